// mesh/surface: GS-point sliding (RemeshOptions::slide). After the other operations, a GS-point
// whose cells are slivers moves along its CAD edge to where its worst cell is best. The mesh
// itself must not change: the same nodes and triangles, every CAD face still tiled exactly. Each
// GS-point stays on its CAD edge, shared by its two sub-edges, within 1 % of the edge's length of
// the plane its path was traced on, and no worst cell gets worse.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "mesh/surface/remesh.hpp"
#include "tests/support/remeshed.hpp"
#include "tests/support/tiling.hpp"

using namespace nefem;

namespace {

test::Remeshed run(const std::string& file, double H, bool slide) {
  surface::RemeshOptions o;
  o.slide = slide;
  return test::remeshed(
      cad::load_model(std::string(NEFEM_SOURCE_DIR) + "/tests/data/shapes/" + file),
      surface::Spacing(H), o);
}

}  // namespace

TEST_CASE("GS-point sliding keeps the mesh and its tiling, and no worst cell gets worse",
          "[surface][remesh][slide]") {
  const std::string file =
      GENERATE("step.brep", "u_channel.brep", "plate_hole.brep", "corner_chamfer.brep");
  INFO(file);
  const test::Remeshed fixed = run(file, 0.3, false), slid = run(file, 0.3, true);
  CHECK(fixed.report.slides == 0);
  const auto &a = fixed.nefem, &b = slid.nefem;
  // The same mesh: sliding moves sub-nodes only.
  CHECK(a.nodes == b.nodes);
  REQUIRE(a.faces.size() == b.faces.size());
  for (std::size_t i = 0; i < a.faces.size(); ++i) CHECK(a.faces[i].nodes == b.faces[i].nodes);
  REQUIRE(a.chains.size() == b.chains.size());
  // Still an exact, closed tiling with no inverted cell.
  const auto tiling = test::check_face_tiling(slid.model, b, slid.standard);
  const double A = slid.model.reference().area;
  CHECK(std::abs(tiling.area_nefem - A) <= 1e-12 * A);
  CHECK(tiling.inverted_cells == 0);
  CHECK(tiling.problem.empty());
  CHECK(slid.report.min_cell_quality >= fixed.report.min_cell_quality);
  // Each GS-point: the same CAD edge, on it, within 1 % of |ab| of the plane through the ends
  // and the unslid GS-point; `moved` counts those that slid.
  const double L = slid.model.tolerances().size;
  int moved = 0;
  for (const auto& [key, chain] : b.chains) {
    const surface::EdgeChain& before = a.chains.at(key);
    REQUIRE(before.gs.size() == chain.gs.size());
    const Vec3 &xa = b.nodes[key.first], &xb = b.nodes[key.second];
    for (std::size_t i = 0; i < chain.gs.size(); ++i) {
      const surface::GsPoint &g0 = a.gs_points[before.gs[i]], &g = b.gs_points[chain.gs[i]];
      CHECK(g.edge == g0.edge);
      CHECK((slid.model.edge(g.edge).geometry->eval(g.t).x - g.x).norm() <= 1e-12 * L);
      const Vec3 m = (xb - xa).cross(g0.x - xa).normalized();
      CHECK(std::abs((g.x - xa).dot(m)) <= 0.01 * (xb - xa).norm() * (1 + 1e-9));
      moved += g.t != g0.t;
      for (const auto* piece : {&chain.pieces[i], &chain.pieces[i + 1]}) {
        const Vec2 uv = piece == &chain.pieces[i] ? piece->uv1 : piece->uv0;
        CHECK((slid.model.face(piece->face).geometry->eval(uv).x - g.x).norm() <= 1e-9 * L);
      }
    }
  }
  CHECK(moved == slid.report.slides);
}

TEST_CASE("GS-point sliding: the plate with a hole's worst cell 0.0139 -> 0.0365",
          "[surface][remesh][slide]") {
  // Figure 5's plate: edges that cross the hole's rim at a shallow angle make sliver cells
  // between the rim and the edge; sliding their GS-points along the rim widens them (measured
  // 2026-12-23: 38 slides, worst cell of a traversing triangle 0.0139 -> 0.0365;
  // scripts/slide_table.sh).
  const test::Remeshed fixed = run("plate_hole.brep", 0.3, false),
                       slid = run("plate_hole.brep", 0.3, true);
  INFO(fixed.report.min_cell_quality << " -> " << slid.report.min_cell_quality);
  CHECK(slid.report.slides > 10);
  CHECK(slid.report.min_cell_quality >= 2 * fixed.report.min_cell_quality);
  CHECK(slid.report.min_normalized_edge == fixed.report.min_normalized_edge);
}
