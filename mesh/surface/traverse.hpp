// nefem — the geometry of traversing surface elements (DESIGN.md §3): mesh edges as paths
// across CAD faces with GS-points, and triangles as sub-meshes of integration cells.
//
// The atlas is the standard (Gmsh) surface mesh: it follows every CAD curve, each of its
// triangles lies in one CAD face, and every node is classified on the B-rep. The NEFEM mesh
// keeps a subset of its nodes, so every NEFEM node is an atlas node.
//
// Path of a mesh edge (a, b). If a and b lie on one CAD edge E, the path is the piece of E
// between them (a CadEdge side). Otherwise, with n = the normalised sum of the outward normals at
// a and b, the path lies on the plane P through x_a and x_b that contains n:
//   P = { x : orient(x_a, x_b, x_a + n, x) = 0 }.
// It is traced over the atlas from a to b (the sign of every atlas node against P is an exact
// orientation predicate; a node on P counts as positive, a symbolic perturbation); where that
// section leaves the edge's neighbourhood, the planes of the single face normals at a and at b
// are tried in turn. Where it
// crosses an atlas edge that lies on CAD edge E, a GS-point sits at the root of
// (C_E(t) - x_a) . m = 0, m the normal of P, within that atlas edge's t-bracket. Between
// consecutive sub-nodes the sub-edge is straight in the (u,v) of the CAD face crossed.
//
// Sub-mesh of a triangle (t0, t1, t2), counter-clockwise seen from outside: its boundary is the
// cycle of its three paths. Each region of it on one CAD face is traced by walking the cycle
// and, at every sub-node where the face changes, turning onto the CAD edge there in the
// direction that keeps the face on the left (the edge's loop direction), following it inside
// the triangle to the next boundary sub-node on it, or to its end vertex (a CAD corner the
// triangle swallows) and on along the face's loop. A face with one loop whose corners are all
// swallowed and whose edges the other faces' regions all run along lies whole inside the
// triangle (a face smaller than it): its loop is a region too. Each region is a polygon in its
// face's (u,v)
// with straight and CAD-edge sides (at a pole, a straight side along its (u,v) segment, which
// maps to the pole); it is cut into cells by straight diagonals (ear clipping with
// exact orientation predicates). Cells are positively oriented: sigma * det > 0.
#pragma once

#include <array>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/vec.hpp"
#include "mesh/cad/model.hpp"
#include "mesh/surface/boundary_mesh.hpp"
#include "mesh/surface/standard_mesh.hpp"

namespace nefem::surface {

/// Samples of a sub-edge tested against its face's trimming (validity check 2).
constexpr int kTrimSamples = 16;

/// A sub-node of a path or a region: a mesh node, a GS-point, or a CAD vertex the path runs
/// through (along the two CAD edges that meet there).
struct SubNode {
  enum class Kind { Node, Gs, Vertex };
  Kind kind = Kind::Node;
  int id = -1;    ///< node id (Node) or CAD vertex id (Vertex)
  int edge = -1;  ///< Gs: the CAD edge crossed
  double t = 0;   ///< Gs: its parameter on that edge
  Vec3 x{0, 0, 0};
};

/// One sub-edge of a path, on CAD face `face` (-1 for a CadEdge path, whose face depends on the
/// side it is seen from; `use` is left -1 for the same reason). The type a chain stores.
using PathPiece = SubEdgeSpec;

/// The path of a mesh edge from node a to node b: nodes[0] = a, nodes.back() = b.
struct Path {
  std::vector<SubNode> nodes;
  std::vector<PathPiece> pieces;  ///< nodes.size() - 1
  /// The same path from b to a.
  Path reversed() const;
  /// Number of GS-points.
  int crossings() const { return static_cast<int>(nodes.size()) - 2; }
};

/// The standard surface mesh as a map of the B-rep: triangle adjacency, each triangle's corners
/// resolved to (u,v) on its face, and which atlas edges lie on CAD edges.
class Atlas {
 public:
  Atlas(const cad::Model& model, const RawSurface& raw);
  /// Validity check 2 on every traced path (fit_sub_edge): off by default (RemeshOptions).
  void set_trim_cubics(bool on) { trim_cubics_ = on; }

  const cad::Model& model() const { return m_; }
  int num_nodes() const { return static_cast<int>(nodes_.size()); }
  const Vec3& x(int n) const { return nodes_[n]; }
  const NodeClass& cls(int n) const { return classes_[n]; }
  /// Triangles around node n.
  const std::vector<int>& fan(int n) const { return fan_[n]; }
  /// Outward unit normals of the faces at node n (one per face it touches).
  const std::vector<Vec3>& normals(int n) const { return normals_[n]; }
  /// Whether node n is a singular point of a face (a pole, a cone's apex).
  bool pole(int n) const { return pole_[n]; }
  /// (u,v) of node n on face f, the candidate nearest `near`.
  std::optional<Vec2> uv_near(int n, int f, const Vec2& near) const;
  /// Exact outward normal of face f at (u,v).
  Vec3 normal(int f, const Vec2& uv) const;

  /// Adds a node inside face f at (u,v), splitting the atlas triangle (or the two across the
  /// atlas edge) it falls in; returns its id, or -1 when (u,v) is in no triangle of f.
  int insert(int f, const Vec2& uv);
  /// Adds a node on CAD edge e at parameter t, splitting the two atlas triangles across the
  /// atlas edge that holds it; returns its id, or -1 when no atlas edge on e holds t.
  int insert_on_edge(int e, double t);

  /// The path of mesh edge (a, b), or nothing (with the reason) when it cannot be traced.
  /// At a pole end P (one end at most) the last sub-edge runs straight in (u,v) from the
  /// sub-node X before it to the point of P's segment nearest X: the iso-line through X, as
  /// boundary_mesh.hpp's pole cells have it.
  std::optional<Path> trace(int a, int b, std::string* why = nullptr) const;
  /// GS-point sliding: the same path with its sub-node i (a GS-point on CAD edge E) moved to
  /// C_E(t). The two sub-edges at it end at E's pcurves on their faces at t (the use nearest
  /// their old ends), still straight in (u,v). Nothing (with the reason) where t leaves E's
  /// open parameter interval, the point comes within 1e-9 model sizes of a neighbouring
  /// sub-node, a neighbour is a pole, or a new sub-edge leaves its face's trimming loops
  /// (sampled at 16 points: validity check 2's test on a sampled curve).
  std::optional<Path> slide(const Path& p, std::size_t i, double t, std::string* why) const;
  /// The (u,v) of pole node n on face f for a sub-edge from `toward`: the point of the
  /// degenerate pcurve's segment (the one with an end nearest `near`) nearest `toward`.
  Vec2 pole_uv(int n, int f, const Vec2& near, const Vec2& toward) const;

  struct Tri {
    std::array<int, 3> v;
    int face = -1;
    std::array<Vec2, 3> uv;
    std::array<int, 3> next{-1, -1, -1};      ///< neighbour across side (v[k], v[k+1])
    std::array<int, 3> cad_edge{-1, -1, -1};  ///< CAD edge under side k, or -1
    bool pole = false;
  };
  const std::vector<Tri>& triangles() const { return tris_; }

 private:
  std::optional<Path> along_edge(int a, int b) const;
  /// Validity check 2: where the straight (u,v) segment of `piece` leaves its face's trimming
  /// (sampled at kTrimSamples points), the piece becomes the cubic through its plane section
  /// `section` (the crossings of atlas edges between its ends) at a third and two thirds of
  /// its length, if that cubic stays inside (twice as many samples); false (with the reason)
  /// where it does not, or where an end is a pole (`at_pole`).
  bool fit_sub_edge(PathPiece& piece, const std::vector<Vec2>& section, bool at_pole,
                    std::string* why) const;
  /// Where no plane serves: the path along two CAD edges that meet at a vertex V between a and
  /// b, nearly straight (length <= 1.05 chord). V is a sub-node of kind Vertex (its edge and t
  /// those of the first edge's end), which the GS-point list records like a crossing.
  std::optional<Path> through_vertex(int a, int b) const;
  /// The path on the plane through a and b that holds the unit vector n.
  std::optional<Path> trace_on(int a, int b, const Vec3& n, std::string* why) const;
  void link_sides(int first);
  int add_node(const Vec3& x, const NodeClass& c);
  void split_triangles(const std::vector<int>& old, int v, std::pair<int, int> skip,
                       const std::function<Vec2(const Tri&)>& uv_of_v);
  void node_normals(int v);
  const cad::Model& m_;
  std::vector<Vec3> nodes_;
  std::vector<NodeClass> classes_;
  std::map<std::pair<int, int>, int> segment_edge_;
  std::vector<Tri> tris_;
  std::vector<std::vector<int>> fan_;
  std::vector<std::vector<Vec3>> normals_;
  std::vector<bool> pole_;
  bool trim_cubics_ = false;
};

/// The sub-mesh of one triangle.
struct SubMesh {
  std::vector<CellSpec> cells;
  /// Exact outward normals at every cell corner (for Algorithm 1 and the visibility check).
  std::vector<Vec3> corner_normals;
  std::vector<int> swallowed_vertices;  ///< CAD vertices inside the triangle
  /// Whether the cells lie on more than one CAD face.
  bool traversing = false;
};

/// Builds the sub-mesh of triangle (n0, n1, n2) from its three paths p[k] from n_k to n_{k+1}.
/// Returns nothing (with the reason) when its regions cannot be traced or a cell would be
/// inverted.
/// `cell_check`, when given, must also accept every cell (e.g. the quadrature's Jacobian test).
std::optional<SubMesh> build_submesh(const Atlas& atlas, const std::array<Path, 3>& p,
                                     std::string* why = nullptr,
                                     const std::function<bool(const CellSpec&)>& cell_check = {});

/// Whether `check` (a caller's cell test) accepts `cell`; an exception from it is a refusal
/// with its message in `why`.
bool accepts(const std::function<bool(const CellSpec&)>& check, const CellSpec& cell,
             std::string* why);

/// Algorithm 1 of the paper: every normal at the target node against every normal of the
/// sub-nodes involved; n_i . n_j < limit (the paper: -1/2) fails.
bool normals_compatible(const std::vector<Vec3>& target, const std::vector<Vec3>& others,
                        double limit = -0.5);

/// Sum over cells of the signed (u,v) area sigma * A_uv, per CAD face (Green's theorem on the
/// cell sides, Gauss-Legendre on curved ones). A remeshing operation keeps it for each face.
void add_uv_areas(const cad::Model& m, const std::vector<CellSpec>& cells,
                  std::vector<double>& per_face);

}  // namespace nefem::surface
