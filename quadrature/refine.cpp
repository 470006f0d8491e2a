#include "quadrature/refine.hpp"

#include <algorithm>
#include <set>
#include <utility>

namespace nefem::quad {

std::vector<surface::PointSource> sources_at_invalid_tets(const volume::VolumeMesh& mesh,
                                                          const ElementRules& rules,
                                                          const surface::Spacing& h) {
  const auto& x = mesh.boundary.nodes;
  std::vector<surface::PointSource> sources;
  for (int t = 0; t < rules.num_tets(); ++t) {
    if (rules.valid(t)) continue;
    const auto& v = mesh.tets[t];
    Vec3 c = Vec3::Zero();
    double lmax = 0;
    for (int i = 0; i < 4; ++i) {
      c += x[v[i]] / 4.0;
      for (int k = i + 1; k < 4; ++k) lmax = std::max(lmax, (x[v[i]] - x[v[k]]).norm());
    }
    sources.push_back(surface::PointSource{c, 0.5 * h(c), lmax, 2.0});
  }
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
    rules.reset();  // it points into the mesh being changed
    for (const auto& [a, b] : edges) split += volume::split_interior_edge(mesh, a, b) >= 0 ? 1 : 0;
    rules = std::make_unique<ElementRules>(model, mesh);
    if (rules->validity().invalid_tets >= invalid) break;  // splitting does not help these tets
  }
  return split;
}

}  // namespace nefem::quad
