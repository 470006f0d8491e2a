// nefem — a standard (FEM) mesh of a B-rep: every CAD curve is followed by mesh edges, every
// triangle lies in one CAD face. Made by Gmsh (gmsh_mesher.hpp); it is the paper's FEM
// baseline and the starting point of the NEFEM remesher.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/cancel.hpp"
#include "mesh/cad/model.hpp"
#include "mesh/surface/boundary_mesh.hpp"
#include "mesh/surface/spacing.hpp"

namespace nefem::surface {

/// Raw classified elements, before the boundary is turned into cells.
struct RawSurface {
  std::vector<Vec3> nodes;
  std::vector<NodeClass> classes;
  struct Triangle {
    std::array<int, 3> v;
    int face;
  };
  struct Segment {
    std::array<int, 2> v;
    int edge;
  };
  std::vector<Triangle> triangles;
  std::vector<Segment> segments;
  std::vector<std::array<int, 4>> tets;  ///< empty for a surface mesh
};

struct StandardMesh {
  BoundaryMesh boundary;
  std::vector<std::array<int, 4>> tets;  ///< positively oriented; empty for a surface mesh
  double seconds = 0;                    ///< Gmsh's meshing time
};

struct GmshOptions {
  int dim = 3;          ///< 2: surface mesh only; 3: also tets
  int algorithm2d = 6;  ///< Gmsh Mesh.Algorithm (6 = Frontal-Delaunay)
  int algorithm3d = 1;  ///< Gmsh Mesh.Algorithm3D (1 = Delaunay)
  int optimize = 1;     ///< Gmsh Mesh.Optimize
  /// Checked before and after Gmsh's meshing (it cannot be stopped from inside).
  CancelToken cancel{};
};

/// Meshes `model` with Gmsh on its own OpenCASCADE shape, with h(x) as the size field, and
/// classifies every node on the B-rep. The map from Gmsh's entities to the model's faces,
/// edges and vertices is built by geometry and checked; a break throws MeshingFailure.
/// A surface mesh (dim 2) has every triangle run the same way in its face's (u,v) as the other
/// triangles of that face: Gmsh's triangles valid in 3D but inverted in (u,v) (a long side near a
/// pole) are mended by a flip, and one that no flip mends throws MeshingFailure.
RawSurface gmsh_mesh_raw(const cad::Model& model, const Spacing& h,
                         const GmshOptions& options = {});

/// Turns classified triangles into boundary faces with their cells (one cell per triangle, two
/// at a pole), oriented outward, and records the canonical curve of every boundary mesh edge.
BoundaryMesh build_boundary(const cad::Model& model, const RawSurface& raw);

/// gmsh_mesh_raw + build_boundary + positively oriented tets.
StandardMesh gmsh_mesh(const cad::Model& model, const Spacing& h, const GmshOptions& options = {});

}  // namespace nefem::surface
