#include "quadrature/refine.hpp"

#include <algorithm>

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

}  // namespace nefem::quad
