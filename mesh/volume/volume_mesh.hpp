// nefem — a tetrahedral mesh with its exact boundary (DESIGN.md §3).
//
// Nodes are shared with the boundary mesh: boundary.nodes holds every node of the mesh, and
// boundary.classes says which lie on the B-rep. Tets are positively oriented:
// (x1-x0) . ((x2-x0) x (x3-x0)) > 0.
#pragma once

#include <array>
#include <vector>

#include "mesh/surface/boundary_mesh.hpp"

namespace nefem::volume {

/// How a tet's geometry is built (DESIGN.md §3, "Curved tetrahedron").
enum class TetKind {
  Straight,  ///< no boundary face or edge: a standard rule
  FaceCone,  ///< one boundary face, no curved edge at the opposite vertex: cones from it
  Split,     ///< anything else curved: four cones from an interior point
};

const char* to_string(TetKind k);

struct VolumeMesh {
  surface::BoundaryMesh boundary;
  std::vector<std::array<int, 4>> tets;
};

/// Whether (a, b) is an edge of the boundary mesh: a boundary edge, a traversing chain, or a side
/// of a boundary face.
bool is_boundary_edge(const VolumeMesh& mesh, int a, int b);

/// Splits the mesh edge (a, b), which must not be a boundary edge, at its midpoint
/// m = (x_a + x_b) / 2: m is appended as an interior node, and every tet (.., a, .., b, ..) is
/// replaced by (.., m, .., b, ..) (in place) and (.., a, .., m, ..) (appended). Each half keeps
/// the orientation, with half the straight volume: det is affine in each vertex, and the vertex
/// swapped for m leaves the other end in the tet. Boundary faces and edges are unchanged, so the
/// meshed domain is too; only interior faces through (a, b) are cut in two. Returns m's id, or
/// -1 (nothing changed) if no tet holds the edge. Throws Error(BadInput) on a boundary edge or
/// a node id out of range.
int split_interior_edge(VolumeMesh& mesh, int a, int b);

}  // namespace nefem::volume
