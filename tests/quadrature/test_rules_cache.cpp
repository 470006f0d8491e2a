// quadrature/element_rules: rules rebuilt with the results of the previous ones (ElementRulesCache)
// are bitwise those built afresh, and the unchanged tets are actually taken from the cache.
// The mesh: cone.brep's standard mesh at 60, whose slivers near the apex are invalid; splitting
// their interior edges (refine.hpp) changes the tets there and keeps the rest.
#include <catch2/catch.hpp>

#include <atomic>
#include <cstring>
#include <string>

#include "core/error.hpp"
#include "mesh/cad/model.hpp"
#include "quadrature/curved_mesh.hpp"

using namespace nefem;
using namespace nefem::quad;

namespace {

bool same_bits(const void* a, const void* b, std::size_t n) {
  return std::memcmp(a, b, n) == 0;
}

// Every per-tet result of a and b, and the element rules at order 3 of the valid tets.
void check_identical(const ElementRules& a, const ElementRules& b) {
  REQUIRE(a.num_tets() == b.num_tets());
  const ElementValidity &va = a.validity(), &vb = b.validity();
  CHECK(va.cells == vb.cells);
  CHECK(va.negative_cells == vb.negative_cells);
  CHECK(va.invalid_tets == vb.invalid_tets);
  CHECK(same_bits(&va.min_ratio, &vb.min_ratio, sizeof(double)));
  CHECK(a.counts().split == b.counts().split);
  CHECK(a.counts().face_cone == b.counts().face_cone);
  for (int t = 0; t < a.num_tets(); ++t) {
    CHECK(a.kind(t) == b.kind(t));
    CHECK(a.valid(t) == b.valid(t));
    CHECK(a.cones(t).size() == b.cones(t).size());
    const JacobianReport &ra = va.tets[t], &rb = vb.tets[t];
    CHECK(same_bits(&ra.min_ratio, &rb.min_ratio, sizeof(double)));
    CHECK(ra.negative_points == rb.negative_points);
    CHECK(ra.samples == rb.samples);
    REQUIRE(a.split_point(t).has_value() == b.split_point(t).has_value());
    if (a.split_point(t))
      CHECK(same_bits(a.split_point(t)->data(), b.split_point(t)->data(), sizeof(Vec3)));
    if (!a.valid(t)) continue;
    const VolumeRule qa = a.compute_element_rule(t, 3), qb = b.compute_element_rule(t, 3);
    REQUIRE(qa.size() == qb.size());
    CHECK(same_bits(qa.points.data(), qb.points.data(), qa.size() * sizeof(Vec3)));
    CHECK(same_bits(qa.weights.data(), qb.weights.data(), qa.size() * sizeof(double)));
  }
}

}  // namespace

TEST_CASE("element rules reuse a previous build's unchanged tets, bitwise",
          "[quadrature][element][cache]") {
  const cad::Model model = cad::load_model(std::string(NEFEM_CAD_DIR) + "/cone.brep");
  surface::Spacing h(60);
  CurvedStandardMesh m = curved_standard_mesh(model, h, {}, 0, 0);
  REQUIRE(m.rules->validity().invalid_tets > 0);
  const int curved = m.rules->num_tets() - m.rules->counts().straight;
  REQUIRE(curved > 0);

  SECTION("the same mesh again: every curved tet is taken") {
    const ElementRules fresh(model, *m.mesh);
    ElementRulesCache previous(std::move(*m.rules));
    CHECK(previous.size() == curved);
    const ElementRules cached(model, *m.mesh, {}, std::move(previous));
    CHECK(previous.size() == 0);  // consumed
    CHECK(cached.reused() == curved);
    check_identical(fresh, cached);
  }

  SECTION("split rounds: the tets away from the split edges are taken") {
    REQUIRE(split_invalid_tets(model, *m.mesh, m.rules, 1) > 0);
    const ElementRules fresh(model, *m.mesh);
    CHECK(fresh.reused() == 0);
    CHECK(m.rules->reused() > 0);
    CHECK(m.rules->reused() < fresh.num_tets() - fresh.counts().straight);
    check_identical(fresh, *m.rules);
  }

  SECTION("moved free nodes: their tets are checked again over the faces' samples, bitwise") {
    // A rebuild on the same boundary samples each boundary face once and checks every apex over
    // it from those samples (the face-cones, vertex cones and split searches of the moved tets).
    volume::VolumeMesh moved = *m.mesh;
    const auto& cls = moved.boundary.classes;
    int free_nodes = 0;
    for (std::size_t v = 0; v < cls.size(); ++v)
      if (cls[v].on == surface::NodeOn::Volume) {
        moved.boundary.nodes[v] += Vec3(1e-7, -2e-7, 1e-7);
        ++free_nodes;
      }
    REQUIRE(free_nodes > 0);
    const ElementRules fresh(model, moved);
    const ElementRules rebuilt(model, moved, {}, ElementRulesCache(ElementRules(model, *m.mesh)));
    CHECK(rebuilt.reused() > 0);
    CHECK(rebuilt.reused() < curved);  // the moved ones were computed again
    check_identical(fresh, rebuilt);
    // And once more from the rebuilt rules, whose samples are then all taken.
    const ElementRules again(model, moved, {}, ElementRulesCache(rebuilt));
    CHECK(again.reused() == curved);
    check_identical(fresh, again);
  }

  SECTION("the faces' samples taken elsewhere (the layer's): the same bits, asked for") {
    const ElementRules fresh(model, *m.mesh);
    const CellRules check(fresh.options().validity_order);
    std::vector<std::vector<ConeBaseSamples>> samples(fresh.num_boundary_faces());
    for (int f = 0; f < fresh.num_boundary_faces(); ++f)
      for (const auto& cell : fresh.face_cells(f))
        samples[f].emplace_back(ConeCell{cell, Vec3(1, 2, 3)}, check);  // any apex
    std::atomic<int> asked{0};
    const auto of = [&](int f) {
      ++asked;
      return &samples[f];
    };
    const ElementRules given(model, *m.mesh, {}, ElementRulesCache{},
                             {fresh.options().validity_order, of});
    CHECK(asked > 0);
    check_identical(fresh, given);
    // Samples of another order are not asked for.
    asked = 0;
    const ElementRules other(model, *m.mesh, {}, ElementRulesCache{},
                             {fresh.options().validity_order + 1, of});
    CHECK(asked == 0);
    check_identical(fresh, other);
  }

  SECTION("one worker or several: the same bits, built afresh and from a cache") {
    ElementRulesOptions one, two, three;
    one.threads = 1;
    two.threads = 2;
    three.threads = 3;
    const ElementRules a(model, *m.mesh, one), b(model, *m.mesh, two), c(model, *m.mesh, three);
    REQUIRE(a.counts().split > 0);
    check_identical(a, b);
    check_identical(a, c);
    REQUIRE(split_invalid_tets(model, *m.mesh, m.rules, 1) > 0);
    const ElementRules d(model, *m.mesh, two, ElementRulesCache(ElementRules(model, *m.mesh, one)));
    CHECK(d.reused() > 0);
    check_identical(ElementRules(model, *m.mesh, one), d);
  }

  SECTION("other options or another boundary: nothing is taken") {
    const volume::VolumeMesh mesh = *m.mesh;
    ElementRulesOptions other;
    other.accept_ratio = 0.2;
    const ElementRules a(model, mesh, other, ElementRulesCache(ElementRules(model, mesh)));
    CHECK(a.reused() == 0);
    volume::VolumeMesh moved = mesh;
    moved.boundary.faces.front().cells.front().uv[0].x() += 1e-9;
    const ElementRules b(model, moved, {}, ElementRulesCache(ElementRules(model, mesh)));
    CHECK(b.reused() == 0);
    const ElementRules c(model, mesh, {}, ElementRulesCache(ElementRules(model, mesh)));
    CHECK(c.reused() == curved);
  }

  SECTION(
      "regression: a boundary edge's end node moved: nothing is taken, its ends checked again") {
    // The rebuild takes the edge curves whole; it did not see that a curve's end node had moved,
    // so a mesh whose nodes left their curve's ends passed on a cache that a fresh build refuses.
    REQUIRE(!m.mesh->boundary.edges.empty());
    const int v = m.mesh->boundary.edges.begin()->first.first;
    const ElementRules before(model, *m.mesh);
    const double tol = before.endpoint_tolerance();
    volume::VolumeMesh nudged = *m.mesh, far = *m.mesh;
    nudged.boundary.nodes[v] += Vec3(tol, -tol, tol) * 1e-3;  // within the tolerance
    far.boundary.nodes[v] += Vec3(tol, -tol, tol) * 100;      // beyond it
    const ElementRules fresh(model, nudged);
    const ElementRules rebuilt(model, nudged, {}, ElementRulesCache(before));
    CHECK(rebuilt.reused() == 0);
    check_identical(fresh, rebuilt);
    const auto bad_input = [](const Error& e) { return e.kind() == ErrorKind::BadInput; };
    CHECK_THROWS_MATCHES(ElementRules(model, far), Error,
                         Catch::Predicate<Error>(bad_input, "BadInput"));
    CHECK_THROWS_MATCHES(ElementRules(model, far, {}, ElementRulesCache(before)), Error,
                         Catch::Predicate<Error>(bad_input, "BadInput"));
  }
}
