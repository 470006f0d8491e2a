// nefem — short edges at free nodes of a valid NEFEM mesh collapsed, under the element rules.
//
// A free node is one inside the volume (NodeOn::Volume: a layer top or a TetGen node). Where the
// spacing grows fast (a line source of slope |grad h| = s), an edge along grad h from a node of
// size h0 has normalised length l / (h0 + s l / 2) < 2 / s for every l: no move of its ends
// lengthens it past that (relax.hpp), only taking a node away does. So where an edge (a, b) has a
// free end and |x_b - x_a| / h((x_a + x_b) / 2) < min_edge, a free end r of it is collapsed into a
// neighbour s (the other end, or any other node of r's star): r goes, the tets on (s, r) go, and
// r's other tets take s (volume::plan_collapse: the link condition). s stays where it is when it
// is not free, else it goes to the midpoint, to x_s or to x_r, the first that passes:
//   - every new tet positively oriented (the exact predicate of plc_check.hpp);
//   - the new star's edges below min_edge better than the two old stars': at the first place
//     where their ascending lists differ, longer, or none left;
//   - its worst mean ratio at least min(the old stars' worst, min_quality).
// Of the collapses that pass, the one with the better short edges, then the better worst ratio.
// Boundary nodes never move and every boundary face keeps a tet (r's star is a ball inside the
// domain), so the domain and its cells are unchanged. One round takes the short edges shortest
// first (ties by ids), no two collapses touching one tet; the rules are then rebuilt once
// (ElementRulesCache: only the changed tets are computed), and a collapse whose new star holds a
// tet that is invalid, or whose rule at weight_order has a non-positive weight, is undone (the
// mesh exactly as before it) and not tried again. The removed nodes' ids are closed up at the end,
// the others keeping their order. So a valid mesh stays valid with positive weights at
// weight_order, and the result is deterministic for any thread count.
#pragma once

#include <functional>
#include <memory>

#include "mesh/cad/model.hpp"
#include "mesh/volume/volume_mesh.hpp"
#include "quadrature/element_rules.hpp"

namespace nefem::quad {

struct FreeCollapseOptions {
  bool enabled = true;
  double min_edge = 0.6;     ///< collapse edges at a free node shorter than this times h
  int rounds = 4;            ///< rounds (each rebuilds the rules once or twice)
  double min_quality = 0.1;  ///< the new star's worst mean ratio may fall to this, no lower
  int weight_order = 20;     ///< the new stars' curved tets keep positive weights here
};

struct FreeCollapseReport {
  int collapsed = 0;             ///< free nodes removed, over all rounds
  int undone = 0;                ///< collapses undone (a new tet invalid or with a weight <= 0)
  double before = 1, after = 1;  ///< smallest normalised edge at a free node (1 when none)
};

/// Collapses the short edges at free nodes of `mesh` as above; `rules` must be valid on `mesh`
/// and is rebuilt on the result. `h` is the wanted edge length at a point. Tet and free-node ids
/// change when anything is collapsed.
FreeCollapseReport collapse_free_edges(const cad::Model& model, volume::VolumeMesh& mesh,
                                       std::unique_ptr<ElementRules>& rules,
                                       const std::function<double(const Vec3&)>& h,
                                       const FreeCollapseOptions& options = {});

}  // namespace nefem::quad
