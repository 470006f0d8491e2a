// Healing by traces (see heal.hpp): the trace of one face becomes the edge of both.
#include "mesh/cad/heal.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>

namespace nefem::cad {
namespace {

constexpr int kSamples = 32;

/// T(t) = S(p(t)) and dT/dt.
CurvePoint trace(const FaceGeometry& s, const PCurve& p, double t) {
  const SurfacePoint sp = s.eval(p.eval(t));
  const Vec2 d = p.deriv(t);
  return {sp.x, sp.du * d.x() + sp.dv * d.y()};
}

std::vector<double> breaks_inside(const PCurve& p, const Interval& r) {
  std::vector<double> out;
  for (double b : p.breaks())
    if (b > r.lo && b < r.hi) out.push_back(b);
  return out;
}

/// p_j(t) = projection of the kept trace T_k(t) onto S_j, seeded by the old p_j(t).
class ProjectedPCurve final : public PCurve {
 public:
  ProjectedPCurve(const FaceGeometry& target, const FaceGeometry& source,
                  std::shared_ptr<const PCurve> source_pc, std::shared_ptr<const PCurve> old)
      : target_(target), source_(source), src_(std::move(source_pc)), old_(std::move(old)) {}
  Vec2 eval(double t) const override {
    return target_.project(source_.eval(src_->eval(t)).x, old_->eval(t)).uv;
  }
  Vec2 deriv(double t) const override {
    const CurvePoint T = trace(source_, *src_, t);
    const SurfacePoint sp = target_.eval(eval(t));
    Eigen::Matrix<double, 3, 2> J;
    J.col(0) = sp.du;
    J.col(1) = sp.dv;
    return (J.transpose() * J).ldlt().solve(J.transpose() * T.dt);
  }
  std::vector<double> breaks() const override { return src_->breaks(); }

 private:
  const FaceGeometry& target_;
  const FaceGeometry& source_;
  std::shared_ptr<const PCurve> src_, old_;
};

/// A 3D curve known by its point function over the old curve's interval: the arc length (8-point
/// Gauss-Legendre on 64 panels between breaks, far below the tolerances that use it) and the
/// inverse (Gauss-Newton seeded by the old curve's inverse: the old curve lies within the file's
/// gap) are shared by the healed curves. A derived class calls finish() once it can evaluate.
class DerivedCurve : public CurveGeometry {
 public:
  explicit DerivedCurve(std::shared_ptr<const CurveGeometry> old)
      : old_(std::move(old)), range_(old_->bounds()) {}
  DerivedCurve(std::shared_ptr<const CurveGeometry> old, const Interval& range)
      : old_(std::move(old)), range_(range) {}
  Interval bounds() const override { return range_; }
  CurveKind kind() const override { return old_->kind(); }
  double length() const override { return length_; }
  bool is_straight() const override { return false; }
  double invert(const Vec3& x, const std::optional<double>& guess) const override {
    double t = old_->invert(x, guess);
    for (int it = 0; it < 30; ++it) {
      const CurvePoint c = eval(t);
      const double next = std::clamp(t - c.dt.dot(c.x - x) / std::max(c.dt.squaredNorm(), 1e-300),
                                     range_.lo, range_.hi);
      const bool done = std::abs(next - t) <= 1e-15 * (range_.length() + std::abs(t));
      t = next;
      if (done) break;
    }
    return t;
  }
  std::vector<double> breaks() const override { return breaks_; }

 protected:
  const CurveGeometry& old() const { return *old_; }
  void finish(std::vector<double> breaks) {
    breaks_ = std::move(breaks);
    static const double x[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267,
                                0.9602898564975363};
    static const double w[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
                                0.1012285362903763};
    std::vector<double> cuts{range_.lo};
    cuts.insert(cuts.end(), breaks_.begin(), breaks_.end());
    cuts.push_back(range_.hi);
    for (std::size_t i = 0; i + 1 < cuts.size(); ++i)
      for (int k = 0; k < 64; ++k) {
        const double a = cuts[i] + (cuts[i + 1] - cuts[i]) * k / 64.0;
        const double h = 0.5 * (cuts[i + 1] - cuts[i]) / 64.0;
        for (int q = 0; q < 4; ++q)
          length_ +=
              h * w[q] * (eval(a + h * (1 - x[q])).dt.norm() + eval(a + h * (1 + x[q])).dt.norm());
      }
  }

 private:
  std::shared_ptr<const CurveGeometry> old_;
  Interval range_;
  std::vector<double> breaks_;
  double length_ = 0;
};

/// C(t) = T_k(t), over the old curve's interval.
class TraceCurve final : public DerivedCurve {
 public:
  TraceCurve(const FaceGeometry& source, std::shared_ptr<const PCurve> pc,
             std::shared_ptr<const CurveGeometry> old)
      : DerivedCurve(std::move(old)), source_(source), pc_(std::move(pc)) {
    finish(breaks_inside(*pc_, bounds()));
  }
  CurvePoint eval(double t) const override { return trace(source_, *pc_, t); }

 private:
  const FaceGeometry& source_;
  std::shared_ptr<const PCurve> pc_;
};

/// The old curve over another interval: an edge whose ends slide along its own curve.
class RetrimmedCurve final : public DerivedCurve {
 public:
  RetrimmedCurve(std::shared_ptr<const CurveGeometry> old, const Interval& range)
      : DerivedCurve(std::move(old), range) {
    std::vector<double> inside;
    for (double b : this->old().breaks())
      if (b > range.lo && b < range.hi) inside.push_back(b);
    finish(std::move(inside));
  }
  CurvePoint eval(double t) const override { return old().eval(t); }
};

/// The point X(t) of S_a ∩ S_b in the plane through Q(t) normal to C'(t) (see heal.hpp), with
/// its parameters on both faces and their derivatives. Newton on the 4x4 system
///   F(w_a, w_b) = [S_a(w_a) - S_b(w_b); (S_a(w_a) - Q(t)) . C'(t)] = 0,
/// seeded by the old pcurves; dw/dt = -J^-1 dF/dt, dF/dt = [0; (X - Q) . C'' - Q' . C'].
class Intersection {
 public:
  struct Point {
    Vec2 wa, wb, dwa, dwb;
    Vec3 x, dx;
    double residual = 0;    ///< |F| at the last iterate
    double transverse = 0;  ///< |n_a x n_b|
  };
  Intersection(const FaceGeometry& a, const FaceGeometry& b, std::shared_ptr<const PCurve> pa,
               std::shared_ptr<const PCurve> pb, std::shared_ptr<const CurveGeometry> c,
               const Vec3& end_lo, const Vec3& end_hi)
      : a_(a),
        b_(b),
        pa_(std::move(pa)),
        pb_(std::move(pb)),
        cp_(std::move(c)),
        c_(*cp_),
        range_(c_.bounds()) {
    d_lo_ = end_lo - c_.eval(range_.lo).x;
    d_hi_ = end_hi - c_.eval(range_.hi).x;
  }

  Point solve(double t) const {
    const CurvePoint c = c_.eval(t);
    const double s = range_.length() > 0 ? (t - range_.lo) / range_.length() : 0.0;
    const Vec3 q = c.x + (1 - s) * d_lo_ + s * d_hi_;
    const Vec3 dq = c.dt + (d_hi_ - d_lo_) / range_.length();
    Eigen::Vector4d w;
    w << pa_->eval(t), pb_->eval(t);
    Point p;
    Eigen::Matrix4d J;
    SurfacePoint sa, sb;
    const auto system = [&](Eigen::Vector4d& F) {
      sa = a_.eval(w.head<2>());
      sb = b_.eval(w.tail<2>());
      F.head<3>() = sa.x - sb.x;
      F[3] = (sa.x - q).dot(c.dt);
      J.setZero();
      J.block<3, 1>(0, 0) = sa.du;
      J.block<3, 1>(0, 1) = sa.dv;
      J.block<3, 1>(0, 2) = -sb.du;
      J.block<3, 1>(0, 3) = -sb.dv;
      J(3, 0) = sa.du.dot(c.dt);
      J(3, 1) = sa.dv.dot(c.dt);
    };
    Eigen::Vector4d F;
    system(F);
    for (int it = 0; it < 40; ++it) {
      const Eigen::Vector4d step = J.partialPivLu().solve(F);
      if (!step.allFinite()) break;
      w -= step;
      system(F);
      if (step.norm() <= 1e-15 * (1 + w.norm())) break;
    }
    p.residual = std::hypot(F.head<3>().norm(), F[3] / std::max(c.dt.norm(), 1e-300));
    // C'' by a difference of C' inside the interval (it multiplies |X - Q|, which is the
    // file's gap at most, so its O(h^2) error is far below round-off of X').
    const double h = 1e-5 * range_.length();
    const double t0 = std::max(range_.lo, t - h), t1 = std::min(range_.hi, t + h);
    const Vec3 ddc = (c_.eval(t1).dt - c_.eval(t0).dt) / (t1 - t0);
    Eigen::Vector4d dF = Eigen::Vector4d::Zero();
    dF[3] = (sa.x - q).dot(ddc) - dq.dot(c.dt);
    const Eigen::Vector4d dw = -J.partialPivLu().solve(dF);
    p.wa = w.head<2>();
    p.wb = w.tail<2>();
    p.dwa = dw.head<2>();
    p.dwb = dw.tail<2>();
    p.x = sa.x;
    p.dx = sa.du * dw[0] + sa.dv * dw[1];
    p.transverse = sa.du.cross(sa.dv).normalized().cross(sb.du.cross(sb.dv).normalized()).norm();
    return p;
  }
  const FaceGeometry& face_a() const { return a_; }
  const FaceGeometry& face_b() const { return b_; }
  const std::shared_ptr<const CurveGeometry>& curve() const { return cp_; }

 private:
  const FaceGeometry &a_, &b_;
  std::shared_ptr<const PCurve> pa_, pb_;
  std::shared_ptr<const CurveGeometry> cp_;
  const CurveGeometry& c_;
  Interval range_;
  Vec3 d_lo_, d_hi_;
};

/// One face's parameters along an Intersection.
class IntersectionPCurve final : public PCurve {
 public:
  IntersectionPCurve(std::shared_ptr<const Intersection> x, bool side_b,
                     std::shared_ptr<const std::vector<double>> breaks)
      : x_(std::move(x)), b_(side_b), breaks_(std::move(breaks)) {}
  Vec2 eval(double t) const override {
    const Intersection::Point p = x_->solve(t);
    return b_ ? p.wb : p.wa;
  }
  Vec2 deriv(double t) const override {
    const Intersection::Point p = x_->solve(t);
    return b_ ? p.dwb : p.dwa;
  }
  std::vector<double> breaks() const override { return *breaks_; }

 private:
  std::shared_ptr<const Intersection> x_;
  bool b_;
  std::shared_ptr<const std::vector<double>> breaks_;
};

/// C(t) = X(t) of an Intersection.
class IntersectionCurve final : public DerivedCurve {
 public:
  IntersectionCurve(std::shared_ptr<const Intersection> x, std::vector<double> breaks)
      : DerivedCurve(x->curve()), x_(std::move(x)) {
    finish(std::move(breaks));
  }
  CurvePoint eval(double t) const override {
    const Intersection::Point p = x_->solve(t);
    return {p.x, p.dx};
  }

 private:
  std::shared_ptr<const Intersection> x_;
};

/// Largest |T_a(t) - T_b(t)| of an edge's two uses, at kSamples + 1 points.
double traces_apart(const std::vector<Face>& faces, const EdgeUse& a, const EdgeUse& b) {
  double d = 0;
  for (int k = 0; k <= kSamples; ++k) {
    const double t = a.range.lo + a.range.length() * k / kSamples;
    d = std::max(d, (faces[a.face].geometry->eval(a.pcurve->eval(t)).x -
                     faces[b.face].geometry->eval(b.pcurve->eval(t)).x)
                        .norm());
  }
  return d;
}

/// Largest distance of the trace of `use` from the surface of `other` (seeded by other's pcurve).
double off_surface(const std::vector<Face>& faces, const EdgeUse& use, const EdgeUse& other) {
  const FaceGeometry& s = *faces[use.face].geometry;
  const FaceGeometry& o = *faces[other.face].geometry;
  double d = 0;
  for (int k = 0; k <= kSamples; ++k) {
    const double t = use.range.lo + use.range.length() * k / kSamples;
    const Vec3 x = s.eval(use.pcurve->eval(t)).x;
    d = std::max(d, o.project(x, other.pcurve->eval(t)).distance);
  }
  return d;
}

/// The parameter of edge `e` at vertex v: its start (v0) or its end.
double end_at(const Edge& e, int v, bool lo) {
  const Interval r = e.geometry ? e.geometry->bounds() : e.uses.front().range;
  return lo && e.v0 == v ? r.lo : r.hi;
}

/// Newton's iteration x -= step() (step() = J^-1 F at x, which system() refreshes) until the
/// step is below 1e-15 |x|, at most `iterations` times; false when a step is not finite.
template <class X, class System, class Step>
bool newton(X& x, int iterations, System&& system, Step&& step) {
  system();
  for (int it = 0; it < iterations; ++it) {
    const X dx = step();
    if (!dx.allFinite()) return false;
    x -= dx;
    system();
    if (dx.norm() <= 1e-15 * (1 + x.norm())) break;
  }
  return true;
}

/// The faces around vertex v (each once, in the order of its edges' uses) and the (u,v) where
/// the first pcurve met on each ends at v.
struct VertexFaces {
  std::vector<int> face;
  std::vector<Vec2> uv;
};
VertexFaces faces_at(const std::vector<Edge>& edges, int v, const std::vector<int>& vertex_edges) {
  VertexFaces out;
  for (int e : vertex_edges)
    for (const EdgeUse& u : edges[e].uses) {
      if (!u.pcurve || std::find(out.face.begin(), out.face.end(), u.face) != out.face.end())
        continue;
      out.face.push_back(u.face);
      out.uv.push_back(u.pcurve->eval(end_at(edges[e], v, true)));
    }
  return out;
}

/// The vertex where the surfaces of all faces around it meet, by Gauss-Newton on
///   r_i = S_i(w_i) - S_0(w_0) = 0,  i = 1..n-1  (3(n-1) rows, 2n unknowns; square for n = 3),
/// seeded by the pcurves' ends; X is the mean of the S_i(w_i). Nothing for fewer than three
/// faces (the point is not fixed) or when some face stays farther than `fit` from X.
std::optional<Vec3> meeting_point(const std::vector<Face>& faces, const std::vector<Edge>& edges,
                                  int v, const std::vector<int>& vertex_edges, double fit) {
  const VertexFaces around = faces_at(edges, v, vertex_edges);
  const std::vector<int>& fs = around.face;
  const std::vector<Vec2>& w = around.uv;
  const int n = static_cast<int>(fs.size());
  if (n != 3) return std::nullopt;
  Eigen::VectorXd x(2 * n), F(3 * (n - 1));
  for (int i = 0; i < n; ++i) x.segment<2>(2 * i) = w[i];
  Eigen::MatrixXd J(3 * (n - 1), 2 * n);
  std::vector<SurfacePoint> sp(n);
  const auto system = [&] {
    for (int i = 0; i < n; ++i) sp[i] = faces[fs[i]].geometry->eval(x.segment<2>(2 * i));
    J.setZero();
    for (int i = 1; i < n; ++i) {
      F.segment<3>(3 * (i - 1)) = sp[i].x - sp[0].x;
      J.block<3, 1>(3 * (i - 1), 0) = -sp[0].du;
      J.block<3, 1>(3 * (i - 1), 1) = -sp[0].dv;
      J.block<3, 1>(3 * (i - 1), 2 * i) = sp[i].du;
      J.block<3, 1>(3 * (i - 1), 2 * i + 1) = sp[i].dv;
    }
  };
  if (!newton(x, 60, system, [&] { return Eigen::VectorXd(J.colPivHouseholderQr().solve(F)); }))
    return std::nullopt;
  Vec3 X = Vec3::Zero();
  for (const SurfacePoint& p : sp) X += p.x / n;
  for (const SurfacePoint& p : sp)
    if (!((p.x - X).norm() <= fit)) return std::nullopt;
  return X;
}

/// New end parameters of edges that slide along their own curve: (edge, at its start) -> t.
using Trims = std::map<std::pair<int, bool>, double>;

/// Whether edge e already ends within `fit` of X at vertex v (at its trimmed end, if any): its
/// curve and its traces.
bool fits(const std::vector<Face>& faces, const std::vector<Edge>& edges, int ei, int v,
          const Vec3& X, double fit, const Trims& trims) {
  const Edge& e = edges[ei];
  for (bool lo : {true, false}) {
    if ((lo ? e.v0 : e.v1) != v) continue;
    const auto trimmed = trims.find({ei, lo});
    const double t = trimmed != trims.end() ? trimmed->second : end_at(e, v, lo);
    if (e.geometry && !((e.geometry->eval(t).x - X).norm() <= fit)) return false;
    for (const EdgeUse& u : e.uses)
      if (u.pcurve && !((faces[u.face].geometry->eval(u.pcurve->eval(t)).x - X).norm() <= fit))
        return false;
  }
  return true;
}

/// Where the curve of edge e meets the surface S_c near e's end at v (lo: its start): Newton on
///   C(t) - S_c(w) = 0  (three equations; t and w unknown),
/// seeded by the end and `wc`. Nothing unless it converges to `on_surface`, t stays within a
/// tenth of the range from the end and the curve crosses S_c at more than 2 degrees.
std::optional<std::pair<Vec3, double>> on_edge(const FaceGeometry& c, const Edge& e, bool lo,
                                               const Vec2& wc, double on_surface) {
  const Interval r = e.geometry->bounds();
  double t = lo ? r.lo : r.hi;
  Eigen::Vector3d x(t, wc.x(), wc.y()), F;
  Eigen::Matrix3d J;
  CurvePoint cp;
  SurfacePoint sp;
  const auto system = [&] {
    cp = e.geometry->eval(x[0]);
    sp = c.eval(x.tail<2>());
    F = cp.x - sp.x;
    J.col(0) = cp.dt;
    J.col(1) = -sp.du;
    J.col(2) = -sp.dv;
  };
  if (!newton(x, 40, system, [&] { return Eigen::Vector3d(J.partialPivLu().solve(F)); }))
    return std::nullopt;
  const double sine = std::abs(cp.dt.normalized().dot(sp.du.cross(sp.dv).normalized()));
  if (!(F.norm() <= on_surface) || !(std::abs(x[0] - t) <= 0.1 * r.length()) || !(sine >= 0.035))
    return std::nullopt;
  return std::pair{cp.x, x[0]};
}

/// The Intersection of edge e's two faces, if Newton converges to a transversal point at 65
/// samples (with the ends corrected to `lo`, `hi`).
std::shared_ptr<const Intersection> intersect(const std::vector<Face>& faces, const Edge& e,
                                              std::shared_ptr<const CurveGeometry> curve,
                                              const Vec3& lo, const Vec3& hi, double on_surface) {
  const EdgeUse &a = e.uses[0], &b = e.uses[1];
  auto x = std::make_shared<const Intersection>(*faces[a.face].geometry, *faces[b.face].geometry,
                                                a.pcurve, b.pcurve, std::move(curve), lo, hi);
  constexpr double kTransverse = 0.035;  // sin 2 degrees: below it the faces are near tangent
  const Interval r = x->curve()->bounds();
  for (int k = 0; k <= 64; ++k) {
    const Intersection::Point p = x->solve(r.lo + r.length() * k / 64);
    if (!(p.residual <= on_surface) || !(p.transverse >= kTransverse)) return nullptr;
  }
  return x;
}

/// Parameters where X(t) crosses a knot line of either face, or C has a break (X is less smooth
/// there): sign changes over 64 samples per piece between C's breaks, bisected.
std::vector<double> intersection_breaks(const Intersection& x) {
  const Interval r = x.curve()->bounds();
  std::vector<double> cuts{r.lo};
  for (double b : x.curve()->breaks())
    if (b > r.lo && b < r.hi) cuts.push_back(b);
  cuts.push_back(r.hi);
  std::vector<double> out(cuts.begin() + 1, cuts.end() - 1);
  struct Line {
    bool b, v;
    double k;
  };
  std::vector<Line> lines;
  for (bool side : {false, true}) {
    const FaceGeometry& g = side ? x.face_b() : x.face_a();
    for (double k : g.u_breaks()) lines.push_back({side, false, k});
    for (double k : g.v_breaks()) lines.push_back({side, true, k});
  }
  if (lines.empty()) return out;
  const auto f = [&](const Intersection::Point& p, const Line& l) {
    const Vec2& w = l.b ? p.wb : p.wa;
    return (l.v ? w.y() : w.x()) - l.k;
  };
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
    constexpr int kSamples = 64;
    std::vector<double> ts(kSamples + 1);
    std::vector<Intersection::Point> ps(kSamples + 1);
    for (int q = 0; q <= kSamples; ++q) {
      ts[q] = cuts[i] + (cuts[i + 1] - cuts[i]) * q / kSamples;
      ps[q] = x.solve(ts[q]);
    }
    for (const Line& l : lines)
      for (int q = 0; q < kSamples; ++q) {
        const double fa = f(ps[q], l), fb = f(ps[q + 1], l);
        if (fa == 0 || fb == 0 || (fa < 0) == (fb < 0)) continue;
        double lo = ts[q], hi = ts[q + 1];
        for (int it = 0; it < 100 && hi - lo > 1e-15 * (std::abs(lo) + std::abs(hi)); ++it) {
          const double mid = 0.5 * (lo + hi);
          if ((f(x.solve(mid), l) < 0) == (fa < 0))
            lo = mid;
          else
            hi = mid;
        }
        out.push_back(0.5 * (lo + hi));
      }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

/// Largest |a(t) - b(t)| at 65 samples of a's interval.
double distance(const CurveGeometry& a, const CurveGeometry& b) {
  const Interval r = a.bounds();
  double d = 0;
  for (int k = 0; k <= 64; ++k) {
    const double t = r.lo + r.length() * k / 64.0;
    d = std::max(d, (a.eval(t).x - b.eval(t).x).norm());
  }
  return d;
}

/// Moves vertex v to x, keeping how far it went from the file's point.
void move_vertex(Vertex& v, const Vec3& x) {
  v.moved += (x - v.x).norm();
  v.x = x;
}

}  // namespace

double measure_gap(const std::vector<Face>& faces, const Edge& edge) {
  double gap = 0;
  if (edge.degenerate || !edge.geometry) return gap;
  const Interval r = edge.geometry->bounds();
  for (const EdgeUse& use : edge.uses) {
    if (!use.pcurve) continue;
    const FaceGeometry& g = *faces[use.face].geometry;
    for (int k = 0; k <= 16; ++k) {
      const double t = r.lo + r.length() * k / 16.0;
      gap = std::max(gap, (g.eval(use.pcurve->eval(t)).x - edge.geometry->eval(t).x).norm());
    }
  }
  return gap;
}

double loop_closure_bound(const std::vector<Face>& faces, const std::vector<Edge>& edges, int f) {
  const Face& face = faces[f];
  const FaceGeometry& g = *face.geometry;
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  double gaps = 0;
  for (const Loop& loop : face.loops) {
    std::vector<std::pair<Vec3, Vec3>> ends;  // images of each use's start and end, loop order
    for (std::size_t i = 0; i < loop.edges.size(); ++i) {
      const EdgeUse& use = edges[loop.edges[i]].uses[loop.uses[i]];
      if (!use.pcurve) return 0;  // no pcurve: nothing to measure
      for (int k = 0; k <= 16; ++k) {
        const Vec3 x = g.eval(use.pcurve->eval(use.range.lo + use.range.length() * k / 16.0)).x;
        lo = lo.cwiseMin(x);
        hi = hi.cwiseMax(x);
      }
      const Vec3 a = g.eval(use.pcurve->eval(use.range.lo)).x,
                 b = g.eval(use.pcurve->eval(use.range.hi)).x;
      ends.emplace_back(use.forward ? a : b, use.forward ? b : a);
    }
    for (std::size_t i = 0; i < ends.size(); ++i)
      gaps += (ends[i].second - ends[(i + 1) % ends.size()].first).norm();
  }
  return gaps > 0 ? gaps * (hi - lo).norm() : 0.0;
}

std::vector<HealedEdge> heal_by_traces(std::vector<Face>& faces, std::vector<Edge>& edges,
                                       std::vector<Vertex>& vertices, double gap_tol,
                                       double on_surface) {
  std::vector<HealedEdge> healed;
  for (int e = 0; e < static_cast<int>(edges.size()); ++e) {
    Edge& edge = edges[e];
    if (edge.degenerate || !edge.geometry || edge.uses.size() != 2 || !(edge.gap > gap_tol))
      continue;
    const EdgeUse &u0 = edge.uses[0], &u1 = edge.uses[1];
    if (u0.face == u1.face || !u0.pcurve || !u1.pcurve) continue;  // seams: one surface
    const double d0 = off_surface(faces, u0, u1), d1 = off_surface(faces, u1, u0);
    int keep;
    bool curve_only = false;
    if (d0 <= on_surface && d1 > on_surface)
      keep = 0;
    else if (d1 <= on_surface && d0 > on_surface)
      keep = 1;
    else if (d0 <= on_surface && d1 <= on_surface && traces_apart(faces, u0, u1) <= on_surface)
      keep = 0, curve_only = true;  // the traces agree: the gap is the 3D curve's alone
    else
      continue;  // both off, or on each other's surface but apart: not this rule
    EdgeUse& kept = edge.uses[keep];
    EdgeUse& moved = edge.uses[1 - keep];
    const FaceGeometry& ks = *faces[kept.face].geometry;
    HealedEdge h{e,        kept.face, curve_only ? -1 : moved.face,
                 edge.gap, 0,         curve_only ? HealRule::Curve : HealRule::Trace};
    if (!curve_only)
      moved.pcurve = std::make_shared<ProjectedPCurve>(*faces[moved.face].geometry, ks, kept.pcurve,
                                                       moved.pcurve);
    std::shared_ptr<const CurveGeometry> old(std::move(edge.geometry));
    edge.geometry = std::make_unique<TraceCurve>(ks, kept.pcurve, old);
    h.shift = distance(*edge.geometry, *old);
    edge.length = edge.geometry->length();
    edge.gap = measure_gap(faces, edge);
    h.gap_after = edge.gap;
    const Interval r = edge.geometry->bounds();
    if (edge.v0 >= 0) move_vertex(vertices[edge.v0], edge.geometry->eval(r.lo).x);
    if (edge.v1 >= 0 && edge.v1 != edge.v0)
      move_vertex(vertices[edge.v1], edge.geometry->eval(r.hi).x);
    healed.push_back(h);
  }
  return healed;
}

std::vector<HealedEdge> heal_by_intersections(std::vector<Face>& faces, std::vector<Edge>& edges,
                                              std::vector<Vertex>& vertices, double gap_tol,
                                              double on_surface, double fit) {
  const int ne = static_cast<int>(edges.size()), nv = static_cast<int>(vertices.size());
  const auto two_faces = [&](const Edge& e) {
    return !e.degenerate && e.geometry && e.uses.size() == 2 && e.uses[0].face != e.uses[1].face &&
           e.uses[0].pcurve && e.uses[1].pcurve;
  };
  // Which edges can follow the intersection at all (their own ends): cached.
  std::vector<int> can(ne, -1);
  const auto eligible = [&](int e) {
    if (can[e] < 0) {
      const Edge& E = edges[e];
      can[e] = 0;
      if (two_faces(E)) {
        const std::shared_ptr<const CurveGeometry> c(E.geometry.get(), [](const CurveGeometry*) {});
        const Interval r = c->bounds();
        can[e] = intersect(faces, E, c, c->eval(r.lo).x, c->eval(r.hi).x, on_surface) ? 1 : 0;
      }
    }
    return can[e] == 1;
  };
  // Edges beyond `on_surface` must heal; those between `gap_tol` and it heal where they can.
  std::vector<char> heal(ne, 0), must(ne, 0);
  for (int e = 0; e < ne; ++e)
    if (two_faces(edges[e]) && edges[e].gap > gap_tol) {
      must[e] = edges[e].gap > on_surface;
      if (eligible(e))
        heal[e] = 1;
      else if (must[e])
        return {};  // it cannot close: leave the model as it is
    }
  // Grow the set to a fixpoint: every vertex of a healed edge moves to its meeting point, so the
  // other edges there must end at it too, or follow the intersection, or the vertex stays and
  // its edges are left as they are. Then every healed edge must follow the intersection with
  // its ends moved; the vertices of one that does not stay, and the fixpoint is sought again.
  std::vector<std::optional<Vec3>> at(nv);
  // An edge dropped once is never taken again, and frozen vertices stay frozen: it ends.
  std::vector<char> frozen(nv, 0), solved(nv, 0), dropped(ne, 0);
  // A vertex whose faces' point misses an edge that already agrees with its faces (two of them
  // tangent along it, simple_wing.brep's leading and trailing edges, where that point is
  // ill-posed) goes where the edge's own curve meets the third surface; the edge slides there.
  Trims trims;
  const auto on_own_curve = [&](int v) -> std::optional<Vec3> {
    const VertexFaces around = faces_at(edges, v, vertices[v].edges);
    const std::vector<int>& fs = around.face;
    const std::vector<Vec2>& w = around.uv;
    if (fs.size() != 3) return at[v];
    for (int e : vertices[v].edges) {
      const Edge& E = edges[e];
      if (heal[e] || !two_faces(E) || E.gap > on_surface || E.v0 == E.v1) continue;
      if (at[v] && fits(faces, edges, e, v, *at[v], fit, trims)) continue;
      std::size_t c = 0;
      while (c < fs.size() && (fs[c] == E.uses[0].face || fs[c] == E.uses[1].face)) ++c;
      if (c == fs.size()) continue;
      const bool lo = E.v0 == v;
      const auto hit = on_edge(*faces[fs[c]].geometry, E, lo, w[c], on_surface);
      if (!hit) continue;
      bool on_faces = true;
      for (const EdgeUse& u : E.uses)
        on_faces =
            on_faces &&
            (faces[u.face].geometry->eval(u.pcurve->eval(hit->second)).x - hit->first).norm() <=
                fit;
      if (!on_faces) continue;
      trims[{e, lo}] = hit->second;
      return hit->first;
    }
    return at[v];
  };
  const auto ends = [&](const Edge& E) {
    const Interval r = E.geometry->bounds();
    const auto moved_to = [&](int v) { return v >= 0 ? at[v] : std::nullopt; };
    return std::pair{moved_to(E.v0).value_or(E.geometry->eval(r.lo).x),
                     moved_to(E.v1).value_or(E.geometry->eval(r.hi).x)};
  };
  for (bool again = true; again;) {
    for (bool changed = true; changed;) {
      changed = false;
      for (int v = 0; v < nv; ++v) {
        bool touched = false;
        for (int e : vertices[v].edges) touched = touched || heal[e];
        if (!touched) continue;
        if (frozen[v]) {
          for (int e : vertices[v].edges)
            if (heal[e]) heal[e] = 0, dropped[e] = 1, changed = true;
          continue;
        }
        if (!solved[v]) {
          solved[v] = 1;
          at[v] = meeting_point(faces, edges, v, vertices[v].edges, fit);
          at[v] = on_own_curve(v);
        }
        if (!at[v]) {
          frozen[v] = 1, changed = true;
          continue;
        }
        for (int e : vertices[v].edges)
          if (!heal[e] && !fits(faces, edges, e, v, *at[v], fit, trims)) {
            if (!dropped[e] && two_faces(edges[e]) && eligible(e))
              heal[e] = 1;
            else
              frozen[v] = 1;
            changed = true;
          }
      }
    }
    for (int v = 0; v < nv; ++v)
      if (frozen[v]) at[v].reset();
    again = false;
    for (int e = 0; e < ne; ++e) {
      if (!heal[e]) continue;
      const Edge& E = edges[e];
      const std::shared_ptr<const CurveGeometry> view(E.geometry.get(),
                                                      [](const CurveGeometry*) {});
      const auto [lo, hi] = ends(E);
      if (intersect(faces, E, view, lo, hi, on_surface)) continue;
      heal[e] = 0;
      dropped[e] = 1;
      for (int v : {E.v0, E.v1})
        if (v >= 0 && at[v]) frozen[v] = 1, at[v].reset(), again = true;
    }
  }

  // All or nothing: a model left open in places keeps the file's faces (partly moved faces
  // would disagree with the rest by more than the file does).
  for (int e = 0; e < ne; ++e)
    if (must[e] && !heal[e]) return {};
  std::vector<HealedEdge> healed;
  for (int e = 0; e < ne; ++e) {
    if (!heal[e]) continue;
    Edge& edge = edges[e];
    const auto [lo, hi] = ends(edge);
    std::shared_ptr<const CurveGeometry> old(std::move(edge.geometry));
    // The same computation as the check above (deterministic), now owning the old curve.
    const auto x = intersect(faces, edge, old, lo, hi, on_surface);
    auto breaks = std::make_shared<const std::vector<double>>(intersection_breaks(*x));
    HealedEdge h{e, -1, -1, edge.gap, 0, HealRule::Intersection};
    edge.uses[0].pcurve = std::make_shared<IntersectionPCurve>(x, false, breaks);
    edge.uses[1].pcurve = std::make_shared<IntersectionPCurve>(x, true, breaks);
    edge.geometry = std::make_unique<IntersectionCurve>(x, *breaks);
    h.shift = distance(*edge.geometry, *old);
    edge.length = edge.geometry->length();
    edge.gap = measure_gap(faces, edge);
    h.gap_after = edge.gap;
    healed.push_back(h);
  }
  const auto touched = [&](int v) {  // only the vertices of healed edges move
    for (int e : vertices[v].edges)
      if (heal[e]) return true;
    return false;
  };
  // Edges that slide along their own curve to a moved vertex: that curve over the new interval.
  std::map<int, Interval> trimmed;
  for (const auto& [key, t] : trims) {
    const auto [e, lo] = key;
    const int v = lo ? edges[e].v0 : edges[e].v1;
    if (heal[e] || !at[v] || !touched(v)) continue;
    Interval& r = trimmed.try_emplace(e, edges[e].geometry->bounds()).first->second;
    (lo ? r.lo : r.hi) = t;
  }
  for (const auto& [e, r] : trimmed) {
    Edge& edge = edges[e];
    std::shared_ptr<const CurveGeometry> old(std::move(edge.geometry));
    const Interval was = old->bounds();
    HealedEdge h{e, -1, -1, edge.gap, 0, HealRule::Trim};
    h.shift = std::max((old->eval(r.lo).x - old->eval(was.lo).x).norm(),
                       (old->eval(r.hi).x - old->eval(was.hi).x).norm());
    edge.geometry = std::make_unique<RetrimmedCurve>(old, r);
    for (EdgeUse& u : edge.uses) {
      if (r.lo != was.lo) u.range.lo = r.lo;
      if (r.hi != was.hi) u.range.hi = r.hi;
    }
    edge.length = edge.geometry->length();
    edge.gap = measure_gap(faces, edge);
    h.gap_after = edge.gap;
    healed.push_back(h);
  }
  std::stable_sort(healed.begin(), healed.end(),
                   [](const HealedEdge& a, const HealedEdge& b) { return a.edge < b.edge; });
  for (int v = 0; v < nv; ++v)
    if (at[v] && touched(v)) move_vertex(vertices[v], *at[v]);
  return healed;
}

}  // namespace nefem::cad
