// nefem — the NEFEM surface remesher (DESIGN.md §3, the paper's §3).
//
// It starts from the standard surface mesh (the atlas, traverse.hpp) and brings it to the
// spacing h(x). Each pass: edges longer than max_length are split at the middle of their longest
// sub-edge; edges far shorter than h are collapsed even across CAD curves and narrow faces;
// flips restore quality; the ends of edges still short are moved (smoothing) over their CAD face
// in (u,v) or along their CAD edge, toward the mean of their neighbours or the point where each
// neighbour sees them at distance h, if that fits their star to h better (the worst of l and 1/l
// over its edges) and does not lower its triangles' worst n_straight . n_exact at the cell
// corners below min(the old worst, 0.8). A moved or added node is a new node of the atlas, so it
// is a point of the B-rep. CAD vertices and poles never move. Every triangle keeps its sub-mesh
// of integration cells, so it still lies exactly on the B-rep. An operation is accepted only if
// all of these hold:
//   - the link condition (the surface stays a closed 2-manifold);
//   - every new edge has a path over the atlas (its GS-points found) and every new triangle a
//     sub-mesh with positively oriented cells;
//   - Algorithm 1: n_i . n_j >= normal_limit between the normals at the target node and those
//     at every cell corner of the new triangles;
//   - visibility: the straight triangle's unit normal . the exact normal >= visibility at every
//     cell corner (the triangle can carry a tetrahedron, §4.3); or, in the retries after the
//     passes (RemeshOptions::retry), some unit d with d . n >= sight_margin for the straight
//     normal and every corner normal n (sight_margin below), so that a top at c - t d sees the
//     triangle and all its cells;
//   - each CAD face's (u,v) area covered by the changed triangles is unchanged (no overlap, no
//     hole);
//   - new edges stay below max_length and new straight triangles above min_quality.
// A singular point of a face (a pole) never moves, but its edges are collapsed like any other:
// a path to it ends on its (u,v) segment, and a swallowed pole is a side along that segment.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "mesh/cad/model.hpp"
#include "mesh/surface/boundary_mesh.hpp"
#include "mesh/surface/spacing.hpp"
#include "mesh/surface/standard_mesh.hpp"

namespace nefem::surface {

/// Parameters of the remesher; lengths are normalised by h at the edge's midpoint.
struct RemeshOptions {
  double collapse_below = 0.6;  ///< collapse edges shorter than this
  double max_length = 1.5;      ///< no operation makes an edge longer than this
  double min_quality =
      0.08;  ///< no new straight triangle below this (4 sqrt3 A / sum l^2, 1 = equilateral)
  double normal_limit = -0.5;  ///< Algorithm 1's bound on n_i . n_j
  double visibility = 0.0;     ///< bound on n_straight . n_exact at cell corners (0: no fold)
  /// The other way to pass the visibility test in the retries: sight_margin(straight and corner
  /// normals) >= this (0.05: about 3 degrees); <= 0 turns it off (the straight normal alone
  /// decides). Not in the passes: there it let plate-cylinders in box:10 at 0.4 make a rim strip
  /// that no later operation could undo (0.0475 left instead of 0.5123).
  double sight_margin = 0.05;
  int passes = 6;      ///< rounds of split, collapse, flip and smoothing
  bool split = true;   ///< split edges longer than max_length at their middle
  bool smooth = true;  ///< move the ends of edges still short to a better place (smoothing)
  /// Where the passes leave an edge below collapse_below, the short edges are tried once more
  /// with the visibility test's second way (sight_margin), and one that no collapse takes then
  /// goes another way if it can: one of its ends onto another neighbour (every new edge longer
  /// than it), or its collapses after a flip of an edge around it (undone where they still
  /// fail), or, in a cluster of 3 or 4 nodes joined by short edges, all of them onto one (the
  /// collapses between free of the shape and visibility tests, the result held to them with the
  /// floor of the cluster's stars before), or, below 0.5 h, one end moved away from the other
  /// (toward h from it, slivers down to half the floor: the two sides of a narrow face). (The
  /// ONERA wing's trailing-edge tip, three CAD vertices within 0.45 mm: 0.0076 h -> 0.516 h at
  /// H = 60.) (Below 0.5 h only, as until 2026-12-23, the blunt wing's surface stopped at 0.535 h
  /// in its farfield box and at 0.553 h as a solid: 0.5995 and 0.6020 now.)
  bool retry = true;
  /// GS-point sliding, after every other operation: a GS-point whose worst cell (the straight
  /// triangle through the cell's corners, 4 sqrt3 A / sum l^2) is below 0.3 moves along its CAD
  /// edge to where that worst cell is best, if it gains 5 % and the worst cell of the edge's two
  /// triangles gets no worse. It stays within half the distance to the sub-nodes beside it, and
  /// within 1 % of the edge's length of the plane its path was traced on: the curve the volume's
  /// tets on the edge follow hardly bends sideways, so a GS-point slides far only where its CAD
  /// edge runs nearly in that plane (a shallow crossing, where the cells are slivers). The moved
  /// sub-edges stay straight in (u,v) and inside their faces' trimming; the two triangles' cells
  /// pass every check of an operation and see their straight triangle no less well.
  bool slide = true;
  /// Validity check 2 (the paper's Figure 5): a sub-edge whose straight (u,v) segment would leave
  /// its face's trimming (16 samples) follows the cubic through its plane section (the crossings
  /// of the atlas's edges) at a third and two thirds of its length, where that cubic stays inside
  /// (32 samples); refused otherwise. Off by default: without it such a segment is refused
  /// only where the covered (u,v) area changes (check()). On, plate-cylinders at 0.4 reaches
  /// 0.6027 on the surface (0.5234 off), but in its farfield box at 0.4 the volume's first pass
  /// keeps 3 invalid tets elsewhere, the gentle respacing trial fails, and the volume ends at
  /// 0.4285 instead of 0.5499 (docs/RESULTS.md, 2026-12-23).
  bool trim_cubics = false;
  /// A further test every new cell must pass, given by the caller: the quadrature's Jacobian
  /// check, say (mesh/surface cannot depend on quadrature/). Empty: the remesher's own test only.
  std::function<bool(const CellSpec&)> cell_check;
  CancelToken cancel;  ///< checked at every pass
};

struct RemeshReport {
  int collapses = 0, flips = 0, moves = 0, splits = 0, slides = 0;
  /// The worst cell of a traversing triangle (4 sqrt3 A / sum l^2 of the straight triangle
  /// through its corners; a pole's cells, with two corners at one point, left out); 1 when no
  /// triangle traverses.
  double min_cell_quality = 1;
  int triangles = 0, traversing = 0, gs_points = 0;
  /// Edges and sub-edges that follow a cubic in (u,v) (validity check 2).
  int cubic_sub_edges = 0;
  double min_normalized_edge = 0, max_normalized_edge = 0;
  /// Edges left below 0.5 h, each with its nodes' CAD entities and why it could not go.
  std::vector<std::string> blocked;
  double seconds = 0;
};

/// The largest m such that some unit d has d . n >= m for every n of `normals` (unit vectors):
/// the distance from the origin to their convex hull where it does not hold the origin (the
/// hull's nearest point p gives d = p / |p|). Computed by Frank-Wolfe steps toward the hull's
/// nearest point, stopped once `enough` is certified (the lower bound min_n d . n of an iterate)
/// or ruled out (the upper bound |p|; enough > 1: run to convergence, at most 200 steps);
/// returns the best lower bound found, <= 0 where none is positive. Deterministic.
double sight_margin(const std::vector<Vec3>& normals, double enough);

/// Remeshes the standard surface `raw` of `model` to the spacing h. The result's faces carry
/// their cells; traversing edges are in `chains` with their GS-points. Every operation keeps the
/// orientation, so a standard surface that is not consistently oriented is refused
/// (Error(MeshingFailure)).
BoundaryMesh remesh(const cad::Model& model, const RawSurface& raw, const Spacing& h,
                    const RemeshOptions& options = {}, RemeshReport* report = nullptr);

}  // namespace nefem::surface
