// nefem — face figures by Green's theorem on nefem's own geometry (see face_figures.hpp).
#include "mesh/cad/face_figures.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <utility>

namespace nefem::cad {
namespace {

constexpr double kAgree = 1e-13;      // two orders agreeing this well are converged
constexpr int kCrossingSamples = 32;  // per piece, to find the knot lines a pcurve crosses
constexpr std::array<int, 5> kOrders = {8, 16, 24, 32, 48};

struct GaussRule {
  std::vector<double> x, w;  // on [-1, 1]
};

// n-point Gauss-Legendre on [-1, 1]: the roots of P_n by Newton from Tricomi's guess.
GaussRule make_gauss(int n) {
  GaussRule r{std::vector<double>(n), std::vector<double>(n)};
  for (int i = 0; i < (n + 1) / 2; ++i) {
    double z = std::cos(std::numbers::pi * (i + 0.75) / (n + 0.5)), dp = 1;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;  // P_0, P_1
      for (int j = 2; j <= n; ++j) {
        const double p2 = ((2 * j - 1) * z * p1 - (j - 1) * p0) / j;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) <= 1e-17) break;
    }
    r.x[i] = -z;
    r.x[n - 1 - i] = z;
    r.w[i] = r.w[n - 1 - i] = 2 / ((1 - z * z) * dp * dp);
  }
  return r;
}

const GaussRule& gauss(int n) {
  static const std::array<GaussRule, kOrders.size()> rules = [] {
    std::array<GaussRule, kOrders.size()> r;
    for (std::size_t i = 0; i < kOrders.size(); ++i) r[i] = make_gauss(kOrders[i]);
    return r;
  }();
  for (std::size_t i = 0; i < kOrders.size(); ++i)
    if (kOrders[i] == n) return rules[i];
  return rules.back();  // not reached: only kOrders are asked for
}

// The loops of one face as pieces of pcurves on which H(p(t)) is smooth.
class GreenRule {
 public:
  template <class EdgeAt>
  GreenRule(const Face& face, EdgeAt&& edge_at, const Vec3& o)
      : s_(*face.geometry), o_(o), u_knots_(s_.u_breaks()), v_knots_(s_.v_breaks()) {
    std::sort(u_knots_.begin(), u_knots_.end());
    for (const Loop& loop : face.loops)
      for (std::size_t i = 0; i < loop.edges.size(); ++i) {
        const EdgeUse& use = edge_at(loop.edges[i]).uses.at(loop.uses[i]);
        if (!use.pcurve) {
          ok_ = false;
          return;
        }
        pieces_of(*use.pcurve, use.forward ? use.range.lo : use.range.hi,
                  use.forward ? use.range.hi : use.range.lo);
      }
    ok_ = !pieces_.empty();
  }
  bool ok() const { return ok_; }
  /// Outer pieces times inner u spans.
  std::size_t cost() const { return pieces_.size() * (u_knots_.size() + 1); }

  /// {eps area, eps sigma 3 volume}: oint H dv and oint G dv at n points.
  std::pair<double, double> integrate(int n) const {
    const GaussRule& r = gauss(n);
    double area = 0, volume = 0;
    for (const Piece& p : pieces_) {
      const double ht = 0.5 * (p.t1 - p.t0);
      for (int i = 0; i < n; ++i) {
        const double t = p.t0 + ht * (1 + r.x[i]);
        const Vec2 uv = p.curve->eval(t);
        const double dv = p.curve->deriv(t).y();
        if (dv == 0) continue;  // an iso-v piece (or a point): nothing to add
        const auto [ha, hg] = inner(uv.x(), uv.y(), r);
        area += r.w[i] * ht * ha * dv;
        volume += r.w[i] * ht * hg * dv;
      }
    }
    return {area, volume};
  }

 private:
  struct Piece {
    const PCurve* curve;
    double t0, t1;
  };

  // The pieces of p over t0 -> t1 (either order), cut at its breaks and the knot lines it
  // crosses.
  void pieces_of(const PCurve& p, double t0, double t1) {
    const double lo = std::min(t0, t1), hi = std::max(t0, t1);
    std::vector<double> ts{lo};
    for (double b : p.breaks())
      if (b > lo && b < hi) ts.push_back(b);
    ts.push_back(hi);
    std::sort(ts.begin(), ts.end());
    std::vector<double> cuts = ts;
    const double scale = std::max({std::abs(lo), std::abs(hi), hi - lo});
    std::vector<Vec2> pts(kCrossingSamples + 1);
    for (std::size_t j = 0; j + 1 < ts.size(); ++j) {
      const double a = ts[j], len = ts[j + 1] - ts[j];
      for (int q = 0; q <= kCrossingSamples; ++q) pts[q] = p.eval(a + len * q / kCrossingSamples);
      for (int axis = 0; axis < 2; ++axis)
        for (double k : axis == 0 ? u_knots_ : v_knots_) {
          const auto f = [&](double t) { return p.eval(t)[axis] - k; };
          double ta = a, fa = pts[0][axis] - k;
          for (int q = 1; q <= kCrossingSamples; ++q) {
            const double tb = a + len * q / kCrossingSamples, fb = pts[q][axis] - k;
            if (fa != 0 && fb != 0 && (fa < 0) != (fb < 0)) {
              double l = ta, h = tb, fl = fa;
              for (int it = 0; it < 100 && h - l > 1e-15 * scale; ++it) {
                const double mid = 0.5 * (l + h), fm = f(mid);
                if ((fm < 0) == (fl < 0))
                  l = mid, fl = fm;
                else
                  h = mid;
              }
              cuts.push_back(0.5 * (l + h));
            }
            if (fb != 0) ta = tb, fa = fb;
          }
        }
    }
    std::sort(cuts.begin(), cuts.end());
    if (t0 > t1) std::reverse(cuts.begin(), cuts.end());
    for (std::size_t j = 0; j + 1 < cuts.size(); ++j)
      if (cuts[j + 1] != cuts[j]) pieces_.push_back({&p, cuts[j], cuts[j + 1]});
    u0_ = std::min({u0_, p.eval(t0).x(), p.eval(t1).x()});
  }

  // {int_{u0}^{u} h(s, v) ds, the same of g}, cut at the surface's u knots.
  std::pair<double, double> inner(double u, double v, const GaussRule& r) const {
    const double a = std::min(u0_, u), b = std::max(u0_, u);
    const auto first = std::upper_bound(u_knots_.begin(), u_knots_.end(), a);
    const auto last = std::lower_bound(first, u_knots_.end(), b);
    double area = 0, volume = 0;
    double s0 = a;
    const auto span = [&](double s1) {
      const double hs = 0.5 * (s1 - s0);
      for (std::size_t i = 0; i < r.x.size(); ++i) {
        const SurfacePoint pt = s_.eval(Vec2(s0 + hs * (1 + r.x[i]), v));
        const Vec3 nrm = pt.du.cross(pt.dv);
        area += r.w[i] * hs * nrm.norm();
        volume += r.w[i] * hs * (pt.x - o_).dot(nrm);
      }
      s0 = s1;
    };
    for (auto k = first; k != last; ++k) span(*k);
    span(b);
    return u < u0_ ? std::pair{-area, -volume} : std::pair{area, volume};
  }

  const FaceGeometry& s_;
  Vec3 o_;
  std::vector<double> u_knots_, v_knots_;
  std::vector<Piece> pieces_;
  double u0_ = 1e300;
  bool ok_ = true;
};

template <class EdgeAt>
std::optional<GreenFigures> green(const Face& face, EdgeAt&& edge_at, const Vec3& o,
                                  double radius) {
  if (!face.geometry) return std::nullopt;
  const GreenRule g(face, edge_at, o);
  if (!g.ok() || g.cost() > kMaxGreenWork) return std::nullopt;
  const double sigma = face.geometry->reversed() ? -1 : 1;
  auto prev = g.integrate(kOrders[0]);
  for (std::size_t i = 1; i < kOrders.size(); ++i) {
    const auto next = g.integrate(kOrders[i]);
    const double eps = next.first < 0 ? -1 : 1;  // the loops' orientation: the area is positive
    const GreenFigures f{eps * next.first, eps * sigma * next.second / 3,
                         std::abs(next.first - prev.first),
                         std::abs(next.second - prev.second) / 3};
    if (f.area > 0 && f.area_error <= kAgree * f.area && f.volume_error <= kAgree * f.area * radius)
      return f;
    prev = next;
  }
  return std::nullopt;
}

template <class FaceAt, class EdgeAt>
std::optional<ReferenceFigures> sum_faces(int num_faces, FaceAt&& face_at, EdgeAt&& edge_at,
                                          const Box3& box) {
  const Vec3 o = box.centre();
  const double radius = 0.5 * box.diagonal();
  ReferenceFigures r;
  r.face_area.assign(num_faces, 0.0);
  double area_error = 0, volume_error = 0;
  for (int f = 0; f < num_faces; ++f) {
    const std::optional<GreenFigures> g = green(face_at(f), edge_at, o, radius);
    if (!g) return std::nullopt;
    r.face_area[f] = g->area;
    r.area += g->area;
    r.volume += g->volume;
    area_error += g->area_error;
    volume_error += g->volume_error;
  }
  r.faces_by_green_rule = num_faces;
  r.volume_by_faces = true;
  r.estimate = std::max(r.area > 0 ? area_error / r.area : 0.0,
                        r.volume != 0 ? volume_error / std::abs(r.volume) : 0.0);
  return r;
}

}  // namespace

std::optional<GreenFigures> green_figures(const std::vector<Face>& faces,
                                          const std::vector<Edge>& edges, int f, const Vec3& o,
                                          double radius) {
  return green(
      faces.at(f), [&](int e) -> const Edge& { return edges.at(e); }, o, radius);
}

std::optional<GreenFigures> green_figures(const Model& m, int f, const Vec3& o, double radius) {
  return green(
      m.face(f), [&](int e) -> const Edge& { return m.edge(e); }, o, radius);
}

std::optional<ReferenceFigures> own_figures(const std::vector<Face>& faces,
                                            const std::vector<Edge>& edges, const Box3& box) {
  return sum_faces(
      static_cast<int>(faces.size()), [&](int f) -> const Face& { return faces.at(f); },
      [&](int e) -> const Edge& { return edges.at(e); }, box);
}

std::optional<ReferenceFigures> own_figures(const Model& m) {
  return sum_faces(
      m.num_faces(), [&](int f) -> const Face& { return m.face(f); },
      [&](int e) -> const Edge& { return m.edge(e); }, m.bbox());
}

}  // namespace nefem::cad
