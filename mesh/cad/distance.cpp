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
  // The k-d tree: each node's points split at the median along its box's longest axis.
  order_.resize(points_.size());
  for (std::size_t i = 0; i < order_.size(); ++i) order_[i] = static_cast<int>(i);
  nodes_.reserve(2 * points_.size() / kLeaf + 2);
  build(0, static_cast<int>(points_.size()));
  sorted_.reserve(points_.size());
  for (int i : order_) sorted_.push_back(points_[i]);
}

int DistanceField::build(int begin, int end) {
  Node n;
  n.begin = begin;
  n.end = end;
  n.lo = n.hi = points_[order_[begin]];
  for (int i = begin; i < end; ++i) {
    n.lo = n.lo.cwiseMin(points_[order_[i]]);
    n.hi = n.hi.cwiseMax(points_[order_[i]]);
  }
  const int id = static_cast<int>(nodes_.size());
  nodes_.push_back(n);
  if (end - begin <= kLeaf) return id;
  int axis = 0;
  const Vec3 ext = n.hi - n.lo;
  for (int d = 1; d < 3; ++d)
    if (ext[d] > ext[axis]) axis = d;
  const int mid = begin + (end - begin) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](int a, int b) {
                     const double pa = points_[a][axis], pb = points_[b][axis];
                     return pa < pb || (pa == pb && a < b);
                   });
  const int left = build(begin, mid);
  const int right = build(mid, end);
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

double DistanceField::operator()(const Vec3& x) const {
  return nearest2(x, std::numeric_limits<double>::infinity(), true);
}

double DistanceField::within(const Vec3& x, double cap) const {
  if (!(cap > 0)) return std::max(cap, 0.0);
  return nearest2(x, cap * cap, false, cap);
}

double DistanceField::nearest2(const Vec3& x, double start2, bool exact, double cap) const {
  // Depth first, the nearer child first; a node whose box is farther than the best sample so far
  // is skipped (with a relative margin, so that rounding cannot hide a nearer sample). Squared
  // distances are compared: sqrt is monotonic, so the root of the least is the least root, bit
  // for bit, whatever the order of the visits.
  const auto box2 = [&](const Node& n) {
    double g2 = 0;
    for (int d = 0; d < 3; ++d) {
      const double g = std::max({0.0, n.lo[d] - x[d], x[d] - n.hi[d]});
      g2 += g * g;
    }
    return g2;
  };
  double best2 = start2;  // nodes farther than this are not searched
  int stack[128];  // pending siblings: at most one per level, and the tree is log2(n / kLeaf) deep
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (box2(n) > best2 * (1 + 1e-12)) continue;
    if (n.left < 0) {
      for (int i = n.begin; i < n.end; ++i) best2 = std::min(best2, (sorted_[i] - x).squaredNorm());
      continue;
    }
    const double dl = box2(nodes_[n.left]), dr = box2(nodes_[n.right]);
    // The nearer child is popped first.
    if (dl <= dr) {
      stack[top++] = n.right;
      stack[top++] = n.left;
    } else {
      stack[top++] = n.left;
      stack[top++] = n.right;
    }
  }
  return exact || best2 < start2 ? std::sqrt(best2) : cap;
}

}  // namespace nefem::cad
