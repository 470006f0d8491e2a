// nefem verify MESH.nefem.h5 [--order Q] [--json]: volume, area, flux, Jacobians, conformity.
#include <cstdio>
#include <memory>

#include "apps/commands.hpp"
#include "apps/common.hpp"
#include "core/error.hpp"
#include "mesh/io/nefem_file.hpp"
#include "verification/verify.hpp"

namespace nefem::app {
namespace {

struct VerifyArgs {
  std::string mesh;
  int order = 20;
  bool json = false, quiet = false;
};

// A surface-stage file: the cells' area, their orientation and the surface's manifoldness.
int verify_surface_file(const VerifyArgs& a, const io::NefemFile& f, const cad::Model& model) {
  const verification::SurfaceReport r =
      verification::verify_surface(model, f.mesh.boundary, std::min(a.order, 16));
  nlohmann::json j;
  j["mesh"] = a.mesh;
  j["stage"] = "surface";
  j["area"] = {{"exact", r.area_exact},
               {"nefem", r.area_nefem},
               {"rel_error", r.area_rel_error},
               {"max_face_rel_error", r.max_face_rel_error},
               {"worst_face", r.worst_face},
               {"max_face_error_ratio", r.max_face_error_ratio},
               {"worst_ratio_face", r.worst_ratio_face}};
  j["jacobians"] = {{"negative", r.inverted_cells}, {"min_ratio", r.min_jacobian_ratio}};
  j["conformity"] = {{"conforming", r.problem.empty()}, {"problem", r.problem}};
  j["triangles"] = f.mesh.boundary.faces.size();
  j["traversing"] = r.traversing;
  j["gs_points"] = f.mesh.boundary.gs_points.size();
  if (a.json) {
    print_json(j);
  } else {
    std::printf("%s (surface mesh)\n", a.mesh.c_str());
    std::printf("  %-12s exact %.15g  nefem %.15g  rel. error %.2e\n", "area", r.area_exact,
                r.area_nefem, r.area_rel_error);
    std::printf("  %-12s worst CAD face %d, rel. error %.2e\n", "face areas", r.worst_face,
                r.max_face_rel_error);
    std::printf("  %-12s worst CAD face %d, error %.3g of max(1e-12 A_f, the file's loop gaps)\n",
                "", r.worst_ratio_face, r.max_face_error_ratio);
    std::printf("  %-12s %d inverted cells, min ratio %.3g\n", "jacobians", r.inverted_cells,
                r.min_jacobian_ratio);
    std::printf("  %-12s %s\n", "conformity", r.problem.empty() ? "yes" : r.problem.c_str());
  }
  if (!r.valid())
    throw Error(ErrorKind::MeshingFailure,
                a.mesh + ": validity failed (" + std::to_string(r.inverted_cells) +
                    " inverted cells" + (r.problem.empty() ? "" : ", " + r.problem) + ")");
  return 0;
}

int run_verify(const VerifyArgs& a) {
  Progress progress(a.quiet);
  if (a.order < 1) throw_bad_usage("--order must be >= 1");
  const io::NefemFile f = io::read(a.mesh);
  const cad::Model model = io::load_model(f, a.mesh);
  progress.say("verify", a.mesh + ": " + std::to_string(f.mesh.tets.size()) + " tets, order " +
                             std::to_string(a.order));
  if (f.mesh.tets.empty()) return verify_surface_file(a, f, model);
  verification::VerifyOptions vo;
  vo.order = a.order;
  const verification::VerifyReport r = verification::verify(model, f.mesh, vo);
  nlohmann::json j;
  j["mesh"] = a.mesh;
  j["order"] = r.order;
  j["volume"] = {{"exact", r.volume_exact},
                 {"nefem", r.volume_nefem},
                 {"rel_error", r.volume_rel_error},
                 {"straight", r.volume_straight},
                 {"straight_rel_error", r.volume_straight_rel_error}};
  j["area"] = {{"exact", r.area_exact}, {"nefem", r.area_nefem}, {"rel_error", r.area_rel_error}};
  j["flux"] = {{"volume_integral", r.flux_volume},
               {"surface_integral", r.flux_surface},
               {"rel_error", r.flux_rel_error}};
  j["jacobians"] = {{"negative", r.negative_cells},
                    {"invalid_tets", r.invalid_tets},
                    {"min_ratio", r.min_jacobian_ratio}};
  j["conformity"] = {{"conforming", r.conformity.conforming()},
                     {"interior_faces", r.conformity.interior_faces},
                     {"boundary_faces", r.conformity.boundary_faces},
                     {"problem", r.conformity.first_problem}};
  j["tets"] = {
      {"straight", r.straight_tets}, {"face_cone", r.face_cone_tets}, {"split", r.split_tets}};
  j["points"] = {{"volume", r.volume_points}, {"surface", r.surface_points}};
  j["model"] = {{"max_edge_gap", r.max_edge_gap},
                {"tolerance", r.model_tolerance},
                {"volume_defined_to", r.volume_defined_to},
                {"gap_edge", r.gap_edge},
                {"gap_faces", r.gap_faces},
                {"open", r.open_model()},
                {"healed", model.heal_gaps()}};
  j["seconds"] = r.seconds;
  const bool ok = r.negative_cells == 0 && r.invalid_tets == 0 && r.conformity.conforming();
  if (a.json) {
    print_json(j);
  } else {
    std::printf("%s (order %d)\n", a.mesh.c_str(), r.order);
    std::printf("  %-12s exact %.15g  nefem %.15g  rel. error %.2e  (straight mesh %.2e)\n",
                "volume", r.volume_exact, r.volume_nefem, r.volume_rel_error,
                r.volume_straight_rel_error);
    std::printf("  %-12s exact %.15g  nefem %.15g  rel. error %.2e\n", "area", r.area_exact,
                r.area_nefem, r.area_rel_error);
    std::printf("  %-12s volume %.15g  surface %.15g  rel. error %.2e\n", "flux", r.flux_volume,
                r.flux_surface, r.flux_rel_error);
    std::printf("  %-12s %d negative, min ratio %.3g\n", "jacobians", r.negative_cells,
                r.min_jacobian_ratio);
    std::printf("  %-12s %s\n", "conformity",
                r.conformity.conforming() ? "yes" : r.conformity.first_problem.c_str());
    if (r.open_model()) {
      std::string faces;
      for (int f : r.gap_faces) faces += (faces.empty() ? "" : ", ") + std::to_string(f);
      std::printf(
          "  %-12s the file's faces do not meet: a gap of %.3g (tolerance %.3g) at CAD "
          "edge %d (faces %s); its volume is defined only to about %.2g relative, and no "
          "mesh's volume or flux is exact beyond the file's gaps%s\n",
          "model", r.max_edge_gap, r.model_tolerance, r.gap_edge, faces.c_str(),
          r.volume_defined_to,
          model.heal_gaps() ? "" : " (nefem mesh --heal closes such edges where it can)");
    }
  }
  if (!ok)
    throw Error(ErrorKind::MeshingFailure,
                a.mesh + ": validity failed (" + std::to_string(r.negative_cells) +
                    " negative cells, " + std::to_string(r.invalid_tets) + " invalid tets" +
                    (r.conformity.conforming() ? "" : ", " + r.conformity.first_problem) + ")");
  return 0;
}

}  // namespace

void register_verify(CLI::App& app, Commands& cmds) {
  auto a = std::make_shared<VerifyArgs>();
  CLI::App* sub =
      app.add_subcommand("verify", "volume, area, flux, Jacobians and conformity of a mesh");
  sub->add_option("mesh", a->mesh, "a .nefem.h5 file")->required();
  sub->add_option("--order", a->order, "quadrature order (default 20)");
  sub->add_flag("--json", a->json, "print one JSON object on stdout");
  sub->add_flag("--quiet", a->quiet, "no progress on stderr");
  sub->callback([a, &cmds] { cmds.run = [a] { return run_verify(*a); }; });
}

}  // namespace nefem::app
