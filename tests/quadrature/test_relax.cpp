// quadrature/relax: the free nodes of a valid NEFEM mesh moved off their short edges. What it
// mended: plate-cylinders in its farfield box at 0.4, whose layer tops and TetGen nodes made
// edges of 0.36 h (top to top) and 0.43 h (surface to top) beside a surface of 0.54 h.
// The mesh here is that one, meshed with the moves off (one respacing pass), then moved against
// the spacing as given.
#include <catch2/catch.hpp>

#include <cstring>

#include "quadrature/nefem_mesh.hpp"
#include "quadrature/relax.hpp"
#include "tests/support/flow_domain.hpp"
#include "tests/support/free_edges.hpp"

using namespace nefem;

namespace {

struct Relaxed {
  std::unique_ptr<volume::VolumeMesh> mesh;  // a stable address: `rules` points into it
  std::unique_ptr<quad::ElementRules> rules;
  quad::RelaxReport report;
};

}  // namespace

TEST_CASE("relax: short edges at free nodes get longer, the mesh stays valid and exact",
          "[quadrature][relax]") {
  const test::FlowDomain d = test::flow_domain("builtin:plate-cylinders", 10, 0.4);
  const surface::Spacing h = *d.h;  // as given (nefem_mesh refines d.h)
  quad::NefemMeshOptions o;
  o.layer.grow_curved = true;  // as nefem mesh in a farfield
  o.relax.enabled = false;
  o.collapse.enabled = false;  // the mesh as the moves find it
  // The surface as it was when this case was measured: with GS-point sliding (on since
  // 2026-12-23) the layer's free nodes start at 0.437, too few short edges for this case.
  o.remesh.slide = false;
  const quad::NefemMesh nm = quad::nefem_mesh(d.model, *d.h, o);
  REQUIRE(nm.rules->validity().invalid_tets == 0);
  REQUIRE(nm.weak_tets.empty());
  CHECK(nm.relax.moved == 0);  // off
  const double before = test::free_minimum(*nm.mesh, h);
  // The moves alone, at their former target: at the default 0.62 more nodes compete and the
  // moves alone stop at 0.42 here; nefem_mesh then collapses what is left (collapse.hpp) and
  // moves again.
  quad::RelaxOptions ro;
  ro.target = 0.55;
  REQUIRE(before < 0.4);  // top-to-top and surface-to-top edges

  const auto run = [&] {
    Relaxed r{std::make_unique<volume::VolumeMesh>(*nm.mesh), nullptr, {}};
    r.rules = std::make_unique<quad::ElementRules>(d.model, *r.mesh, nm.rules->options());
    r.report = quad::relax_short_edges(
        d.model, *r.mesh, r.rules, [&](const Vec3& x) { return h(x); }, ro);
    return r;
  };
  const Relaxed r = run();
  CHECK(r.report.moved > 0);
  CHECK(r.report.before == Approx(before));
  CHECK(r.report.after > before);
  // The moves alone take the shortest edge from 0.37 h to 0.45 h here; the 0.5 is
  // reached with the collapses that follow them in nefem_mesh (tests/volume/test_volume.cpp).
  CHECK(r.report.after >= 0.45);
  CHECK(test::free_minimum(*r.mesh, h) == Approx(r.report.after));

  // Only free nodes move; the tets and the boundary are as they were.
  REQUIRE(r.mesh->boundary.nodes.size() == nm.mesh->boundary.nodes.size());
  int moved = 0;
  for (std::size_t v = 0; v < r.mesh->boundary.nodes.size(); ++v) {
    const bool same = r.mesh->boundary.nodes[v] == nm.mesh->boundary.nodes[v];
    if (r.mesh->boundary.classes[v].on != surface::NodeOn::Volume) CHECK(same);
    moved += same ? 0 : 1;
  }
  CHECK(moved > 0);
  CHECK(r.mesh->tets == nm.mesh->tets);

  // Valid, positive weights at verify's order, and the volume exact.
  CHECK(r.rules->validity().invalid_tets == 0);
  int non_positive = 0;
  for (int t = 0; t < r.rules->num_tets(); ++t) {
    if (r.rules->kind(t) == volume::TetKind::Straight) continue;
    for (double w : r.rules->compute_element_rule(t, 20).weights) non_positive += w > 0 ? 0 : 1;
  }
  CHECK(non_positive == 0);
  const double exact = d.model.reference().volume;
  CHECK(std::abs(quad::total_volume(*r.rules, 8) - exact) <= 1e-12 * exact);

  // Deterministic: the same mesh gives the same nodes, bit for bit.
  const Relaxed again = run();
  REQUIRE(again.mesh->boundary.nodes.size() == r.mesh->boundary.nodes.size());
  CHECK(std::memcmp(again.mesh->boundary.nodes.data(), r.mesh->boundary.nodes.data(),
                    r.mesh->boundary.nodes.size() * sizeof(Vec3)) == 0);
}

TEST_CASE("relax: a mesh whose free nodes are all far enough is left as it is",
          "[quadrature][relax]") {
  const test::FlowDomain d = test::flow_domain("builtin:cylinder", 3, 0.4);
  quad::NefemMeshOptions o;
  o.layer.grow_curved = true;  // as nefem mesh in a farfield
  o.relax.enabled = false;
  const quad::NefemMesh nm = quad::nefem_mesh(d.model, *d.h, o);
  volume::VolumeMesh m = *nm.mesh;
  auto rules = std::make_unique<quad::ElementRules>(d.model, m, nm.rules->options());
  quad::RelaxOptions ro;
  ro.target = 0.5 * test::free_minimum(m, *d.h);  // every free node is already past it
  const quad::RelaxReport rep = quad::relax_short_edges(
      d.model, m, rules, [&](const Vec3& x) { return (*d.h)(x); }, ro);
  CHECK(rep.moved == 0);
  CHECK(rep.undone == 0);
  CHECK(m.boundary.nodes == nm.mesh->boundary.nodes);
}
