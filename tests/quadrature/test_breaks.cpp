// Tests of quadrature/breaks: cells cut where the geometry is not smooth (knot lines of a face,
// knots of a pcurve, breaks of a blended face's edge curves) — by invariants: a piecewise
// polynomial integrand is integrated exactly once cut, cuts tile a cell exactly (smooth
// integrands agree with the uncut cell to round-off), cells that meet no break are untouched,
// and a real B-spline model reaches round-off against its closed form.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "mesh/cad/model.hpp"
#include "quadrature/breaks.hpp"
#include "quadrature/curved_mesh.hpp"

using namespace nefem;
using namespace nefem::quad;

namespace {

const double kPi = std::acos(-1.0);

/// The graph S(u,v) = (u, v, f(u,v)) with declared break lines. f(u,v) = k ((u-c)_+^2 +
/// (v-d)_+^2) is only C1 across u = c and v = d (`kinked`), or f = sin(u) cos(v) (smooth, the
/// breaks then only declared).
class GraphFace : public cad::FaceGeometry {
 public:
  GraphFace(bool kinked, std::vector<double> u, std::vector<double> v, bool reversed = false)
      : kinked_(kinked), u_(std::move(u)), v_(std::move(v)), reversed_(reversed) {}
  static constexpr double k = 0.8, c = 0.37, d = 0.61;
  cad::SurfacePoint eval(const Vec2& uv) const override {
    const double u = uv.x(), v = uv.y();
    if (kinked_) {
      const double pu = std::max(u - c, 0.0), pv = std::max(v - d, 0.0);
      return {Vec3(u, v, k * (pu * pu + pv * pv)), Vec3(1, 0, 2 * k * pu), Vec3(0, 1, 2 * k * pv)};
    }
    return {Vec3(u, v, std::sin(u) * std::cos(v)), Vec3(1, 0, std::cos(u) * std::cos(v)),
            Vec3(0, 1, -std::sin(u) * std::sin(v))};
  }
  cad::ParamBox bounds() const override { return {{-2, 2}, {-2, 2}}; }
  bool reversed() const override { return reversed_; }
  cad::SurfaceKind kind() const override { return cad::SurfaceKind::BSpline; }
  bool is_planar() const override { return false; }
  bool contains(const Vec2&) const override { return true; }
  cad::SurfaceProjection project(const Vec3& x, const std::optional<Vec2>&) const override {
    const Vec2 uv(x.x(), x.y());
    return {uv, eval(uv).x, (eval(uv).x - x).norm()};
  }
  std::vector<double> u_breaks() const override { return u_; }
  std::vector<double> v_breaks() const override { return v_; }

 private:
  bool kinked_;
  std::vector<double> u_, v_;
  bool reversed_;
};

/// p(t) = c + r (cos t, sin t), with declared knots.
class ArcPCurve : public cad::PCurve {
 public:
  ArcPCurve(Vec2 c, double r, std::vector<double> knots) : c_(c), r_(r), knots_(std::move(knots)) {}
  Vec2 eval(double t) const override { return c_ + r_ * Vec2(std::cos(t), std::sin(t)); }
  Vec2 deriv(double t) const override { return r_ * Vec2(-std::sin(t), std::cos(t)); }
  std::vector<double> breaks() const override { return knots_; }

 private:
  Vec2 c_;
  double r_;
  std::vector<double> knots_;
};

struct Integrals {
  double area = 0, flux = 0;  // flux of F = (x, y, z^2 + sin x)
};

Integrals integrate(const std::vector<SurfaceCell>& cells, const CellRules& rules) {
  Integrals out;
  for (const auto& cell : cells) {
    const FaceRule r = surface_rule(cell, rules);
    for (std::size_t q = 0; q < r.size(); ++q) {
      const Vec3& x = r.points[q];
      out.area += r.weights[q];
      out.flux +=
          r.weights[q] * Vec3(x.x(), x.y(), x.z() * x.z() + std::sin(x.x())).dot(r.normals[q]);
    }
  }
  return out;
}

/// A circular arc in R^3 over s in [0,1]: centre o, radius r, in the plane of e0, e1, from
/// angle a0 to a1.
class ArcCurve : public SpaceCurve {
 public:
  ArcCurve(Vec3 o, double r, Vec3 e0, Vec3 e1, double a0, double a1)
      : o_(o), r_(r), e0_(e0), e1_(e1), a0_(a0), a1_(a1) {}
  cad::CurvePoint eval(double s) const override {
    const double a = a0_ + s * (a1_ - a0_);
    return {o_ + r_ * (std::cos(a) * e0_ + std::sin(a) * e1_),
            (a1_ - a0_) * r_ * (-std::sin(a) * e0_ + std::cos(a) * e1_)};
  }

 private:
  Vec3 o_;
  double r_;
  Vec3 e0_, e1_;
  double a0_, a1_;
};

}  // namespace

TEST_CASE("knot lines: straddling cells are cut there, so a C1 graph's flux is exact",
          "[quadrature][breaks]") {
  // The unit square in two straight cells; u = c and v = d cross both. F = (x, y, 0) has
  // F.(S_u x S_v) = -u f_u - v f_v, piecewise cubic: exact once cut, algebraic if not.
  const double c = GraphFace::c, d = GraphFace::d, k = GraphFace::k;
  const double exact =
      -2 * k * ((1.0 / 3 - c / 2 + c * c * c / 6) + (1.0 / 3 - d / 2 + d * d * d / 6));
  for (bool reversed : {false, true}) {
    const GraphFace face(true, {-5.0, c}, {d, 3.0},
                         reversed);  // lines outside the cells are ignored
    const double sign = reversed ? -1 : 1;
    std::vector<std::array<Vec2, 3>> tris = {{Vec2(0, 0), Vec2(1, 0), Vec2(1, 1)},
                                             {Vec2(0, 0), Vec2(1, 1), Vec2(0, 1)}};
    if (reversed)
      for (auto& t : tris) std::swap(t[1], t[2]);
    const CellRules check(8);
    CellSplitter splitter(check);
    std::vector<SurfaceCell> cells, uncut;
    for (const auto& t : tris) {
      uncut.emplace_back(&face, t);
      splitter.split(uncut.back(), cells);
    }
    CHECK(splitter.stats().split == 2);
    CHECK(splitter.stats().unsplit == 0);
    CHECK(cells.size() == std::size_t(splitter.stats().pieces));
    for (const auto& cell : cells) CHECK(orientation(cell, check).valid());
    for (int q : {3, 4, 8}) {
      const CellRules rules(q);
      double flux = 0;
      for (const auto& cell : cells) {
        const FaceRule r = surface_rule(cell, rules);
        for (std::size_t i = 0; i < r.size(); ++i)
          flux += r.weights[i] * Vec3(r.points[i].x(), r.points[i].y(), 0).dot(r.normals[i]);
      }
      CHECK(std::abs(sign * flux - exact) <= 1e-14 * std::abs(exact));
    }
    // Uncut, the same rule is only algebraically accurate: the test above has teeth.
    double flux = 0;
    for (const auto& cell : uncut) {
      const FaceRule r = surface_rule(cell, CellRules(8));
      for (std::size_t i = 0; i < r.size(); ++i)
        flux += r.weights[i] * Vec3(r.points[i].x(), r.points[i].y(), 0).dot(r.normals[i]);
    }
    CHECK(std::abs(sign * flux - exact) > 1e-8 * std::abs(exact));
  }
}

TEST_CASE("knot cuts tile curved cells exactly: pcurve sides, pcurve knots, lens pieces",
          "[quadrature][breaks]") {
  // A cell with one circular-arc pcurve side (bulging to u = 0.5), on a smooth graph. The
  // lines u = 0.45 (crosses the arc twice: a lens), u = 0 and v = 0.1, and a knot of the pcurve
  // at t = 0.2 cut it; the pieces must integrate smooth functions as the whole cell does.
  const GraphFace face(false, {0.0, 0.45}, {0.1});
  const auto arc =
      std::make_shared<ArcPCurve>(Vec2(-0.5, 0), 1.0, std::vector<double>{-3.0, 0.2, 3.0});
  const double t0 = -0.5, t1 = 0.5;
  const std::array<Vec2, 3> corners = {arc->eval(t0), arc->eval(t1), Vec2(-0.5, 0.05)};
  const SurfaceCell cell(
      &face, corners,
      {CellSide::on_pcurve(arc, t0, t1), CellSide::straight(), CellSide::straight()});
  const CellRules check(8);
  CellSplitter splitter(check);
  std::vector<SurfaceCell> pieces;
  splitter.split(cell, pieces);
  CHECK(splitter.stats().split == 1);
  CHECK(splitter.stats().unsplit == 0);
  CHECK(pieces.size() >= 6);
  for (const auto& p : pieces) {
    CHECK(orientation(p, check).valid());
    // No piece straddles a line: its corners and side midpoints lie on one side of each.
    for (double line : {0.0, 0.45}) {
      int lo = 0, hi = 0;
      for (int k = 0; k < 3; ++k)
        for (double s : {0.0, 0.5}) {
          const double u = p.side_point(k, s).x() - line;
          lo += u < -1e-12;
          hi += u > 1e-12;
        }
      CHECK((lo == 0 || hi == 0));
    }
  }
  const CellRules rules(24);
  const Integrals whole = integrate({cell}, rules), cut = integrate(pieces, rules);
  CHECK(std::abs(cut.area - whole.area) <= 1e-14 * whole.area);
  CHECK(std::abs(cut.flux - whole.flux) <= 1e-14 * (std::abs(whole.flux) + whole.area));
}

TEST_CASE("cells that meet no break are returned as they are (the fast path)",
          "[quadrature][breaks]") {
  const GraphFace face(false, {0.9}, {-0.9});
  const auto arc =
      std::make_shared<ArcPCurve>(Vec2(-0.5, 0), 1.0, std::vector<double>{0.7});  // t outside
  const SurfaceCell cell(
      &face, {arc->eval(-0.5), arc->eval(0.5), Vec2(-0.5, 0.05)},
      {CellSide::on_pcurve(arc, -0.5, 0.5), CellSide::straight(), CellSide::straight()});
  const CellRules check(4);
  CellSplitter splitter(check);
  std::vector<SurfaceCell> out;
  splitter.split(cell, out);
  REQUIRE(out.size() == 1);
  CHECK(splitter.stats().split == 0);
  const FaceRule a = surface_rule(cell, 6), b = surface_rule(out[0], 6);
  CHECK(a.points == b.points);
  CHECK(a.weights == b.weights);
}

TEST_CASE("cut: a line meeting a polygon more than twice is refused, one missing it is ignored",
          "[quadrature][breaks]") {
  CurvedPolygon square;
  square.v = {Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1)};
  square.e.assign(4, CellSide::straight());
  std::vector<CurvedPolygon> out;
  CHECK(cut(square, Vec2(1, 0), 2.0, 1e-13, out) == CutResult::Missed);
  CHECK(cut(square, Vec2(1, 0), 1.0, 1e-13, out) == CutResult::Missed);  // along a side
  CHECK(out.empty());
  CHECK(cut(square, Vec2(1, 1) / std::sqrt(2.0), 0.5 / std::sqrt(2.0), 1e-13, out) ==
        CutResult::Cut);
  REQUIRE(out.size() == 2);
  CHECK(out[0].size() + out[1].size() == 3 + 5);  // a triangle and a pentagon
  // A cubic side crossing u = 0.3 twice, and the two straight sides crossing it too.
  CurvedPolygon wiggle;
  wiggle.v = {Vec2(0.4, 0), Vec2(0.4, 1), Vec2(-1, 0.5)};
  wiggle.e = {CellSide::cubic(Vec2(0.4, 0), Vec2(1.4, 0.33), Vec2(-0.6, 0.66), Vec2(0.4, 1)),
              CellSide::straight(), CellSide::straight()};
  out.clear();
  CHECK(cut(wiggle, Vec2(1, 0), 0.3, 1e-13, out) == CutResult::NotSimple);
  CHECK(out.empty());
}

TEST_CASE("regression: a curved side that meets a knot line at one of its samples is still cut",
          "[quadrature][breaks]") {
  // Caught by onera_m6_blunt_te.igs: a cell's linear pcurve side over v in [32, 48] was sampled
  // at v = 32, 33, ..., 48, exactly on its face's knot lines. A sample on the line has sign 0,
  // so no sign change was seen, the lines v = 33..47 were refused as meeting the cell once, and
  // the cell's top piece straddled 16 knot spans: its area moved by 1.6 % between orders 30
  // and 60, and the standard mesh's face areas by 2e-5.
  CurvedPolygon tri;  // the side from (0, 16) down to (0, 0) is a cubic with uniform speed
  tri.v = {Vec2(0, 0), Vec2(1, 0), Vec2(0, 16)};
  tri.e = {CellSide::straight(), CellSide::straight(),
           CellSide::cubic(Vec2(0, 16), Vec2(0, 32.0 / 3), Vec2(0, 16.0 / 3), Vec2(0, 0))};
  for (int line = 1; line < 16; ++line) {  // the side's samples j/16 land on every line
    INFO("v = " << line);
    std::vector<CurvedPolygon> out;
    REQUIRE(cut(tri, Vec2(0, 1), line, 1e-13, out) == CutResult::Cut);
    REQUIRE(out.size() == 2);
    // Both pieces meet the line at u = 0 (the curved side) and on the hypotenuse.
    for (const auto& piece : out) {
      int on_line = 0;
      for (const Vec2& v : piece.v) on_line += std::abs(v.y() - line) < 1e-12;
      CHECK(on_line == 2);
    }
  }
}

TEST_CASE("regression: a thin wedge between two curved sides with knots is cut by ear clipping",
          "[quadrature][breaks]") {
  // Caught by t20_part.step: a cell of face 13 with two pcurve sides (4 and 2 knots inside their
  // ranges) meeting at a 9-degree corner, the third side straight. Every fan of the 9-gon holds a
  // triangle of three points on one curve, which bends the wrong way for one of them, so no fan
  // was valid and the cell was left straddling its pcurves' knots: its area moved by 1.6e-7
  // between orders 20 and 40, and the face's by 8e-9 of its area. The cell's corners and the
  // midpoints of its sides (translated), on arcs through them:
  const Vec2 a(0.06946706, -0.5934902), b(-0.03480857, 0.5333333), c(-0.08155413, -0.0166107);
  const auto arc_through = [](const Vec2& p, const Vec2& q, const Vec2& r, int knots) {
    const double d =
        2 * (p.x() * (q.y() - r.y()) + q.x() * (r.y() - p.y()) + r.x() * (p.y() - q.y()));
    const Vec2 o((p.squaredNorm() * (q.y() - r.y()) + q.squaredNorm() * (r.y() - p.y()) +
                  r.squaredNorm() * (p.y() - q.y())) /
                     d,
                 (p.squaredNorm() * (r.x() - q.x()) + q.squaredNorm() * (p.x() - r.x()) +
                  r.squaredNorm() * (q.x() - p.x())) /
                     d);
    const auto angle = [&](const Vec2& x) { return std::atan2(x.y() - o.y(), x.x() - o.x()); };
    const double t0 = angle(p), t1 = angle(r);  // a short arc: no wrap at +-pi here
    std::vector<double> k;
    for (int i = 1; i <= knots; ++i) k.push_back(t0 + (t1 - t0) * i / (knots + 1));
    struct Arc {
      std::shared_ptr<ArcPCurve> curve;
      double t0, t1;
    };
    return Arc{std::make_shared<ArcPCurve>(o, (p - o).norm(), k), t0, t1};
  };
  const auto ab = arc_through(a, Vec2(0.01670306, -0.0684313), b, 4);
  const auto bc = arc_through(b, Vec2(-0.05800772, 0.2507498), c, 2);
  const GraphFace face(false, {}, {});
  const SurfaceCell cell(&face,
                         {ab.curve->eval(ab.t0), bc.curve->eval(bc.t0), bc.curve->eval(bc.t1)},
                         {CellSide::on_pcurve(ab.curve, ab.t0, ab.t1),
                          CellSide::on_pcurve(bc.curve, bc.t0, bc.t1), CellSide::straight()});
  const CellRules check(8);
  REQUIRE(orientation(cell, check).valid());
  CellSplitter splitter(check);
  std::vector<SurfaceCell> pieces;
  splitter.split(cell, pieces);
  CHECK(splitter.stats().split == 1);
  CHECK(splitter.stats().unsplit == 0);
  REQUIRE(pieces.size() >= 7);
  for (const auto& p : pieces) {
    CHECK(orientation(p, check).valid());
    for (int k = 0; k < 3; ++k) {  // no pcurve side straddles a knot of its curve
      const CellSide& side = p.side(k);
      if (side.kind != SideKind::PCurve) continue;
      for (double t : side.pcurve->breaks()) CHECK_FALSE((t - side.t0) * (t - side.t1) < -1e-24);
    }
  }
  const CellRules rules(24);
  const Integrals whole = integrate({cell}, rules), cut = integrate(pieces, rules);
  // 1e-13 apart at orders 24 and 48 alike: the whole cell's blend across its 9-degree corner.
  CHECK(std::abs(cut.area - whole.area) <= 1e-12 * whole.area);
  CHECK(std::abs(cut.flux - whole.flux) <= 1e-12 * (std::abs(whole.flux) + whole.area));
}

TEST_CASE("blended faces are cut along the rays of their edges' breaks; the pieces tile the face",
          "[quadrature][breaks]") {
  // Two curved sides (circular arcs) with breaks; cones from a point below over the pieces
  // must give the whole face's cone volume, and the pieces' singular corners are the whole's.
  const std::array<Vec3, 3> x = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  const Vec3 o = Vec3::Zero();
  const auto arc01 = std::make_shared<ArcCurve>(o, 1.0, Vec3(1, 0, 0), Vec3(0, 1, 0), 0, kPi / 2);
  const auto arc12 = std::make_shared<ArcCurve>(o, 1.0, Vec3(0, 1, 0), Vec3(0, 0, 1), 0, kPi / 2);
  const BlendedTriangle tri(x, {BlendSide{arc01, false}, BlendSide{arc12, false}, BlendSide{}});
  const auto pieces =
      split_at_breaks(tri, {std::vector<double>{0.3}, std::vector<double>{0.6, 0.8}, {}});
  CHECK(pieces.size() >= 6);
  CHECK(split_at_breaks(tri, {}).size() == 1);
  const Vec3 apex(0.1, 0.1, 0.1);
  const double whole = quad::volume(ConeCell{tri, apex}, 24);
  double sum = 0;
  for (const auto& p : pieces) {
    CHECK(p.is_piece());
    CHECK(validity(ConeCell{p, apex}, 8).valid());
    sum += quad::volume(ConeCell{p, apex}, 24);
  }
  CHECK(std::abs(sum - whole) <= 1e-14 * std::abs(whole));
  // Pieces at corner 2 (opposite side 0) and corner 0 (opposite side 1) are flagged there.
  int at2 = 0, at0 = 0;
  for (const auto& p : pieces) {
    const auto sing = p.singular_corners();
    for (int i = 0; i < 3; ++i) {
      const Vec3 xi = p.map(i == 1 ? 1 : 0, i == 2 ? 1 : 0).x;
      if ((xi - x[2]).norm() < 1e-14) at2 += sing[i] ? 1 : -100;
      if ((xi - x[0]).norm() < 1e-14) at0 += sing[i] ? 1 : -100;
    }
  }
  CHECK(at2 >= 2);
  CHECK(at0 >= 2);
}

TEST_CASE("sphere_bspline: cells split at knot lines reach 1e-13", "[quadrature][breaks][cad]") {
  // Two rational quadratic patches, C0 in their parameters at u = 10.996 and v = 0 (double knots):
  // uncut, the order-16 rules stalled at 5e-7 relative; cut, volume and area meet the closed form
  // of the sphere r = 7 to round-off. (The file's BRepGProp figures are themselves 9e-12 off.)
  const cad::Model model = cad::load_model(std::string(NEFEM_CAD_DIR) + "/sphere_bspline.brep");
  REQUIRE(model.face(0).geometry->u_breaks().size() == 1);
  REQUIRE(model.face(0).geometry->v_breaks().size() == 1);
  surface::Spacing h(3.5);
  const CurvedStandardMesh m = curved_standard_mesh(model, h);
  const ElementValidity& v = m.rules->validity();
  REQUIRE(v.valid());
  CHECK(v.breaks.split > 0);
  CHECK(v.breaks.unsplit == 0);
  const double r = 7, volume = 4.0 / 3 * kPi * r * r * r, area = 4 * kPi * r * r;
  CHECK(std::abs(total_volume(*m.rules, 16) - volume) <= 1e-13 * volume);
  CHECK(std::abs(total_area(*m.rules, 16) - area) <= 1e-13 * area);
}
