// nefem — the interior mesh after TetGen: short edges at free nodes collapsed.
//
// TetGen's Steiner points (the free nodes, ids >= first_free) can come closer than the spacing
// asks: its quality bound is on the radius-edge ratio, not on the edge length against h(x). An
// edge (a, b), a < b, with b free and |x_b - x_a| < min_edge h(m), m = (x_a + x_b) / 2, is
// collapsed (b goes, the tets on (a, b) go, b's other tets take a): into a where a is fixed,
// else with a moved to m, or else to x_a or to x_b (the first that passes), when
//   - the link condition holds, Lk(a) ∩ Lk(b) = Lk(ab): a vertex, edge or triangle seen from
//     both a and b is seen from the edge (a, b), so the new star of m is still a ball;
//   - every tet of the new star is positively oriented (the exact predicate of plc_check.hpp):
//     m sees each face of the star's boundary, so the cones from m tile the old star;
//   - the new star's shortest edge against h is longer than the old star's, and its worst tet
//     quality (the mean ratio 12 (3V)^(2/3) / sum l^2, 1 for the regular tet) is at least the
//     smaller of the old worst and min_quality.
// Edges are taken shortest first (ties by node ids), over at most `rounds` sweeps. Fixed nodes
// never move and a face of fixed nodes is never removed, so the boundary and the region meshed
// are unchanged. The free nodes that remain keep their order (renumbered down to close the gaps),
// so the result is deterministic. Tets stay positively oriented.
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <vector>

#include "core/vec.hpp"

namespace nefem::volume {

struct CollapseOptions {
  bool enabled = true;
  double min_edge = 0.5;     ///< collapse edges at a free node shorter than this times h
  double min_quality = 0.2;  ///< the new star's worst mean ratio may fall to this, no lower
  int rounds = 3;            ///< sweeps over the short edges
};

struct CollapseReport {
  int collapsed = 0;   ///< edges collapsed (free nodes removed)
  int candidates = 0;  ///< short edges at a free node found in the first sweep
};

/// Collapses the short edges at free nodes of a positively oriented tet mesh in place (see above).
/// `h` is the wanted edge length at a point. `h_slope`, when >= 0, is a Lipschitz bound of h
/// (Spacing::max_slope): the sweeps then skip, by the sizes at their ends, the edges that cannot
/// be short, and evaluate h at the midpoints of the others only. The result is the same.
CollapseReport collapse_short_edges(std::vector<Vec3>& nodes, std::vector<std::array<int, 4>>& tets,
                                    int first_free, const std::function<double(const Vec3&)>& h,
                                    const CollapseOptions& options = {}, double h_slope = -1);

/// The collapse of the edge (a, b) into a, from the stars of a and b (ids into `tets`, ascending,
/// every tet alive): the tets holding both go, b's other tets take a. nullopt unless some tet of
/// a's star holds b and the link condition above holds. Positions are not looked at: the
/// caller tests the orientation and the quality of `after` with a where it goes.
struct EdgeCollapse {
  std::vector<int> gone;                   ///< the tets holding a and b
  std::vector<int> changed;                ///< b's tets without a (b becomes a), ascending
  std::vector<std::array<int, 4>> before;  ///< the two stars' tets (a's, then b's without a)
  std::vector<std::array<int, 4>> after;   ///< a's tets without b, then `changed` renamed
};
std::optional<EdgeCollapse> plan_collapse(const std::vector<std::array<int, 4>>& tets, int a, int b,
                                          const std::vector<int>& star_a,
                                          const std::vector<int>& star_b);

/// The mean ratio of a tet, 12 (3 |V|)^(2/3) / sum of its six squared edge lengths, signed as V:
/// 1 for the regular tet, 0 for a flat one.
double mean_ratio(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

}  // namespace nefem::volume
