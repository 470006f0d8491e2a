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
  Straight,   ///< no boundary face or edge: a standard rule
  FaceCone,   ///< one boundary face, no curved edge at the opposite vertex: cones from it
  Split,      ///< anything else curved: four cones from an interior point
};

const char* to_string(TetKind k);

struct VolumeMesh {
  surface::BoundaryMesh boundary;
  std::vector<std::array<int, 4>> tets;
};

}  // namespace nefem::volume
