// quadrature/nefem_mesh: the first respacing is tried gently (gentle_refinement) and undone when
// that pass is not valid. The solid plate-cylinders at 0.35 (a thin wall: several passes) is where
// the trial fails: undone, the passes then give the very mesh they give without the trial (at 0.4
// the trial is valid since the split points by linear programme). In its farfield box at 0.4 the
// trial is valid, and keeps more of the spacing than the usual respacing.
#include <catch2/catch.hpp>

#include "quadrature/nefem_mesh.hpp"
#include "tests/support/flow_domain.hpp"

using namespace nefem;

namespace {

quad::NefemMesh mesh_of(const cad::Model& model, surface::Spacing h, double gentle,
                        bool grow_curved) {
  quad::NefemMeshOptions o;
  o.gentle_refinement = gentle;
  o.layer.grow_curved = grow_curved;
  return quad::nefem_mesh(model, h, o);
}

}  // namespace

TEST_CASE(
    "respacing: a failed gentle trial is undone, and the passes give the mesh they give "
    "without it",
    "[quadrature][nefem_mesh]") {
  const cad::Model model = cad::load_model("builtin:plate-cylinders");
  const surface::Spacing h(0.35);
  const quad::NefemMesh with = mesh_of(model, h, 0.9, false);
  const quad::NefemMesh without = mesh_of(model, h, 0, false);
  REQUIRE(without.passes >= 2);              // the trial's pass would have been the second meshing
  CHECK(with.passes == without.passes + 1);  // the trial, undone, did not count
  CHECK(with.rules->validity().invalid_tets == without.rules->validity().invalid_tets);
  CHECK(with.refined_tets == without.refined_tets);
  CHECK(with.mesh->tets == without.mesh->tets);
  CHECK(with.mesh->boundary.nodes == without.mesh->boundary.nodes);
}

TEST_CASE("respacing: a valid gentle trial keeps more of the spacing (plate-cylinders in a box)",
          "[quadrature][nefem_mesh]") {
  const test::FlowDomain d = test::flow_domain("builtin:plate-cylinders", 10, 0.4);
  const surface::Spacing& given = *d.h;
  const quad::NefemMesh with = mesh_of(d.model, given, 0.9, true);
  const quad::NefemMesh without = mesh_of(d.model, given, 0, true);
  REQUIRE(with.rules->validity().invalid_tets == 0);
  REQUIRE(without.rules->validity().invalid_tets == 0);
  CHECK(with.passes == 1);  // the trial was enough
  const auto min_of = [&](const quad::NefemMesh& m) {
    return volume::normalized_edge_lengths(m.mesh->boundary.nodes, m.mesh->tets, given).min;
  };
  CHECK(min_of(with) > min_of(without));
  CHECK(min_of(with) >= 0.5);  // the figure for this model
}
