// nefem — the NEFEM volume mesh (DESIGN.md §2, the paper's §4): a layer of tetrahedra grown from
// the traversing boundary triangles, the rest of the domain meshed by TetGen, stitched by
// renumbering.
//
// Traversing triangle: a boundary face whose cells lie on more than one CAD face, or one of
// whose edges is a traversing edge (BoundaryMesh::chains).
//
// With grow_curved, triangles with a cell on a curved face or a curved edge (curved_edge) grow
// too: every curved edge then lies between two layer tets (a shared top, a gap tet or a closing
// tet), so the interior mesher never makes a tet whose only contact with the boundary is a curved
// edge (such a tet, at a convex corner of the body, is crossed by the edge's arc).
//
// Edge loop (paper §4.2). Two traversing (or, with grow_curved, curved) triangles T1 = (a,b,c), T2
// = (b,a,d) sharing an edge, with the straight dihedral angle theta inside the domain below
// close_angle (2 pi / 3), are closed by the one tet {a,b,c,d} (sharpest angle first; a triangle is
// closed once). Every other traversing triangle T grows one tet (T, p_T) with its top node
//   p_T = c_T - d * m_T,  c_T the centroid, d = height * h(c_T),
// m_T the unit mean of the exact outward normals at T's cell centroids weighted by cell area
// (surface-based averaging over the integration cells). The top must see T's curved face (the
// visibility of §4.3): the caller's place_apex moves p_T into the intersection of the cells'
// tangent half-spaces (a rim triangle over a thin edge needs its top beyond both faces), and
// apex_quality(face, p) (the smallest Jacobian ratio of the cones from p over the face's cells,
// from quadrature/) must then be >= min_apex_quality. d is halved (at most shrink_steps times)
// until it is, then the straight normal is tried instead of m_T; failing both, the best top of
// quality >= min_apex_quality / 5 found is taken. A traversing triangle that still has no top
// (cells turning through most of a half-turn, or at a pole, where S_u x S_v vanishes and every
// cone's ratio is tiny) takes the point that sees its cells with the largest margin (a linear
// programme, deepest_apex) when its cones are valid there.
// A triangle whose top cannot be placed is left to TetGen and reported (unplaced).
// Tops of grown tets on neighbouring triangles closer than merge_below h(x) are merged into one
// shared top when it still sees each face (as the paper's top nodes serve both triangles of an
// edge): the tets then share the side face over the edge, and no sliver is left between them.
//
// Second loop (the paper's Figure 8c): over each edge (a, b) between two grown tets with tops
// p1 != p2, the gap tet {a, b, p1, p2} is added, so the interior mesher never sees the curved
// (traversing) edge: only the layer's tets carry it. It is added only where the two tents leave
// a gap (p2 across the plane (a, b, p1) from T1, and p1 across (a, b, p2) from T2), a test made
// again in every repair round, since a repair moves tops: otherwise the tents overlap, and their
// crossing side faces go to the repairs.
//
// Self-intersection. The PLC (the non-layer boundary triangles, the exterior faces of the layer
// tets and of the closing tets) is checked exactly (plc_check.hpp). A layer tet in an
// intersecting pair has its height halved, then is removed (its triangle goes back to the PLC),
// a closing tet is removed at once; at most max_repairs rounds, then Error(MeshingFailure)
// naming the triangles and their CAD faces.
//
// Interior: TetGen (tetgen_adapter.hpp) with sizes h at the PLC nodes, then its interior edges
// shorter than collapse.min_edge h collapsed (improve.hpp). The result's nodes are
// the boundary nodes (same ids, same classes), then the top nodes, then TetGen's interior
// nodes (class Volume). Tets are positively oriented.
#pragma once

#include <functional>
#include <numbers>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "mesh/cad/model.hpp"
#include "mesh/surface/boundary_mesh.hpp"
#include "mesh/surface/spacing.hpp"
#include "mesh/volume/improve.hpp"
#include "mesh/volume/tetgen_adapter.hpp"
#include "mesh/volume/volume_mesh.hpp"

namespace nefem::volume {

struct LayerOptions {
  bool grow = true;          ///< false: TetGen on the NEFEM surface alone
  bool grow_curved = false;  ///< also grow on triangles with a curved cell or a curved edge
  /// Whether boundary edge (a, b) is curved (the element rules' test). Used by grow_curved (a
  /// triangle with a curved edge grows) and by the merges over curved edges; empty: neither.
  std::function<bool(int a, int b)> curved_edge;
  std::vector<int> also_grow;                     ///< further boundary faces to grow on
  double height = 0.5;                            ///< d = height * h(c_T)
  double close_angle = 2 * std::numbers::pi / 3;  ///< close two triangles below this angle
  int shrink_steps = 3;                           ///< halvings of d per direction
  double min_apex_quality = 0.05;                 ///< bound on apex_quality
  /// Self-intersection repair rounds (6 left crank_arm.brep at 21.8 with crossings; 20 clear
  /// them). A crossing layer tet is shrunk in the first shrink_rounds rounds, then removed.
  int max_repairs = 20;
  int shrink_rounds = 2;
  /// Smallest Jacobian ratio of the cones from p over boundary face f's cells (> 0: valid).
  /// Empty: every top is accepted.
  std::function<double(int face, const Vec3& p)> apex_quality;
  /// The same with a cell's samples at a pole judged by their height (quad::ConeBaseSamples'
  /// lift_poles), tried only for a traversing triangle no top reaches under apex_quality; empty:
  /// not tried.
  std::function<double(int face, const Vec3& p)> apex_quality_at_poles;
  /// A top near p that sees the cells of every face in `faces` with a margin (a length), or
  /// nothing (quadrature's visible_apex). Empty: p itself.
  std::function<std::optional<Vec3>(const std::vector<int>& faces, const Vec3& p, double margin)>
      place_apex;
  /// The point that sees the cells of boundary face `face` with the largest margin, inside the
  /// box of half-width `reach` about `centre` and at least `depth` into the domain from the plane
  /// through `centre` normal to `inward` (inward . (p - centre) >= depth), or nothing when no
  /// point there sees every cell (quadrature's deepest_apex, a linear programme). Tried for a
  /// traversing triangle where neither normal's tops are valid (centre: its centroid, reach d,
  /// depth d / 4); such a top is taken when its cones are valid at all (apex_quality > 0), and a
  /// shared top over it must keep half its quality. Empty: not tried.
  std::function<std::optional<Vec3>(int face, const Vec3& centre, double reach, const Vec3& inward,
                                    double depth)>
      deepest_apex;
  double margin = 0.05;              ///< of the placement, times d
  double min_top_distance = 0.8;     ///< top to its triangle's corners, times d
  double merge_below = 0.6;          ///< merge neighbouring tops closer than this h
  double merge_curved_below = 1.2;   ///< the same over a curved edge (needs curved_edge)
  double min_shared_top_edge = 0.6;  ///< a shared top nearer a corner moves in, if it can (h)
  /// Pairs of boundary faces (f1 < f2, sharing an edge) whose tops merge before any other pair,
  /// as over a curved edge, whatever their distance: the caller's retry where the interior mesher
  /// made an invalid tet on their edge.
  std::set<std::pair<int, int>> merge_first;
  /// TetGen's short interior edges, collapsed after it (improve.hpp).
  CollapseOptions collapse;
};

struct NefemVolumeReport {
  int traversing = 0;      ///< traversing boundary triangles
  int layer_tets = 0;      ///< grown tets plus closing tets
  int closing_tets = 0;    ///< tets closing two triangles at a sharp edge
  int gap_tets = 0;        ///< tets closing the gap between two grown tets over an edge
  int unplaced = 0;        ///< traversing triangles left to TetGen
  int repairs = 0;         ///< layer tets shrunk or removed for self-intersection
  int recoveries = 0;      ///< TetGen runs redone after it lost a layer facet (the layer repaired)
  int merged_tops = 0;     ///< grown tets that share a neighbour's top
  int interior_tets = 0;   ///< TetGen's
  int interior_nodes = 0;  ///< TetGen's new nodes, after the collapses
  int collapsed = 0;       ///< TetGen's short interior edges collapsed
  int regions = 0, kept_regions = 0;  ///< regions TetGen found, and those inside the domain
  double layer_seconds = 0;           ///< the layer and the PLC checks, up to TetGen
  double interior_seconds = 0;        ///< TetGen and the short-edge collapse
  std::vector<int> layer;             ///< ids of the layer tets in the result
};

/// Throws Error(MeshingFailure) when the PLC cannot be made valid or TetGen fails.
VolumeMesh nefem_volume(const cad::Model& model, const surface::BoundaryMesh& surface,
                        const surface::Spacing& h, const LayerOptions& layer = {},
                        const TetgenOptions& tetgen = {}, NefemVolumeReport* report = nullptr);

/// Whether boundary face f of `surface` is traversing (see above).
bool traversing(const surface::BoundaryMesh& surface, int f);

}  // namespace nefem::volume
