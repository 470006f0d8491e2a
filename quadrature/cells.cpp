#include "quadrature/cells.hpp"

#include "core/lp.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "core/bezier.hpp"
#include "core/error.hpp"

namespace nefem::quad {
namespace {

constexpr int next(int k) {
  return (k + 1) % 3;
}
constexpr int opposite(int k) {
  return (k + 2) % 3;
}  // corner opposite side k
std::string sci(double x) {  // 3 significant digits: tolerances are far below %f's 1e-6
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}

// d l_i / d xi and d l_i / d eta.
constexpr double kDlXi[3] = {-1, 1, 0};
constexpr double kDlEta[3] = {-1, 0, 1};

Vec2 curve_point(const CellSide& side, double s) {
  return side.curve_point(s);
}
Vec2 curve_deriv(const CellSide& side, double s) {
  return side.curve_deriv(s);
}

void check_order(int order) {
  if (order < 0) throw_bad_usage("quadrature order must be >= 0, got " + std::to_string(order));
}

// Collapsed (Duffy) rule on the sub-triangle (p, q0, q1) of T, collapse vertex p.
void add_collapsed(TriangleRule& out, const Vec2& p, const Vec2& q0, const Vec2& q1,
                   const Rule1D& r, const Rule1D& s) {
  const Vec2 e0 = q0 - p, e1 = q1 - p;
  const double det = std::abs(e0.x() * e1.y() - e0.y() * e1.x());
  for (std::size_t i = 0; i < r.size(); ++i)
    for (std::size_t j = 0; j < s.size(); ++j) {
      const Vec2 x = p + r.points[i] * ((1 - s.points[j]) * e0 + s.points[j] * e1);
      out.points.push_back({x.x(), x.y()});
      out.weights.push_back(r.weights[i] * s.weights[j] * det);
    }
}

// Affine image of a reference-triangle rule on the sub-triangle (a, b, c) of T.
void add_mapped(TriangleRule& out, const TriangleRule& ref, const Vec2& a, const Vec2& b,
                const Vec2& c) {
  const Vec2 e0 = b - a, e1 = c - a;
  const double det = std::abs(e0.x() * e1.y() - e0.y() * e1.x());
  for (std::size_t i = 0; i < ref.size(); ++i) {
    const Vec2 x = a + ref.points[i][0] * e0 + ref.points[i][1] * e1;
    out.points.push_back({x.x(), x.y()});
    out.weights.push_back(ref.weights[i] * det);
  }
}

// Validation lattice: (n) nodes per direction, pulled towards the centroid.
template <class F>
void for_lattice(int order, F&& f) {
  const int n = 2 * order + 4;
  const double h = 1.0 / (n - 1), pull = 1 - 1e-6, g = 1.0 / 3;
  for (int i = 0; i < n; ++i)
    for (int j = 0; i + j < n; ++j) f(g + pull * (i * h - g), g + pull * (j * h - g));
}

struct Sampler {
  double min = 0, sum_abs = 0;
  int negative = 0, count = 0;
  void add(double j) {
    min = count == 0 ? j : std::min(min, j);
    sum_abs += std::abs(j);
    negative += j <= 0 ? 1 : 0;
    ++count;
  }
  JacobianReport report() const {
    JacobianReport r;
    r.samples = count;
    r.negative_points = negative;
    r.min_ratio = sum_abs > 0 ? min / (sum_abs / count) : 0;
    return r;
  }
};

std::array<Vec3, 3> flat_vertices(const ConeCell& cone) {
  if (const auto* t = std::get_if<FlatTriangle>(&cone.base)) return t->x;
  if (const auto* b = std::get_if<BlendedTriangle>(&cone.base)) return b->corners();
  const auto& cell = std::get<SurfaceCell>(cone.base);
  return {cell.face().eval(cell.corner(0)).x, cell.face().eval(cell.corner(1)).x,
          cell.face().eval(cell.corner(2)).x};
}

// The reference rule of a cone's base (curved bases only; flat ones use the tet rule).
const TriangleRule& base_rule(const ConeCell& cone, const CellRules& rules) {
  if (const auto* cell = std::get_if<SurfaceCell>(&cone.base)) return rules.for_cell(*cell);
  if (const auto* b = std::get_if<BlendedTriangle>(&cone.base))
    return rules.for_corners(b->singular_corners());
  return rules.straight();
}

}  // namespace

// ---- CellSide -------------------------------------------------------------------------------

CellSide CellSide::cubic(const Vec2& b0, const Vec2& b1, const Vec2& b2, const Vec2& b3) {
  CellSide s;
  s.kind = SideKind::Cubic;
  s.control = {b0, b1, b2, b3};
  return s;
}

Vec2 CellSide::curve_point(double s) const {
  if (kind == SideKind::Cubic) return bezier(control, s);
  return pcurve->eval(t0 + s * (t1 - t0));
}

Vec2 CellSide::curve_deriv(double s) const {
  if (kind == SideKind::Cubic) return bezier_deriv(control, s);
  return (t1 - t0) * pcurve->deriv(t0 + s * (t1 - t0));
}

CellSide CellSide::restricted(double s0, double s1) const {
  CellSide r = *this;
  if (kind == SideKind::PCurve) {
    r.t0 = t0 + s0 * (t1 - t0);
    r.t1 = t0 + s1 * (t1 - t0);
  } else if (kind == SideKind::Cubic) {
    // [s0, s1] = the head [0, s1] of the curve, then the tail of that from s0 / s1.
    const std::array<Vec2, 4> head = s1 < 1 ? bezier_head(control, s1) : control;
    const double u = s1 > 0 ? s0 / s1 : 0;
    const std::array<Vec2, 4> rev = {head[3], head[2], head[1], head[0]};
    const std::array<Vec2, 4> tail = u > 0 ? bezier_head(rev, 1 - u) : rev;
    r.control = {tail[3], tail[2], tail[1], tail[0]};
    r.control[0] = curve_point(s0);  // the corners of a piece are the curve's own points
    r.control[3] = curve_point(s1);
  }
  return r;
}

CellSide CellSide::on_pcurve(std::shared_ptr<const cad::PCurve> p, double t0, double t1) {
  CellSide s;
  s.kind = SideKind::PCurve;
  s.pcurve = std::move(p);
  s.linear = s.pcurve && s.pcurve->is_line();
  s.t0 = t0;
  s.t1 = t1;
  return s;
}

// ---- SurfaceCell ----------------------------------------------------------------------------

SurfaceCell::SurfaceCell(const cad::FaceGeometry* face, const std::array<Vec2, 3>& corners,
                         const std::array<CellSide, 3>& sides, double tol)
    : face_(face), corners_(corners), sides_(sides), tol_(tol) {
  if (!face_) throw_bad_input("surface cell: null face geometry");
  double scale = 1;
  for (const auto& c : corners_) scale = std::max(scale, c.cwiseAbs().maxCoeff());
  const double eps = tol * scale;
  for (int k = 0; k < 3; ++k) {
    const CellSide& s = sides_[k];
    const Vec2& a = corners_[k];
    const Vec2& b = corners_[next(k)];
    if (s.kind == SideKind::PCurve && !s.pcurve)
      throw_bad_input("surface cell: side " + std::to_string(k) +
                      " is a pcurve piece without a pcurve");
    ends_[k] = s.curved() ? std::array<Vec2, 2>{curve_point(s, 0), curve_point(s, 1)}
                          : std::array<Vec2, 2>{a, b};
    const double da = (ends_[k][0] - a).cwiseAbs().maxCoeff();
    const double db = (ends_[k][1] - b).cwiseAbs().maxCoeff();
    if (!(da <= eps && db <= eps))
      throw_bad_input("surface cell: side " + std::to_string(k) +
                      " endpoints miss its corners by " + sci(std::max(da, db)) +
                      " in (u,v) (tolerance " + sci(eps) +
                      "); pass matching corners or a larger tolerance");
  }
  sigma_ = face_->reversed() ? -1.0 : 1.0;
  affine_ = curved_sides() == 0 && face_->is_planar();
}

int SurfaceCell::curved_sides() const {
  return int(sides_[0].curved()) + int(sides_[1].curved()) + int(sides_[2].curved());
}

Vec2 SurfaceCell::side_point(int k, double s) const {
  if (!sides_[k].curved()) return (1 - s) * corners_[k] + s * corners_[next(k)];
  return curve_point(sides_[k], s);
}

Vec2 SurfaceCell::side_tangent(int k, double s) const {
  if (!sides_[k].curved()) return corners_[next(k)] - corners_[k];
  return curve_deriv(sides_[k], s);
}

UvMap SurfaceCell::map_uv(double xi, double eta) const {
  const double l[3] = {1 - xi - eta, xi, eta};
  UvMap m;
  m.uv = l[0] * corners_[0] + l[1] * corners_[1] + l[2] * corners_[2];
  m.jac.col(0) = corners_[1] - corners_[0];
  m.jac.col(1) = corners_[2] - corners_[0];
  for (int k = 0; k < 3; ++k) {
    if (!sides_[k].curved() || sides_[k].linear) continue;
    const int a = k, b = next(k);
    const double sig = l[a] + l[b];
    if (!(sig > 0)) continue;  // the corner opposite side k: the term is 0
    const double s = l[b] / sig;
    const Vec2 chord = ends_[k][1] - ends_[k][0];
    const Vec2 c = curve_point(sides_[k], s) - ((1 - s) * ends_[k][0] + s * ends_[k][1]);
    const Vec2 dc = curve_deriv(sides_[k], s) - chord;
    m.uv += sig * c;
    // T = sig c(s), s = l_b/sig:  dT/dl_a = c - s c',  dT/dl_b = c + (1-s) c'.
    const Vec2 ta = c - s * dc, tb = c + (1 - s) * dc;
    m.jac.col(0) += kDlXi[a] * ta + kDlXi[b] * tb;
    m.jac.col(1) += kDlEta[a] * ta + kDlEta[b] * tb;
  }
  return m;
}

CellPoint SurfaceCell::map(double xi, double eta) const {
  const UvMap m = map_uv(xi, eta);
  const cad::SurfacePoint sp = face_->eval(m.uv);
  CellPoint p;
  p.uv = m.uv;
  p.jac = m.jac;
  p.x = sp.x;
  p.dxi = sp.du * m.jac(0, 0) + sp.dv * m.jac(1, 0);
  p.deta = sp.du * m.jac(0, 1) + sp.dv * m.jac(1, 1);
  const Vec3 n = sp.du.cross(sp.dv);
  const double len = n.norm();
  p.normal = len > 0 ? Vec3(sigma_ / len * n) : Vec3::Zero();
  p.area_density = std::abs(m.jac.determinant()) * len;
  return p;
}

// ---- rules ----------------------------------------------------------------------------------

void FaceRule::append(const FaceRule& o) {
  points.insert(points.end(), o.points.begin(), o.points.end());
  weights.insert(weights.end(), o.weights.begin(), o.weights.end());
  normals.insert(normals.end(), o.normals.begin(), o.normals.end());
}

void VolumeRule::append(const VolumeRule& o) {
  points.insert(points.end(), o.points.begin(), o.points.end());
  weights.insert(weights.end(), o.weights.begin(), o.weights.end());
}

CellRules::CellRules(int order) : order_(order) {
  check_order(order);
  straight_ = triangle_rule(order);
  const int n = (order + 2) / 2;  // ceil((q+1)/2): 2n-1 >= q
  const Rule1D r = gauss_jacobi(n, 0, 1), s = gauss_legendre(n);
  const std::array<Vec2, 3> v = {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1)};
  for (int i = 0; i < 3; ++i) {
    collapsed_[i].degree = 2 * n - 1;
    add_collapsed(collapsed_[i], v[i], v[next(i)], v[opposite(i)], r, s);
  }
  split_.degree = std::min(2 * n - 1, straight_.degree);
  for (int i = 0; i < 3; ++i)
    add_collapsed(split_, v[i], 0.5 * (v[i] + v[next(i)]), 0.5 * (v[i] + v[opposite(i)]), r, s);
  add_mapped(split_, straight_, 0.5 * (v[0] + v[1]), 0.5 * (v[1] + v[2]), 0.5 * (v[2] + v[0]));
  theta_ = gauss_jacobi(n, 2, 0);
  tet_ = tet_rule(order);
}

const TriangleRule& CellRules::for_cell(const SurfaceCell& cell) const {
  return for_sides({cell.side(0).curved(), cell.side(1).curved(), cell.side(2).curved()});
}

const TriangleRule& CellRules::for_sides(const std::array<bool, 3>& curved) const {
  // A curved side k makes its opposite corner (k + 2) mod 3 singular.
  return for_corners({curved[1], curved[2], curved[0]});
}

const TriangleRule& CellRules::for_corners(const std::array<bool, 3>& singular) const {
  switch (int(singular[0]) + int(singular[1]) + int(singular[2])) {
    case 0:
      return straight_;
    case 1:
      for (int i = 0; i < 3; ++i)
        if (singular[i]) return collapsed_[i];
      [[fallthrough]];
    default:
      return split_;
  }
}

namespace {
// The per-point loop of surface_rule: SurfaceCell::map() without dx/dxi, dx/deta, written in
// place. uv_of(xi, eta) gives U and |det dU/d(xi,eta)| by map_uv()'s arithmetic, so the rule is
// bitwise map()'s (bench/bench_quadrature.cpp times this loop against the bare evaluation).
template <class UvOf>
void fill_surface_rule(const SurfaceCell& cell, const TriangleRule& ref, FaceRule& out,
                       UvOf&& uv_of) {
  const cad::FaceGeometry& face = cell.face();
  const double sigma = cell.sigma();
  const std::size_t nq = ref.size(), base = out.points.size();  // appends after `base`
  out.points.resize(base + nq);
  out.weights.resize(base + nq);
  out.normals.resize(base + nq);
  for (std::size_t q = 0; q < nq; ++q) {
    const auto [uv, det] = uv_of(ref.points[q][0], ref.points[q][1]);
    const cad::SurfacePoint sp = face.eval(uv);
    const Vec3 n = sp.du.cross(sp.dv);
    const double len = n.norm();
    out.points[base + q] = sp.x;
    out.weights[base + q] = ref.weights[q] * (det * len);
    out.normals[base + q] = len > 0 ? Vec3(sigma / len * n) : Vec3::Zero();
  }
}
}  // namespace

FaceRule surface_rule(const SurfaceCell& cell, const CellRules& rules) {
  FaceRule out;
  append_surface_rule(cell, rules, out);
  return out;
}

void append_surface_rule(const SurfaceCell& cell, const CellRules& rules, FaceRule& out) {
  if (cell.affine()) {
    const TriangleRule& ref = rules.straight();
    const cad::SurfacePoint p0 = cell.face().eval(cell.corner(0));
    const Vec3 e0 = cell.face().eval(cell.corner(1)).x - p0.x;
    const Vec3 e1 = cell.face().eval(cell.corner(2)).x - p0.x;
    const double dens = e0.cross(e1).norm();
    const Vec3 n = p0.du.cross(p0.dv);
    const Vec3 normal = n.norm() > 0 ? Vec3(cell.sigma() / n.norm() * n) : Vec3::Zero();
    out.points.reserve(out.points.size() + ref.size());
    for (std::size_t q = 0; q < ref.size(); ++q) {
      out.points.push_back(p0.x + ref.points[q][0] * e0 + ref.points[q][1] * e1);
      out.weights.push_back(ref.weights[q] * dens);
    }
    out.normals.insert(out.normals.end(), ref.size(), normal);
    return;
  }
  const TriangleRule& ref = rules.for_cell(cell);
  if (cell.curved_sides() == 0) {
    // map_uv() of a cell with straight sides: U(l) = sum_i l_i U_i, constant Jacobian.
    const Vec2 &u0 = cell.corner(0), &u1 = cell.corner(1), &u2 = cell.corner(2);
    Mat2 jac;
    jac.col(0) = u1 - u0;
    jac.col(1) = u2 - u0;
    const double det = std::abs(jac.determinant());
    fill_surface_rule(cell, ref, out, [&](double xi, double eta) {
      return std::pair<Vec2, double>(Vec2((1 - xi - eta) * u0 + xi * u1 + eta * u2), det);
    });
  } else {
    fill_surface_rule(cell, ref, out, [&](double xi, double eta) {
      const UvMap m = cell.map_uv(xi, eta);
      return std::pair<Vec2, double>(m.uv, std::abs(m.jac.determinant()));
    });
  }
}

FaceRule surface_rule(const SurfaceCell& cell, int order) {
  return surface_rule(cell, CellRules(order));
}

double area(const SurfaceCell& cell, const CellRules& rules) {
  double a = 0;
  for (double w : surface_rule(cell, rules).weights) a += w;
  return a;
}

double area(const SurfaceCell& cell, int order) {
  return area(cell, CellRules(order));
}

JacobianReport orientation(const SurfaceCell& cell, const CellRules& rules) {
  Sampler s;
  const auto add = [&](double xi, double eta) {
    s.add(cell.sigma() * cell.map_uv(xi, eta).jac.determinant());
  };
  const TriangleRule& ref = rules.for_cell(cell);
  for (const auto& p : ref.points) add(p[0], p[1]);
  for_lattice(rules.order(), add);
  return s.report();
}

JacobianReport orientation(const SurfaceCell& cell, int order) {
  return orientation(cell, CellRules(order));
}

// ---- blended triangles ----------------------------------------------------------------------

namespace {
cad::CurvePoint blend_curve(const BlendSide& side, double s) {
  if (!side.reversed) return side.curve->eval(s);
  const cad::CurvePoint p = side.curve->eval(1 - s);
  return {p.x, -p.dt};
}
}  // namespace

BlendedTriangle::BlendedTriangle(const std::array<Vec3, 3>& corners,
                                 const std::array<BlendSide, 3>& sides, double tol)
    : corners_(corners), sides_(sides) {
  double scale = 1;
  for (const auto& c : corners_) scale = std::max(scale, c.cwiseAbs().maxCoeff());
  const double eps = tol * scale;
  for (int k = 0; k < 3; ++k) {
    const Vec3& a = corners_[k];
    const Vec3& b = corners_[next(k)];
    ends_[k] = sides_[k].curved()
                   ? std::array<Vec3, 2>{blend_curve(sides_[k], 0).x, blend_curve(sides_[k], 1).x}
                   : std::array<Vec3, 2>{a, b};
    const double d =
        std::max((ends_[k][0] - a).cwiseAbs().maxCoeff(), (ends_[k][1] - b).cwiseAbs().maxCoeff());
    if (!(d <= eps))
      throw_bad_input("blended triangle: side " + std::to_string(k) +
                      " curve ends miss its corners by " + std::to_string(d) + " (tolerance " +
                      std::to_string(eps) + "); the edge curve must run between the face's nodes");
  }
}

int BlendedTriangle::curved_sides() const {
  return int(sides_[0].curved()) + int(sides_[1].curved()) + int(sides_[2].curved());
}

std::array<bool, 3> BlendedTriangle::curved() const {
  return {sides_[0].curved(), sides_[1].curved(), sides_[2].curved()};
}

Vec3 BlendedTriangle::side_point(int k, double s) const {
  if (!sides_[k].curved()) return (1 - s) * corners_[k] + s * corners_[next(k)];
  return blend_curve(sides_[k], s).x;
}

Vec3 BlendedTriangle::side_tangent(int k, double s) const {
  if (!sides_[k].curved()) return corners_[next(k)] - corners_[k];
  return blend_curve(sides_[k], s).dt;
}

BlendedTriangle BlendedTriangle::piece(const std::array<Vec2, 3>& ref) const {
  BlendedTriangle p = *this;
  if (!piece_) {
    p.piece_ = ref;
    return p;
  }
  const auto to_whole = [&](const Vec2& r) {  // a piece of a piece: compose the affine maps
    const auto& q = *piece_;
    return Vec2(q[0] + r.x() * (q[1] - q[0]) + r.y() * (q[2] - q[0]));
  };
  p.piece_ = std::array<Vec2, 3>{to_whole(ref[0]), to_whole(ref[1]), to_whole(ref[2])};
  return p;
}

std::array<bool, 3> BlendedTriangle::singular_corners() const {
  const std::array<Vec2, 3> v = {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1)};
  std::array<bool, 3> out{false, false, false};
  for (int k = 0; k < 3; ++k) {
    if (!sides_[k].curved()) continue;
    const Vec2& c = v[opposite(k)];
    if (!piece_) {
      out[opposite(k)] = true;
      continue;
    }
    for (int i = 0; i < 3; ++i)
      out[i] = out[i] || ((*piece_)[i] - c).cwiseAbs().maxCoeff() <= 1e-14;
  }
  return out;
}

ConeBasePoint BlendedTriangle::map(double xi, double eta) const {
  if (!piece_) return map_whole(xi, eta);
  const auto& q = *piece_;
  const Vec2 e0 = q[1] - q[0], e1 = q[2] - q[0], r = q[0] + xi * e0 + eta * e1;
  const ConeBasePoint w = map_whole(r.x(), r.y());
  return {w.x, e0.x() * w.dxi + e0.y() * w.deta, e1.x() * w.dxi + e1.y() * w.deta};
}

ConeBasePoint BlendedTriangle::map_whole(double xi, double eta) const {
  const double l[3] = {1 - xi - eta, xi, eta};
  ConeBasePoint p{l[0] * corners_[0] + l[1] * corners_[1] + l[2] * corners_[2],
                  corners_[1] - corners_[0], corners_[2] - corners_[0]};
  for (int k = 0; k < 3; ++k) {
    if (!sides_[k].curved()) continue;
    const int a = k, b = next(k);
    const double sig = l[a] + l[b];
    if (!(sig > 0)) continue;  // the corner opposite side k: the term is 0
    const double s = l[b] / sig;
    const cad::CurvePoint g = blend_curve(sides_[k], s);
    const Vec3 c = g.x - ((1 - s) * ends_[k][0] + s * ends_[k][1]);
    const Vec3 dc = g.dt - (ends_[k][1] - ends_[k][0]);
    p.x += sig * c;
    // T = sig c(s), s = l_b/sig:  dT/dl_a = c - s c',  dT/dl_b = c + (1-s) c'.
    const Vec3 ta = c - s * dc, tb = c + (1 - s) * dc;
    p.dxi += kDlXi[a] * ta + kDlXi[b] * tb;
    p.deta += kDlEta[a] * ta + kDlEta[b] * tb;
  }
  return p;
}

// ---- cones ----------------------------------------------------------------------------------

bool ConeCell::flat() const {
  if (std::holds_alternative<FlatTriangle>(base)) return true;
  if (const auto* b = std::get_if<BlendedTriangle>(&base)) return b->curved_sides() == 0;
  return std::get<SurfaceCell>(base).affine();
}

ConeBasePoint ConeCell::base_point(double xi, double eta) const {
  if (const auto* t = std::get_if<FlatTriangle>(&base)) {
    const Vec3 e0 = t->x[1] - t->x[0], e1 = t->x[2] - t->x[0];
    return {t->x[0] + xi * e0 + eta * e1, e0, e1};
  }
  if (const auto* b = std::get_if<BlendedTriangle>(&base)) return b->map(xi, eta);
  // SurfaceCell::map() without the normal and area density (not needed for a cone).
  const SurfaceCell& cell = std::get<SurfaceCell>(base);
  const UvMap m = cell.map_uv(xi, eta);
  const cad::SurfacePoint sp = cell.face().eval(m.uv);
  return {sp.x, sp.du * m.jac(0, 0) + sp.dv * m.jac(1, 0),
          sp.du * m.jac(0, 1) + sp.dv * m.jac(1, 1)};
}

Vec3 ConeCell::map(double xi, double eta, double theta) const {
  return (1 - theta) * base_point(xi, eta).x + theta * apex;
}

double ConeCell::base_jacobian(double xi, double eta) const {
  const ConeBasePoint p = base_point(xi, eta);
  return p.dxi.cross(p.deta).dot(p.x - apex);
}

namespace {
// The reference tet mapped by x = o + xi e0 + eta e1 + zeta e2, weights times `scale`
// (|det| for a straight tet, the signed cone Jacobian for a flat cone).
VolumeRule affine_tet_rule(const Vec3& o, const Vec3& e0, const Vec3& e1, const Vec3& e2,
                           const TetRule& ref, double scale) {
  VolumeRule out;
  out.points.reserve(ref.size());
  out.weights.reserve(ref.size());
  for (std::size_t q = 0; q < ref.size(); ++q) {
    const auto& p = ref.points[q];
    out.points.push_back(o + p[0] * e0 + p[1] * e1 + p[2] * e2);
    out.weights.push_back(ref.weights[q] * scale);
  }
  return out;
}

VolumeRule mapped_tet(const std::array<Vec3, 4>& v, const TetRule& ref) {
  const Vec3 e0 = v[1] - v[0], e1 = v[2] - v[0], e2 = v[3] - v[0];
  return affine_tet_rule(v[0], e0, e1, e2, ref, std::abs(e0.cross(e1).dot(e2)));
}
}  // namespace

VolumeRule cone_rule(const ConeCell& cone, const CellRules& rules) {
  VolumeRule out;
  if (cone.flat()) {
    // Straight tet (x0, x1, x2, a): x = x0 + xi e0 + eta e1 + zeta (a - x0), |det| = |j|.
    const auto x = flat_vertices(cone);
    const Vec3 e0 = x[1] - x[0], e1 = x[2] - x[0], e2 = cone.apex - x[0];
    return affine_tet_rule(x[0], e0, e1, e2, rules.tet(), e0.cross(e1).dot(x[0] - cone.apex));
  }
  const TriangleRule& ref = base_rule(cone, rules);
  const Rule1D& th = rules.theta();
  out.points.reserve(ref.size() * th.size());
  out.weights.reserve(ref.size() * th.size());
  for (std::size_t q = 0; q < ref.size(); ++q) {
    const ConeBasePoint p = cone.base_point(ref.points[q][0], ref.points[q][1]);
    const double wj = ref.weights[q] * p.dxi.cross(p.deta).dot(p.x - cone.apex);
    for (std::size_t k = 0; k < th.size(); ++k) {
      const double t = th.points[k];
      out.points.push_back((1 - t) * p.x + t * cone.apex);
      out.weights.push_back(wj * th.weights[k]);
    }
  }
  return out;
}

VolumeRule cone_rule(const ConeCell& cone, int order) {
  return cone_rule(cone, CellRules(order));
}

double volume(const ConeCell& cone, int order) {
  double v = 0;
  for (double w : cone_rule(cone, order).weights) v += w;
  return v;
}

std::vector<std::array<double, 2>> validity_points(const ConeCell& cone, const CellRules& rules) {
  std::vector<std::array<double, 2>> pts = base_rule(cone, rules).points;
  for_lattice(rules.order(), [&](double xi, double eta) { pts.push_back({xi, eta}); });
  return pts;
}

// Streams the samples (no vectors kept): apex_quality calls it for every candidate top. The
// same j as validity(ConeBaseSamples(cone, rules), cone.apex), bit for bit.
JacobianReport validity(const ConeCell& cone, const CellRules& rules) {
  Sampler s;
  for (const auto& p : validity_points(cone, rules)) s.add(cone.base_jacobian(p[0], p[1]));
  return s.report();
}

ConeBaseSamples::ConeBaseSamples(const ConeCell& cone, const CellRules& rules, bool lift_poles) {
  const auto points = validity_points(cone, rules);
  n.reserve(points.size());
  x.reserve(points.size());
  nx.reserve(points.size());
  for (const auto& p : points) {
    const ConeBasePoint b = cone.base_point(p[0], p[1]);
    n.push_back(b.dxi.cross(b.deta));
    x.push_back(b.x);
  }
  // At a pole corner the area density |n| vanishes (linearly: the lattice stops 1e-6 short of
  // it), so every cone over the cell has a Jacobian ratio near 0 whatever its apex. Such
  // samples (|n| below kFloor of the mean) are judged as if the density there were the mean,
  // in their own direction: no sign changes, and a cell whose |n| stays above kFloor of the
  // mean everywhere keeps its samples as they are.
  if (lift_poles) {
    constexpr double kFloor = 1e-3;
    double mean = 0;
    for (const Vec3& v : n) mean += v.norm();
    mean /= std::max<std::size_t>(n.size(), 1);
    for (Vec3& v : n)
      if (const double l = v.norm(); l > 0 && l < kFloor * mean) v *= mean / l;
  }
  for (std::size_t i = 0; i < n.size(); ++i) nx.push_back(n[i].dot(x[i]));
}

JacobianReport validity(const ConeBaseSamples& samples, const Vec3& apex) {
  Sampler s;
  for (std::size_t i = 0; i < samples.n.size(); ++i) s.add(samples.n[i].dot(samples.x[i] - apex));
  return s.report();
}

JacobianReport validity(const ConeCell& cone, int order) {
  return validity(cone, CellRules(order));
}

VolumeRule straight_tet_rule(const std::array<Vec3, 4>& v, const CellRules& rules) {
  return mapped_tet(v, rules.tet());
}

VolumeRule straight_tet_rule(const std::array<Vec3, 4>& v, int order) {
  check_order(order);
  return mapped_tet(v, tet_rule(order));
}

std::optional<DeepestApex> deepest_apex(const std::vector<const ConeBaseSamples*>& samples,
                                        const Vec3& centre, double reach,
                                        const std::vector<HalfSpace>& also) {
  // Unknowns (a - centre) / reach and t / reach: every row is of unit scale.
  std::vector<Vec4> rows;
  std::vector<double> bounds;
  for (const ConeBaseSamples* s : samples)
    for (std::size_t k = 0; k < s->n.size(); ++k) {
      const double len = s->n[k].norm();
      if (!(len > 0)) continue;
      const Vec3 u = s->n[k] / len;
      rows.emplace_back(u.x(), u.y(), u.z(), 1.0);
      bounds.push_back((s->nx[k] / len - u.dot(centre)) / reach);
    }
  if (rows.empty()) return std::nullopt;
  for (const HalfSpace& h : also) {
    const double len = h.n.norm();
    if (!(len > 0)) continue;
    const Vec3 u = h.n / len;
    rows.emplace_back(u.x(), u.y(), u.z(), 0.0);
    bounds.push_back((h.bound / len - u.dot(centre)) / reach);
  }
  for (int i = 0; i < 3; ++i) {
    Vec4 e = Vec4::Zero();
    e[i] = 1;
    rows.push_back(e);
    bounds.push_back(1);
    rows.push_back(-e);
    bounds.push_back(1);
  }
  const LpResult r = maximize(rows, bounds, Vec4(0, 0, 0, 1));
  if (r.status != LpStatus::Optimal) return std::nullopt;
  return DeepestApex{centre + reach * r.x.head<3>(), reach * r.x[3]};
}

}  // namespace nefem::quad
