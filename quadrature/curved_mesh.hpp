// nefem — a standard (Gmsh) mesh made valid for exact-geometry quadrature.
//
// Every tet touching the boundary must have a cone decomposition with positive Jacobian
// (element_rules.hpp). Where a tet has none (too coarse for the curvature), the spacing is
// halved around it — a point source at its centroid with radius its longest edge and ratio 2,
// the size read from h as it was before the pass, so a pass halves h at most once locally —
// and the model is meshed again, at most `max_passes` times.
#pragma once

#include <memory>

#include "mesh/cad/model.hpp"
#include "mesh/surface/standard_mesh.hpp"
#include "mesh/volume/volume_mesh.hpp"
#include "quadrature/element_rules.hpp"

namespace nefem::quad {

struct CurvedStandardMesh {
  std::unique_ptr<volume::VolumeMesh> mesh;  ///< a stable address: `rules` points into it
  std::unique_ptr<ElementRules> rules;
  int refined_tets = 0;                      ///< point sources added over all passes
  int passes = 0;                            ///< meshings after the first
  double gmsh_seconds = 0;                   ///< Gmsh's time in the last meshing
};

/// The last attempt is returned whether or not it is valid: check rules->validity().
CurvedStandardMesh curved_standard_mesh(const cad::Model& model, surface::Spacing& h,
                                        const surface::GmshOptions& options = {}, int max_passes = 3);

}  // namespace nefem::quad
