#include "quadrature/curved_mesh.hpp"

#include <algorithm>

namespace nefem::quad {

CurvedStandardMesh curved_standard_mesh(const cad::Model& model, surface::Spacing& h,
                                        const surface::GmshOptions& options, int max_passes) {
  CurvedStandardMesh out;
  for (int pass = 0;; ++pass) {
    surface::StandardMesh sm = surface::gmsh_mesh(model, h, options);
    out.gmsh_seconds = sm.seconds;
    out.rules.reset();  // it points into the mesh it replaces
    out.mesh = std::make_unique<volume::VolumeMesh>(volume::VolumeMesh{std::move(sm.boundary), std::move(sm.tets)});
    out.rules = std::make_unique<ElementRules>(model, *out.mesh);
    out.passes = pass;
    if (out.rules->validity().invalid_tets == 0 || pass >= max_passes) return out;
    const auto& x = out.mesh->boundary.nodes;
    std::vector<surface::PointSource> sources;
    for (int t = 0; t < out.rules->num_tets(); ++t) {
      if (out.rules->valid(t)) continue;
      const auto& v = out.mesh->tets[t];
      Vec3 c = Vec3::Zero();
      double lmax = 0;
      for (int i = 0; i < 4; ++i) {
        c += x[v[i]] / 4.0;
        for (int k = i + 1; k < 4; ++k) lmax = std::max(lmax, (x[v[i]] - x[v[k]]).norm());
      }
      sources.push_back(surface::PointSource{c, 0.5 * h(c), lmax, 2.0});
    }
    for (const auto& s : sources) h.add(s);
    out.refined_tets += static_cast<int>(sources.size());
  }
}

}  // namespace nefem::quad
