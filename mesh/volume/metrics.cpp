#include "mesh/volume/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

namespace nefem::volume {
namespace {

template <std::size_t N>
EdgeLengthStats edge_stats(const std::vector<Vec3>& x, const std::vector<std::array<int, N>>& cells,
                           const surface::Spacing& h) {
  std::vector<std::pair<int, int>> edges;
  edges.reserve(cells.size() * (N == 4 ? 6 : 3));
  for (const auto& c : cells)
    for (std::size_t i = 0; i < N; ++i)
      for (std::size_t j = i + 1; j < N; ++j) edges.emplace_back(std::min(c[i], c[j]), std::max(c[i], c[j]));
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  EdgeLengthStats s;
  s.edges = edges.size();
  if (edges.empty()) return s;
  s.min = std::numeric_limits<double>::infinity();
  double sum = 0;
  for (auto [a, b] : edges) {
    const double l = (x[b] - x[a]).norm() / h(0.5 * (x[a] + x[b]));
    s.min = std::min(s.min, l);
    s.max = std::max(s.max, l);
    sum += l;
  }
  s.mean = sum / static_cast<double>(edges.size());
  return s;
}

}  // namespace

EdgeLengthStats normalized_edge_lengths(const std::vector<Vec3>& nodes,
                                        const std::vector<std::array<int, 4>>& tets,
                                        const surface::Spacing& h) {
  return edge_stats(nodes, tets, h);
}

EdgeLengthStats normalized_edge_lengths(const std::vector<Vec3>& nodes,
                                        const std::vector<std::array<int, 3>>& triangles,
                                        const surface::Spacing& h) {
  return edge_stats(nodes, triangles, h);
}

TetQuality tet_quality(const std::vector<Vec3>& x, const std::vector<std::array<int, 4>>& tets) {
  TetQuality q;
  if (tets.empty()) return q;
  q.min_dihedral_deg = 180;
  q.min_volume = std::numeric_limits<double>::infinity();
  static constexpr int kFaces[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  for (const auto& t : tets) {
    const Vec3 p[4] = {x[t[0]], x[t[1]], x[t[2]], x[t[3]]};
    const double vol = (p[1] - p[0]).dot((p[2] - p[0]).cross(p[3] - p[0])) / 6.0;
    q.min_volume = std::min(q.min_volume, vol);
    Vec3 n[4];  // outward face normals
    for (int f = 0; f < 4; ++f) {
      const Vec3& a = p[kFaces[f][0]];
      n[f] = (p[kFaces[f][1]] - a).cross(p[kFaces[f][2]] - a).normalized();
    }
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) {
        const double ang = 180.0 - std::acos(std::clamp(n[i].dot(n[j]), -1.0, 1.0)) * 180.0 / std::numbers::pi;
        q.min_dihedral_deg = std::min(q.min_dihedral_deg, ang);
        q.max_dihedral_deg = std::max(q.max_dihedral_deg, ang);
      }
    // Circumradius from the standard formula |a^2 (b x c) + b^2 (c x a) + c^2 (a x b)| / (12 V).
    const Vec3 a = p[1] - p[0], b = p[2] - p[0], c = p[3] - p[0];
    const double R = (a.squaredNorm() * b.cross(c) + b.squaredNorm() * c.cross(a) + c.squaredNorm() * a.cross(b)).norm() /
                     (12.0 * std::abs(vol));
    double lmin = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) lmin = std::min(lmin, (p[j] - p[i]).norm());
    q.max_radius_edge = std::max(q.max_radius_edge, R / lmin);
  }
  return q;
}

double straight_volume(const std::vector<Vec3>& x, const std::vector<std::array<int, 4>>& tets) {
  double v = 0;
  for (const auto& t : tets) v += (x[t[1]] - x[t[0]]).dot((x[t[2]] - x[t[0]]).cross(x[t[3]] - x[t[0]])) / 6.0;
  return v;
}

}  // namespace nefem::volume
