#include "quadrature/curved_mesh.hpp"

#include "quadrature/refine.hpp"

namespace nefem::quad {

CurvedStandardMesh curved_standard_mesh(const cad::Model& model, surface::Spacing& h,
                                        const surface::GmshOptions& options, int max_passes,
                                        int split_rounds) {
  CurvedStandardMesh out;
  for (int pass = 0;; ++pass) {
    surface::StandardMesh sm = surface::gmsh_mesh(model, h, options);
    out.gmsh_seconds = sm.seconds;
    out.rules.reset();  // it points into the mesh it replaces
    out.mesh = std::make_unique<volume::VolumeMesh>(
        volume::VolumeMesh{std::move(sm.boundary), std::move(sm.tets)});
    out.rules = std::make_unique<ElementRules>(model, *out.mesh);
    options.cancel.check("the element rules");
    out.passes = pass;
    out.mended = mend_invalid_tets(model, *out.mesh, out.rules);
    out.split_edges = split_invalid_tets(model, *out.mesh, out.rules, split_rounds);
    if (out.rules->validity().invalid_tets == 0 || pass >= max_passes) return out;
    const std::vector<surface::PointSource> sources =
        sources_at_invalid_tets(*out.mesh, *out.rules, h);
    h.add(sources);
    out.refined_tets += static_cast<int>(sources.size());
  }
}

}  // namespace nefem::quad
