// Regression: traversing triangles that neither of the layer's normals gives a top. What
// onera_m6_blunt_te.igs in its farfield box at H = 100 caught: two triangles at the wing tip (cells
// on CAD faces 6 and 7, and on the tip cap's face 14, where S_u x S_v vanishes at a pole, so every
// cone's ratio there is tiny from any apex) had no top of quality min_apex_quality / 5 on the two
// lines tried, and were left to TetGen. TetGen's tet on one of them and a tet on the curved edge
// (10, 940) beside it alone were invalid, so the first pass failed and the respacing passes
// ended at a min normalised edge of 0.0924. The layer now takes, for such a triangle, the point
// of the box about its centroid that sees its cells with the largest margin (a linear
// programme, quad::deepest_apex) when its cones are valid: the first pass is valid.
#include <catch2/catch.hpp>

#include <algorithm>

#include "quadrature/nefem_mesh.hpp"
#include "tests/support/cad_files.hpp"
#include "tests/support/flow_domain.hpp"

using namespace nefem;

namespace {

quad::NefemMesh first_pass(bool linear_programme) {
  const test::FlowDomain d = test::flow_domain(test::cad_path("onera_m6_blunt_te.igs"), 5, 100.0);
  quad::NefemMeshOptions o;
  o.max_passes = 0;
  o.layer.grow_curved = true;  // as nefem mesh in a farfield
  if (!linear_programme)
    o.layer.deepest_apex = [](int, const Vec3&, double, const Vec3&,
                              double) -> std::optional<Vec3> { return std::nullopt; };
  return quad::nefem_mesh(d.model, *d.h, o);
}

}  // namespace

TEST_CASE("regression: ONERA's wing-tip triangles get layer tops by linear programme",
          "[quadrature][nefem_mesh][layer][regression]") {
  const quad::NefemMesh without = first_pass(false);
  CHECK(without.volume.unplaced > 0);
  CHECK(without.rules->validity().invalid_tets > 0);

  const quad::NefemMesh with = first_pass(true);
  CHECK(with.volume.unplaced < without.volume.unplaced);
  CHECK(with.rules->validity().invalid_tets == 0);
  CHECK(with.rules->validity().min_ratio > 0);
  CHECK(with.weak_tets.empty());
  // Every node is in a tet (the tops, and TetGen's points outside the body only).
  std::vector<char> used(with.mesh->boundary.nodes.size(), 0);
  for (const auto& t : with.mesh->tets)
    for (int v : t) used[v] = 1;
  CHECK(std::count(used.begin(), used.end(), 0) == 0);
}
