// mesh/surface: regression cases of real CAD files through the standard mesh and the remesher
// (issue 3): Gmsh's entity map, vertex corners on pcurves with gaps, the caller's cell check,
// and collapses among the slivers of a narrow face.
#include <catch2/catch.hpp>

#include <map>
#include <stdexcept>

#include "mesh/cad/distance.hpp"
#include "mesh/surface/remesh.hpp"
#include "mesh/surface/standard_mesh.hpp"
#include "quadrature/cells.hpp"
#include "quadrature/element_rules.hpp"
#include "tests/support/cad_files.hpp"
#include "tests/support/tiling.hpp"
#include "verification/verify.hpp"

using namespace nefem;

namespace {

surface::RawSurface surface_mesh(const cad::Model& m, const surface::Spacing& h) {
  surface::GmshOptions o;
  o.dim = 2;
  return surface::gmsh_mesh_raw(m, h, o);
}

surface::RawSurface surface_mesh(const cad::Model& m, double size) {
  return surface_mesh(m, surface::Spacing(size));
}

// Every directed edge once, and its reverse once: a closed, consistently oriented 2-manifold.
bool closed_manifold(const surface::BoundaryMesh& b) {
  std::map<std::pair<int, int>, int> directed;
  for (const auto& f : b.faces)
    for (int k = 0; k < 3; ++k) ++directed[{f.nodes[k], f.nodes[(k + 1) % 3]}];
  for (const auto& [e, n] : directed)
    if (n != 1 || directed.count({e.second, e.first}) != 1) return false;
  return true;
}

}  // namespace

TEST_CASE(
    "regression pump_nut: a tiny cone face whose seam node Gmsh wraps by 2 pi maps to its face",
    "[surface][gmsh][regression]") {
  const cad::Model m = cad::load_model(test::cad_path("pump_nut.brep"));
  surface::RawSurface raw;
  REQUIRE_NOTHROW(raw = surface_mesh(m, 8));
  std::vector<int> per_face(m.num_faces(), 0);
  for (const auto& t : raw.triangles) ++per_face.at(t.face);
  for (int f = 0; f < m.num_faces(); ++f) {
    INFO("face " << f);
    CHECK(per_face[f] > 0);
  }
  const surface::BoundaryMesh b = surface::build_boundary(m, raw);
  CHECK(closed_manifold(b));
}

TEST_CASE(
    "regression crank_arm: vertex corners take their CAD-edge side's pcurve end; edges agree "
    "up to the file's gaps",
    "[surface][gmsh][regression]") {
  const cad::Model m = cad::load_model(test::cad_path("crank_arm.brep"));
  const surface::RawSurface raw = surface_mesh(m, 8);
  surface::BoundaryMesh b;
  REQUIRE_NOTHROW(b = surface::build_boundary(m, raw));
  CHECK(closed_manifold(b));
  // A corner with one pcurve side is that pcurve's end (to round-off).
  int checked = 0;
  for (const auto& f : b.faces)
    for (const auto& c : f.cells)
      for (int k = 0; k < 3; ++k) {
        const auto& out = c.sides[k];
        const auto& in = c.sides[(k + 2) % 3];
        const bool o = out.kind == surface::SideKind::CadEdge;
        const bool i = in.kind == surface::SideKind::CadEdge;
        if (o == i) continue;
        const auto& s = o ? out : in;
        const Vec2 end = m.edge(s.edge).uses[s.use].pcurve->eval(o ? s.t0 : s.t1);
        CHECK((end - c.uv[k]).norm() <= 1e-12 * (1 + end.norm()));
        ++checked;
      }
  CHECK(checked > 100);
}

TEST_CASE("regression: the remesher applies the caller's cell check, and a throwing check refuses",
          "[surface][remesh][regression]") {
  const cad::Model m = cad::load_model("builtin:plate-cylinders");
  const surface::RawSurface raw = surface_mesh(m, 0.4);
  const surface::Spacing h(0.4);
  int calls = 0;
  surface::RemeshOptions o;
  o.cell_check = [&calls](const surface::CellSpec&) { return ++calls > 0; };
  surface::RemeshReport counted;
  surface::remesh(m, raw, h, o, &counted);
  CHECK(calls > 0);
  CHECK(counted.collapses > 0);

  o.cell_check = [](const surface::CellSpec&) -> bool { throw std::runtime_error("no"); };
  surface::RemeshReport refused;
  surface::BoundaryMesh b;
  REQUIRE_NOTHROW(b = surface::remesh(m, raw, h, o, &refused));
  CHECK(refused.collapses == 0);
  CHECK(refused.flips == 0);
  CHECK(b.faces.size() == raw.triangles.size());
  CHECK(closed_manifold(b));
}

TEST_CASE(
    "regression pump_nut: slivers of its 0.002 faces collapse, bent rims cut finer: min >= 0.4, "
    "tiling exact",
    "[surface][remesh][regression]") {
  const cad::Model m = cad::load_model(test::cad_path("pump_nut.brep"));
  const surface::RawSurface raw = surface_mesh(m, 8);
  const surface::Spacing h(8);
  surface::RemeshReport rep;
  const surface::BoundaryMesh b = surface::remesh(m, raw, h, {}, &rep);
  for (const auto& s : rep.blocked) INFO(s);
  // Gmsh's min is 0.00027 (the 0.002 edge): flat triangles go one collapse at a time, and
  // cells along its strongly bent rims are cut finer.
  CHECK(rep.min_normalized_edge >= 0.4);
  CHECK(closed_manifold(b));
  const auto ours = test::check_face_tiling(m, b, surface::build_boundary(m, raw));
  INFO(ours.problem);
  CHECK(ours.valid());
  CHECK(ours.area_rel_error <= 1e-12);
}

TEST_CASE(
    "regression plate-cylinders in a farfield box: the rim edge whose mean-normal plane "
    "wanders off goes, on a single face normal's plane",
    "[surface][remesh][regression]") {
  const cad::Model body = cad::load_model("builtin:plate-cylinders");
  const cad::Model m = cad::make_farfield(body, cad::parse_farfield("box:10"));
  const cad::DistanceField distance(body, 0.2);
  surface::Growth g;
  g.size = 0.4;
  g.far = m.bbox().max_extent() / 10;
  g.distance = [&distance](const Vec3& x) { return distance(x); };
  surface::Spacing h(g.far);
  h.set_growth(g);
  const surface::RawSurface graded = surface_mesh(m, h);
  surface::RemeshReport rep;
  const surface::BoundaryMesh b = surface::remesh(m, graded, h, {}, &rep);
  for (const auto& s : rep.blocked) INFO(s);
  CHECK(rep.blocked.empty());
  CHECK(rep.min_normalized_edge >= 0.5);
  CHECK(closed_manifold(b));
  const auto report = verification::verify_surface(m, b);
  INFO(report.problem);
  CHECK(report.valid());
  CHECK(report.area_rel_error <= 1e-12);
}

TEST_CASE(
    "every CAD face of the shared files tiles to 1e-12 of its area or to the file's own loop "
    "gaps, before and after remeshing",
    "[surface][remesh][tiling]") {
  // Issue 3's per-face figure. A face whose loops do not close (screw.step: 2e-11 at its
  // vertices, crank_arm.brep: 1e-5) has an area defined only up to the slivers that close them
  // (cad::ReferenceFigures::face_area_bound); every other face must tile to 1e-12. Caught:
  // t20_part.step's face 13, 8e-9 off after remeshing (a thin wedge cell left straddling its
  // pcurves' knots), and crank_arm.brep's face 38, 1.7e-10 off BRepGProp's reference; with
  // crank_arm's loop gaps, its remeshed faces differ from the standard mesh's by up to 6e-7.
  const std::vector<std::pair<const char*, double>> cases = {{"screw.step", 3},
                                                             {"t20_part.step", 5},
                                                             {"plate_six_holes.stp", 20},
                                                             {"crank_arm.brep", 4},
                                                             {"pump_nut.brep", 8}};
  for (const auto& [file, size] : cases) {
    INFO(file << " at " << size);
    const cad::Model m = cad::load_model(test::cad_path(file));
    const surface::RawSurface raw = surface_mesh(m, size);
    surface::RemeshOptions o;  // with the cell check `nefem mesh` passes
    o.cell_check = [&m](const surface::CellSpec& c) {
      return quad::orientation(quad::make_cell(m, c), 8).negative_points == 0;
    };
    const surface::BoundaryMesh b = surface::remesh(m, raw, surface::Spacing(size), o);
    const auto report = verification::verify_surface(m, b);
    INFO("worst face " << report.worst_ratio_face << ", rel. error " << report.max_face_rel_error);
    CHECK(report.valid());
    CHECK(report.max_face_error_ratio <= 1);
    // The standard mesh too, where Gmsh's is valid (plate_six_holes.stp's planar faces have
    // cells inverted by bulging hole sides, which the remesher mends).
    const auto standard = verification::verify_surface(m, surface::build_boundary(m, raw));
    if (standard.valid()) CHECK(standard.max_face_error_ratio <= 1);
  }
}
