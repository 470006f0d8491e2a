// mesh/surface: the remesher's retries of the edges its passes leave below 0.5 h (RemeshOptions::
// retry): an end collapsed onto another neighbour, or the collapses tried again after a flip.
#include <catch2/catch.hpp>

#include <string>

#include "mesh/cad/distance.hpp"
#include "mesh/surface/remesh.hpp"
#include "tests/support/remeshed.hpp"
#include "tests/support/tiling.hpp"

using namespace nefem;

TEST_CASE(
    "regression: an edge across the blunt wing's root cap goes by collapsing an end elsewhere",
    "[surface][remesh]") {
  // `nefem mesh builtin:blunt-wing --spacing examples/spacing/blunt_wing.json --farfield box:5`:
  // the passes left one edge at 0.354 h from the middle of the root cap (face 7) to the lower
  // surface (face 10) by the leading edge. Onto each other or onto its middle, the new triangles
  // would wrap the cap and not see their cells; its ends could not move. The cap node goes onto
  // another neighbour instead (measured 0.3538 -> 0.5350 on 2026-12-21).
  const cad::Model body = cad::load_model("builtin:blunt-wing");
  cad::Model domain = cad::make_farfield(body, {cad::FarfieldShape::Box, 5});
  auto h = surface::Spacing::from_json_file(std::string(NEFEM_SOURCE_DIR) +
                                            "/examples/spacing/blunt_wing.json");
  const double H = h.background();
  const cad::DistanceField distance(body, 0.5 * H);  // as nefem mesh --farfield sets the growth
  surface::Growth g;
  g.size = H;
  g.far = domain.bbox().max_extent() / 10;
  g.distance = [&](const Vec3& x) { return distance(x); };
  h.set_background(std::max(H, g.far));
  h.set_growth(g);

  surface::RemeshOptions off;
  off.retry = false;
  const auto before =
      test::remeshed(cad::make_farfield(body, {cad::FarfieldShape::Box, 5}), h, off);
  const auto after = test::remeshed(std::move(domain), h, {});
  REQUIRE(before.report.blocked.size() == 1);
  CHECK(before.report.blocked[0].find("face 7 and face 10") != std::string::npos);
  CHECK(before.report.min_normalized_edge < 0.36);
  std::string left;
  for (const auto& b : after.report.blocked) left += b + "\n";
  INFO(left);
  CHECK(after.report.blocked.empty());
  CHECK(after.report.min_normalized_edge >= 0.5);
  CHECK(after.report.max_normalized_edge <= 1.5);
  const auto tiling = test::check_face_tiling(after.model, after.nefem, after.standard);
  CHECK(tiling.inverted_cells == 0);
  CHECK(tiling.problem.empty());
}
