#include "quadrature/refine.hpp"

#include "mesh/volume/plc_check.hpp"

#include <algorithm>
#include <set>
#include <utility>

namespace nefem::quad {

namespace {

// Centred at the vertex centroid c, size factor * h(c), radius the longest edge, ratio 2.
template <std::size_t N>
surface::PointSource source_over(const std::vector<Vec3>& x, const std::array<int, N>& v,
                                 const surface::Spacing& h, double factor = 0.5) {
  Vec3 c = Vec3::Zero();
  double lmax = 0;
  for (std::size_t i = 0; i < N; ++i) {
    c += x[v[i]] / double(N);
    for (std::size_t k = i + 1; k < N; ++k) lmax = std::max(lmax, (x[v[i]] - x[v[k]]).norm());
  }
  return surface::PointSource{c, factor * h(c), lmax, 2.0};
}

}  // namespace

std::vector<surface::PointSource> sources_at_invalid_tets(const volume::VolumeMesh& mesh,
                                                          const ElementRules& rules,
                                                          const surface::Spacing& h,
                                                          double factor) {
  const auto& x = mesh.boundary.nodes;
  std::vector<surface::PointSource> sources;
  for (int t = 0; t < rules.num_tets(); ++t)
    if (!rules.valid(t)) sources.push_back(source_over(x, mesh.tets[t], h, factor));
  return sources;
}

std::vector<surface::PointSource> sources_at_tets(const volume::VolumeMesh& mesh,
                                                  const std::vector<int>& tets,
                                                  const surface::Spacing& h, double factor) {
  std::vector<surface::PointSource> sources;
  for (int t : tets) sources.push_back(source_over(mesh.boundary.nodes, mesh.tets[t], h, factor));
  return sources;
}

std::vector<surface::PointSource> sources_at_crossing_triangles(const surface::BoundaryMesh& b,
                                                                const surface::Spacing& h,
                                                                std::size_t limit) {
  std::vector<std::array<int, 3>> tris;
  tris.reserve(b.faces.size());
  for (const auto& f : b.faces) tris.push_back(f.nodes);
  const volume::PlcReport r = volume::check_plc(b.nodes, tris, limit);
  std::set<int> crossing;  // sorted and unique: a triangle in several pairs gets one source
  for (const auto& [i, j] : r.intersections) crossing.insert({i, j});
  std::vector<surface::PointSource> sources;
  for (int t : crossing) sources.push_back(source_over(b.nodes, tris[t], h));
  return sources;
}

int split_invalid_tets(const cad::Model& model, volume::VolumeMesh& mesh,
                       std::unique_ptr<ElementRules>& rules, int rounds) {
  int split = 0;
  for (int round = 0; round < rounds && rules->validity().invalid_tets > 0; ++round) {
    const auto& x = mesh.boundary.nodes;
    std::set<std::pair<int, int>> edges;  // sorted: the splits do not depend on the tet order
    for (int t = 0; t < rules->num_tets(); ++t) {
      if (rules->valid(t)) continue;
      const auto& v = mesh.tets[t];
      std::pair<int, int> best{-1, -1};
      double longest = 0;
      for (int i = 0; i < 4; ++i)
        for (int k = i + 1; k < 4; ++k) {
          const double l = (x[v[i]] - x[v[k]]).norm();
          if (l > longest && !volume::is_boundary_edge(mesh, v[i], v[k]))
            longest = l, best = surface::edge_key(v[i], v[k]);
        }
      if (best.first >= 0) edges.insert(best);
    }
    if (edges.empty()) break;
    const int invalid = rules->validity().invalid_tets;
    const volume::VolumeMesh before = mesh;
    // The tets away from the splits keep their results.
    int made = 0;
    rebuild_rules(model, mesh, rules, [&] {
      for (const auto& [a, b] : edges) made += volume::split_interior_edge(mesh, a, b) >= 0 ? 1 : 0;
    });
    if (rules->validity().invalid_tets < invalid) {
      split += made;
      continue;
    }
    // Splitting does not help these tets (a tet whose only boundary contact is a curved edge
    // keeps it in both halves, each thinner): the round is undone.
    rebuild_rules(model, mesh, rules, [&] { mesh = before; });
    break;
  }
  return split;
}

}  // namespace nefem::quad
