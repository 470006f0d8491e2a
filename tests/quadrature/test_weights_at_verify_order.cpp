// quadrature/nefem_mesh: every tet's rule at nefem verify's order (20) has positive weights. What
// the robustness sweep caught: screw.step at 6.35 and 3.63 and pump_nut.brep at 3.4 were written
// by nefem mesh and then failed nefem verify ("a cone has a non-positive weight at order 20
// though it passed the validity sampling"): the validity samples (order 8) missed a negative
// Jacobian between them. Such tets now get the spacing halved around them, as invalid ones do.
#include <catch2/catch.hpp>

#include "quadrature/nefem_mesh.hpp"
#include "tests/support/cad_files.hpp"

using namespace nefem;

TEST_CASE("NEFEM mesh: positive weights at nefem verify's order", "[quadrature][nefem_mesh]") {
  const cad::Model m = cad::load_model(test::cad_path("screw.step"));
  surface::Spacing h(3.63);
  const quad::NefemMesh nm = quad::nefem_mesh(m, h);
  REQUIRE(nm.rules->validity().invalid_tets == 0);
  CHECK(nm.weak_tets.empty());
  int curved = 0, non_positive = 0;
  for (int t = 0; t < nm.rules->num_tets(); ++t) {
    if (nm.rules->kind(t) == volume::TetKind::Straight) continue;
    ++curved;
    const quad::VolumeRule r = nm.rules->compute_element_rule(t, 20);  // throws if one is <= 0
    for (double w : r.weights) non_positive += w > 0 ? 0 : 1;
  }
  CHECK(curved > 0);
  CHECK(non_positive == 0);
}
