// nefem — conformity of a tet mesh with its exact boundary.
//
// Conforming: every triangle of the tets is shared by two tets (interior) or is one boundary
// face (boundary), the boundary faces are exactly the triangles used once, and every boundary
// face is used by exactly one tet.
#pragma once

#include <string>

#include "mesh/volume/volume_mesh.hpp"

namespace nefem::volume {

struct ConformityReport {
  int interior_faces = 0;
  int boundary_faces = 0;
  int overused_faces = 0;         ///< triangles in three or more tets
  int unmatched_open_faces = 0;   ///< triangles in one tet that are not boundary faces
  int orphan_boundary_faces = 0;  ///< boundary faces that no tet uses
  std::string first_problem;      ///< names the first offending triangle
  bool conforming() const { return overused_faces == 0 && unmatched_open_faces == 0 && orphan_boundary_faces == 0; }
};

ConformityReport check_conformity(const VolumeMesh& mesh);

}  // namespace nefem::volume
