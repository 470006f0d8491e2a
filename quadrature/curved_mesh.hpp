// nefem — a standard (Gmsh) mesh made valid for exact-geometry quadrature.
//
// Every tet touching the boundary must have a cone decomposition with positive Jacobian
// (element_rules.hpp). Where a tet has none, three remedies are tried, the cheap ones first:
//   0. Local mending (refine.hpp, mend_invalid_tets): the shell of a curved edge of an
//      invalid tet replaced by the star from a new interior node that sees the edge's boundary
//      faces, or one of its interior edges removed, where every new tet is valid.
//   1. Interior edge splits (up to `split_rounds` rounds, no remeshing): each invalid tet's
//      longest edge that is not a boundary edge is split at its midpoint
//      (volume::split_interior_edge), and the rules are rebuilt. This takes Gmsh's slivers whose
//      four nodes lie on a curved face: the halves of such a tet each hold at most one of its
//      boundary faces, seen from the new interior node. It is what makes a cone's apex work, where
//      the surface is singular (S_u = 0) and self-similar, so that no spacing resolves it: a ring
//      of nodes at distance d from the apex has about 2 pi d sin(alpha) / h of them, and the ring
//      next to the apex always has two or three (docs/RESULTS.md, cone.brep).
//   2. Remeshing (up to `max_passes` more Gmsh meshings): the spacing is halved around each tet
//      still invalid, a point source at its centroid with radius its longest edge and ratio 2,
//      the size read from h as it was before the pass, so a pass halves h at most once locally.
#pragma once

#include <memory>

#include "mesh/cad/model.hpp"
#include "mesh/surface/standard_mesh.hpp"
#include "mesh/volume/volume_mesh.hpp"
#include "quadrature/element_rules.hpp"
#include "quadrature/refine.hpp"

namespace nefem::quad {

struct CurvedStandardMesh {
  std::unique_ptr<volume::VolumeMesh> mesh;  ///< a stable address: `rules` points into it
  std::unique_ptr<ElementRules> rules;
  int refined_tets = 0;     ///< point sources added over all passes
  int passes = 0;           ///< meshings after the first
  int split_edges = 0;      ///< interior edges split, in the last meshing
  int mended = 0;           ///< stars and edge removals kept, in the last meshing
  double gmsh_seconds = 0;  ///< Gmsh's time in the last meshing
};

/// The last attempt is returned whether or not it is valid: check rules->validity().
CurvedStandardMesh curved_standard_mesh(const cad::Model& model, surface::Spacing& h,
                                        const surface::GmshOptions& options = {},
                                        int max_passes = 3, int split_rounds = 4);

}  // namespace nefem::quad
