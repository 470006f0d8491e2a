// quadrature/nefem_mesh with the layer over every curved face (volume::LayerOptions::grow_curved),
// as nefem mesh builds flow domains. What plate-cylinders in its farfield box caught: 47 of the
// 83 invalid tets of the first pass had no boundary face, only a curved boundary edge, at the
// cylinders' convex edges (the arc of a 0.4-long edge on a radius 0.25 sags by 0.1 into them).
// With the layer over every curved face and tops merged over curved edges, a curved boundary
// edge lies in layer tets (a shared top, or a gap tet between two tops), and the interior mesher
// seldom meets the boundary in a curved edge alone: on the cylinder in a box at 0.4, 140 such
// tets with the traversing faces' layer, 9 with every curved face's (where a gap tet was not
// made: the two tents overlap over a concave edge), and no invalid tet.
#include <catch2/catch.hpp>

#include <algorithm>
#include <set>

#include "quadrature/nefem_mesh.hpp"
#include "tests/support/flow_domain.hpp"

using namespace nefem;

namespace {

struct Count {
  int edge_only = 0;  // non-layer tets whose only boundary contact is a curved edge
  int invalid = 0;
};

Count edge_only_tets(bool grow_curved) {
  const test::FlowDomain d = test::flow_domain("builtin:cylinder", 3, 0.4);
  quad::NefemMeshOptions o;
  o.max_passes = 0;  // the first pass as it is
  o.split_rounds = 0;
  o.layer.grow_curved = grow_curved;
  const quad::NefemMesh nm = quad::nefem_mesh(d.model, *d.h, o);
  const auto& m = *nm.mesh;
  std::set<std::array<int, 3>> boundary;
  for (const auto& f : m.boundary.faces) {
    auto k = f.nodes;
    std::sort(k.begin(), k.end());
    boundary.insert(k);
  }
  const std::set<int> layer(nm.volume.layer.begin(), nm.volume.layer.end());
  Count c;
  c.invalid = nm.rules->validity().invalid_tets;
  for (int t = 0; t < static_cast<int>(m.tets.size()); ++t) {
    if (layer.count(t)) continue;
    const auto& v = m.tets[t];
    bool face = false, curved = false;
    for (int skip = 0; skip < 4; ++skip) {
      std::array<int, 3> k;
      for (int i = 0, j = 0; i < 4; ++i)
        if (i != skip) k[j++] = v[i];
      std::sort(k.begin(), k.end());
      face = face || boundary.count(k) > 0;
    }
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) curved = curved || nm.rules->curved_edge(v[i], v[j]);
    c.edge_only += !face && curved ? 1 : 0;
  }
  return c;
}

}  // namespace

TEST_CASE("layer over curved faces: few interior tets meet the boundary in a curved edge alone",
          "[quadrature][nefem_mesh][layer]") {
  const Count traversing_only = edge_only_tets(false);
  const Count every_curved = edge_only_tets(true);
  INFO("traversing faces only: " << traversing_only.edge_only << " edge-only tets, "
                                 << traversing_only.invalid << " invalid");
  CHECK(traversing_only.edge_only > 0);  // the case the option exists for
  CHECK(every_curved.edge_only * 10 < traversing_only.edge_only);
  CHECK(every_curved.invalid == 0);
}
