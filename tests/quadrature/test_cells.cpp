// Tests of quadrature/cells: surface cells, cones, straight tets — by invariants (exactness on
// straight cells, exact tilings of closed analytic solids, the divergence theorem, side
// interpolation, Jacobians against finite differences, validity reports).
#include <catch2/catch.hpp>

#include "tests/support/errors.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <sstream>
#include <vector>

#include "core/error.hpp"
#include "quadrature/cells.hpp"

using namespace nefem;
using namespace nefem::quad;

namespace {

const double kPi = std::acos(-1.0);

// ---- analytic faces -------------------------------------------------------------------------

double wrap_angle(double a) {
  return a < 0 ? a + 2 * kPi : a;
}

/// S(u,v) = o + u a + v b.
class PlaneFace : public cad::FaceGeometry {
 public:
  PlaneFace(Vec3 o, Vec3 a, Vec3 b, bool reversed = false, bool report_planar = true)
      : o_(o), a_(a), b_(b), reversed_(reversed), planar_(report_planar) {}
  cad::SurfacePoint eval(const Vec2& uv) const override {
    return {o_ + uv.x() * a_ + uv.y() * b_, a_, b_};
  }
  cad::ParamBox bounds() const override { return {{-10, 10}, {-10, 10}}; }
  bool reversed() const override { return reversed_; }
  cad::SurfaceKind kind() const override { return cad::SurfaceKind::Plane; }
  bool is_planar() const override { return planar_; }
  bool contains(const Vec2& uv) const override {
    return bounds().u.contains(uv.x()) && bounds().v.contains(uv.y());
  }
  cad::SurfaceProjection project(const Vec3& x, const std::optional<Vec2>&) const override {
    Eigen::Matrix<double, 3, 2> m;
    m << a_, b_;
    const Vec2 uv = (m.transpose() * m).ldlt().solve(m.transpose() * (x - o_));
    const Vec3 p = eval(uv).x;
    return {uv, p, (x - p).norm()};
  }

 private:
  Vec3 o_, a_, b_;
  bool reversed_, planar_;
};

/// S(u,v) = c + R (cos u sin v, sin u sin v, cos v); S_u x S_v points inwards, so the face is
/// reversed (outward normal = -(S_u x S_v)).
class SphereFace : public cad::FaceGeometry {
 public:
  SphereFace(Vec3 c, double r) : c_(c), r_(r) {}
  cad::SurfacePoint eval(const Vec2& uv) const override {
    const double cu = std::cos(uv.x()), su = std::sin(uv.x()), cv = std::cos(uv.y()),
                 sv = std::sin(uv.y());
    return {c_ + r_ * Vec3(cu * sv, su * sv, cv), r_ * Vec3(-su * sv, cu * sv, 0),
            r_ * Vec3(cu * cv, su * cv, -sv)};
  }
  cad::ParamBox bounds() const override { return {{0, 2 * kPi}, {0, kPi}}; }
  bool reversed() const override { return true; }
  cad::SurfaceKind kind() const override { return cad::SurfaceKind::Sphere; }
  bool is_planar() const override { return false; }
  bool contains(const Vec2& uv) const override {
    return bounds().u.contains(uv.x()) && bounds().v.contains(uv.y());
  }
  cad::SurfaceProjection project(const Vec3& x, const std::optional<Vec2>&) const override {
    const Vec3 d = x - c_;
    const Vec2 uv(wrap_angle(std::atan2(d.y(), d.x())),
                  std::acos(std::clamp(d.z() / d.norm(), -1.0, 1.0)));
    return {uv, eval(uv).x, std::abs(d.norm() - r_)};
  }

 private:
  Vec3 c_;
  double r_;
};

/// S(u,v) = c + (R cos u, R sin u, v); S_u x S_v is outward.
class CylinderFace : public cad::FaceGeometry {
 public:
  CylinderFace(Vec3 c, double r, double h) : c_(c), r_(r), h_(h) {}
  cad::SurfacePoint eval(const Vec2& uv) const override {
    const double cu = std::cos(uv.x()), su = std::sin(uv.x());
    return {c_ + Vec3(r_ * cu, r_ * su, uv.y()), Vec3(-r_ * su, r_ * cu, 0), Vec3(0, 0, 1)};
  }
  cad::ParamBox bounds() const override { return {{0, 2 * kPi}, {0, h_}}; }
  bool reversed() const override { return false; }
  cad::SurfaceKind kind() const override { return cad::SurfaceKind::Cylinder; }
  bool is_planar() const override { return false; }
  bool contains(const Vec2& uv) const override {
    return bounds().u.contains(uv.x()) && bounds().v.contains(uv.y());
  }
  cad::SurfaceProjection project(const Vec3& x, const std::optional<Vec2>&) const override {
    const Vec3 d = x - c_;
    const Vec2 uv(wrap_angle(std::atan2(d.y(), d.x())), d.z());
    const Vec3 p = eval(uv).x;
    return {uv, p, (x - p).norm()};
  }

 private:
  Vec3 c_;
  double r_, h_;
};

/// p(t) = c + (a cos t, b sin t): a circle (a = b) or an ellipse in a face's (u,v).
class EllipsePCurve : public cad::PCurve {
 public:
  EllipsePCurve(Vec2 c, double a, double b) : c_(c), a_(a), b_(b) {}
  Vec2 eval(double t) const override { return c_ + Vec2(a_ * std::cos(t), b_ * std::sin(t)); }
  Vec2 deriv(double t) const override { return Vec2(-a_ * std::sin(t), b_ * std::cos(t)); }

 private:
  Vec2 c_;
  double a_, b_;
};

// ---- exact integrals of powers of linear forms ----------------------------------------------

/// Complete homogeneous symmetric polynomial h_q(alpha).
double h_complete(const std::vector<double>& alpha, int q) {
  std::vector<double> h(q + 1, 0.0);
  h[0] = 1;
  for (double a : alpha)
    for (int k = 1; k <= q; ++k) h[k] += a * h[k - 1];
  return h[q];
}

double factorial(int n) {
  return n <= 1 ? 1.0 : n * factorial(n - 1);
}

/// Integral of (c.x + d)^q over the triangle x0 x1 x2.
double exact_triangle(const std::array<Vec3, 3>& x, const Vec3& c, double d, int q) {
  const double area2 = (x[1] - x[0]).cross(x[2] - x[0]).norm();
  std::vector<double> alpha;
  for (const auto& p : x) alpha.push_back(c.dot(p) + d);
  return area2 * factorial(q) / factorial(q + 2) * h_complete(alpha, q);
}

/// Integral of (c.x + d)^q over the tetrahedron v0..v3.
double exact_tet(const std::array<Vec3, 4>& v, const Vec3& c, double d, int q) {
  const double vol6 = std::abs((v[1] - v[0]).cross(v[2] - v[0]).dot(v[3] - v[0]));
  std::vector<double> alpha;
  for (const auto& p : v) alpha.push_back(c.dot(p) + d);
  return vol6 * factorial(q) / factorial(q + 3) * h_complete(alpha, q);
}

template <class Rule, class F>
double integrate(const Rule& r, F&& f) {
  double s = 0;
  for (std::size_t i = 0; i < r.size(); ++i) s += r.weights[i] * f(r.points[i]);
  return s;
}

double sum(const std::vector<double>& w) {
  double s = 0;
  for (double x : w) s += x;
  return s;
}

const std::vector<Vec3> kDirections = {Vec3(0.7, -0.4, 0.3), Vec3(-0.2, 0.5, 0.9),
                                       Vec3(0.45, 0.35, -0.6)};

// ---- tilings of closed solids ---------------------------------------------------------------

Vec3 field(const Vec3& x) {
  return {std::sin(x.x()) * x.y() * x.y(), std::cos(x.y()) * x.z(),
          x.x() * x.y() * std::pow(x.z(), 3)};
}
double div_field(const Vec3& x) {
  return std::cos(x.x()) * x.y() * x.y() - std::sin(x.y()) * x.z() +
         3 * x.x() * x.y() * x.z() * x.z();
}

/// A closed surface as cells, with an interior apex for its cones.
struct Solid {
  std::vector<std::unique_ptr<cad::FaceGeometry>> faces;
  std::vector<SurfaceCell> cells;
  Vec3 apex;
  double area = 0, volume = 0;
};

/// Cells of the (u,v) rectangle grid [u0,u1]x[v0,v1], two triangles per rectangle, oriented by
/// the face's sigma; optionally each rectangle's diagonal is a cubic shared by its two triangles.
void add_grid(Solid& s, const cad::FaceGeometry* f, double u0, double u1, int nu, double v0,
              double v1, int nv, bool cubic_diagonals) {
  const double du = (u1 - u0) / nu, dv = (v1 - v0) / nv;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const Vec2 a(u0 + i * du, v0 + j * dv), b = a + Vec2(du, 0), c = a + Vec2(du, dv),
                                              d = a + Vec2(0, dv);
      // Bulge the diagonal a->c sideways, differently at both interior control points.
      const Vec2 perp(-dv, du);
      const Vec2 b1 = a + (c - a) / 3 + 0.08 * perp, b2 = a + 2 * (c - a) / 3 - 0.05 * perp;
      const CellSide diag = cubic_diagonals ? CellSide::cubic(a, b1, b2, c) : CellSide::straight();
      const CellSide diag_rev =
          cubic_diagonals ? CellSide::cubic(c, b2, b1, a) : CellSide::straight();
      const CellSide st = CellSide::straight();
      if (f->reversed()) {  // clockwise in (u,v): (a, c, b) and (a, d, c)
        s.cells.emplace_back(f, std::array<Vec2, 3>{a, c, b},
                             std::array<CellSide, 3>{diag, st, st});
        s.cells.emplace_back(f, std::array<Vec2, 3>{a, d, c},
                             std::array<CellSide, 3>{st, st, diag_rev});
      } else {  // counter-clockwise: (a, b, c) and (a, c, d)
        s.cells.emplace_back(f, std::array<Vec2, 3>{a, b, c},
                             std::array<CellSide, 3>{st, st, diag_rev});
        s.cells.emplace_back(f, std::array<Vec2, 3>{a, c, d},
                             std::array<CellSide, 3>{diag, st, st});
      }
    }
}

const Vec3 kSphereCentre(0.3, -0.2, 0.5);
const double kSphereR = 1.3;

Solid sphere(bool cubic_diagonals) {
  Solid s;
  s.faces.push_back(std::make_unique<SphereFace>(kSphereCentre, kSphereR));
  // Octants: 4 x 2 rectangles in (u,v); the rows at v = 0 and v = pi have a degenerate
  // (pole) side.
  add_grid(s, s.faces[0].get(), 0, 2 * kPi, 4, 0, kPi, 2, cubic_diagonals);
  s.apex = kSphereCentre;
  s.area = 4 * kPi * kSphereR * kSphereR;
  s.volume = 4.0 / 3.0 * kPi * std::pow(kSphereR, 3);
  return s;
}

/// Closed cylinder: lateral face straight in (u,v); caps tiled by sectors from an off-centre
/// point whose outer side is the circle pcurve (the same circle as the lateral face's rims).
Solid cylinder() {
  const Vec3 c(0.1, 0.2, -0.3);
  const double r = 0.8, h = 1.7;
  const int n = 6;
  Solid s;
  s.faces.push_back(std::make_unique<CylinderFace>(c, r, h));
  s.faces.push_back(std::make_unique<PlaneFace>(c, Vec3(1, 0, 0), Vec3(0, 1, 0), true));
  s.faces.push_back(
      std::make_unique<PlaneFace>(c + Vec3(0, 0, h), Vec3(1, 0, 0), Vec3(0, 1, 0), false));
  add_grid(s, s.faces[0].get(), 0, 2 * kPi, n, 0, h, 2, false);
  auto circle = std::make_shared<EllipsePCurve>(Vec2(0, 0), r, r);
  const Vec2 m(0.25 * r, -0.15 * r);
  const CellSide st = CellSide::straight();
  for (int k = 0; k < n; ++k) {
    const double t0 = 2 * kPi * k / n, t1 = 2 * kPi * (k + 1) / n;
    const Vec2 p0 = circle->eval(t0), p1 = circle->eval(t1);
    s.cells.emplace_back(s.faces[1].get(), std::array<Vec2, 3>{m, p1, p0},
                         std::array<CellSide, 3>{st, CellSide::on_pcurve(circle, t1, t0), st});
    s.cells.emplace_back(s.faces[2].get(), std::array<Vec2, 3>{m, p0, p1},
                         std::array<CellSide, 3>{st, CellSide::on_pcurve(circle, t0, t1), st});
  }
  s.apex = c + Vec3(0.1 * r, -0.2 * r, 0.45 * h);
  s.area = 2 * kPi * r * r + 2 * kPi * r * h;
  s.volume = kPi * r * r * h;
  return s;
}

struct SolidSums {
  double area = 0, volume = 0, flux = 0, divergence = 0;
};

SolidSums integrate_solid(const Solid& s, int order) {
  const CellRules rules(order);
  SolidSums r;
  for (const auto& cell : s.cells) {
    const FaceRule fr = surface_rule(cell, rules);
    r.area += sum(fr.weights);
    for (std::size_t i = 0; i < fr.size(); ++i)
      r.flux += fr.weights[i] * field(fr.points[i]).dot(fr.normals[i]);
    const VolumeRule vr = cone_rule(ConeCell{cell, s.apex}, rules);
    r.volume += sum(vr.weights);
    r.divergence += integrate(vr, div_field);
  }
  return r;
}

}  // namespace

namespace {

using test::kind_of_error;

/// A cell with all three kinds of sides on a plane: side 0 a cubic, side 1 a circle pcurve
/// piece, side 2 a cubic.
struct MixedCell {
  PlaneFace plane{Vec3(0.3, -0.1, 0.7), Vec3(1, 0.2, -0.3), Vec3(0.1, 0.9, 0.4)};
  std::shared_ptr<EllipsePCurve> circle = std::make_shared<EllipsePCurve>(Vec2(0, 0), 1.0, 1.0);
  Vec2 c0{0.1, 0.05};
  SurfaceCell cell() const {
    const Vec2 c1 = circle->eval(0.2), c2 = circle->eval(1.1);
    return SurfaceCell(&plane, {c0, c1, c2},
                       {CellSide::cubic(c0, Vec2(0.4, -0.05), Vec2(0.7, 0.05), c1),
                        CellSide::on_pcurve(circle, 0.2, 1.1),
                        CellSide::cubic(c2, Vec2(0.25, 0.6), Vec2(0.05, 0.35), c0)});
  }
};

}  // namespace

TEST_CASE("planar affine cells: area, moments and normals exact", "[quadrature][cells]") {
  const int q = GENERATE(range(0, 9));
  for (bool reversed : {false, true}) {
    const PlaneFace plane(Vec3(0.3, -0.1, 0.7), Vec3(1, 0.2, -0.3), Vec3(0.1, 0.9, 0.4), reversed);
    // Same plane, not declared affine: takes the general (per-point) path.
    const PlaneFace general(Vec3(0.3, -0.1, 0.7), Vec3(1, 0.2, -0.3), Vec3(0.1, 0.9, 0.4), reversed,
                            false);
    const std::array<Vec2, 3> uv = {Vec2(0.1, 0.2), Vec2(0.8, 0.3), Vec2(0.3, 0.9)};
    const SurfaceCell cell(&plane, uv), cell_g(&general, uv);
    REQUIRE(cell.affine());
    REQUIRE_FALSE(cell_g.affine());
    const std::array<Vec3, 3> x = {plane.eval(uv[0]).x, plane.eval(uv[1]).x, plane.eval(uv[2]).x};
    const Vec3 n =
        (reversed ? -1.0 : 1.0) * Vec3(1, 0.2, -0.3).cross(Vec3(0.1, 0.9, 0.4)).normalized();
    for (const SurfaceCell* c : {&cell, &cell_g}) {
      const FaceRule r = surface_rule(*c, q);
      CHECK(sum(r.weights) == Approx(0.5 * (x[1] - x[0]).cross(x[2] - x[0]).norm()).epsilon(1e-14));
      for (const auto& nq : r.normals) CHECK((nq - n).norm() < 1e-15);
      for (const Vec3& dir : kDirections) {
        const double exact = exact_triangle(x, dir, 1.5, q);
        const double got =
            integrate(r, [&](const Vec3& p) { return std::pow(dir.dot(p) + 1.5, q); });
        CHECK(std::abs(got - exact) <= 1e-14 * std::abs(exact));
      }
    }
    CHECK(area(cell, q) == Approx(area(cell_g, q)).epsilon(1e-14));
  }
}

TEST_CASE("planar cells with a circle pcurve side tile a disc exactly", "[quadrature][cells]") {
  const PlaneFace plane(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0));
  const double rho = 0.9;
  auto circle = std::make_shared<EllipsePCurve>(Vec2(0.2, -0.1), rho, rho);
  const Vec2 m(0.35, 0.1);  // off-centre interior corner
  std::vector<SurfaceCell> cells;
  const double t[] = {0, 1.0, 2.2, 3.9, 5.1, 2 * kPi};  // unequal sectors
  for (int k = 0; k < 5; ++k) {
    const double t0 = t[k], t1 = t[k + 1];
    cells.emplace_back(
        &plane, std::array<Vec2, 3>{m, circle->eval(t0), circle->eval(t1)},
        std::array<CellSide, 3>{CellSide::straight(), CellSide::on_pcurve(circle, t0, t1),
                                CellSide::straight()});
  }
  const double exact = kPi * rho * rho;
  double err = 1;
  std::ostringstream table;
  for (int q = 2; q <= 20; q += 2) {
    double a = 0;
    for (const auto& c : cells) {
      REQUIRE(orientation(c, q).valid());
      a += area(c, q);
    }
    err = std::abs(a - exact) / exact;
    table << "q=" << q << " err=" << err << "; ";
  }
  INFO(table.str());
  CHECK(err <= 1e-13);
}

TEST_CASE("blended map interpolates corners and curved sides exactly", "[quadrature][cells]") {
  const MixedCell mc;
  const SurfaceCell cell = mc.cell();
  REQUIRE(cell.curved_sides() == 3);
  for (int i = 0; i < 3; ++i) {
    const Vec2 ref[3] = {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1)};
    CHECK((cell.map_uv(ref[i].x(), ref[i].y()).uv - cell.corner(i)).norm() < 1e-15);
  }
  for (int j = 0; j <= 20; ++j) {
    const double s = j / 20.0;
    // side 0: (s, 0); side 1: (1-s, s); side 2: (0, 1-s).
    const Vec2 on_side[3] = {cell.map_uv(s, 0).uv, cell.map_uv(1 - s, s).uv,
                             cell.map_uv(0, 1 - s).uv};
    for (int k = 0; k < 3; ++k) {
      CHECK((on_side[k] - cell.side_point(k, s)).norm() < 1e-14);
    }
    CHECK((on_side[1] - mc.circle->eval(0.2 + s * 0.9)).norm() < 1e-14);
    CHECK((cell.map(1 - s, s).x - mc.plane.eval(mc.circle->eval(0.2 + s * 0.9)).x).norm() < 1e-14);
  }
  CHECK(orientation(cell, 6).valid());
}

TEST_CASE("cells reject sides whose endpoints miss their corners", "[quadrature][cells]") {
  const MixedCell mc;
  const Vec2 c1 = mc.circle->eval(0.2), c2 = mc.circle->eval(1.1);
  const CellSide st = CellSide::straight();
  CHECK(
      kind_of_error([&] {
        SurfaceCell(&mc.plane, {mc.c0, c1, c2}, {st, CellSide::on_pcurve(mc.circle, 0.2, 1.2), st});
      }) == ErrorKind::BadInput);
  CHECK(kind_of_error([&] {
          SurfaceCell(&mc.plane, {mc.c0, c1, c2},
                      {CellSide::cubic(mc.c0 + Vec2(1e-3, 0), mc.c0, c1, c1), st, st});
        }) == ErrorKind::BadInput);
  CHECK(kind_of_error([&] {
          SurfaceCell(&mc.plane, {mc.c0, c1, c2}, {st, CellSide::on_pcurve(nullptr, 0, 1), st});
        }) == ErrorKind::BadInput);
  CHECK(kind_of_error([&] { SurfaceCell(nullptr, {mc.c0, c1, c2}); }) == ErrorKind::BadInput);
  // Within the tolerance: accepted.
  CHECK(kind_of_error([&] {
          SurfaceCell(&mc.plane, {mc.c0, c1, c2},
                      {st, CellSide::on_pcurve(mc.circle, 0.2 + 1e-9, 1.1), st});
        }) == ErrorKind::Internal);
  CHECK(kind_of_error([&] { CellRules(-1); }) == ErrorKind::BadUsage);
}

TEST_CASE("blended map Jacobians match finite differences", "[quadrature][cells]") {
  const SphereFace sphere(kSphereCentre, kSphereR);
  // On the sphere: a cubic side, an ellipse pcurve side, a straight side.
  auto ell = std::make_shared<EllipsePCurve>(Vec2(1.0, 1.5), 0.5, 0.3);
  const Vec2 c1 = ell->eval(-0.4), c2 = ell->eval(0.9), c0(0.4, 1.2);
  // Clockwise in (u,v), as the reversed sphere needs.
  const SurfaceCell on_sphere(&sphere, {c0, c2, c1},
                              {CellSide::cubic(c0, c0 + Vec2(0.25, 0.25), c0 + Vec2(0.6, 0.3), c2),
                               CellSide::on_pcurve(ell, 0.9, -0.4), CellSide::straight()});
  REQUIRE(orientation(on_sphere, 6).valid());
  const MixedCell mc;
  const SurfaceCell mixed = mc.cell();
  for (const SurfaceCell* cell : {&on_sphere, &mixed}) {
    const double h = 1e-6;
    for (const auto& p :
         {Vec2(0.2, 0.3), Vec2(0.6, 0.1), Vec2(0.05, 0.9), Vec2(0.33, 0.33), Vec2(0.9, 0.05)}) {
      const UvMap m = cell->map_uv(p.x(), p.y());
      const Vec2 fd_xi =
          (cell->map_uv(p.x() + h, p.y()).uv - cell->map_uv(p.x() - h, p.y()).uv) / (2 * h);
      const Vec2 fd_eta =
          (cell->map_uv(p.x(), p.y() + h).uv - cell->map_uv(p.x(), p.y() - h).uv) / (2 * h);
      CHECK((m.jac.col(0) - fd_xi).norm() < 1e-8 * (1 + fd_xi.norm()));
      CHECK((m.jac.col(1) - fd_eta).norm() < 1e-8 * (1 + fd_eta.norm()));
      const CellPoint c = cell->map(p.x(), p.y());
      const Vec3 x_xi = (cell->map(p.x() + h, p.y()).x - cell->map(p.x() - h, p.y()).x) / (2 * h);
      const Vec3 x_eta = (cell->map(p.x(), p.y() + h).x - cell->map(p.x(), p.y() - h).x) / (2 * h);
      CHECK((c.dxi - x_xi).norm() < 1e-8 * (1 + x_xi.norm()));
      CHECK((c.deta - x_eta).norm() < 1e-8 * (1 + x_eta.norm()));
      CHECK(c.area_density == Approx(c.dxi.cross(c.deta).norm()).epsilon(1e-13));
      // the normal is the exact outward one and agrees with the cell's orientation
      if (cell == &on_sphere) CHECK((c.normal - (c.x - kSphereCentre).normalized()).norm() < 1e-14);
      CHECK(c.dxi.cross(c.deta).dot(c.normal) > 0);
    }
  }
}

TEST_CASE("sphere: area, volume and the divergence theorem converge to round-off",
          "[quadrature][cells]") {
  const bool cubic = GENERATE(false, true);
  const Solid s = sphere(cubic);
  std::ostringstream table;
  std::vector<double> area_err, vol_err;
  SolidSums last;
  for (int q = 2; q <= 30; q += 2) {
    last = integrate_solid(s, q);
    area_err.push_back(std::abs(last.area - s.area) / s.area);
    vol_err.push_back(std::abs(last.volume - s.volume) / s.volume);
    table << "q=" << q << " area " << area_err.back() << " volume " << vol_err.back() << " div "
          << std::abs(last.flux - last.divergence) / std::abs(last.flux) << "\n";
  }
  INFO("cubic diagonals: " << cubic << "\n" << table.str());
  CHECK(area_err.back() <= 1e-13);
  CHECK(vol_err.back() <= 1e-13);
  CHECK(std::abs(last.flux - last.divergence) <= 1e-12 * std::abs(last.flux));
  // Exponential convergence: every 4 orders gain a factor >= 100 until round-off.
  for (std::size_t i = 0; i + 2 < area_err.size(); ++i) {
    if (area_err[i] > 1e-11) CHECK(area_err[i + 2] < 1e-2 * area_err[i]);
    if (vol_err[i] > 1e-11) CHECK(vol_err[i + 2] < 1e-2 * vol_err[i]);
  }
  for (const auto& cell : s.cells) {
    CHECK(orientation(cell, 8).valid());
    CHECK(validity(ConeCell{cell, s.apex}, 8).valid());
  }
}

TEST_CASE("closed cylinder with pcurve caps: area, volume, divergence theorem",
          "[quadrature][cells]") {
  const Solid s = cylinder();
  std::ostringstream table;
  SolidSums r;
  double area_err = 1, vol_err = 1;
  for (int q = 2; q <= 24; q += 2) {
    r = integrate_solid(s, q);
    area_err = std::abs(r.area - s.area) / s.area;
    vol_err = std::abs(r.volume - s.volume) / s.volume;
    table << "q=" << q << " area " << area_err << " volume " << vol_err << " div "
          << std::abs(r.flux - r.divergence) / std::abs(r.flux) << "\n";
  }
  INFO(table.str());
  CHECK(area_err <= 1e-13);
  CHECK(vol_err <= 1e-13);
  CHECK(std::abs(r.flux - r.divergence) <= 1e-12 * std::abs(r.flux));
  for (const auto& cell : s.cells) CHECK(validity(ConeCell{cell, s.apex}, 6).valid());
}

TEST_CASE("cells with three curved sides (split rule) tile a disc", "[quadrature][cells]") {
  const PlaneFace plane(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0));
  const double rho = 1.1;
  auto circle = std::make_shared<EllipsePCurve>(Vec2(0.1, 0.2), rho, rho);
  const Vec2 m(0.25, 0.05);
  // Three sectors around m; their shared sides m -> P_k are cubics, their outer sides arcs.
  std::vector<CellSide> spokes, spokes_rev;
  for (int k = 0; k < 3; ++k) {
    const Vec2 pk = circle->eval(2 * kPi * k / 3), d = pk - m, perp(-d.y(), d.x());
    const Vec2 b1 = m + d / 3 + 0.1 * perp, b2 = m + 2 * d / 3 - 0.06 * perp;
    spokes.push_back(CellSide::cubic(m, b1, b2, pk));
    spokes_rev.push_back(CellSide::cubic(pk, b2, b1, m));
  }
  std::vector<SurfaceCell> cells;
  for (int k = 0; k < 3; ++k) {
    const double t0 = 2 * kPi * k / 3, t1 = 2 * kPi * (k + 1) / 3;
    cells.emplace_back(&plane, std::array<Vec2, 3>{m, circle->eval(t0), circle->eval(t1)},
                       std::array<CellSide, 3>{spokes[k], CellSide::on_pcurve(circle, t0, t1),
                                               spokes_rev[(k + 1) % 3]});
    REQUIRE(cells.back().curved_sides() == 3);
    REQUIRE(orientation(cells.back(), 8).valid());
  }
  const double exact = kPi * rho * rho;
  std::ostringstream table;
  double err = 1;
  for (int order = 2; order <= 24; order += 2) {
    double a = 0;
    for (const auto& c : cells) a += area(c, order);
    err = std::abs(a - exact) / exact;
    table << "q=" << order << " err=" << err << "; ";
  }
  INFO(table.str());
  CHECK(err <= 1e-13);
}

TEST_CASE("straight cones and tets are exact for polynomials", "[quadrature][cells]") {
  const int q = GENERATE(range(0, 9));
  const std::array<Vec3, 3> base = {Vec3(0, 0, 0), Vec3(1, 0.1, 0), Vec3(0.2, 1, 0.1)};
  const Vec3 apex(0.3, 0.3, -0.9);
  const std::array<Vec3, 4> tet = {base[0], base[1], base[2], apex};
  const CellRules rules(q);

  const ConeCell flat{FlatTriangle{base}, apex};
  REQUIRE(flat.base_jacobian(0.2, 0.2) > 0);
  // The same cone over surface cells of a plane through the base: declared affine (tet path)
  // and not (base rule x Gauss-Jacobi path).
  const Vec3 o = base[0], a = base[1] - base[0], b = base[2] - base[0];
  const PlaneFace affine_plane(o, a, b), general_plane(o, a, b, false, false);
  const std::array<Vec2, 3> uv = {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1)};
  const ConeCell over_affine{SurfaceCell(&affine_plane, uv), apex};
  const ConeCell over_general{SurfaceCell(&general_plane, uv), apex};
  REQUIRE(over_affine.flat());
  REQUIRE_FALSE(over_general.flat());

  const std::vector<VolumeRule> vrules = {
      cone_rule(flat, rules), cone_rule(over_affine, rules), cone_rule(over_general, rules),
      straight_tet_rule(tet, rules), straight_tet_rule({apex, base[0], base[1], base[2]}, q)};
  const double vol = std::abs((base[1] - base[0]).cross(base[2] - base[0]).dot(apex - base[0])) / 6;
  for (const auto& vr : vrules) {
    CHECK(sum(vr.weights) == Approx(vol).epsilon(1e-14));
    for (const Vec3& dir : kDirections) {
      const double exact = exact_tet(tet, dir, 1.5, q);
      const double got =
          integrate(vr, [&](const Vec3& x) { return std::pow(dir.dot(x) + 1.5, q); });
      CHECK(std::abs(got - exact) <= 1e-14 * std::abs(exact));
    }
  }
  CHECK(volume(flat, q) == Approx(vol).epsilon(1e-14));
  // Psi maps theta = 0 to the base and theta = 1 to the apex.
  CHECK((flat.map(0.2, 0.3, 0) - (base[0] + 0.2 * a + 0.3 * b)).norm() < 1e-15);
  CHECK((flat.map(0.2, 0.3, 1) - apex).norm() < 1e-15);
}

TEST_CASE("Jacobian validity: valid cones pass, inverted ones are detected",
          "[quadrature][cells]") {
  const SphereFace sphere(kSphereCentre, kSphereR);
  // A cell on the sphere around (u,v) = (1, 1.2), clockwise in (u,v) (the face is reversed).
  const std::array<Vec2, 3> uv = {Vec2(0.8, 1.0), Vec2(1.0, 1.4), Vec2(1.2, 1.0)};
  const SurfaceCell cell(&sphere, uv,
                         {CellSide::cubic(uv[0], Vec2(0.85, 1.15), Vec2(0.95, 1.3), uv[1]),
                          CellSide::straight(), CellSide::straight()});
  REQUIRE(orientation(cell, 6).valid());
  const Vec3 centroid = cell.map(1.0 / 3, 1.0 / 3).x;
  const Vec3 out = (centroid - kSphereCentre).normalized();

  const JacobianReport ok = validity(ConeCell{cell, kSphereCentre}, 6);
  CHECK(ok.valid());
  CHECK(ok.negative_points == 0);
  CHECK(ok.min_ratio > 0.5);
  CHECK(ok.samples > 50);

  // Apex far outside: the whole cell is seen from behind.
  const JacobianReport all_bad = validity(ConeCell{cell, centroid + 2 * out}, 6);
  CHECK_FALSE(all_bad.valid());
  CHECK(all_bad.negative_points == all_bad.samples);
  // Apex just outside the cell (beyond the curved surface's chord): mixed signs.
  const Vec3 corner = cell.map(0, 0).x;
  const JacobianReport mixed =
      validity(ConeCell{cell, corner + 0.02 * out + 0.05 * (centroid - corner)}, 6);
  CHECK_FALSE(mixed.valid());
  CHECK(mixed.negative_points > 0);
  CHECK(mixed.negative_points < mixed.samples);
  CHECK(mixed.min_ratio < 0);
  // Flat inverted cone: apex on the outer side of a counter-clockwise triangle.
  const std::array<Vec3, 3> base = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  CHECK(validity(ConeCell{FlatTriangle{base}, Vec3(0.2, 0.2, -1)}, 4).valid());
  const JacobianReport flat_bad = validity(ConeCell{FlatTriangle{base}, Vec3(0.2, 0.2, 1)}, 4);
  CHECK(flat_bad.min_ratio == Approx(-1));
  CHECK(flat_bad.negative_points == flat_bad.samples);
  CHECK(volume(ConeCell{FlatTriangle{base}, Vec3(0.2, 0.2, 1)}, 2) == Approx(-1.0 / 6));

  // Surface orientation: the same corners counter-clockwise are inverted on a reversed face.
  const SurfaceCell inverted(&sphere, {uv[0], uv[2], uv[1]});
  const JacobianReport inv = orientation(inverted, 4);
  CHECK_FALSE(inv.valid());
  CHECK(inv.negative_points == inv.samples);
}

TEST_CASE("regression: a cone over a cell with a pole corner is judged by its height there",
          "[quadrature][cells]") {
  // Caught by onera_m6_blunt_te.igs in a farfield box: triangles on its tip caps, whose patches
  // have poles, got no layer top, since |S_u x S_v| -> 0 at the pole made the Jacobian ratio of
  // every cone over their cells about 1e-6, below the layer's bound (0.05) from any apex. Their
  // tets went to TetGen: 4 of the 7 invalid tets of the first pass. The layer now tries such a
  // triangle again with lifted samples (LayerOptions::apex_quality_at_poles). A cell with a
  // corner at the sphere's pole v = 0 (the pole cell (P_a, a, b) of boundary_mesh.hpp):
  const SphereFace sphere(kSphereCentre, kSphereR);
  const std::array<Vec2, 3> uv = {Vec2(0.3, 0.0), Vec2(0.3, 0.4), Vec2(0.8, 0.4)};  // clockwise
  const SurfaceCell cell(&sphere, uv);
  REQUIRE(orientation(cell, 6).valid());
  const CellRules rules(6);
  const ConeBaseSamples samples(ConeCell{cell, Vec3::Zero()}, rules, /*lift_poles=*/true);
  // Seen from the centre, the cone's heights are all R: a sound cone, whatever |n| does.
  const JacobianReport centre = validity(samples, kSphereCentre);
  CHECK(centre.valid());
  CHECK(centre.min_ratio > 0.1);
  // The element rules' plain samples keep the vanishing density (their verdicts have the same
  // signs): a ratio of about 1e-6.
  const ConeBaseSamples plain_pole(ConeCell{cell, Vec3::Zero()}, rules);
  CHECK(validity(plain_pole, kSphereCentre).valid());
  CHECK(validity(plain_pole, kSphereCentre).min_ratio < 1e-3);
  // The verdicts keep their signs: from outside the sphere every sample is negative.
  const Vec3 out = cell.map(1.0 / 3, 1.0 / 3).x;
  const JacobianReport outside = validity(samples, kSphereCentre + 2 * (out - kSphereCentre));
  CHECK(outside.negative_points == outside.samples);
  // A cell away from the pole keeps its samples: the ratio is that of the cone itself.
  const SurfaceCell away(&sphere, {Vec2(0.3, 1.0), Vec2(0.3, 1.4), Vec2(0.8, 1.4)});
  const ConeBaseSamples plain(ConeCell{away, Vec3::Zero()}, rules, /*lift_poles=*/true);
  CHECK(validity(plain, kSphereCentre).min_ratio ==
        validity(ConeCell{away, kSphereCentre}, rules).min_ratio);
}
