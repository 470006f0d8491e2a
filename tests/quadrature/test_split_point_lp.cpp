// Regression: a tet at a corner of the body, with three boundary faces, whose split-point
// candidates (lattice points, points by the curved geometry, a compass search) all leave a cone
// inverted. What the ONERA wing as a solid at H = 120 caught: at the root's leading edge, a tet
// on boundary faces over CAD faces 0, 1, 3 and 4 was at a min Jacobian ratio of -0.000935 after
// the search, and the first pass failed on it. The cones' j is affine in the apex, so the point
// that sees every cone's samples with the largest margin is a linear programme
// (quad::deepest_apex); where it is positive, that point is a valid split point. Only tried when
// no candidate is valid, so a tet the candidates serve keeps its apex bit for bit. The same pass
// had a tet on two boundary faces that the 2-3 face flip mends (volume::face_flip).
#include <catch2/catch.hpp>

#include "quadrature/nefem_mesh.hpp"
#include "tests/support/cad_files.hpp"

using namespace nefem;

TEST_CASE("regression: a split point by linear programme where no candidate is valid",
          "[quadrature][element_rules][regression]") {
  const cad::Model model = cad::load_model(test::cad_path("onera_m6_blunt_te.igs"));
  surface::Spacing h(120);
  quad::NefemMeshOptions o;
  o.max_passes = 0;  // the first pass, where the tet was
  const quad::NefemMesh nm = quad::nefem_mesh(model, h, o);
  const auto& rules = *nm.rules;
  int on_boundary = 0, invalid_on_boundary = 0;
  for (int t = 0; t < rules.num_tets(); ++t) {
    int faces = 0;
    for (int i = 0; i < 4; ++i) faces += rules.boundary_face(t, i) >= 0 ? 1 : 0;
    if (faces < 2) continue;
    ++on_boundary;
    if (!rules.valid(t)) {
      ++invalid_on_boundary;
      WARN("invalid: " << rules.describe(t));
    }
  }
  CHECK(on_boundary > 0);
  CHECK(invalid_on_boundary == 0);
}
