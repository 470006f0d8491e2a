// nefem — short edges at free nodes lengthened by moving the nodes, under the element rules.
//
// A free node is one inside the volume (NodeOn::Volume: a layer top or a TetGen node); boundary
// nodes never move, so the boundary, its cells and the domain are unchanged. The normalised
// length of an edge (v, w) is |x_v - x_w| / h((x_v + x_w) / 2), and a free node's figure is
//   f(v) = min over its edges (v, w) of that length.
// Each round takes the free nodes with f(v) < target, shortest first (ties by id), no two in one
// tet, and moves each one away from its short edges:
//   g = sum over edges with l_w < target of (target - l_w) (x_v - x_w) / |x_v - x_w|,
//   p = x_v + alpha (target - f(v)) h(x_v) d,  alpha = 1, 1/2, 1/4, 1/8,
// with d = g / |g|, or (g / |g| + 0.7 e) normalised for e = +-e1, +-e2 (an orthonormal pair
// across g): of these 20 points, the one with the largest f among those with
//   - every tet of the star positively oriented (the exact predicate of plc_check.hpp);
//   - f at p above f(v) (strictly);
//   - the star's worst mean ratio (improve.hpp) at least min(its old worst, min_quality).
// The rules are then rebuilt on the moved mesh (ElementRulesCache: only the moved stars' tets are
// computed again), and a node whose star holds a tet that is now invalid, or whose rule at
// weight_order has a non-positive weight, goes back where it was; its later rounds try steps 4
// times shorter, 16 times after a second undo, 64 after a third, and then it stays. So a valid mesh
// stays valid, with every tet's rule at weight_order positive: this runs only on a mesh that is
// valid and whose rules at weight_order are positive (as nefem_mesh's last pass is). Deterministic:
// the same mesh gives the same result, for any thread count.
#pragma once

#include <functional>
#include <memory>

#include "mesh/cad/model.hpp"
#include "mesh/volume/volume_mesh.hpp"
#include "quadrature/element_rules.hpp"

namespace nefem::quad {

struct RelaxOptions {
  bool enabled = true;
  /// Lengthen edges at free nodes shorter than this times h (0.55 before the collapses of
  /// collapse.hpp followed the moves: the blunt wing in box:5 then stopped at 0.55 h, 0.598 now).
  double target = 0.62;
  int rounds = 12;           ///< rounds of moves (each rebuilds the rules once or twice)
  double min_quality = 0.1;  ///< the star's worst mean ratio may fall to this, no lower
  int weight_order = 20;     ///< every moved star's curved tets keep positive weights here
};

struct RelaxReport {
  int moved = 0;                 ///< node moves kept, over all rounds
  int undone = 0;                ///< moves undone (a tet of the star invalid or with a weight <= 0)
  double before = 0, after = 0;  ///< smallest f over the free nodes (1 when none is short)
};

/// Moves the free nodes of `mesh` as above; `rules` must be valid on `mesh` and is rebuilt on
/// the result. `h` is the wanted edge length at a point.
RelaxReport relax_short_edges(const cad::Model& model, volume::VolumeMesh& mesh,
                              std::unique_ptr<ElementRules>& rules,
                              const std::function<double(const Vec3&)>& h,
                              const RelaxOptions& options = {});

}  // namespace nefem::quad
