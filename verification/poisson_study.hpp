// nefem — Poisson verification with a manufactured solution (`nefem solve`, `nefem study`).
//
// Manufactured solution, scaled to the model: with c the bounding box's centre, L its largest
// extent and k = 2 / L (so that k (x - c) spans [-1, 1] along the longest side),
//   u(x) = sin(X) cos(Y) exp(Z / 2),   (X, Y, Z) = k (x - c),
//   -lap u = f = (7/4) k^2 u.
// On builtin:sphere this is u = sin(x) cos(y) exp(z/2).
//
// Study: for every size H the model is meshed by Gmsh (surface::gmsh_mesh, uniform spacing H;
// where a tet has no valid NEFEM decomposition the spacing is halved around it and the model is
// meshed again, as `nefem mesh` does), its ElementRules are built and, for every degree p, the
// problem is solved through the deal.II bridge:
//   rows           NEFEM: exact geometry, the element and face rules of order 2p + 2;
//   baseline_rows  the isoparametric baselines on the same mesh (StudyOptions::baselines), each
//                  row naming its geometry:
//                  "straight": straight tets, QGaussSimplex, straight faces and normals;
//                  "p2": MappingFEField of FE_SimplexP<3>(2) with boundary edge nodes on the
//                        B-rep, QGaussSimplex through it, the P2 faces' normals;
//                  both with Nitsche data from the true boundary (bridge.hpp) and errors on
//                  their own domain. baseline_rows are ordered by baseline, then degree, then
//                  size.
// Rates. Gmsh's meshes at a nominal H differ in density from it, so a rate is measured against
// the mesh's own size h_eff = (|Omega| / tets)^(1/3):
//   rate = log(e_prev / e) / log(h_eff_prev / h_eff), between consecutive sizes of a degree.
// The solver is passed in (the bridge's solve_poisson lives in libnefem_dealii, which links this
// library), so verification does not link deal.II.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/cancel.hpp"
#include "core/vec.hpp"
#include "mesh/cad/model.hpp"
#include "mesh/surface/limits.hpp"
#include "solver_bridge/bridge.hpp"

namespace nefem::verification {

struct Manufactured {
  Vec3 centre{0, 0, 0};
  double k = 1;
  double u(const Vec3& x) const;
  Vec3 grad(const Vec3& x) const;
  double f(const Vec3& x) const;  ///< -lap u
  static Manufactured for_model(const cad::Model& model);
  /// The problem for the bridge (its functions copy this object). Neumann data on the CAD faces
  /// `neumann_faces` and, with `neumann_side` one of "+x", "-x", "+y", "-y", "+z", "-z", on the
  /// boundary points on that side of the centre (x > c_x for "+x"): a mixed problem on a model
  /// of one CAD face. Throws Error(BadUsage) for another side.
  bridge::PoissonProblem problem(const std::vector<int>& neumann_faces = {},
                                 const std::string& neumann_side = {}) const;
  std::string describe() const;
};

using PoissonSolver = std::function<bridge::SolveResult(
    const bridge::Mesh&, const bridge::PoissonProblem&, const bridge::SolveOptions&)>;

struct StudyOptions {
  std::vector<double> sizes;
  std::vector<int> degrees{1, 2, 3};
  int order = 0;  ///< quadrature order; 0: bridge::default_order(p) = 2p + 2
  std::vector<bridge::Geometry> baselines{bridge::Geometry::Straight, bridge::Geometry::P2};
  double penalty = 10;
  bridge::Preconditioner preconditioner = bridge::Preconditioner::AMG;
  std::vector<int> neumann_faces;
  std::string neumann_side;  ///< see Manufactured::problem
  /// Every size is checked against these before it is meshed (its estimate) and after (its
  /// tets): Error(BadUsage) beyond them (mesh/surface/limits.hpp).
  surface::MeshLimits limits;
  CancelToken cancel;  ///< checked before and after every mesh and solve
};

struct StudyRow {
  double h = 0;      ///< nominal size H
  double h_eff = 0;  ///< (|Omega| / tets)^(1/3)
  int degree = 0;
  std::string geometry;  ///< "nefem", "straight" or "p2"
  std::size_t tets = 0, dofs = 0;
  double l2_error = 0, h1_error = 0;
  std::optional<double> rate_l2, rate_h1;  ///< against the previous size of the degree
  int iterations = 0;
  double seconds = 0;
};

struct StudyMesh {
  double h = 0, h_eff = 0;
  std::size_t nodes = 0, tets = 0, curved_tets = 0, boundary_faces = 0;
  int refined_tets = 0;
  double seconds = 0;
};

struct StudyReport {
  std::string model, solution;
  std::vector<StudyMesh> meshes;
  std::vector<StudyRow> rows, baseline_rows;
  double seconds = 0;
};

/// Fills rate_l2 and rate_h1 of rows grouped by geometry and degree (each group in the order of
/// the sizes): a row's rates are against the previous row of its group; a group's first row has
/// none.
void fill_rates(std::vector<StudyRow>& rows);

/// Runs the study. `progress` (may be empty) gets one line per solve. Throws Error(BadUsage) on
/// empty or non-positive sizes or degrees, Error(MeshingFailure) if a size gives no valid mesh.
StudyReport poisson_study(const cad::Model& model, const StudyOptions& options,
                          const PoissonSolver& solve,
                          const std::function<void(const std::string&)>& progress = {});

}  // namespace nefem::verification
