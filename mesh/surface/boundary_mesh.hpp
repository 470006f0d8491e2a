// nefem — the boundary of a NEFEM mesh: nodes classified on the B-rep, boundary mesh edges as
// exact curves, and boundary faces as sets of integration cells (DESIGN.md §3).
//
// Every boundary mesh edge (a, b) has one canonical curve C(s), s in [0,1], C(0) = x_a,
// C(1) = x_b, shared by every element that touches the edge:
//   - StraightUV: C(s) = S_f((1-s) uv_a + s uv_b), straight in the (u,v) of face f;
//   - CadEdge:    C(s) = C_e(t_a + s (t_b - t_a)), a piece of CAD edge e;
//   - CubicUV:    C(s) = S_f(B(s)), B the cubic Bezier with control points cubic[0..3] in the
//     (u,v) of face f (a sub-edge whose straight segment would leave f's trimming, below).
// A traversing edge (one that crosses CAD edges) is an EdgeChain instead: sub-nodes
// (a, g_1, ..., g_k, b), where each g_i is a GS-point on a CAD edge, and one sub-edge per CAD face
// crossed, straight in that face's (u,v) (or a piece of a CAD edge; or a cubic in (u,v) where the
// straight segment would cross a trimming curve of the face: validity check 2, the paper's
// Figure 5). Its parameter s in [0,1] is
// split at s_i = (chord length from a to g_i) / (total chord length), stored with the edge, so
// every element that shares the edge sees the same curve.
// A boundary face is a triangle of three nodes; its integration cells tile exactly the part of
// the B-rep it covers. Each cell lies on one CAD face, with its corners' (u,v) on that face and
// a kind per side. Cells are positively oriented: sigma * det d(u,v)/d(xi,eta) > 0 where
// sigma = -1 for a reversed face. At a singular point of a face (a pole: a degenerate edge, or
// a cone's apex) the (u,v) of a node is a segment; a triangle with a pole corner P is then two
// cells (P_a, a, b), (P_a, b, P_b) where P_a = (u_a, v_pole), so that each edge from the pole is
// the iso-u line through its other end, whichever triangle it is seen from.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "core/vec.hpp"

namespace nefem::surface {

/// What B-rep entity a node lies on.
enum class NodeOn { Volume, Face, Edge, Vertex };

struct NodeClass {
  NodeOn on = NodeOn::Volume;
  int entity = -1;  ///< face, edge or vertex id (-1 inside the volume)
  double t = 0;     ///< on an edge: its parameter
  Vec2 uv{0, 0};    ///< on a face: its parameters
};

enum class SideKind { StraightUV, CubicUV, CadEdge };

/// One side of a cell, from its corner k to corner k+1 (mod 3).
struct CellSideSpec {
  SideKind kind = SideKind::StraightUV;
  int edge = -1;          ///< CadEdge: the CAD edge
  int use = -1;           ///< CadEdge: which use of the edge (its pcurve on the cell's face)
  double t0 = 0, t1 = 0;  ///< CadEdge: parameter range along the side's direction
  std::array<Vec2, 4> cubic{Vec2::Zero(), Vec2::Zero(), Vec2::Zero(),
                            Vec2::Zero()};  ///< CubicUV: Bezier control points
  bool operator==(const CellSideSpec&) const = default;
};

struct CellSpec {
  int face = -1;
  std::array<Vec2, 3> uv{Vec2::Zero(), Vec2::Zero(), Vec2::Zero()};
  std::array<CellSideSpec, 3> sides;
  bool operator==(const CellSpec&) const = default;
};

struct BoundaryFace {
  std::array<int, 3> nodes;  ///< oriented so that the straight normal points out of the domain
  std::vector<CellSpec> cells;
  bool operator==(const BoundaryFace&) const = default;
};

struct EdgeCurveSpec {
  SideKind kind = SideKind::StraightUV;
  int face = -1;  ///< StraightUV: the face
  Vec2 uv0{0, 0}, uv1{0, 0};
  int edge = -1;  ///< CadEdge: the CAD edge
  double t0 = 0, t1 = 0;
  /// CubicUV: Bezier control points in the face's (u,v), cubic[0] = uv0, cubic[3] = uv1.
  std::array<Vec2, 4> cubic{Vec2::Zero(), Vec2::Zero(), Vec2::Zero(), Vec2::Zero()};
  bool operator==(const EdgeCurveSpec&) const = default;
};

/// A GS-point (geometric supporting point): where a mesh edge crosses CAD edge `edge`, at its
/// parameter t. It carries no degree of freedom.
struct GsPoint {
  int edge = -1;
  double t = 0;
  Vec3 x{0, 0, 0};
};

/// One sub-edge of a traversing mesh edge, on CAD face `face`, from sub-node i to i+1.
struct SubEdgeSpec {
  SideKind kind = SideKind::StraightUV;
  int face = -1;
  Vec2 uv0{0, 0}, uv1{0, 0};  ///< its ends in the face's (u,v)
  int edge = -1, use = -1;    ///< CadEdge: the CAD edge and its use on `face`
  double t0 = 0, t1 = 0;      ///< CadEdge: parameter range
  /// CubicUV: Bezier control points in the face's (u,v), cubic[0] = uv0, cubic[3] = uv1 (validity
  /// check 2: a sub-edge whose straight (u,v) segment would leave its face's trimming follows
  /// the cubic through its plane section instead).
  std::array<Vec2, 4> cubic{Vec2::Zero(), Vec2::Zero(), Vec2::Zero(), Vec2::Zero()};
  bool operator==(const SubEdgeSpec&) const = default;
};

/// A traversing mesh edge, oriented from the smaller node id to the larger.
struct EdgeChain {
  std::vector<int> gs;    ///< GS-point ids (BoundaryMesh::gs_points), in order along the edge
  std::vector<double> s;  ///< s_i of each GS-point, increasing in (0,1)
  std::vector<SubEdgeSpec> pieces;  ///< gs.size() + 1 sub-edges
  bool operator==(const EdgeChain&) const = default;
};

/// A mesh edge key with the smaller node first; `reversed` says whether (a, b) was flipped.
inline std::pair<int, int> edge_key(int a, int b) {
  return a < b ? std::pair{a, b} : std::pair{b, a};
}

struct BoundaryMesh {
  std::vector<Vec3> nodes;
  std::vector<NodeClass> classes;
  std::vector<BoundaryFace> faces;
  /// Curve of every boundary mesh edge, keyed by edge_key(a, b) and oriented from the smaller
  /// node id to the larger.
  std::map<std::pair<int, int>, EdgeCurveSpec> edges;
  /// The traversing mesh edges (not in `edges`), and the GS-points on them.
  std::map<std::pair<int, int>, EdgeChain> chains;
  std::vector<GsPoint> gs_points;
};

}  // namespace nefem::surface
