// nefem — limits of a meshing run: the element budget and the smallest spacing, checked before
// any meshing (from an estimate of the element count) and after it (on the real count).
//
// Estimate. A regular tetrahedron of edge h has volume h^3 / (6 sqrt 2) and an equilateral
// triangle of side h has area (sqrt 3 / 4) h^2, so a mesh that follows h(x) has about
//   tets      ~ kTetsPerH3 * integral over the domain of h^-3 dV,   kTetsPerH3 = 6 sqrt 2 ~ 8.49
//   triangles ~ kTrianglesPerH2 * integral over the boundary of h^-2 dA,
//                                                       kTrianglesPerH2 = 4 / sqrt 3 ~ 2.31.
// Delaunay meshers make fewer, flatter tets than the regular ones: Gmsh makes 0.57-0.86 of the
// tet figure on the models of tests/surface/test_limits.cpp (sphere, torus, a point source,
// plate_six_holes, screw), and 1.04-1.26 times the triangle figure. A run that refines (the
// respacing around invalid tets) can exceed it: plate-cylinders in a farfield box:10 at 0.4
// has 1.07 times the tet figure. Hence the second check, on the real count.
// The volume integral runs over an octree of the bounding box, each cell split while the
// spacing may vary in it by more than a factor 2 (a Lipschitz bound, Spacing::max_slope), and
// is scaled by the domain's share of the box (reference volume / box volume). The surface
// integral runs over a (u,v) lattice of each face kept inside its trimming, split the same way,
// scaled to the reference area. Both stop refining at a fixed number of cells, so the estimate
// costs well under a second and never depends on how small h is.
#pragma once

#include <cstddef>
#include <string>

#include "mesh/cad/model.hpp"
#include "mesh/surface/spacing.hpp"

namespace nefem::surface {

inline constexpr double kTetsPerH3 = 8.48528137423857;        ///< 6 sqrt 2
inline constexpr double kTrianglesPerH2 = 2.309401076758503;  ///< 4 / sqrt 3

struct MeshLimits {
  /// The most elements a run may make: tets for a volume mesh, triangles for a surface mesh.
  /// Default 5e7 (a few GB of memory and an hour of TetGen on one core); raise it for bigger
  /// runs.
  double max_elements = 5e7;
  /// The smallest spacing h(x) allowed, relative to the model size L (its bounding-box
  /// diagonal): the uniform size, the background size and each source's inner size. Below
  /// 1e-6 L (the model's own length tolerance is 1e-9 L) a mesh cannot be made in any memory.
  double min_size_rel = 1e-6;
};

struct ElementEstimate {
  double tets = 0;        ///< kTetsPerH3 * integral of h^-3 over the domain (0 for an open model)
  double triangles = 0;   ///< kTrianglesPerH2 * integral of h^-2 over the boundary
  double min_size = 0;    ///< Spacing::min_size()
  double model_size = 0;  ///< L, the bounding-box diagonal
  /// The figure the limit applies to.
  double elements(bool volume) const { return volume ? tets : triangles; }
};

ElementEstimate estimate_elements(const cad::Model& model, const Spacing& h);

/// Refuses a run (Error(BadUsage), naming the model, the spacing, the estimate and the remedy)
/// whose smallest spacing is below limits.min_size_rel * L, or whose estimate exceeds
/// limits.max_elements. `volume`: the run makes tets (else triangles). Returns the estimate.
ElementEstimate check_limits(const cad::Model& model, const Spacing& h, const MeshLimits& limits,
                             bool volume);

/// After meshing: Error(BadUsage) when `count` elements exceed limits.max_elements.
void check_element_count(const cad::Model& model, std::size_t count, const MeshLimits& limits,
                         bool volume);

}  // namespace nefem::surface
