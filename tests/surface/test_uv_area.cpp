// mesh/surface: the (u,v) areas of cells (add_uv_areas), which every remeshing operation keeps
// per CAD face.
#include <catch2/catch.hpp>

#include <cmath>

#include "mesh/surface/traverse.hpp"

using namespace nefem;

TEST_CASE("regression: a cell's (u,v) area along a B-spline pcurve is integrated knot span by span",
          "[surface][remesh]") {
  // The blunt wing's root cap (face 3) bounded by its upper section curve (CAD edge 0, a cubic
  // B-spline through 41 points): one 5-point rule over a side spanning many knots erred by about
  // 1e-5 of the cell's area, and the remesher's area test refused collapses that keep the area.
  const cad::Model m = cad::load_model("builtin:blunt-wing");
  const cad::Edge& e = m.edge(0);
  int use = -1;
  for (int u = 0; u < (int)e.uses.size(); ++u)
    if (e.uses[u].face == 3) use = u;
  REQUIRE(use >= 0);
  const cad::PCurve& pc = *e.uses[use].pcurve;
  const cad::Interval r = e.uses[use].range;
  const double t0 = r.lo + 0.1 * r.length(), t1 = r.lo + 0.9 * r.length();
  REQUIRE(pc.breaks().size() > 10);
  surface::CellSpec c;
  c.face = 3;
  c.uv[0] = pc.eval(t0);
  c.uv[1] = pc.eval(t1);
  c.uv[2] = 0.5 * (c.uv[0] + c.uv[1]);
  c.sides[0].kind = surface::SideKind::CadEdge;
  c.sides[0].edge = 0;
  c.sides[0].use = use;
  c.sides[0].t0 = t0;
  c.sides[0].t1 = t1;
  // Reference: the same boundary as a polyline of 200000 pieces (error ~ 1e-10 of the area).
  double ref = 0;
  const int n = 200000;
  Vec2 prev = pc.eval(t0);
  for (int i = 1; i <= n; ++i) {
    const Vec2 p = pc.eval(t0 + (t1 - t0) * i / n);
    ref += 0.5 * (prev.x() * p.y() - prev.y() * p.x());
    prev = p;
  }
  for (int k = 1; k < 3; ++k) {
    const Vec2 &a = c.uv[k], &b = c.uv[(k + 1) % 3];
    ref += 0.5 * (a.x() * b.y() - a.y() * b.x());
  }
  if (m.face(3).geometry->reversed()) ref = -ref;
  std::vector<double> per_face;
  surface::add_uv_areas(m, {c}, per_face);
  INFO("add_uv_areas " << per_face[3] << " reference " << ref);
  CHECK(std::abs(per_face[3] - ref) <= 1e-8 * std::abs(ref));
}
