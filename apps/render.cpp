// nefem render MESH.nefem.h5 --view surface|clip|layer|compare -o F.png [--width W] [--height H]
// Pictures of a mesh file, drawn by VTK (mesh/io/vtk_render.hpp, views in render_views.hpp):
//   surface  the boundary mesh, traversing faces and GS-points highlighted, CAD curves drawn;
//   clip     the volume mesh crinkle-clipped at the body's mid-plane y, curved tets coloured;
//   layer    the curved (NEFEM layer) tets in green over the surface mesh;
//   compare  Gmsh's standard FEM surface mesh of the same B-rep and spacing, next to nefem's.
// All with one fixed isometric camera fitted to the body, so reruns give the same picture.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "apps/commands.hpp"
#include "apps/common.hpp"
#include "core/error.hpp"
#include "mesh/cad/model.hpp"
#include "mesh/io/nefem_file.hpp"
#include "mesh/io/render_views.hpp"
#include "mesh/io/vtk_render.hpp"
#include "mesh/surface/standard_mesh.hpp"
#include "mesh/volume/metrics.hpp"

namespace nefem::app {
namespace {

struct RenderArgs {
  std::string mesh, view = "surface", output;
  int width = 0, height = 900;  // width 0: 1200 per panel
  bool json = false, quiet = false;
};

std::string fixed(double x, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}

// The spacing the file was meshed with, on the body: its spacing file when it is still there,
// else the uniform size H (a farfield's growth is H + g d, which is H on the body).
surface::Spacing body_spacing(const io::NefemFile& f) {
  const auto j =
      nlohmann::json::parse(f.spacing_json.empty() ? "{}" : f.spacing_json, nullptr, false);
  if (j.is_object() && j.contains("spacing_file") && j["spacing_file"].is_string()) {
    const std::string file = j["spacing_file"].get<std::string>();
    if (!file.empty() && std::filesystem::exists(file))
      return surface::Spacing::from_json_file(file);
  }
  return surface::Spacing(f.size_h);
}

std::vector<std::array<int, 3>> body_triangles(const io::NefemFile& f, const io::MeshViews& views) {
  std::vector<std::array<int, 3>> tris;
  const auto faces = views.body_faces();
  for (const auto& bf : f.mesh.boundary.faces)
    if (std::binary_search(faces.begin(), faces.end(), bf.cells.front().face))
      tris.push_back(bf.nodes);
  return tris;
}

// Gmsh's standard surface mesh of the body's faces (a farfield's outer faces left out), with the
// same spacing, as the left panel of the comparison.
io::Panel gmsh_panel(const cad::Model& model, const io::MeshViews& views, const surface::Spacing& h,
                     nlohmann::json& out) {
  const std::vector<int> faces = views.body_faces();
  std::optional<cad::Model> sub;
  if (views.farfield()) {
    cad::LoadOptions lo;
    lo.allow_open = true;
    sub = cad::load_brep_text(cad::brep_text(model, faces), model.name() + " (body faces)", lo);
  }
  const cad::Model& body = sub ? *sub : model;
  surface::GmshOptions g;
  g.dim = 2;
  const surface::RawSurface raw = surface::gmsh_mesh_raw(body, h, g);
  // The body model's faces in the file model's numbering: the face that holds the centroid of
  // the body face's first triangle.
  std::vector<int> to_model(static_cast<std::size_t>(body.num_faces()), -1);
  if (!sub)
    for (int i = 0; i < body.num_faces(); ++i) to_model[static_cast<std::size_t>(i)] = i;
  std::vector<std::array<int, 3>> tris;
  std::vector<int> tri_faces;
  for (const auto& t : raw.triangles) {
    int& m = to_model[static_cast<std::size_t>(t.face)];
    if (m < 0) {
      const Vec3 c = (raw.nodes[t.v[0]] + raw.nodes[t.v[1]] + raw.nodes[t.v[2]]) / 3;
      double best = std::numeric_limits<double>::infinity();
      for (int fm : faces) {
        const auto p = model.face(fm).geometry->project(c);
        if (p.distance < best && model.face(fm).geometry->contains(p.uv)) best = p.distance, m = fm;
      }
      if (m < 0) m = faces.front();
    }
    tris.push_back(t.v);
    tri_faces.push_back(m);
  }
  io::Panel p = views.standard_surface(raw.nodes, tris, tri_faces);
  const auto e = volume::normalized_edge_lengths(raw.nodes, tris, h);
  p.title = "Gmsh (standard FEM): " + std::to_string(tris.size()) +
            " triangles, min normalised edge " + fixed(e.min, 3);
  out["gmsh"] = {
      {"triangles", tris.size()}, {"min_normalized_edge", e.min}, {"max_normalized_edge", e.max}};
  return p;
}

int run_render(const RenderArgs& a) {
  Progress progress(a.quiet);
  if (a.view != "surface" && a.view != "layer" && a.view != "clip" && a.view != "compare")
    throw_bad_usage("--view '" + a.view + "': expected surface, clip, layer or compare");
  io::check_output_path(a.output);  // before any reading or drawing
  const io::NefemFile f = io::read(a.mesh);
  const cad::Model model = io::load_model(f, a.mesh);
  const io::MeshViews views(f, model);
  if (views.body_triangles() == 0)
    throw_bad_input(a.mesh + ": no boundary face of the body to draw");
  io::Picture pic;
  nlohmann::json j = {{"output", a.output}, {"view", a.view}, {"mesh", a.mesh}};
  if (a.view == "surface") {
    pic.panels.push_back(views.surface());
  } else if (a.view == "clip") {
    pic.panels.push_back(views.clip());
  } else if (a.view == "layer") {
    pic.panels.push_back(views.layer());
  } else {
    const surface::Spacing h = body_spacing(f);
    progress.say("render", "Gmsh's standard surface mesh of the same B-rep");
    pic.panels.push_back(gmsh_panel(model, views, h, j));
    io::Panel nefem = views.surface();
    const auto e =
        volume::normalized_edge_lengths(f.mesh.boundary.nodes, body_triangles(f, views), h);
    nefem.title = "nefem (NEFEM): " + std::to_string(views.body_triangles()) + " triangles, " +
                  std::to_string(views.traversing_faces()) + " traversing, min normalised edge " +
                  fixed(e.min, 3);
    j["nefem"] = {{"triangles", views.body_triangles()},
                  {"min_normalized_edge", e.min},
                  {"max_normalized_edge", e.max}};
    pic.panels.push_back(std::move(nefem));
  }
  if (pic.panels.front().triangles.empty() && pic.panels.front().tets.empty())
    throw_bad_input(a.mesh + ": nothing to draw in the " + a.view + " view (no " +
                    (a.view == "layer" ? "curved tets" : "tets") + " near the body)");
  pic.width = a.width > 0 ? a.width : 1200 * static_cast<int>(pic.panels.size());
  pic.height = a.height;
  io::write_picture_png(pic, a.output);
  progress.say("render", a.view + " view -> " + a.output);
  j["traversing"] = views.traversing_faces();
  j["gs_points"] = views.gs_points();
  j["width"] = pic.width;
  j["height"] = pic.height;
  if (a.json) print_json(j);
  return 0;
}

}  // namespace

void register_render(CLI::App& app, Commands& cmds) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* sub = app.add_subcommand("render", "draw a mesh as a PNG picture (VTK)");
  sub->add_option("mesh", a->mesh, "a .nefem.h5 file")->required();
  sub->add_option(
      "--view", a->view,
      "surface (boundary mesh, CAD curves, GS-points), clip (volume cut at the mid-plane), "
      "layer (curved tets) or compare (Gmsh's FEM surface mesh next to nefem's)");
  sub->add_option("-o,--output", a->output, "output .png")->required();
  sub->add_option("--width", a->width, "pixels (default 1200 per panel)");
  sub->add_option("--height", a->height, "pixels (default 900)");
  sub->add_flag("--json", a->json, "print one JSON object on stdout");
  sub->add_flag("--quiet", a->quiet, "no progress on stderr");
  sub->callback([a, &cmds] { cmds.run = [a] { return run_render(*a); }; });
}

}  // namespace nefem::app
