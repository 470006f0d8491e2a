#include "mesh/cad/distance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace nefem::cad {

DistanceField::DistanceField(const Model& m, double s) {
  s = std::max(s, 1e-6 * m.tolerances().size);
  for (int f = 0; f < m.num_faces(); ++f) {
    const FaceGeometry& g = *m.face(f).geometry;
    const ParamBox b = g.bounds();
    // Lattice density from the face's longest polyline length along each parameter direction.
    double lu = 0, lv = 0;
    for (int k = 0; k <= 4; ++k) {
      const double fr = k / 4.0;
      double au = 0, av = 0;
      for (int q = 0; q < 16; ++q) {
        const double t0 = q / 16.0, t1 = (q + 1) / 16.0;
        au += (g.eval({b.u.lo + t1 * b.u.length(), b.v.lo + fr * b.v.length()}).x -
               g.eval({b.u.lo + t0 * b.u.length(), b.v.lo + fr * b.v.length()}).x)
                  .norm();
        av += (g.eval({b.u.lo + fr * b.u.length(), b.v.lo + t1 * b.v.length()}).x -
               g.eval({b.u.lo + fr * b.u.length(), b.v.lo + t0 * b.v.length()}).x)
                  .norm();
      }
      lu = std::max(lu, au);
      lv = std::max(lv, av);
    }
    const int nu = std::clamp(static_cast<int>(std::ceil(1.5 * lu / s)) + 1, 2, 2000);
    const int nv = std::clamp(static_cast<int>(std::ceil(1.5 * lv / s)) + 1, 2, 2000);
    for (int i = 0; i <= nu; ++i)
      for (int j = 0; j <= nv; ++j) {
        const Vec2 uv(b.u.lo + b.u.length() * i / nu, b.v.lo + b.v.length() * j / nv);
        if (g.contains(uv)) points_.push_back(g.eval(uv).x);
      }
  }
  for (int e = 0; e < m.num_edges(); ++e) {
    const Edge& edge = m.edge(e);
    if (edge.degenerate) continue;
    const Interval r = edge.geometry->bounds();
    const int n = std::clamp(static_cast<int>(std::ceil(edge.length / s)), 1, 100000);
    for (int k = 0; k <= n; ++k)
      points_.push_back(edge.geometry->eval(r.lo + r.length() * k / n).x);
  }
  for (int v = 0; v < m.num_vertices(); ++v) points_.push_back(m.vertex(v).x);
  lo_ = hi_ = points_.front();
  for (const Vec3& p : points_) lo_ = lo_.cwiseMin(p), hi_ = hi_.cwiseMax(p);
  // Bucket grid with about one sample per cell on average.
  const Box3 box = m.bbox();
  origin_ = box.lo;
  const Vec3 ext = box.extent().cwiseMax(Vec3::Constant(1e-12 * m.tolerances().size));
  cell_ = std::max({ext.x(), ext.y(), ext.z()}) /
          std::max(1.0, std::cbrt(static_cast<double>(points_.size())));
  for (int d = 0; d < 3; ++d) n_[d] = std::max(1, static_cast<int>(std::ceil(ext[d] / cell_)));
  std::vector<int> count(static_cast<std::size_t>(n_[0]) * n_[1] * n_[2] + 1, 0);
  auto idx = [&](const Vec3& p) {
    int ijk[3];
    for (int d = 0; d < 3; ++d)
      ijk[d] = std::clamp(static_cast<int>((p[d] - origin_[d]) / cell_), 0, n_[d] - 1);
    return bucket(ijk[0], ijk[1], ijk[2]);
  };
  for (const Vec3& p : points_) ++count[idx(p) + 1];
  for (std::size_t i = 1; i < count.size(); ++i) count[i] += count[i - 1];
  start_ = count;
  items_.resize(points_.size());
  std::vector<int> fill(start_.begin(), start_.end() - 1);
  for (int i = 0; i < static_cast<int>(points_.size()); ++i) items_[fill[idx(points_[i])]++] = i;
}

double DistanceField::operator()(const Vec3& x) const {
  // Search shells of buckets (Chebyshev rings) around x's cell, clamped to the grid, until the
  // best distance found is closer than any unvisited bucket can be.
  int c[3], r0 = 0;
  for (int d = 0; d < 3; ++d) {
    c[d] = static_cast<int>(std::floor((x[d] - origin_[d]) / cell_));
    r0 = std::max({r0, -c[d], c[d] - (n_[d] - 1)});
  }
  const int rmax = r0 + n_[0] + n_[1] + n_[2];
  // Squared distances are compared (sqrt is monotonic, so the root of the least is the least
  // root, bit for bit).
  double best2 = std::numeric_limits<double>::infinity();
  double g2[3], sum_g2 = 0;  // squared distances from x to the samples' box, per axis
  for (int d = 0; d < 3; ++d) {
    const double g = std::max({0.0, lo_[d] - x[d], x[d] - hi_[d]});
    g2[d] = g * g;
    sum_g2 += g2[d];
  }
  for (int r = r0; r <= rmax; ++r) {
    const int lo[3] = {std::max(0, c[0] - r), std::max(0, c[1] - r), std::max(0, c[2] - r)};
    const int hi[3] = {std::min(n_[0] - 1, c[0] + r), std::min(n_[1] - 1, c[1] + r),
                       std::min(n_[2] - 1, c[2] + r)};
    for (int k = lo[2]; k <= hi[2]; ++k)
      for (int j = lo[1]; j <= hi[1]; ++j) {
        const bool face_kj = std::abs(k - c[2]) == r || std::abs(j - c[1]) == r;
        for (int i = lo[0]; i <= hi[0]; ++i) {
          if (!face_kj && std::abs(i - c[0]) != r) {  // interior of the ring: jump to its far side
            if (i < c[0] + r) i = std::max(i, c[0] + r - 1);
            continue;
          }
          const int b = bucket(i, j, k);
          for (int q = start_[b]; q < start_[b + 1]; ++q)
            best2 = std::min(best2, (points_[items_[q]] - x).squaredNorm());
        }
      }
    const double best = std::sqrt(best2);
    if (best <= r * cell_) return best;  // unvisited buckets are at least r cells away
    // The header's bound, with a relative margin so that rounding cannot hide a nearer sample.
    double bound = std::numeric_limits<double>::infinity();
    const double rc2 = (r * cell_) * (r * cell_);
    for (int d = 0; d < 3; ++d) bound = std::min(bound, std::max(rc2, g2[d]) + sum_g2 - g2[d]);
    if (best * (1 + 1e-12) <= std::sqrt(bound)) return best;
  }
  return std::sqrt(best2);
}

}  // namespace nefem::cad
