// nefem CLI: pieces shared by `nefem solve` and `nefem study` (the deal.II bridge's options,
// its errors, and its results as JSON).
#pragma once

#include <CLI/CLI.hpp>

#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "core/error.hpp"
#include "solver_bridge/bridge.hpp"

namespace nefem::app {

inline bridge::Preconditioner parse_preconditioner(const std::string& s) {
  if (s == "amg") return bridge::Preconditioner::AMG;
  if (s == "ssor") return bridge::Preconditioner::SSOR;
  throw_bad_usage("--preconditioner '" + s + "': expected amg or ssor");
}

inline bridge::Geometry parse_geometry(const std::string& s) {
  if (s == "nefem") return bridge::Geometry::Nefem;
  if (s == "straight") return bridge::Geometry::Straight;
  if (s == "p2") return bridge::Geometry::P2;
  throw_bad_usage("--geometry '" + s + "': expected nefem, straight or p2");
}

inline void check_problem(const std::string& problem) {
  if (problem != "poisson")
    throw_bad_usage("--problem '" + problem + "': only poisson is available");
}

/// Runs f, turning the bridge's errors into nefem's (exit codes 2, 3, 4, 1).
template <class F>
auto call_bridge(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const bridge::Error& e) {
    switch (e.kind()) {
      case bridge::Error::Kind::BadUsage:
        throw Error(ErrorKind::BadUsage, e.what());
      case bridge::Error::Kind::BadInput:
        throw Error(ErrorKind::BadInput, e.what());
      case bridge::Error::Kind::SolverFailure:
        throw Error(ErrorKind::MeshingFailure, e.what());
      case bridge::Error::Kind::Internal:
        break;
    }
    throw Error(ErrorKind::Internal, e.what());
  }
}

inline nlohmann::json to_json(const bridge::SolveResult& r) {
  nlohmann::json j;
  j["degree"] = r.degree;
  j["geometry"] = r.geometry;
  j["dofs"] = r.dofs;
  j["cells"] = r.cells;
  j["curved_cells"] = r.curved_cells;
  j["boundary_faces"] = r.boundary_faces;
  j["quadrature_points"] = r.quadrature_points;
  j["folded_cells"] = r.folded_cells;
  j["l2_error"] = r.l2_error;
  j["h1_error"] = r.h1_error;
  j["l2_rel_error"] = r.l2_norm > 0 ? r.l2_error / r.l2_norm : 0.0;
  j["h1_rel_error"] = r.h1_seminorm > 0 ? r.h1_error / r.h1_seminorm : 0.0;
  j["volume"] = r.volume;
  j["area"] = r.area;
  j["max_point_error"] = r.max_point_error;
  j["iterations"] = r.iterations;
  j["processes"] = r.processes;
  j["partition"] = {{"min_cells", r.min_owned_cells},
                    {"max_cells", r.max_owned_cells},
                    {"weight_imbalance", r.weight_imbalance},
                    {"weights", "quadrature points per cell"}};
  j["residual"] = r.residual;
  j["preconditioner"] = r.preconditioner;
  j["solver_timings"] = {{"setup", r.setup_seconds},
                         {"assemble", r.assemble_seconds},
                         {"solve", r.solve_seconds},
                         {"errors", r.error_seconds},
                         {"total", r.seconds}};
  return j;
}

}  // namespace nefem::app
