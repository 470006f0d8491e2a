// nefem — local refinement of the spacing where a tet has no valid cone decomposition.
//
// One point source per invalid tet: centred at its vertex centroid c, size factor * h(c) (0.5
// unless asked), radius its longest edge, ratio 2. The size is read from h as it is before the
// sources are added, so a pass refines h at most once locally.
#pragma once

#include <memory>
#include <vector>

#include "mesh/cad/model.hpp"
#include "mesh/surface/spacing.hpp"
#include "mesh/volume/volume_mesh.hpp"
#include "quadrature/element_rules.hpp"

namespace nefem::quad {

std::vector<surface::PointSource> sources_at_invalid_tets(const volume::VolumeMesh& mesh,
                                                          const ElementRules& rules,
                                                          const surface::Spacing& h,
                                                          double factor = 0.5);

/// The same at the given tets, by their nodes (ids into `nodes`).
std::vector<surface::PointSource> sources_at_tets(const std::vector<Vec3>& nodes,
                                                  const std::vector<std::array<int, 4>>& tets,
                                                  const surface::Spacing& h, double factor = 0.5);

/// Line sources along the whole of every CAD edge that a curved boundary edge of one of `tets`
/// follows (an EdgeCurveSpec or a traversing chain's piece of kind CadEdge): the tets that fail at
/// a curved CAD edge sit along it, and a point source at each moves the next pass's failures to
/// the rest of the edge. The edge's curve is cut into n = ceil(length / size) chords (at most
/// max_segments) at uniform parameter steps, each a line source of size = factor * h(c) (the
/// smallest over the edge's tets, c their centroids, h as it is before the sources are added),
/// radius their longest edge, ratio 2. Tets by their nodes (ids into b.nodes). Sorted by CAD
/// edge; empty when no such edge.
std::vector<surface::LineSource> sources_along_cad_edges(
    const cad::Model& model, const surface::BoundaryMesh& b,
    const std::vector<std::array<int, 4>>& tets, const surface::Spacing& h, double factor = 0.5,
    int max_segments = 256);

/// The same, one source per triangle of the straight surface that crosses another one (exact
/// test, volume/plc_check.hpp; at most `limit` pairs): a coarse mesh of a thin feature, by Gmsh
/// or by the remesher, whose sides meet through the material. Empty when none cross.
std::vector<surface::PointSource> sources_at_crossing_triangles(const surface::BoundaryMesh& b,
                                                                const surface::Spacing& h,
                                                                std::size_t limit = 64);

/// Split rounds until every tet is valid, no invalid tet has an interior edge left, or a round
/// leaves as many invalid tets as before, which is then undone (mesh and rules as before it);
/// returns the number of edges split and kept. `rules` is rebuilt on `mesh` after each round,
/// taking the results of the tets the splits left (ElementRulesCache).
int split_invalid_tets(const cad::Model& model, volume::VolumeMesh& mesh,
                       std::unique_ptr<ElementRules>& rules, int rounds);

/// Local mending of tets with no valid cone decomposition, without touching the surface. Three
/// operations, tried in this order for each invalid tet:
///   1. A star over one of its curved edges (a, b) (volume::EdgeStar): the edge's shell is
///      replaced by the star from a new interior node p, so that only the cones over the edge's
///      boundary faces hold the edge. p is placed as the layer's tops are: from the centroid of
///      the shell's other vertices, then from the chord's midpoint moved into the domain by 0.3,
///      0.6 and 1 times |ab| along the faces' mean inward normal, by visible_apex over the
///      boundary faces' cells and the half-spaces that keep every star tet positive (a gap of
///      margin |ab| to each). Where no point sees both boundary faces F1, F2 (a crease, a thin
///      wedge), each gets a top p_k of its own (seeing F_k, its tent positive), the gap tet
///      (a, b, p1, p2) goes between them, and the rest of the cavity is the star from a third node
///      q found by the same projections (point_in).
///   2. Edge removal of one of its interior edges (volume::edge_removal): a sliver at a curved
///      edge goes with the edge it holds.
///   3. A 2-3 flip of one of its interior faces (volume::face_flip): a tet with three boundary
///      faces (a corner of the body) has no interior edge, and the flip gives each boundary face
///      a tet of its own, from the neighbour's far vertex.
/// Every new tet is checked exactly (orientation). The operations of one round have disjoint
/// shells; the rules are rebuilt once per round (ElementRulesCache), and an operation is kept
/// only if all its tets are valid with positive weights at weight_order, the others undone (the
/// mesh exactly as before them). Each edge is tried once per operation; rounds end when every tet
/// is valid or nothing is left to try. Tet ids change (volume::remove_dead_tets).
struct MendOptions {
  int rounds = 3;
  int check_order = 8;    ///< sampling order of the apex search
  int weight_order = 20;  ///< the new tets must have positive weights at this order
  double margin = 0.02;   ///< of the apex search, times |ab|
};

/// `weak`: further tets to mend (valid, but a non-positive weight at weight_order), left as
/// those still to mend (their ids after the round). Returns the number of operations kept.
int mend_invalid_tets(const cad::Model& model, volume::VolumeMesh& mesh,
                      std::unique_ptr<ElementRules>& rules, const MendOptions& options = {},
                      std::vector<int>* weak = nullptr);

}  // namespace nefem::quad
