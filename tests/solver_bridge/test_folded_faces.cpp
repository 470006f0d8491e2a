// solver_bridge/export_mesh: a curved interior face whose map folds over its straight triangle.
// What it caught: `nefem solve --degree 3` on plate-cylinders in its farfield box at 0.4 failed
// with "interior face (...) folds over its straight triangle": at order 8 (2p + 2) a few points of
// a blended face (a curved edge seen nearly edge-on from the opposite corner) have X_xi x X_eta
// pointing back. Such a face is now exported with its map's own unit normals and |X_xi x X_eta|
// in the weights, so w n is the oriented area element X_xi x X_eta w_ref at every point, and each
// curved tet's faces close: the sum of w n over its faces is 0 (the divergence theorem for a
// constant field), which it would not be with those normals turned to the straight side.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <map>
#include <set>

#include "quadrature/nefem_mesh.hpp"
#include "solver_bridge/export_mesh.hpp"
#include "tests/support/flow_domain.hpp"

using namespace nefem;

namespace {

Vec3 vec(const bridge::Point& p) {
  return {p[0], p[1], p[2]};
}

std::array<int, 3> sorted(std::array<int, 3> k) {
  std::sort(k.begin(), k.end());
  return k;
}

// Per tet: the sum of w n over its faces (as exported; straight faces by their vector area) and
// the sum of |w n|. `turned`: the folded points' normals turned to the straight triangle's side.
struct Closure {
  std::map<int, Vec3> sum;
  std::map<int, double> area;
  void add(int tet, const Vec3& wn) {
    sum.try_emplace(tet, Vec3::Zero()).first->second += wn;
    area[tet] += wn.norm();
  }
};

Closure closure(const bridge::Mesh& m, bool turned, int& folded) {
  Closure c;
  std::set<std::array<int, 3>> exported;
  folded = 0;
  for (const auto& F : m.interior_faces) {
    exported.insert(sorted(F.nodes));
    const Vec3 a = vec(m.nodes[F.nodes[0]]), b = vec(m.nodes[F.nodes[1]]),
               d = vec(m.nodes[F.nodes[2]]);
    const Vec3 straight = (b - a).cross(d - a);
    for (std::size_t q = 0; q < F.points.size(); ++q) {
      Vec3 wn = F.weights[q] * vec(F.normals[q]);
      if (wn.dot(straight) <= 0) {
        ++folded;
        if (turned) wn = -wn;
      }
      c.add(F.tets[0], wn);   // out of tets[0]
      c.add(F.tets[1], -wn);  // into tets[1]
    }
  }
  constexpr int kFaces[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};  // outward
  for (const auto& F : m.faces) {
    const auto& t = m.tets[F.tet];
    exported.insert(sorted(
        {t[kFaces[F.local_face][0]], t[kFaces[F.local_face][1]], t[kFaces[F.local_face][2]]}));
    for (std::size_t q = 0; q < F.points.size(); ++q)
      c.add(F.tet, F.weights[q] * vec(F.normals[q]));
  }
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    if (!m.curved[t]) continue;
    const auto& v = m.tets[t];
    for (const auto& f : kFaces) {
      if (exported.count(sorted({v[f[0]], v[f[1]], v[f[2]]}))) continue;
      const Vec3 a = vec(m.nodes[v[f[0]]]), b = vec(m.nodes[v[f[1]]]), d = vec(m.nodes[v[f[2]]]);
      c.add(int(t), 0.5 * (b - a).cross(d - a));
    }
  }
  return c;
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
  for (const auto& F : m.interior_faces)
    for (std::size_t q = 0; q < F.points.size(); ++q) {
      CHECK(F.weights[q] > 0);
      CHECK(vec(F.normals[q]).norm() == Approx(1.0));
    }
  int folded = 0;
  const Closure as_exported = closure(m, false, folded);
  REQUIRE(folded > 0);  // the case is still here: some points lie past a fold
  const Closure turned = closure(m, true, folded);
  double worst = 0, worst_turned = 0;
  for (const auto& [t, s] : as_exported.sum) {
    if (!m.curved[t]) continue;
    worst = std::max(worst, s.norm() / as_exported.area.at(t));
    worst_turned = std::max(worst_turned, turned.sum.at(t).norm() / turned.area.at(t));
  }
  INFO("folded points " << folded << "; worst closure " << worst << ", turned " << worst_turned);
  CHECK(worst < 1e-6);
  CHECK(worst_turned > 10 * worst);
}
