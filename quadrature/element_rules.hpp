// nefem — element and boundary-face quadratures of a NEFEM volume mesh (DESIGN.md §3-4).
//
// Edge curves. A boundary mesh edge (a, b), a < b, has one canonical curve C(s), s in [0,1]:
//   StraightUV: C(s) = S_f((1-s) uv0 + s uv1),      C'(s) = S_u du + S_v dv, (du,dv) = uv1 - uv0;
//   CadEdge:    C(s) = C_e(t0 + s (t1 - t0)),        C'(s) = (t1 - t0) C_e'(t).
// EdgeCurve evaluates it (a SpaceCurve). An edge counts as curved when it is in
// mesh.boundary.edges, unless (Options::detect_straight_edges) it is a straight segment with an
// affine parametrisation: StraightUV on a planar face or along a ruling (u fixed on a cylinder,
// cone or extrusion), or a CadEdge on a straight curve, confirmed at 7 samples to 1e-12 relative.
//
// Tet kinds (volume::TetKind). The faces of a tet are matched to mesh.boundary.faces by node set.
//   Straight: no boundary face and no curved edge -> straight_tet_rule (tet_rule(q) mapped).
//   FaceCone: exactly one boundary face, and none of the three edges at the opposite vertex
//             curved -> one cone per cell of the face, apex at the opposite vertex (paper Eq. 1).
//             More generally (vertex cone): any tet with a vertex v such that no curved edge
//             touches v and every boundary face through v is planar is the cone from v over
//             its opposite face (cells, blend or flat): the faces through v are then ruled from
//             v. This takes the tets at a sharp CAD edge (a planar cap and a curved side), which
//             no single interior point can see. Their kind is FaceCone too.
//   Split:    anything else -> four cones from an interior point m, one over each face oriented
//             outward from the tet: a boundary face by its cells, an interior face with curved
//             edges by the BlendedTriangle of its curved edges, a straight face flat.
// Faces of a positively oriented tet (v0..v3), outward: (1,2,3), (0,3,2), (0,1,3), (0,2,1).
// Since each face's geometry is canonical (cells, or the edge blend of its edges, which for one
// curved edge is the ruled surface the paper's cones give), neighbours agree on shared faces and
// the choice between FaceCone and Split does not change the tet's geometry.
//
// Split point m. j = (F_xi x F_eta).(F - m) is affine in m, so each base is sampled once (at
// validity_points of Options::validity_order) and candidates cost a dot product per sample. The
// vertex centroid is taken when every cone's min ratio (min j / mean |j|) is >= accept_ratio;
// otherwise the best (largest smallest ratio over the four cones) of: the centroid, the interior
// barycentric lattices of denominators 8 and 12, points of the tet's curved edges (s = 1/4, 1/2,
// 3/4) and boundary-cell centroids pulled towards the centroid by 2, 10, 25, 50 %, then a compass
// search from the best of these within the bounding box of the vertices and those points.
// A tet with no valid decomposition (FaceCone cones not all valid, or no split point found) is
// invalid: it is reported, and its rule is never returned (throws). So is a tet
// on the wrong side of one of its boundary faces (the face's node order, outward from the
// domain, is not the tet's outward order): reported with min ratio <= -1, no search.
//
// Traversing edges (BoundaryMesh::chains) are curved edges too: their EdgeCurve is piecewise, its
// s_k are among its breaks, so a blended face is cut where each s_k split is met (DESIGN §3).
//
// Validity: every 3D cell (cone, or a straight tet: det of its affine map, ratio +-1) is sampled
// as quad::validity does at validity_order; surface cells by quad::orientation.
//
// Reuse (ElementRulesCache): rules rebuilt on a changed mesh of the same model, boundary faces,
// boundary edges and options (a layer regrowth, an interior edge split) take a tet's results
// from the previous rules when its key matches: the vertex coordinates (bitwise, in the tet's
// order), the boundary face on each local face, the curved edges and the orientation test. All
// the tet's results depend on only these, so they are bitwise those computed afresh. The boundary
// faces' cells (cut at knot lines, orientation-checked) are taken whole: they depend on the faces.
//
// Lifetimes and threads: the Model and the VolumeMesh must outlive the ElementRules (cells point
// into the model's geometry; straight tets read the mesh). Construction builds the tets' cones
// on Options::threads workers (the geometry's const evaluation must be thread-safe, as
// cad::FaceGeometry's is); afterwards every const member is thread-safe (the caches are
// mutex-guarded). Deterministic: the same input gives bitwise the same rules, for any thread
// count. Nothing prints. Bad input throws Error(BadInput), an invalid tet's rule
// Error(MeshingFailure).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "mesh/cad/model.hpp"
#include "mesh/surface/boundary_mesh.hpp"
#include "mesh/volume/volume_mesh.hpp"
#include "quadrature/breaks.hpp"
#include "quadrature/cells.hpp"

namespace nefem::quad {

/// The canonical curve of a boundary mesh edge. Holds pointers into the model's geometry.
/// A traversing edge (EdgeChain) is piecewise: on [s_i, s_{i+1}] (s_0 = 0, s_{k+1} = 1) it is its
/// sub-edge i at sigma = (s - s_i) / (s_{i+1} - s_i), so C'(s) = C_i'(sigma) / (s_{i+1} - s_i).
class EdgeCurve final : public SpaceCurve {
 public:
  /// Throws Error(BadInput) on a bad face or edge index, or a degenerate CAD edge. A CubicUV
  /// piece is S_f(B(sigma)), B its cubic in the face's (u,v).
  EdgeCurve(const cad::Model& model, const surface::EdgeCurveSpec& spec);
  /// A traversing edge. Throws Error(BadInput) as above, or when the s_i are not increasing in
  /// (0,1) or do not match the pieces.
  EdgeCurve(const cad::Model& model, const surface::EdgeChain& chain);
  cad::CurvePoint eval(double s) const override;
  /// A straight segment with an affine parametrisation (see the header comment); a chain never is.
  bool straight() const;
  /// Values of s in (0,1), sorted, where C is not smooth: the s_i of a chain, the CAD curve's
  /// knots (CadEdge), or where a (u,v) segment crosses a knot line of its face (StraightUV).
  const std::vector<double>& breaks() const { return breaks_; }
  int num_pieces() const { return static_cast<int>(pieces_.size()); }

 private:
  struct Piece {
    double s0 = 0, s1 = 1;
    surface::SideKind kind = surface::SideKind::StraightUV;
    Vec2 uv0{0, 0}, uv1{0, 0};
    double t0 = 0, t1 = 0;
    std::array<Vec2, 4> cubic{Vec2::Zero(), Vec2::Zero(), Vec2::Zero(), Vec2::Zero()};
    const cad::FaceGeometry* face = nullptr;
    const cad::CurveGeometry* curve = nullptr;
  };
  void add_piece(const cad::Model& model, surface::SideKind kind, int face, int edge, Piece p);
  std::vector<Piece> pieces_;
  std::vector<double> breaks_;
};

/// The blend of an interior face with nodes f and corners x, cut into smooth pieces: side k (from
/// f[k] to f[k+1]) follows curves[k], an edge's curve run from its smaller node id to its larger
/// (null: a straight side), and the blend is cut at the curves' breaks (split_at_breaks). Empty
/// when no side is curved (the face is its flat triangle). ElementRules cones over these pieces,
/// and the bridge integrates interior faces on them: the same surface on both sides.
std::vector<BlendedTriangle> interior_face_pieces(
    const std::array<int, 3>& f, const std::array<Vec3, 3>& x,
    const std::array<std::shared_ptr<const EdgeCurve>, 3>& curves, double tol);

/// The surface cell of a cell spec: CadEdge sides follow uses[use].pcurve over [t0, t1], CubicUV
/// sides are Bezier cubics. Throws Error(BadInput) on bad indices or a use on another face.
SurfaceCell make_cell(const cad::Model& model, const surface::CellSpec& spec,
                      double tol = SurfaceCell::kDefaultTol);

struct ElementRulesOptions {
  int validity_order = 8;             ///< sampling order of the validity checks
  bool vertex_cones = true;           ///< try cones from a vertex before a Split
  bool detect_straight_edges = true;  ///< straight boundary edges do not count as curved
  double accept_ratio = 0.1;          ///< centroid accepted as split point above this ratio
  /// Where no split-point candidate is valid, the point by linear programme is taken only if
  /// every cone's rule from it has positive weights at this order (nefem verify's and the
  /// mending's 20).
  int split_weight_order = 20;
  /// Edge curve ends vs nodes, relative to the model size; never below twice the model's
  /// measured edge gap (cad::Model::max_edge_gap): a node on one face and a curve on the other
  /// face's pcurve are that far apart in a file whose faces do not meet.
  double endpoint_tol = 1e-7;
  /// Workers that build the tets' cones (0: one per core). The rules are the same bytes for
  /// any count: each tet's results depend on that tet alone.
  int threads = 0;
  bool operator==(const ElementRulesOptions&) const = default;
};

struct ElementValidity {
  std::vector<JacobianReport> tets;  ///< per tet: min ratio over its cells, samples summed
  int cells = 0;                     ///< 3D cells checked (a straight tet counts as one)
  int negative_cells = 0;            ///< 3D cells with a sample j <= 0
  int invalid_tets = 0;
  double min_ratio = 1;            ///< over all 3D cells
  int surface_cells = 0;           ///< boundary cells, after the cuts at knot lines
  int negative_surface_cells = 0;  ///< boundary cells not positively oriented in (u,v)
  BreakStats breaks;               ///< cells cut at knot lines (quadrature/breaks.hpp)
  double min_surface_ratio = 1;
  bool valid() const {
    return negative_cells == 0 && invalid_tets == 0 && negative_surface_cells == 0;
  }
};

struct TetKindCounts {
  int straight = 0, face_cone = 0, split = 0;
};

class ElementRulesCache;

class ElementRules {
 public:
  ElementRules(const cad::Model& model, const volume::VolumeMesh& mesh,
               const ElementRulesOptions& options = {});
  /// The same, taking the results of the tets that match one in `previous` (see Reuse above).
  /// `previous` is ignored unless it has the same model, options, boundary faces and edges; it
  /// is consumed (left empty).
  ElementRules(const cad::Model& model, const volume::VolumeMesh& mesh,
               const ElementRulesOptions& options, ElementRulesCache&& previous);
  /// Samples of a boundary face's cells taken elsewhere (the layer's apex tests), or null: each
  /// must be ConeBaseSamples(ConeCell{cell, any apex}, CellRules(order)) of the face's cells as
  /// CellSplitter(CellRules(order)) cuts them, in that order. Called from several workers
  /// during the construction only; used when `order` is options.validity_order and the count
  /// of samples is the face's count of cells. The results are bitwise those without it.
  struct Presampled {
    int order = 0;
    std::function<const std::vector<ConeBaseSamples>*(int face)> of;
  };
  ElementRules(const cad::Model& model, const volume::VolumeMesh& mesh,
               const ElementRulesOptions& options, ElementRulesCache&& previous,
               Presampled presampled);
  ~ElementRules();
  ElementRules(ElementRules&&) noexcept;
  ElementRules& operator=(ElementRules&&) noexcept;

  int num_tets() const { return static_cast<int>(tets_.size()); }
  int num_boundary_faces() const { return static_cast<int>(face_cells_.size()); }
  volume::TetKind kind(int tet) const { return tets_.at(tet).kind; }
  bool valid(int tet) const { return tets_.at(tet).valid; }
  /// The tet's 3D cells (empty for a straight tet).
  const std::vector<ConeCell>& cones(int tet) const { return tets_.at(tet).cones; }
  /// The apex m of a Split tet's four cones.
  std::optional<Vec3> split_point(int tet) const;
  /// Whether the mesh edge (a, b) counts as curved.
  bool curved_edge(int a, int b) const;
  /// The curve of a curved mesh edge (a, b), run from its smaller node id; null when straight.
  std::shared_ptr<const EdgeCurve> edge_curve(int a, int b) const;
  /// The boundary face on the tet's local face i (opposite vertex i), or -1.
  int boundary_face(int tet, int local_face) const { return tets_.at(tet).faces[local_face]; }
  const std::vector<SurfaceCell>& face_cells(int face) const { return face_cells_.at(face); }

  /// Physical points and (positive) weights. Curved tets are cached per (tet, order); straight
  /// ones are mapped on each call. Throws Error(MeshingFailure) for an invalid tet or if a weight
  /// comes out non-positive.
  VolumeRule element_rule(int tet, int order) const;
  /// The same without touching the cache.
  VolumeRule compute_element_rule(int tet, int order) const;
  /// Whether the tet's rule at `order` comes out with positive weights (a straight tet's always
  /// does); an invalid tet's does not. Uncached, as compute_element_rule.
  bool positive_weights(int tet, int order) const;
  /// Union of the face's cells' surface rules, with exact outward normals; cached.
  FaceRule boundary_face_rule(int face, int order) const;

  const ElementValidity& validity() const { return validity_; }
  const ElementRulesOptions& options() const { return options_; }
  TetKindCounts counts() const { return counts_; }
  /// "tet T (kind, boundary faces [F(traversing),...], curved edges [(a, b),...], CAD faces [..],
  /// at (x, y, z), min Jacobian ratio r)": the CAD entities a failure at that tet involves (those
  /// of its boundary faces and of the triangles on its curved edges) and its centroid.
  std::string describe(int tet) const;
  /// The first `limit` invalid tets, each described, "; "-separated (empty when all are valid).
  std::string describe_invalid(int limit = 3) const;
  /// Reference rules of one order (cached).
  const CellRules& rules(int order) const;
  /// The tolerance its BlendedTriangles are built with (edge curve ends vs nodes, absolute).
  double endpoint_tolerance() const { return endpoint_tol_; }
  /// Tets whose results were taken from `previous`.
  int reused() const { return reused_; }

 private:
  friend class ElementRulesCache;
  struct Tet {
    volume::TetKind kind = volume::TetKind::Straight;
    bool valid = true;
    bool misoriented = false;  // outside one of its boundary faces
    int bad = 0;               // invalid 3D cells
    std::array<int, 4> faces{-1, -1, -1, -1};
    std::vector<ConeCell> cones;
    std::optional<Vec3> m;
  };
  struct Cache;
  struct Key;  // what a tet's results depend on (see Reuse above)
  Key key(int tet, const Tet& t) const;
  std::array<Vec3, 4> vertices(int tet) const;
  /// Appends the cones from `apex` over the tet's local face i (its cells, blend or flat).
  void face_cones(int tet, const Tet& t, int i, const Vec3& apex,
                  std::vector<ConeCell>& cones) const;
  /// Cones from one vertex over its opposite face, when every face through that vertex is ruled
  /// from it (no curved edge at the vertex; boundary faces through it planar). True if valid.
  bool build_vertex_cone(int tet, Tet& t, JacobianReport& report);
  void build_split(int tet, Tet& t, JacobianReport& report, bool search);

  const cad::Model* model_ = nullptr;
  const volume::VolumeMesh* mesh_ = nullptr;
  ElementRulesOptions options_;
  double endpoint_tol_ = 0;
  struct EdgeKeyHash {
    std::size_t operator()(const std::pair<int, int>& e) const {
      return std::hash<std::uint64_t>{}(std::uint64_t(std::uint32_t(e.first)) << 32 |
                                        std::uint32_t(e.second));
    }
  };
  /// The curved edges by (smaller, larger) node: looked up per face of every cone and split
  /// sample (a hash: the tree's lookups were 4 % of a crank_arm run). Never iterated in order.
  std::unordered_map<std::pair<int, int>, std::shared_ptr<const EdgeCurve>, EdgeKeyHash> curved_;
  std::vector<char> curved_node_;  // nodes with a curved edge: a test before curved_'s lookup
  struct FaceKeyHash {
    std::size_t operator()(const std::array<int, 3>& f) const {
      std::uint64_t h = 1469598103934665603ull;
      for (int v : f) h = (h ^ std::uint64_t(std::uint32_t(v))) * 1099511628211ull;
      return h;
    }
  };
  /// The boundary face of each sorted node triple, and the nodes of some boundary face (a test
  /// before the lookup).
  std::unordered_map<std::array<int, 3>, int, FaceKeyHash> face_of_;
  std::vector<char> face_node_;
  std::vector<std::vector<SurfaceCell>> face_cells_;
  /// Per boundary face, its cells' bases sampled at validity_order's points, taken on first use
  /// in a rebuild on the same boundary (relax, mend, layer regrowth: the faces do not change, the
  /// apexes over them do) and shared with the rules and caches of that boundary; null in a first
  /// build, whose faces are each checked once. Cones over a face are checked from its samples bit
  /// for bit as validity(ConeCell) does, without evaluating the surface again.
  struct FaceSamples;
  std::shared_ptr<FaceSamples> face_samples_;
  bool rebuilt_ = false;   // a rebuild (face_samples_ in use)
  Presampled presampled_;  // during the construction only
  /// The face's samples (one per cell, none for a plane's cells), or null in a first build.
  const std::vector<ConeBaseSamples>* sampled(int face) const;
  std::vector<Tet> tets_;
  ElementValidity validity_;
  TetKindCounts counts_;
  int reused_ = 0;
  std::unique_ptr<Cache> cache_;
};

/// The per-tet results of an ElementRules, kept after its mesh is gone, for the ElementRules of
/// a changed mesh (see Reuse above).
class ElementRulesCache {
 public:
  ElementRulesCache();
  /// Takes the results out of `rules`, whose mesh must still be alive; `rules` is left moved
  /// from (destroy it or assign to it).
  explicit ElementRulesCache(ElementRules&& rules);
  /// The same, copying the results out of `rules`, which stays as it was.
  explicit ElementRulesCache(const ElementRules& rules);
  ~ElementRulesCache();
  ElementRulesCache(ElementRulesCache&&) noexcept;
  ElementRulesCache& operator=(ElementRulesCache&&) noexcept;
  int size() const;  ///< tets held (straight tets are not: they cost less than a look-up)

 private:
  friend class ElementRules;
  struct Data;
  template <class Rules>
  void hold(Rules&& rules);  // takes or copies the results of `rules`
  std::unique_ptr<Data> data_;
};

/// Rebuilds `rules` on `mesh` after change() alters the mesh (moved nodes, split edges), taking
/// the results of the tets the change left as they were. The cache is taken before the change:
/// its keys read the mesh's coordinates.
template <class Change>
void rebuild_rules(const cad::Model& model, const volume::VolumeMesh& mesh,
                   std::unique_ptr<ElementRules>& rules, Change&& change) {
  const ElementRulesOptions options = rules->options();
  ElementRulesCache previous(std::move(*rules));
  rules.reset();  // it points into the mesh being changed
  change();
  rules = std::make_unique<ElementRules>(model, mesh, options, std::move(previous));
}

/// Sum of every element rule's weights (throws for an invalid tet; does not fill the cache).
double total_volume(const ElementRules& rules, int order);
/// Sum of every boundary face rule's weights.
double total_area(const ElementRules& rules, int order);

}  // namespace nefem::quad
