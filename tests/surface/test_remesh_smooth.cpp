// mesh/surface: the remesher's smoothing (a node moves over its CAD face or along its CAD edge)
// and its splits of long edges. A moved or added node is a point of the B-rep, the cells still
// tile every CAD face exactly, and each operation does what it is for on a real case.
#include <catch2/catch.hpp>

#include <string>

#include "mesh/surface/remesh.hpp"
#include "tests/support/remeshed.hpp"
#include "tests/support/tiling.hpp"

using namespace nefem;

namespace {

// The surface is exact: every node lies on the CAD entity it is classified on, and the cells
// tile every CAD face as the standard mesh's do.
void check_exact(const test::Remeshed& r) {
  const auto& b = r.nefem;
  const double L = r.model.tolerances().size;
  for (std::size_t i = 0; i < b.nodes.size(); ++i) {
    const surface::NodeClass& c = b.classes[i];
    INFO("node " << i);
    if (c.on == surface::NodeOn::Face)
      CHECK((r.model.face(c.entity).geometry->eval(c.uv).x - b.nodes[i]).norm() <= 1e-12 * L);
    if (c.on == surface::NodeOn::Edge)
      CHECK((r.model.edge(c.entity).geometry->eval(c.t).x - b.nodes[i]).norm() <= 1e-12 * L);
  }
  const auto ours = test::check_face_tiling(r.model, b, r.standard);
  CHECK(ours.inverted_cells == 0);
  CHECK(ours.problem.empty());
}

}  // namespace

TEST_CASE("regression: smoothing lifts the blunt wing with line sources above 0.5 h",
          "[surface][remesh]") {
  // The paper's §5.2 spacing (examples/spacing/blunt_wing.json). Collapses and flips alone left
  // 4 edges inside the wing's faces at 0.435-0.492 h: every collapse of them would make an edge
  // longer than 1.5 h or a triangle too flat. Moving their ends takes them all (measured
  // 0.4352 -> 0.5531 on 2026-12-15).
  const auto spacing = surface::Spacing::from_json_file(std::string(NEFEM_SOURCE_DIR) +
                                                        "/examples/spacing/blunt_wing.json");
  surface::RemeshOptions fixed;
  fixed.smooth = false;
  fixed.retry = false;  // the retries take them too (0.5154 without smoothing, 2026-12-21)
  const auto before = test::remeshed(cad::load_model("builtin:blunt-wing"), spacing, fixed);
  const auto after = test::remeshed(cad::load_model("builtin:blunt-wing"), spacing, {});
  CHECK(before.report.moves == 0);
  CHECK(before.report.min_normalized_edge < 0.5);
  CHECK_FALSE(before.report.blocked.empty());
  CHECK(after.report.moves > 0);
  std::string left;  // the edges left short, with their reasons, if any
  for (const auto& b : after.report.blocked) left += b + "\n";
  INFO(left);
  CHECK(after.report.min_normalized_edge >= 0.5);
  CHECK(after.report.max_normalized_edge <= 1.5);
  CHECK(after.report.blocked.empty());
  check_exact(after);
}

TEST_CASE("remesh: splits bring the standard mesh's long edges under max_length",
          "[surface][remesh]") {
  // The remeshed step block at H = 0.3 has edges up to 1.26 h; with a bound of 1.1 h the splits
  // must take every edge above it that the collapses do not, and nothing else may change the
  // exactness.
  surface::RemeshOptions o;
  o.max_length = 1.1;
  o.smooth = false;
  const std::string file = std::string(NEFEM_SOURCE_DIR) + "/tests/data/shapes/step.brep";
  const auto r = test::remeshed(cad::load_model(file), surface::Spacing(0.3), o);
  o.split = false;
  const auto unsplit = test::remeshed(cad::load_model(file), surface::Spacing(0.3), o);
  INFO("max " << r.report.max_normalized_edge << " unsplit " << unsplit.report.max_normalized_edge);
  CHECK(unsplit.report.splits == 0);
  CHECK(unsplit.report.max_normalized_edge > 1.1);
  CHECK(r.report.splits > 0);
  CHECK(r.report.max_normalized_edge <= 1.1);
  check_exact(r);
}
