// nefem — the figures that describe a mesh (DESIGN.md §5).
//
// Normalised edge length of a mesh edge (a, b): |x_b - x_a| / h((x_a + x_b)/2).
// Dihedral angles are those of the straight tets; radius-edge ratio = circumradius / shortest
// edge (sqrt(6)/4 ~ 0.612 for the regular tet).
#pragma once

#include <array>
#include <vector>

#include "core/vec.hpp"
#include "mesh/surface/spacing.hpp"

namespace nefem::volume {

struct EdgeLengthStats {
  double min = 0, max = 0, mean = 0;
  std::size_t edges = 0;
};

struct TetQuality {
  double min_dihedral_deg = 0, max_dihedral_deg = 0;
  double max_radius_edge = 0;
  double min_volume = 0;  ///< smallest signed straight volume (> 0 for a valid mesh)
};

/// Over the unique edges of the tets (or of the triangles, for a surface mesh).
EdgeLengthStats normalized_edge_lengths(const std::vector<Vec3>& nodes,
                                        const std::vector<std::array<int, 4>>& tets,
                                        const surface::Spacing& h);
EdgeLengthStats normalized_edge_lengths(const std::vector<Vec3>& nodes,
                                        const std::vector<std::array<int, 3>>& triangles,
                                        const surface::Spacing& h);

TetQuality tet_quality(const std::vector<Vec3>& nodes, const std::vector<std::array<int, 4>>& tets);

/// Sum of the straight tets' volumes.
double straight_volume(const std::vector<Vec3>& nodes, const std::vector<std::array<int, 4>>& tets);

}  // namespace nefem::volume
