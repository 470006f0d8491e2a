// solver_bridge/export_mesh: a curved interior face whose map folds over its straight triangle.
// What it caught: `nefem solve --degree 3` on plate-cylinders in its farfield box at 0.4 failed
// with "interior face (...) folds over its straight triangle": at order 8 (2p + 2) a few points of
// a blended face (a curved edge seen nearly edge-on from the opposite corner) have X_xi x X_eta
// pointing back. Such a face is now exported with its map's own unit normals and |X_xi x X_eta|
// in the weights, so w n is the oriented area element X_xi x X_eta w_ref at every point.
#include <catch2/catch.hpp>

#include "quadrature/nefem_mesh.hpp"
#include "solver_bridge/export_mesh.hpp"
#include "tests/support/flow_domain.hpp"

using namespace nefem;

namespace {

Vec3 vec(const bridge::Point& p) {
  return {p[0], p[1], p[2]};
}

}  // namespace

TEST_CASE("regression: a folded curved interior face is exported with its map's normals",
          "[bridge]") {
  const test::FlowDomain d = test::flow_domain("builtin:plate-cylinders", 10, 0.4);
  quad::NefemMeshOptions o;
  o.layer.grow_curved = true;  // as nefem mesh in a farfield
  const quad::NefemMesh nm = quad::nefem_mesh(d.model, *d.h, o);
  REQUIRE(nm.rules->validity().invalid_tets == 0);
  const bridge::Mesh m = bridge::export_mesh(d.model, *nm.mesh, *nm.rules, 8);  // threw before
  REQUIRE(!m.interior_faces.empty());
  int folded = 0, points = 0;
  for (const auto& F : m.interior_faces) {
    const Vec3 a = vec(m.nodes[F.nodes[0]]), b = vec(m.nodes[F.nodes[1]]),
               c = vec(m.nodes[F.nodes[2]]);
    const Vec3 straight = (b - a).cross(c - a);
    REQUIRE(F.points.size() == F.weights.size());
    REQUIRE(F.points.size() == F.normals.size());
    for (std::size_t q = 0; q < F.points.size(); ++q) {
      ++points;
      CHECK(F.weights[q] > 0);
      CHECK(vec(F.normals[q]).norm() == Approx(1.0));
      folded += vec(F.normals[q]).dot(straight) <= 0 ? 1 : 0;
    }
  }
  CHECK(folded > 0);             // the case is still here: some points lie past a fold
  CHECK(folded < points / 100);  // and they are few
}
