// mesh/surface: the remesher on small hand-built cases (tests/data/shapes, made by
// make_shapes.cpp there): a 0.02 step across a block's top, a groove 0.04 wide and deep (the
// paper's Figure 4), a plate with a hole of radius 0.03 (Figure 5) and a block with a corner cut
// off 0.03 from it, all at a spacing of 0.3.
// Whatever the remesher does to them, the result must tile every CAD face exactly, be a closed
// 2-manifold with one curve per edge and no inverted cell, be the same on a second run, and name
// every edge it leaves below 0.5 h.
#include <catch2/catch.hpp>

#include <map>
#include <set>
#include <string>

#include "mesh/surface/remesh.hpp"
#include "tests/support/remeshed.hpp"
#include "tests/support/tiling.hpp"
#include "verification/verify.hpp"

using namespace nefem;

namespace {

using Case = test::Remeshed;

Case run(const std::string& file, double H) {
  return test::remeshed(
      cad::load_model(std::string(NEFEM_SOURCE_DIR) + "/tests/data/shapes/" + file), H);
}

}  // namespace

TEST_CASE("remesh cases: step, U-channel and hole keep an exact, closed, named surface",
          "[surface][remesh]") {
  const std::string file =
      GENERATE("step.brep", "u_channel.brep", "plate_hole.brep", "corner_chamfer.brep");
  INFO(file);
  const double H = 0.3;
  const Case c = run(file, H);
  const auto& b = c.nefem;
  // Exact tiling, face by face, against the standard mesh's cells and the B-rep's area.
  const auto ours = test::check_face_tiling(c.model, b, c.standard);
  const double A = c.model.reference().area;
  CHECK(std::abs(ours.area_nefem - A) <= 1e-12 * A);
  CHECK(ours.inverted_cells == 0);
  CHECK(ours.problem.empty());  // closed, consistently oriented, one curve per edge
  // Something was remeshed: fewer triangles, and some traverse CAD curves.
  CHECK(b.faces.size() < c.standard.faces.size());
  CHECK(c.report.traversing > 0);
  // Every edge left below 0.5 h is reported: its ends' CAD entities (a face, a CAD edge or a CAD
  // vertex), then why each collapse was refused.
  const surface::Spacing h(H);
  std::set<std::pair<int, int>> short_edges;
  for (const auto& t : b.faces)
    for (int k = 0; k < 3; ++k) {
      const Vec3 &x = b.nodes[t.nodes[k]], &y = b.nodes[t.nodes[(k + 1) % 3]];
      if ((x - y).norm() < 0.5 * h(0.5 * (x + y)))
        short_edges.insert(surface::edge_key(t.nodes[k], t.nodes[(k + 1) % 3]));
    }
  CHECK(c.report.blocked.size() == short_edges.size());
  for (const auto& why : c.report.blocked) {
    INFO(why);
    CHECK(why.rfind("edge between ", 0) == 0);
    CHECK(why.find(" and ") != std::string::npos);
    CHECK(why.find("): ") != std::string::npos);
  }
  // Deterministic.
  const Case again = run(file, H);
  REQUIRE(again.nefem.faces.size() == b.faces.size());
  for (std::size_t i = 0; i < b.faces.size(); ++i)
    CHECK(again.nefem.faces[i].nodes == b.faces[i].nodes);
  CHECK(again.nefem.nodes == b.nodes);
}

TEST_CASE("remesh cases: the groove of the U-channel is traversed, min edge 0.13 -> 0.6",
          "[surface][remesh]") {
  // Figure 4 of the paper: Gmsh's edges across the 0.04 groove are 0.13 h; nefem's triangles
  // traverse the groove (measured 0.6151 on 2026-12-15; docs/RESULTS.md).
  const Case c = run("u_channel.brep", 0.3);
  INFO("min " << c.report.min_normalized_edge << " max " << c.report.max_normalized_edge);
  CHECK(c.report.min_normalized_edge >= 0.6);
  CHECK(c.report.max_normalized_edge <= 1.6);
  CHECK(c.report.blocked.empty());
  CHECK(c.report.gs_points > 0);
}

TEST_CASE("regression: a plane through a CAD vertex is no GS-point (the step's riser is traversed)",
          "[surface][remesh]") {
  // The step's riser (0.02) between CAD vertices 5 and 6: collapsing one onto the other makes
  // edges whose plane runs up the riser's front edge and crosses the next edge exactly at its
  // vertex. That crossing was taken as a GS-point on the edge, and the sub-mesh then followed the
  // wrong face's edge from it ("CAD edge 16 leads inside the triangle to a sub-node of another
  // face"): Gmsh's 0.067 stayed. Such a plane is now refused, and another start or plane is taken.
  const Case c = run("step.brep", 0.3);
  for (const auto& why : c.report.blocked) INFO(why);
  INFO("min " << c.report.min_normalized_edge << " max " << c.report.max_normalized_edge);
  CHECK(c.report.min_normalized_edge >= 0.6);  // measured 0.6466
  CHECK(c.report.max_normalized_edge <= 1.6);
  CHECK(c.report.blocked.empty());
}

TEST_CASE("remesh cases: a face smaller than a triangle lies whole inside one (the corner cut)",
          "[surface][remesh]") {
  // The cut corner is a triangular face with 0.042 sides. At 0.3 one triangle covers it whole,
  // none of its corners on the face's CAD vertices: its sub-mesh has a region that is the face's
  // own loop, bounded by the regions of the three faces around it. Before, such a collapse was
  // refused ("it swallows a whole face"), and two triangles shared the face.
  const Case c = run("corner_chamfer.brep", 0.3);
  int small = -1;  // the face whose edges are all shorter than 0.05
  for (int f = 0; f < c.model.num_faces(); ++f) {
    bool all_short = true;
    for (const auto& loop : c.model.face(f).loops)
      for (int e : loop.edges) all_short = all_short && c.model.edge(e).length < 0.05;
    if (all_short) small = f;
  }
  REQUIRE(small >= 0);
  int holding = 0;     // triangles with a cell on the small face
  bool inside = true;  // and none of their corners at a CAD vertex
  for (const auto& t : c.nefem.faces) {
    bool on = false;
    for (const auto& cell : t.cells) on = on || cell.face == small;
    holding += on ? 1 : 0;
    if (on)
      for (int v : t.nodes) inside = inside && c.nefem.classes[v].on != surface::NodeOn::Vertex;
  }
  CHECK(holding == 1);
  CHECK(inside);
  const auto tiling = test::check_face_tiling(c.model, c.nefem, c.standard);
  CHECK(tiling.problem.empty());
  CHECK(tiling.inverted_cells == 0);
  const double A = c.model.reference().area;
  CHECK(std::abs(tiling.area_nefem - A) <= 1e-12 * A);
  INFO("min " << c.report.min_normalized_edge);
  CHECK(c.report.min_normalized_edge >= 0.6);  // Gmsh's: 0.14
  CHECK(c.report.blocked.empty());
}
