// nefem — checks of a straight closed surface before it is meshed inside (CGAL).
//
// A PLC for TetGen must be a closed, oriented, 2-manifold triangle surface with no two triangles
// intersecting except at their shared vertices or edges. The test is exact (CGAL's
// Polygon_mesh_processing::self_intersections on the Epick kernel: exact predicates).
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "core/vec.hpp"

namespace nefem::volume {

struct PlcReport {
  bool manifold = true;   ///< closed, oriented, each edge in two triangles
  std::string problem;    ///< the first non-manifold triangle, or empty
  int bad_triangle = -1;  ///< a triangle at that problem
  std::vector<std::pair<int, int>>
      intersections;  ///< intersecting triangle pairs (at most `limit`)
  bool valid() const { return manifold && intersections.empty(); }
};

/// The exact sign (+1, 0, -1) of (b-a) x (c-a) . (d-a): +1 when (a, b, c, d) is a positively
/// oriented tet, i.e. d lies on the side of (a, b, c) its normal (b-a) x (c-a) points to.
int orientation(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

/// Triangle indices in the report are those of `triangles`.
PlcReport check_plc(const std::vector<Vec3>& nodes,
                    const std::vector<std::array<int, 3>>& triangles, std::size_t limit = 16);

}  // namespace nefem::volume
