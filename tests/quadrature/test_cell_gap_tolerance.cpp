// quadrature: a cell side on a CAD edge whose pcurve misses the corner nodes' (u,v) by the file's
// gaps. What the robustness sweep caught: crank_arm.brep at 12.5 (--method nefem) and 7.28
// (--method standard) stopped with "surface cell: side 0 endpoints miss its corners by 0.000000
// in (u,v) (tolerance 0.000000)", simple_wing.brep (gaps up to 0.648) at every size: the (u,v)
// tolerance was relative to the (u,v) values only, not to the measured gaps. A miss that S maps
// within twice the model's largest gap is accepted, also in the pieces that the knot-line
// splitter cuts from the cell; a larger one is still refused.
#include <catch2/catch.hpp>

#include "core/error.hpp"
#include "quadrature/breaks.hpp"
#include "quadrature/element_rules.hpp"
#include "tests/support/cad_files.hpp"

using namespace nefem;

TEST_CASE("cells: pcurve ends that miss their corners by the edge gap are accepted",
          "[quadrature][cells]") {
  const cad::Model m = cad::load_model(test::cad_path("crank_arm.brep"));
  // The edge with the loosest pcurves, on its first face.
  int e = -1;
  for (int i = 0; i < m.num_edges(); ++i)
    if (!m.edge(i).degenerate && m.edge(i).uses.size() > 0 && m.edge(i).uses[0].pcurve &&
        (e < 0 || m.edge(i).gap > m.edge(e).gap))
      e = i;
  REQUIRE(e >= 0);
  const double gap = m.edge(e).gap;
  REQUIRE(gap > 0);  // the file is loose
  const cad::EdgeUse& use = m.edge(e).uses[0];
  const auto& g = *m.face(use.face).geometry;
  const double t0 = use.range.lo, t1 = use.range.lo + 0.1 * use.range.length();
  const Vec2 p0 = use.pcurve->eval(t0), p1 = use.pcurve->eval(t1);
  // Corner 0 moved off the pcurve's end, across the side, so that S moves it by `miss` in 3D.
  const Vec2 chord = p1 - p0;
  const Vec2 across = Vec2(-chord.y(), chord.x()).normalized();
  const auto moved = [&](double miss) {
    const double speed = (g.eval(p0 + 1e-6 * across).x - g.eval(p0).x).norm() / 1e-6;
    return Vec2(p0 + (miss / speed) * across);
  };
  const auto cell = [&](const Vec2& c0) {
    surface::CellSpec c;
    c.face = use.face;
    c.uv = {c0, p1, 0.5 * (p0 + p1) + 0.5 * chord.norm() * across};
    c.sides[0].kind = surface::SideKind::CadEdge;
    c.sides[0].edge = e;
    c.sides[0].use = 0;
    c.sides[0].t0 = t0;
    c.sides[0].t1 = t1;
    return c;
  };
  double scale = 1;
  for (const auto& x : cell(p0).uv) scale = std::max(scale, x.cwiseAbs().maxCoeff());
  const Vec2 within = moved(1.5 * gap);
  REQUIRE((within - p0).cwiseAbs().maxCoeff() > 2 * quad::SurfaceCell::kDefaultTol * scale);
  const quad::CellRules check(8);
  quad::CellSplitter splitter(check);
  std::vector<quad::SurfaceCell> out;
  REQUIRE_NOTHROW(splitter.split(quad::make_cell(m, cell(within)), out));
  CHECK(!out.empty());
  CHECK_THROWS_AS(quad::make_cell(m, cell(moved(10 * gap))), Error);
}
