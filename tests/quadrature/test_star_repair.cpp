// quadrature/refine: invalid tets mended in place (stars over curved edges, edge removals), and
// the CAD edges of invalid tets refined whole. What the robustness sweep caught: crank_arm.brep
// (solid at 21.8, in its farfield at 12.5 and 7.28; the solid at 12.5 still fails) kept tets that
// meet the boundary only at a hole's curved edge through all 8 respacing passes, because each pass
// remeshes everything and the invalid tets move (to the next stretch of the same CAD edge). Here:
// plate-cylinders in a box at 0.3 with the traversing faces' layer only, whose first pass has 11
// invalid tets at the cylinders' rims and the plate's edges.
#include <catch2/catch.hpp>

#include <cmath>
#include <map>
#include <set>

#include "mesh/volume/conformity.hpp"
#include "quadrature/nefem_mesh.hpp"
#include "tests/support/flow_domain.hpp"

using namespace nefem;

namespace {

quad::NefemMesh first_pass(const test::FlowDomain& d, int rounds) {
  quad::NefemMeshOptions o;
  o.max_passes = 0;  // the first pass as it is
  o.split_rounds = 0;
  o.local_rounds = 0;
  o.layer.grow_curved = false;
  o.mend.rounds = rounds;
  // The surface as it was when this case was measured: GS-point sliding (on since 2026-12-23)
  // gives another layer and interior, where the mending leaves 1 of 15 invalid tets (a later
  // pass would respace it).
  o.remesh.slide = false;
  return quad::nefem_mesh(d.model, *d.h, o);
}

}  // namespace

TEST_CASE("mend: invalid tets at curved edges are mended in place, the mesh stays exact",
          "[quadrature][refine][mend]") {
  const test::FlowDomain d = test::flow_domain("builtin:plate-cylinders", 3, 0.3);
  const quad::NefemMesh without = first_pass(d, 0);
  const int invalid = without.rules->validity().invalid_tets;
  INFO("invalid tets without mending: " << invalid);
  REQUIRE(invalid > 0);  // the case the repair exists for
  CHECK(without.mended == 0);

  const quad::NefemMesh with = first_pass(d, 3);
  const int left = with.rules->validity().invalid_tets;
  INFO("operations kept: " << with.mended << ", invalid tets left: " << left);
  CHECK(with.mended > 0);
  CHECK(left < invalid);
  // A star adds one node (three with two tops), an edge removal none: the surface and its nodes
  // are untouched (the valid mesh's free nodes are then moved off short edges, relax.hpp).
  const auto& m = *with.mesh;
  CHECK(m.boundary.faces == without.mesh->boundary.faces);
  REQUIRE(m.boundary.nodes.size() >= without.mesh->boundary.nodes.size());
  for (const auto& f : m.boundary.faces)
    for (int v : f.nodes) CHECK(m.boundary.nodes[v] == without.mesh->boundary.nodes[v]);
  const auto c = volume::check_conformity(m);
  INFO(c.first_problem);
  CHECK(c.conforming());
  // Valid now, and exact: the rules integrate 1 to the domain's volume.
  REQUIRE(left == 0);
  const double exact = d.model.reference().volume;
  CHECK(std::abs(quad::total_volume(*with.rules, 8) - exact) <= 1e-12 * exact);
  for (int t = 0; t < with.rules->num_tets(); ++t) CHECK(with.rules->positive_weights(t, 20));
  // Deterministic: the same input gives the same mesh.
  const quad::NefemMesh again = first_pass(d, 3);
  CHECK(again.mesh->tets == m.tets);
  CHECK(again.mesh->boundary.nodes == m.boundary.nodes);
}

TEST_CASE("refine: the CAD edges of invalid tets are refined along their whole length",
          "[quadrature][refine]") {
  // plate-cylinders in a box at 0.4, traversing layer, first pass: invalid tets at the cylinders'
  // rims (curved CAD edges).
  const test::FlowDomain d = test::flow_domain("builtin:plate-cylinders", 3, 0.4);
  const quad::NefemMesh nm = first_pass(d, 0);
  const auto& m = *nm.mesh;
  std::vector<int> invalid;
  std::vector<std::array<int, 4>> nodes_of;  // the same tets by their nodes
  for (int t = 0; t < nm.rules->num_tets(); ++t)
    if (!nm.rules->valid(t)) {
      invalid.push_back(t);
      nodes_of.push_back(m.tets[t]);
    }
  REQUIRE(!invalid.empty());
  std::set<int> cad;  // the CAD edges their boundary edges follow
  for (int t : invalid)
    for (int i = 0; i < 4; ++i)
      for (int k = i + 1; k < 4; ++k) {
        const auto e = m.boundary.edges.find(surface::edge_key(m.tets[t][i], m.tets[t][k]));
        if (e != m.boundary.edges.end() && e->second.kind == surface::SideKind::CadEdge)
          cad.insert(e->second.edge);
      }
  REQUIRE(!cad.empty());
  const auto lines = quad::sources_along_cad_edges(d.model, m.boundary, nodes_of, *d.h, 0.5);
  REQUIRE(!lines.empty());
  double hmax = 0;  // the spacing at the tets' centroids
  for (int t : invalid) {
    Vec3 c = Vec3::Zero();
    for (int v : m.tets[t]) c += m.boundary.nodes[v] / 4.0;
    hmax = std::max(hmax, (*d.h)(c));
  }
  std::map<int, int> chords;  // per CAD edge
  for (const auto& l : lines) {
    CHECK(l.h > 0);
    CHECK(l.h <= 0.5 * hmax);  // half the spacing at its tets
    CHECK(l.radius > 0);
    CHECK(l.ratio == 2);
    int on = -1;  // the CAD edge both ends lie on
    for (int e : cad) {
      const auto& g = *d.model.edge(e).geometry;
      const double da = (g.eval(g.invert(l.a)).x - l.a).norm(),
                   db = (g.eval(g.invert(l.b)).x - l.b).norm();
      if (da < 1e-9 && db < 1e-9) on = e;
    }
    CHECK(on >= 0);
    ++chords[on];
  }
  CHECK(chords.size() == cad.size());  // every such edge, and only those
  for (const auto& [e, n] : chords) {  // covering the whole edge in chords of the source's size
    const double length = d.model.edge(e).length;
    CHECK(n >= std::ceil(length / (0.5 * hmax)) - 1e-9);
  }
  CHECK(quad::sources_along_cad_edges(d.model, m.boundary, {}, *d.h).empty());
}
