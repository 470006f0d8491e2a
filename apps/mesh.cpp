// nefem mesh MODEL --size H [--spacing F] [--farfield box:K|sphere:K] [--growth G] [--order Q]
//            [--baseline] [--stage surface|volume] [--method nefem|standard] -o OUT.nefem.h5
//            [--msh FILE] [--json]
// --method nefem (default): Gmsh's standard surface -> NEFEM remesher -> grown layer + TetGen
// interior (quadrature/nefem_mesh.hpp). --method standard: Gmsh's standard volume mesh with
// every boundary tet curved (quadrature/curved_mesh.hpp), the baseline of the paper's tables.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>

#include "apps/commands.hpp"
#include "apps/common.hpp"
#include "core/error.hpp"
#include "mesh/cad/distance.hpp"
#include "mesh/io/msh.hpp"
#include "mesh/io/nefem_file.hpp"
#include "mesh/io/xdmf.hpp"
#include "mesh/surface/limits.hpp"
#include "mesh/surface/remesh.hpp"
#include "mesh/surface/standard_mesh.hpp"
#include "mesh/volume/conformity.hpp"
#include "mesh/volume/metrics.hpp"
#include "quadrature/curved_mesh.hpp"
#include "quadrature/element_rules.hpp"
#include "quadrature/nefem_mesh.hpp"
#include "verification/verify.hpp"

namespace nefem::app {
namespace {

struct MeshOptions {
  std::string model, spacing_file, farfield, stage = "volume", method = "nefem", output;
  double size = 0, growth = 0.2;
  int order = 0;
  bool baseline = false, json = false, quiet = false;
  bool heal = false;
  bool no_slide = false;  // --no-slide: GS-points stay where their edge's plane cuts the CAD edge
  bool trim_cubics = false;  // --trim-cubics: validity check 2 (RemeshOptions::trim_cubics)
  std::string command_line;
  std::string msh_file;                                  // --msh FILE: also a Gmsh 4.1 export
  surface::MeshLimits limits;                            // --max-elements
  int max_passes = quad::NefemMeshOptions{}.max_passes;  // --max-passes
  int threads = 0;                                       // --threads (0: every core)
};

std::string fmt_count(double n) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", n);
  return b;
}

std::string fmt_fixed(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4f", x);
  return b;
}

nlohmann::json estimate_json(const surface::ElementEstimate& e) {
  return {{"tets", e.tets},
          {"triangles", e.triangles},
          {"min_size", e.min_size},
          {"model_size", e.model_size}};
}

std::vector<std::array<int, 3>> triangles(const surface::BoundaryMesh& b) {
  std::vector<std::array<int, 3>> t;
  t.reserve(b.faces.size());
  for (const auto& f : b.faces) t.push_back(f.nodes);
  return t;
}

io::PrecomputedRules precompute(const quad::ElementRules& rules, int order) {
  io::PrecomputedRules p;
  p.order = order;
  p.element_offsets.push_back(0);
  for (int t = 0; t < rules.num_tets(); ++t) {
    const quad::VolumeRule q = rules.element_rule(t, order);
    p.element_points.insert(p.element_points.end(), q.points.begin(), q.points.end());
    p.element_weights.insert(p.element_weights.end(), q.weights.begin(), q.weights.end());
    p.element_offsets.push_back(static_cast<std::int64_t>(p.element_points.size()));
  }
  p.face_offsets.push_back(0);
  for (int f = 0; f < rules.num_boundary_faces(); ++f) {
    const quad::FaceRule q = rules.boundary_face_rule(f, order);
    p.face_points.insert(p.face_points.end(), q.points.begin(), q.points.end());
    p.face_weights.insert(p.face_weights.end(), q.weights.begin(), q.weights.end());
    p.face_normals.insert(p.face_normals.end(), q.normals.begin(), q.normals.end());
    p.face_offsets.push_back(static_cast<std::int64_t>(p.face_points.size()));
  }
  return p;
}

// The NEFEM surface's figures (DESIGN.md §7: nefem_surface.*).
nlohmann::json nefem_surface_json(const surface::RemeshReport& rep,
                                  const verification::SurfaceReport& fig) {
  return {{"triangles", rep.triangles},
          {"traversing", rep.traversing},
          {"gs_points", rep.gs_points},
          {"min_normalized_edge", rep.min_normalized_edge},
          {"max_normalized_edge", rep.max_normalized_edge},
          {"area_rel_error", fig.area_rel_error},
          {"max_face_area_rel_error", fig.max_face_rel_error},
          {"worst_face", fig.worst_face},
          {"max_face_error_ratio", fig.max_face_error_ratio},
          {"worst_ratio_face", fig.worst_ratio_face},
          {"inverted_cells", fig.inverted_cells},
          {"min_cell_jacobian_ratio", fig.min_jacobian_ratio},
          {"collapses", rep.collapses},
          {"flips", rep.flips},
          {"moves", rep.moves},
          {"splits", rep.splits},
          {"slides", rep.slides},
          {"cubic_sub_edges", rep.cubic_sub_edges},
          {"min_cell_quality", rep.min_cell_quality},
          {"blocked", rep.blocked}};
}

// Fills the file's model, spacing and provenance, and writes it with its exports: each is staged
// under its temporary name first, then all are moved into place together, so an error or an
// interruption on the way leaves none of them (and every earlier file at those paths as it was).
void write_outputs(const MeshOptions& o, const cad::Model& model, const surface::Spacing& spacing,
                   io::NefemFile& file, nlohmann::json& j, Progress& progress,
                   const CancelToken& cancel) {
  const surface::Spacing* h = &spacing;
  file.brep_text = cad::brep_text(model);
  file.brep_counts = io::counts_of(model);
  file.heal_gaps = model.heal_gaps();
  file.ref_volume = model.reference().volume;
  file.ref_area = model.reference().area;
  file.closed_form = model.reference().closed_form;
  file.size_h = o.size > 0 ? o.size : h->background();
  nlohmann::json sp = {{"size", o.size},
                       {"spacing_file", o.spacing_file},
                       {"farfield", o.farfield},
                       {"growth", o.growth},
                       {"stage", o.stage}};
  file.spacing_json = sp.dump();
  file.provenance.tool_version = NEFEM_VERSION;
  file.provenance.input_name = o.model;
  file.provenance.input_hash =
      o.model.rfind("builtin:", 0) == 0 ? io::fnv1a64_hex(o.model) : io::hash_file(o.model);
  file.provenance.options = o.command_line;
  std::vector<io::AtomicFile> staged;
  staged.push_back(io::stage(file, o.output));
  // Exports of the straight mesh: the XDMF sidecar (always) and, with --msh, Gmsh 4.1.
  staged.push_back(io::stage_xdmf(file, o.output));
  j["xdmf"] = staged.back().path();
  j["msh"] = nullptr;
  if (!o.msh_file.empty()) {
    staged.push_back(io::stage_msh(file, o.msh_file));
    j["msh"] = o.msh_file;
  }
  cancel.check("writing " + o.output);
  for (io::AtomicFile& f : staged) {
    f.commit();
    progress.say("done", "wrote " + f.path());
  }
}

int run_mesh(const MeshOptions& o) {
  Progress progress(o.quiet);
  nlohmann::json j;
  nlohmann::json timings;
  const auto start = std::chrono::steady_clock::now();
  if (o.stage != "surface" && o.stage != "volume")
    throw_bad_usage("--stage '" + o.stage + "': expected surface or volume");
  if (o.size <= 0 && o.spacing_file.empty())
    throw_bad_usage("mesh: give --size H or --spacing FILE");
  if (o.order < 0) throw_bad_usage("--order must be >= 0");
  if (o.method != "nefem" && o.method != "standard")
    throw_bad_usage("--method '" + o.method + "': expected nefem or standard");
  if (!(o.limits.max_elements >= 1))
    throw_bad_usage("--max-elements must be at least 1 (default 5e7)");
  // Unwritable outputs are refused before any work (and checked again when written).
  io::check_output_path(o.output);
  io::check_output_path(io::xdmf_path_for(o.output));
  if (!o.msh_file.empty()) io::check_output_path(o.msh_file);
  const CancelToken cancel = cancel_token();
  const bool volume_run = o.stage == "volume";

  // Spacing first: a bad spacing file costs no meshing.
  std::unique_ptr<surface::Spacing> h =
      o.spacing_file.empty()
          ? std::make_unique<surface::Spacing>(o.size)
          : std::make_unique<surface::Spacing>(surface::Spacing::from_json_file(o.spacing_file));
  cad::LoadOptions lo;
  lo.heal_gaps = o.heal;
  const LoadedModel lm = load(o.model, o.farfield, lo);
  const cad::Model& model = lm.model();
  timings["cad"] = progress.lap();
  progress.say("cad", model.name() + ": " + std::to_string(model.num_faces()) + " faces, " +
                          std::to_string(model.num_edges()) + " edges");
  std::unique_ptr<cad::DistanceField> distance;
  if (lm.domain) {
    const double H = o.size > 0 ? o.size : h->background();
    surface::Growth g;
    g.size = H;
    g.rate = o.growth;
    g.far = model.bbox().max_extent() / 10;
    // The body's size grows away from it up to h_far, whether H is --size or the background
    // of a spacing file (whose sources are kept).
    if (o.spacing_file.empty())
      h = std::make_unique<surface::Spacing>(std::max(H, g.far));
    else
      h->set_background(std::max(H, g.far));
    // The limits first, on the distance to the body's box (no farther than the body, so the
    // estimate errs high): the distance field below costs in proportion to the spacing.
    surface::Spacing probe = *h;
    surface::Growth gb = g;
    gb.distance = [b = lm.body.bbox()](const Vec3& x) {
      return (x - x.cwiseMax(b.lo).cwiseMin(b.hi)).norm();
    };
    probe.set_growth(gb);
    j["estimate"] = estimate_json(surface::check_limits(model, probe, o.limits, volume_run));
    // Sampled at half the body spacing: h = H + g d is then within g H / 4 of its value.
    distance = std::make_unique<cad::DistanceField>(lm.body, 0.5 * H);
    g.distance = [d = distance.get()](const Vec3& x) { return (*d)(x); };
    g.distance_within = [d = distance.get()](const Vec3& x, double cap) {
      return d->within(x, cap);
    };
    h->set_growth(g);
  } else {
    j["estimate"] = estimate_json(surface::check_limits(model, *h, o.limits, volume_run));
  }
  progress.say("cad", "estimate: about " + fmt_count(j["estimate"]["tets"].get<double>()) +
                          " tets, " + fmt_count(j["estimate"]["triangles"].get<double>()) +
                          " boundary triangles");
  cancel.check("loading " + o.model);

  // Writes the file and its exports, and closes the timings.
  auto write_and_time = [&](io::NefemFile& file) {
    write_outputs(o, model, *h, file, j, progress, cancel);
    timings["write"] = progress.lap();
    timings["total"] =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    j["timings"] = timings;
    j["output"] = o.output;
  };
  surface::GmshOptions gopt;
  gopt.dim = o.stage == "surface" ? 2 : 3;
  gopt.cancel = cancel;
  if (o.stage == "surface") {
    // The NEFEM surface: the standard mesh remeshed to the spacing across CAD curves.
    progress.say("surface", "standard mesh by Gmsh");
    const surface::RawSurface raw = surface::gmsh_mesh_raw(model, *h, gopt);
    std::vector<std::array<int, 3>> fem_tris;
    for (const auto& t : raw.triangles) fem_tris.push_back(t.v);
    const auto fem = volume::normalized_edge_lengths(raw.nodes, fem_tris, *h);
    timings["surface"] = progress.lap();
    progress.say("surface", std::to_string(fem_tris.size()) + " triangles, min normalised edge " +
                                std::to_string(fem.min));
    j["fem_surface"] = {{"triangles", fem_tris.size()},
                        {"min_normalized_edge", fem.min},
                        {"max_normalized_edge", fem.max}};
    progress.say("remesh", "collapsing edges shorter than the spacing across CAD curves");
    surface::RemeshReport rep;
    volume::VolumeMesh vm;
    surface::RemeshOptions ropt;
    // Every new cell must also pass the quadrature's dense orientation test.
    const quad::CellRules check(8);
    ropt.cell_check = [&model, &check](const surface::CellSpec& c) {
      return quad::orientation(quad::make_cell(model, c), check).negative_points == 0;
    };
    ropt.cancel = cancel;
    ropt.slide = !o.no_slide;
    ropt.trim_cubics = o.trim_cubics;
    vm.boundary = surface::remesh(model, raw, *h, ropt, &rep);
    surface::check_element_count(model, vm.boundary.faces.size(), o.limits, false);
    timings["remesh"] = progress.lap();
    progress.say("remesh", std::to_string(rep.collapses) + " collapses, " +
                               std::to_string(rep.flips) + " flips, " + std::to_string(rep.moves) +
                               " moves, " + std::to_string(rep.splits) + " splits, " +
                               std::to_string(rep.slides) + " GS-point slides; " +
                               std::to_string(rep.traversing) + " traversing triangles, " +
                               std::to_string(rep.gs_points) + " GS-points, min normalised edge " +
                               std::to_string(rep.min_normalized_edge));
    for (const auto& b : rep.blocked) progress.say("remesh", b);
    const verification::SurfaceReport fig = verification::verify_surface(model, vm.boundary);
    timings["quadrature"] = progress.lap();
    j["nefem_surface"] = nefem_surface_json(rep, fig);
    j["method"] = "nefem";
    j["validity"] = {{"negative_jacobian_cells", fig.inverted_cells},
                     {"invalid_tets", 0},
                     {"min_jacobian_ratio", fig.min_jacobian_ratio},
                     {"conforming", fig.problem.empty()}};
    if (!fig.valid())
      throw Error(ErrorKind::MeshingFailure,
                  model.name() + ": the NEFEM surface has " + std::to_string(fig.inverted_cells) +
                      " inverted cells" + (fig.problem.empty() ? "" : ", " + fig.problem) +
                      "; nothing written");
    io::NefemFile file;
    file.mesh = vm;
    write_and_time(file);
    if (o.json) {
      print_json(j);
    } else {
      std::printf("%s -> %s (NEFEM surface)\n", model.name().c_str(), o.output.c_str());
      std::printf("  %-34s %zu -> %d\n", "triangles (FEM -> NEFEM)", fem_tris.size(),
                  rep.triangles);
      std::printf("  %-34s %.4f -> %.4f (x%.2f)\n", "min normalised edge", fem.min,
                  rep.min_normalized_edge, rep.min_normalized_edge / fem.min);
      std::printf("  %-34s %.4f\n", "max normalised edge", rep.max_normalized_edge);
      std::printf("  %-34s %d / %d\n", "traversing triangles / GS-points", rep.traversing,
                  rep.gs_points);
      std::printf("  %-34s %.3g\n", "surface area rel. error",
                  j["nefem_surface"]["area_rel_error"].get<double>());
      std::printf("  %-34s %.3g (face %d)\n", "worst face's area rel. error",
                  j["nefem_surface"]["max_face_area_rel_error"].get<double>(),
                  j["nefem_surface"]["worst_face"].get<int>());
      std::printf("  %-34s %.2f s\n", "total time", timings["total"].get<double>());
    }
    return 0;
  }
  const surface::Spacing user_h =
      *h;  // as given: the baseline and the figures use it, not the refined one
  const volume::VolumeMesh* mesh = nullptr;
  const quad::ElementRules* rules_ptr = nullptr;
  quad::CurvedStandardMesh cm;
  quad::NefemMesh nm;
  double rules_seconds = 0;  // the element rules built inside nefem_mesh
  int layer_tets = 0;
  if (o.method == "nefem") {
    // Standard surface -> NEFEM remesher -> layer + TetGen -> rules (quadrature/nefem_mesh.hpp).
    progress.say("surface", "standard mesh by Gmsh, NEFEM remesher, layer, TetGen interior");
    quad::NefemMeshOptions nopt;
    nopt.cancel = cancel;
    nopt.remesh.slide = !o.no_slide;
    nopt.remesh.trim_cubics = o.trim_cubics;
    // Around a body the layer grows into open space: every curved face gets its tet, so no
    // interior tet touches a curved edge alone. Inside a solid the layers of facing walls meet
    // in its thin parts, and only the traversing faces grow (screw.step at 3.63: 0 invalid tets
    // after one respacing that way, 2 after five with every curved face).
    nopt.layer.grow_curved = lm.domain.has_value();
    nopt.max_passes = o.max_passes;
    nopt.threads = o.threads;
    nopt.on_pass = [&](const std::string& line) { progress.say("surface", line); };
    nm = quad::nefem_mesh(model, *h, nopt);
    if (nm.passes > 0)
      progress.say("surface", "meshed " + std::to_string(nm.passes) +
                                  " more times, refined around " + std::to_string(nm.refined_tets) +
                                  " tets with no valid cone split and " +
                                  std::to_string(nm.refined_triangles) +
                                  " surface triangles that cross another");
    // Each stage's time summed over the passes (quadrature/nefem_mesh.hpp); the rules built
    // inside nefem_mesh count under quadrature, with the checks below.
    timings["surface"] = nm.surface_seconds;
    timings["remesh"] = nm.remesh_seconds;
    timings["layer"] = nm.layer_seconds;
    timings["interior"] = nm.interior_seconds;
    timings["respace"] = nm.respace_seconds;
    rules_seconds = nm.rules_seconds;
    progress.lap();
    if (!nm.weak_tets.empty())
      throw Error(ErrorKind::MeshingFailure,
                  model.name() + ": the mesh is not valid: " + std::to_string(nm.weak_tets.size()) +
                      " tets (tet " + std::to_string(nm.weak_tets.front()) +
                      " first) pass the validity samples but have a non-positive quadrature " +
                      "weight at order 20, nefem verify's; nothing written");
    mesh = nm.mesh.get();
    rules_ptr = nm.rules.get();
    j["refined_tets"] = nm.refined_tets;
    j["refined_triangles"] = nm.refined_triangles;
    j["refined_line_sources"] = nm.refined_line_sources;
    j["split_edges"] = nm.split_edges;
    j["mended"] = nm.mended;
    j["layer_regrowths"] = nm.local_rounds;
    j["relax"] = {{"moved", nm.relax.moved},
                  {"undone", nm.relax.undone},
                  {"min_before", nm.relax.before},
                  {"min_after", nm.relax.after}};
    j["collapse"] = {{"collapsed", nm.collapse.collapsed},
                     {"undone", nm.collapse.undone},
                     {"min_before", nm.collapse.before},
                     {"min_after", nm.collapse.after}};
    j["fem_surface"] = {{"triangles", nm.fem_triangles},
                        {"min_normalized_edge", nm.fem_surface.min},
                        {"max_normalized_edge", nm.fem_surface.max}};
    const verification::SurfaceReport fig = verification::verify_surface(model, mesh->boundary);
    const auto& rep = nm.remesh;
    j["nefem_surface"] = nefem_surface_json(rep, fig);
    const auto& vr = nm.volume;
    j["layer"] = {{"traversing", vr.traversing},
                  {"layer_tets", vr.layer_tets},
                  {"closing_tets", vr.closing_tets},
                  {"gap_tets", vr.gap_tets},
                  {"merged_tops", vr.merged_tops},
                  {"collapsed", vr.collapsed},
                  {"unplaced", vr.unplaced},
                  {"repairs", vr.repairs},
                  {"recoveries", vr.recoveries},
                  {"interior_tets", vr.interior_tets},
                  {"interior_nodes", vr.interior_nodes},
                  {"regions", vr.regions},
                  {"kept_regions", vr.kept_regions}};
    layer_tets = vr.layer_tets;
    j["method"] = "nefem";
    progress.say("layer", std::to_string(vr.layer_tets) + " layer tets (" +
                              std::to_string(vr.closing_tets) + " closing), " +
                              std::to_string(vr.unplaced) + " traversing triangles left to TetGen");
    progress.say("interior", std::to_string(vr.interior_tets) + " tets by TetGen, " +
                                 std::to_string(vr.interior_nodes) + " interior nodes, " +
                                 std::to_string(vr.kept_regions) + " of " +
                                 std::to_string(vr.regions) + " regions inside the domain");
    if (nm.mended > 0)
      progress.say("interior", "mended invalid tets in place: " + std::to_string(nm.mended) +
                                   " stars over curved edges and edge removals");
    if (nm.relax.moved > 0)
      progress.say("interior", "moved " + std::to_string(nm.relax.moved) +
                                   " interior nodes off their short edges: min normalised edge at "
                                   "interior nodes " +
                                   fmt_fixed(nm.relax.before) + " -> " + fmt_fixed(nm.relax.after));
    if (nm.collapse.collapsed > 0)
      progress.say("interior",
                   "collapsed " + std::to_string(nm.collapse.collapsed) +
                       " interior nodes at edges still short: " + fmt_fixed(nm.collapse.before) +
                       " -> " + fmt_fixed(nm.collapse.after));
  } else {
    // The standard mesh, refined where a tet is too coarse for the curvature (curved_mesh.hpp).
    progress.say("surface", "standard mesh by Gmsh");
    cm = quad::curved_standard_mesh(model, *h, gopt, 3);
    if (cm.passes > 0)
      progress.say("surface", "meshed " + std::to_string(cm.passes) +
                                  " more times, refined around " + std::to_string(cm.refined_tets) +
                                  " tets with no valid cone split");
    if (cm.mended > 0)
      progress.say("surface", "mended invalid tets in place: " + std::to_string(cm.mended) +
                                  " stars over curved edges and edge removals");
    if (cm.split_edges > 0)
      progress.say("surface", "split " + std::to_string(cm.split_edges) +
                                  " interior edges of tets with no valid cone split");
    mesh = cm.mesh.get();
    rules_ptr = cm.rules.get();
    j["refined_tets"] = cm.refined_tets;
    j["split_edges"] = cm.split_edges;
    j["mended"] = cm.mended;
    timings["surface"] = progress.lap();
    const auto tris = triangles(mesh->boundary);
    const auto fem = volume::normalized_edge_lengths(mesh->boundary.nodes, tris, *h);
    j["fem_surface"] = {{"triangles", tris.size()},
                        {"min_normalized_edge", fem.min},
                        {"max_normalized_edge", fem.max}};
    // Every boundary element curved with a one-face sub-mesh (no traversing elements).
    timings["remesh"] = 0.0;
    timings["layer"] = 0.0;
    const double area =
        quad::total_area(*rules_ptr, 16);  // round-off on smooth cells (docs/QUADRATURE.md)
    j["nefem_surface"] = {
        {"triangles", tris.size()},
        {"traversing", 0},
        {"gs_points", 0},
        {"min_normalized_edge", fem.min},
        {"max_normalized_edge", fem.max},
        {"area_rel_error", std::abs(area - model.reference().area) / model.reference().area}};
    j["method"] = "standard";
    timings["interior"] = cm.gmsh_seconds;
  }
  const volume::VolumeMesh& vm = *mesh;
  const quad::ElementRules& rules = *rules_ptr;
  surface::check_element_count(model, vm.tets.size(), o.limits, true);
  const auto tris = triangles(vm.boundary);
  const double fem_min = j["fem_surface"]["min_normalized_edge"].get<double>();
  const double fem_max = j["fem_surface"]["max_normalized_edge"].get<double>();
  progress.say("surface", std::to_string(tris.size()) +
                              " boundary triangles, FEM min normalised edge " +
                              std::to_string(fem_min));
  if (o.stage == "volume") {
    const auto vol = volume::normalized_edge_lengths(vm.boundary.nodes, vm.tets, user_h);
    const auto q = volume::tet_quality(vm.boundary.nodes, vm.tets);
    const auto counts = rules.counts();
    j["volume"] = {{"nodes", vm.boundary.nodes.size()},
                   {"tets", vm.tets.size()},
                   {"layer_tets", layer_tets},
                   {"curved_tets", counts.face_cone + counts.split},
                   {"min_normalized_edge", vol.min},
                   {"max_normalized_edge", vol.max},
                   {"min_dihedral_deg", q.min_dihedral_deg},
                   {"max_dihedral_deg", q.max_dihedral_deg},
                   {"max_radius_edge", q.max_radius_edge}};
    if (o.baseline) {
      // Gmsh's standard volume mesh of the same CAD and spacing (straight, as Gmsh gives it).
      progress.say("baseline", "Gmsh's standard volume mesh");
      surface::GmshOptions bopt;
      bopt.dim = 3;
      bopt.cancel = cancel;
      const surface::StandardMesh sm = surface::gmsh_mesh(model, user_h, bopt);
      const auto bvol = volume::normalized_edge_lengths(sm.boundary.nodes, sm.tets, user_h);
      j["baseline"] = {
          {"tets", sm.tets.size()}, {"min_normalized_edge", bvol.min}, {"seconds", sm.seconds}};
      j["increase_factor"] = bvol.min > 0 ? vol.min / bvol.min : 0.0;
      progress.lap();
    }
  }
  const auto& v = rules.validity();
  const auto conf = volume::check_conformity(vm);
  const bool conforming = o.stage == "surface" || conf.conforming();
  j["validity"] = {{"negative_jacobian_cells", v.negative_cells + v.negative_surface_cells},
                   {"invalid_tets", v.invalid_tets},
                   {"min_jacobian_ratio", v.min_ratio},
                   {"conforming", conforming}};
  io::NefemFile file;
  if (o.order > 0 && o.stage == "volume") file.rules.push_back(precompute(rules, o.order));
  timings["quadrature"] = rules_seconds + progress.lap();
  if (!v.valid() || !conforming) {
    throw Error(ErrorKind::MeshingFailure,
                model.name() + ": the mesh is not valid (" + std::to_string(v.negative_cells) +
                    " negative 3D cells, " + std::to_string(v.negative_surface_cells) +
                    " inverted surface cells, " + std::to_string(v.invalid_tets) + " invalid tets" +
                    (conforming ? std::string() : ", " + conf.first_problem) + ")" +
                    (v.invalid_tets > 0 ? ": " + rules.describe_invalid(3) +
                                              "; refine the spacing there (a smaller --size, "
                                              "a point source, or more --max-passes)"
                                        : std::string()) +
                    "; nothing written");
  }
  for (int t = 0; t < rules.num_tets(); ++t)
    file.tet_kinds.push_back(static_cast<std::int8_t>(rules.kind(t)));
  file.mesh = vm;
  write_and_time(file);
  if (o.json) {
    print_json(j);
  } else {
    std::printf("%s -> %s\n", model.name().c_str(), o.output.c_str());
    std::printf("  %-34s %zu\n", "boundary triangles", tris.size());
    std::printf("  %-34s %.4f / %.4f\n", "FEM surface min / max norm. edge", fem_min, fem_max);
    if (j.contains("volume")) {
      std::printf("  %-34s %zu / %zu\n", "nodes / tets", j["volume"]["nodes"].get<std::size_t>(),
                  j["volume"]["tets"].get<std::size_t>());
      std::printf("  %-34s %d\n", "curved tets", j["volume"]["curved_tets"].get<int>());
      std::printf("  %-34s %d\n", "layer tets", layer_tets);
      std::printf("  %-34s %.4f / %.4f\n", "volume min / max norm. edge",
                  j["volume"]["min_normalized_edge"].get<double>(),
                  j["volume"]["max_normalized_edge"].get<double>());
      std::printf("  %-34s %.2f\n", "min dihedral (deg)",
                  j["volume"]["min_dihedral_deg"].get<double>());
      if (j.contains("baseline"))
        std::printf("  %-34s %zu tets, min norm. edge %.4f, %.2f s (increase factor %.2f)\n",
                    "Gmsh standard volume mesh", j["baseline"]["tets"].get<std::size_t>(),
                    j["baseline"]["min_normalized_edge"].get<double>(),
                    j["baseline"]["seconds"].get<double>(), j["increase_factor"].get<double>());
    }
    std::printf("  %-34s %.3g\n", "surface area rel. error",
                j["nefem_surface"]["area_rel_error"].get<double>());
    std::printf("  %-34s %.3g\n", "min Jacobian ratio", v.min_ratio);
    std::printf("  %-34s %.2f s\n", "total time", timings["total"].get<double>());
  }
  return 0;
}

}  // namespace

void register_mesh(CLI::App& app, Commands& cmds) {
  auto o = std::make_shared<MeshOptions>();
  CLI::App* sub = app.add_subcommand("mesh", "mesh a model and write OUT.nefem.h5");
  sub->add_option("model", o->model, "CAD file or builtin:NAME")->required();
  sub->add_option("--size", o->size, "uniform spacing H (model units)");
  sub->add_option("--spacing", o->spacing_file,
                  "spacing file (JSON: background, point and line sources)");
  sub->add_option("--farfield", o->farfield, "mesh the flow domain inside box:K or sphere:K");
  sub->add_option("--growth", o->growth, "farfield growth rate g of h = H + g d (default 0.2)");
  sub->add_option("--order", o->order, "also store element and face rules of order Q in the file");
  sub->add_flag("--baseline", o->baseline, "report the standard Gmsh mesh's figures too");
  sub->add_flag("--no-slide", o->no_slide,
                "keep each GS-point where its edge's plane cuts the CAD curve (no sliding)");
  sub->add_flag("--trim-cubics", o->trim_cubics,
                "a sub-edge that would cut a trimming curve follows a cubic in (u,v) instead");
  sub->add_flag(
      "--heal", o->heal,
      "close the slits of a B-rep whose faces disagree on an edge: where one face's trace "
      "lies on the other's surface, it becomes the edge of both; where neither does, the edge "
      "follows the surfaces' intersection, if every such edge can (off: the file as it is)");
  sub->add_option("--stage", o->stage, "surface or volume (default volume)");
  sub->add_option(
      "--method", o->method,
      "nefem (default: remesher, layer, TetGen) or standard (Gmsh's volume mesh, curved)");
  sub->add_option("-o,--output", o->output, "output .nefem.h5 file")->required();
  sub->add_option("--msh", o->msh_file, "also write the straight mesh as a Gmsh 4.1 .msh file");
  sub->add_option("--max-passes", o->max_passes,
                  "times the model is meshed again with the spacing refined around invalid tets "
                  "(--method nefem; default " +
                      std::to_string(o->max_passes) + ")")
      ->check(CLI::Range(0, 20));
  add_threads_option(sub, o->threads, "the mesh and its rules are the same for any count");
  sub->add_option("--max-elements", o->limits.max_elements,
                  "refuse a run of more tets (triangles with --stage surface) than this: on the "
                  "estimate from the spacing before meshing and on the real count after; exit 2 "
                  "(bad usage: change --size/--spacing or raise the limit; default 5e7)");
  sub->add_flag("--json", o->json, "print one JSON object on stdout");
  sub->add_flag("--quiet", o->quiet, "no progress on stderr");
  sub->callback([o, &cmds, sub] {
    o->command_line.clear();
    for (const auto* opt : sub->get_options())
      // The output path and display flags are not inputs: the same mesh gives the same bytes.
      if (opt->count() > 0 && !opt->get_name().empty() && opt->get_name() != "--help" &&
          opt->get_name() != "--output" && opt->get_name() != "--json" &&
          opt->get_name() != "--quiet" && opt->get_name() != "--msh" &&
          opt->get_name() != "--max-elements")
        o->command_line +=
            (o->command_line.empty() ? "" : " ") + opt->get_name() + "=" + opt->as<std::string>();
    cmds.run = [o] { return run_mesh(*o); };
  });
}

}  // namespace nefem::app
