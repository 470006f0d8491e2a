// nefem — what the pictures of a .nefem.h5 file show (`nefem render`; after the paper's
// Figures 13, 16 and 19), as Panels for the VTK adapter (vtk_render.hpp). No VTK here.
//
// The body. In a farfield domain (the file's spacing records a farfield) the outer boundary
// would hide the body, so the pictures leave out every CAD face with a node on the domain's
// bounding box, and the volume views keep the tets whose centroid lies in the body's box grown
// by half its extent on each side. Otherwise every face and tet is the body's.
//
// CAD curves are sampled from the B-rep embedded in the file (every non-degenerate edge of a
// body face: 2 points on a straight edge, 129 otherwise). GS-points are the sub-nodes of the
// integration cells that are not nodes of their boundary face (GS-points and swallowed CAD
// vertices, DESIGN.md §3), evaluated as S_f(u,v) on their cell's face.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "core/vec.hpp"
#include "mesh/io/nefem_file.hpp"
#include "mesh/io/vtk_render.hpp"

namespace nefem::cad {
class Model;
}

namespace nefem::io {

class MeshViews {
 public:
  /// `model` is load_model(file, ...): the B-rep embedded in `file`. Both must outlive this.
  MeshViews(const NefemFile& file, const cad::Model& model);

  /// The boundary mesh of the body: triangles by CAD face or, when the mesh has traversing
  /// faces (cells on two or more CAD faces), traversing (orange) against ordinary (light blue);
  /// CAD curves in black, GS-points in red.
  Panel surface() const;
  /// The volume mesh near the body, crinkle-clipped by the plane y = (body centre): straight
  /// tets grey, curved tets orange (cones from one face) and red (split at an interior point).
  Panel clip() const;
  /// The curved (NEFEM layer) tets in green, crinkle-clipped by x = (body centre), over the
  /// body's surface mesh on the other side of that plane, with the CAD curves.
  Panel layer() const;
  /// Another surface mesh of the same model (Gmsh's standard one, say): `faces[i]` is the
  /// CAD face (this model's numbering) of `triangles[i]`. By CAD face, with the CAD curves.
  Panel standard_surface(const std::vector<Vec3>& nodes,
                         const std::vector<std::array<int, 3>>& triangles,
                         const std::vector<int>& faces) const;

  bool farfield() const { return farfield_; }
  /// The body's CAD faces, sorted.
  std::vector<int> body_faces() const;
  std::size_t body_triangles() const { return body_tris_.size(); }
  std::size_t traversing_faces() const { return traversing_; }
  std::size_t gs_points() const { return gs_points_.size(); }

 private:
  std::vector<std::vector<Vec3>> cad_curves() const;
  bool in_region(const std::array<int, 4>& tet) const;

  const NefemFile& file_;
  const cad::Model& model_;
  bool farfield_ = false;
  std::vector<bool> body_face_;         ///< per CAD face
  std::vector<std::size_t> body_tris_;  ///< boundary faces on the body
  std::vector<bool> outer_node_;        ///< node on a farfield face
  Box3 body_box_, region_;
  std::size_t traversing_ = 0;
  std::vector<Vec3> gs_points_;
};

}  // namespace nefem::io
