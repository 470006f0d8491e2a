// quadrature/refine: point sources where the straight surface crosses itself. What the
// robustness sweep caught: crank_arm.brep at 21.8 and 7.28, whose coarse surface (Gmsh's at 21.8,
// the remesher's at 7.28) has triangles that meet through the material, so TetGen had no PLC.
#include <catch2/catch.hpp>

#include "quadrature/refine.hpp"

using namespace nefem;

namespace {

// The outward surface of the tet (a, b, c, d), positively oriented, appended to b.
void add_tet_surface(surface::BoundaryMesh& b, const std::array<Vec3, 4>& x) {
  const int o = static_cast<int>(b.nodes.size());
  b.nodes.insert(b.nodes.end(), x.begin(), x.end());
  for (const auto& f : {std::array<int, 3>{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}})
    b.faces.push_back({{o + f[0], o + f[1], o + f[2]}, {}});
}

}  // namespace

TEST_CASE("refine: a self-crossing straight surface gets sources at the crossing triangles",
          "[quadrature][refine]") {
  const surface::Spacing h(1.0);
  surface::BoundaryMesh b;
  add_tet_surface(b, {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)});
  CHECK(quad::sources_at_crossing_triangles(b, h).empty());  // one closed surface: none
  // A second tet far away: two closed surfaces that do not meet, still none.
  add_tet_surface(b, {Vec3(5, 0, 0), Vec3(6, 0, 0), Vec3(5, 1, 0), Vec3(5, 0, 1)});
  CHECK(quad::sources_at_crossing_triangles(b, h).empty());
  // A third one through the first one's slanted face (x + y + z = 1) only.
  add_tet_surface(
      b, {Vec3(0.3, 0.3, 0.3), Vec3(1.3, 0.3, 0.3), Vec3(0.3, 1.3, 0.3), Vec3(0.3, 0.3, 1.3)});
  const auto s = quad::sources_at_crossing_triangles(b, h);
  REQUIRE(!s.empty());
  for (const auto& p : s) {
    CHECK(p.h == Approx(0.5));  // h halved
    CHECK(p.radius > 0);
    CHECK(p.centre.x() < 2);  // none at the tet that crosses nothing
  }
}
