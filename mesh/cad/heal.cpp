// Healing by traces (see heal.hpp): the trace of one face becomes the edge of both.
#include "mesh/cad/heal.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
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

/// C(t) = T_k(t), over the old curve's interval.
class TraceCurve final : public CurveGeometry {
 public:
  TraceCurve(const FaceGeometry& source, std::shared_ptr<const PCurve> pc,
             std::unique_ptr<CurveGeometry> old)
      : source_(source), pc_(std::move(pc)), old_(std::move(old)), range_(old_->bounds()) {
    breaks_ = breaks_inside(*pc_, range_);
    // Arc length by 8-point Gauss-Legendre on 64 panels (cut at the breaks): far below the
    // tolerances that use it.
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
  CurvePoint eval(double t) const override { return trace(source_, *pc_, t); }
  Interval bounds() const override { return range_; }
  CurveKind kind() const override { return old_->kind(); }
  double length() const override { return length_; }
  bool is_straight() const override { return false; }
  double invert(const Vec3& x, const std::optional<double>& guess) const override {
    // The old curve is within the file's gap of this one: its inverse seeds Gauss-Newton on
    // |C(t) - x|^2 (the residual is small, so it converges fast).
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

 private:
  const FaceGeometry& source_;
  std::shared_ptr<const PCurve> pc_;
  std::unique_ptr<CurveGeometry> old_;
  Interval range_;
  std::vector<double> breaks_;
  double length_ = 0;
};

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
    if (d0 <= on_surface && d1 > on_surface)
      keep = 0;
    else if (d1 <= on_surface && d0 > on_surface)
      keep = 1;
    else
      continue;  // both on (the gap is the 3D curve's alone) or both off: not this rule
    EdgeUse& kept = edge.uses[keep];
    EdgeUse& moved = edge.uses[1 - keep];
    const FaceGeometry& ks = *faces[kept.face].geometry;
    HealedEdge h{e, kept.face, moved.face, edge.gap, 0};
    moved.pcurve = std::make_shared<ProjectedPCurve>(*faces[moved.face].geometry, ks, kept.pcurve,
                                                     moved.pcurve);
    edge.geometry = std::make_unique<TraceCurve>(ks, kept.pcurve, std::move(edge.geometry));
    edge.length = edge.geometry->length();
    edge.gap = measure_gap(faces, edge);
    h.gap_after = edge.gap;
    const Interval r = edge.geometry->bounds();
    if (edge.v0 >= 0) vertices[edge.v0].x = edge.geometry->eval(r.lo).x;
    if (edge.v1 >= 0 && edge.v1 != edge.v0) vertices[edge.v1].x = edge.geometry->eval(r.hi).x;
    healed.push_back(h);
  }
  return healed;
}

}  // namespace nefem::cad
