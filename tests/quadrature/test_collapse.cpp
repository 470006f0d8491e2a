// quadrature/collapse: free nodes of a valid NEFEM mesh taken away at edges still short after
// relax. What it mended: the blunt wing in its farfield box with the paper's line sources
// (examples/spacing/blunt_wing.json), where h grows at slope 4 off the leading edge. Layer tops
// by the root's leading edge sat in that band, 0.41 h and 0.42 h from a root-cap node and 0.48 h
// from a leading-edge node: no move lengthens such edges (along grad h an edge from a node of size
// h0 is l / (h0 + 2 l) < 1/2 for every l). The volume mesh stopped at 0.4067 against a surface of
// 0.5350; with the collapses it reached the surface's figure (measured 2026-12-23).
#include <catch2/catch.hpp>

#include <cstring>
#include <set>

#include "mesh/volume/conformity.hpp"
#include "mesh/volume/plc_check.hpp"
#include "quadrature/collapse.hpp"
#include "quadrature/nefem_mesh.hpp"
#include "tests/support/flow_domain.hpp"
#include "tests/support/free_edges.hpp"

using namespace nefem;

namespace {

struct Collapsed {
  std::unique_ptr<volume::VolumeMesh> mesh;  // a stable address: `rules` points into it
  std::unique_ptr<quad::ElementRules> rules;
  quad::FreeCollapseReport report;
};

}  // namespace

TEST_CASE("regression: the blunt wing's layer tops where h grows at slope 4 go by collapse",
          "[quadrature][collapse]") {
  const test::FlowDomain d =
      test::flow_domain("builtin:blunt-wing", 5,
                        surface::Spacing::from_json_file(std::string(NEFEM_SOURCE_DIR) +
                                                         "/examples/spacing/blunt_wing.json"));
  const surface::Spacing h = *d.h;  // as given (nefem_mesh refines d.h)
  quad::NefemMeshOptions o;
  o.layer.grow_curved = true;  // as nefem mesh in a farfield
  o.collapse.enabled = false;
  const quad::NefemMesh nm = quad::nefem_mesh(d.model, *d.h, o);
  REQUIRE(nm.rules->validity().invalid_tets == 0);
  REQUIRE(nm.weak_tets.empty());
  CHECK(nm.collapse.collapsed == 0);  // off
  const double before = test::free_minimum(*nm.mesh, h);
  REQUIRE(before < 0.5);  // relax has run: these edges are past its reach

  const auto run = [&] {
    Collapsed c{std::make_unique<volume::VolumeMesh>(*nm.mesh), nullptr, {}};
    c.rules = std::make_unique<quad::ElementRules>(d.model, *c.mesh, nm.rules->options());
    c.report = quad::collapse_free_edges(d.model, *c.mesh, c.rules,
                                         [&](const Vec3& x) { return h(x); }, {});
    return c;
  };
  const Collapsed c = run();
  CHECK(c.report.collapsed > 0);
  CHECK(c.report.before == Approx(before));
  CHECK(c.report.after >= 0.5);  // the figure
  CHECK(test::free_minimum(*c.mesh, h) == Approx(c.report.after));

  // Free nodes go, boundary nodes stay with their ids, and no node is left without a tet (what
  // caught TetGen's Steiner points inside the body, left in the result after their region's tets
  // were dropped, once the layer's tops by linear programme changed this mesh; 2026-12-24).
  const auto& x0 = nm.mesh->boundary;
  const auto& x1 = c.mesh->boundary;
  CHECK(x1.nodes.size() + c.report.collapsed == x0.nodes.size());
  for (std::size_t v = 0; v < x0.classes.size(); ++v)
    if (x0.classes[v].on != surface::NodeOn::Volume) {
      REQUIRE(v < x1.nodes.size());
      CHECK(x1.nodes[v] == x0.nodes[v]);
      CHECK(x1.classes[v].on == x0.classes[v].on);
    }
  std::set<int> used;
  for (const auto& t : c.mesh->tets) used.insert(t.begin(), t.end());
  CHECK(used.size() == x1.nodes.size());

  // Conforming, every tet positive, every curved tet valid with positive weights at verify's
  // order, and the volume exact.
  CHECK(volume::check_conformity(*c.mesh).conforming());
  int negative = 0;
  for (const auto& t : c.mesh->tets)
    negative +=
        volume::orientation(x1.nodes[t[0]], x1.nodes[t[1]], x1.nodes[t[2]], x1.nodes[t[3]]) > 0 ? 0
                                                                                                : 1;
  CHECK(negative == 0);
  CHECK(c.rules->validity().invalid_tets == 0);
  int non_positive = 0;
  for (int t = 0; t < c.rules->num_tets(); ++t) {
    if (c.rules->kind(t) == volume::TetKind::Straight) continue;
    for (double w : c.rules->compute_element_rule(t, 20).weights) non_positive += w > 0 ? 0 : 1;
  }
  CHECK(non_positive == 0);
  const double exact = d.model.reference().volume;
  CHECK(std::abs(quad::total_volume(*c.rules, 8) - exact) <= 1e-12 * exact);

  // Deterministic: the same mesh gives the same tets and nodes, bit for bit.
  const Collapsed again = run();
  CHECK(again.mesh->tets == c.mesh->tets);
  REQUIRE(again.mesh->boundary.nodes.size() == x1.nodes.size());
  CHECK(std::memcmp(again.mesh->boundary.nodes.data(), x1.nodes.data(),
                    x1.nodes.size() * sizeof(Vec3)) == 0);
}

TEST_CASE("collapse: a mesh whose free edges are all long enough is left as it is",
          "[quadrature][collapse]") {
  const test::FlowDomain d = test::flow_domain("builtin:cylinder", 3, 0.4);
  const quad::NefemMesh nm = quad::nefem_mesh(d.model, *d.h, {});
  volume::VolumeMesh m = *nm.mesh;
  auto rules = std::make_unique<quad::ElementRules>(d.model, m, nm.rules->options());
  quad::FreeCollapseOptions co;
  co.min_edge = 0.5 * test::free_minimum(m, *d.h);  // every edge at a free node is already past it
  const quad::FreeCollapseReport rep = quad::collapse_free_edges(
      d.model, m, rules, [&](const Vec3& x) { return (*d.h)(x); }, co);
  CHECK(rep.collapsed == 0);
  CHECK(rep.undone == 0);
  CHECK(m.boundary.nodes == nm.mesh->boundary.nodes);
  CHECK(m.tets == nm.mesh->tets);
}
