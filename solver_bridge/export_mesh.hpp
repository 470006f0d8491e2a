// nefem — fills the deal.II bridge's plain Mesh (solver_bridge/bridge.hpp) from a NEFEM mesh.
//
// This is the C++20 half of the bridge: it lives in libnefem and sees nefem's types; the deal.II
// half (libnefem_dealii) sees only bridge.hpp.
//
// export_mesh(model, mesh, rules, order):
//   nodes, tets       as in the VolumeMesh (tets positively oriented);
//   curved, rules     per tet: curved when its kind is not Straight, and then its element rule
//                     of the order (physical points, positive weights; not cached in `rules`);
//   faces             one per (tet, local face) with a boundary face: the union of the face's
//                     cells' surface rules, with exact outward normals and the CAD face of
//                     every point; cad_face is the first cell's;
//   interior_faces    every interior face with a curved edge (rules.curved_edge): the edge blend
//                     of its curved edges (quad::BlendedTriangle, the geometry ElementRules gives
//                     the cells on both sides), with the reference rule ElementRules would use
//                     on it (CellRules::for_sides) and the unit normals of its map, out of
//                     the first tet (where the map folds over its straight triangle they point
//                     back: w n is the oriented area element X_xi x X_eta w_ref either way);
//   boundary_edges    every boundary mesh edge (mesh.boundary.edges) with a point of the B-rep
//                     at its middle (the P2 baseline's edge nodes): the closest point of its
//                     CAD face to the chord's midpoint, or the CAD edge's point at s = 1/2;
//   exact figures     the model's reference volume and area;
//   to_boundary       closest point on the face's CAD surfaces and the exact outward normal
//                     there: FaceGeometry::project seeded at each cell's (u,v) centroid and
//                     corners (then OCC's global search), keeping the nearest result that is a
//                     stationary point of the distance (x - S along the normal; Newton can stop
//                     at a pole of the parametrisation, where S_u = 0), its normal oriented as
//                     the cell's (past a pole S_u x S_v points inwards). It points into `model`,
//                     which must outlive the returned Mesh's use of it.
// Throws what ElementRules throws for an invalid tet (Error(MeshingFailure)), and
// Error(BadInput) when a boundary face is bounded by no tet.
#pragma once

#include "mesh/cad/model.hpp"
#include "mesh/volume/volume_mesh.hpp"
#include "quadrature/element_rules.hpp"
#include "solver_bridge/bridge.hpp"

namespace nefem::bridge {

Mesh export_mesh(const cad::Model& model, const volume::VolumeMesh& mesh,
                 const quad::ElementRules& rules, int order);

/// The quadrature order the bridge uses for FE degree p unless told otherwise: 2p + 2.
inline int default_order(int degree) {
  return 2 * degree + 2;
}

}  // namespace nefem::bridge
