// nefem — a B-rep model: faces, edges, vertices, their adjacency, and reference figures.
//
// Entities are numbered 0..n-1 per kind in a fixed, deterministic order (OpenCASCADE's
// TopExp::MapShapes order). A Model owns its geometry and is movable, not copyable.
//
// Tolerances are relative to the model size L = diagonal of the bounding box:
//   Tolerances::length = 1e-9 L unless the caller sets another factor.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/vec.hpp"
#include "mesh/cad/geometry.hpp"

namespace nefem::cad {

/// Tolerances of a model, all derived from its size.
struct Tolerances {
  double size = 1;    ///< L: diagonal of the model's bounding box (model units)
  double rel = 1e-9;  ///< relative factor
  double length() const { return rel * size; }
};

/// One use of an edge by a face: the edge bounds `face`; `forward` is the edge's orientation in
/// the face's loop (already including the face's own orientation in the shell). A seam edge has
/// two uses on the same face, with two different pcurves.
struct EdgeUse {
  int face = -1;
  int loop = -1;  ///< index of the loop of `face` that holds this use
  bool forward = true;
  std::shared_ptr<const PCurve> pcurve;
  Interval range;  ///< the pcurve's parameter range (the edge's, also for degenerate edges)
};

struct Loop {
  std::vector<int> edges;  ///< edge ids in loop order
  std::vector<int> uses;   ///< for each, the index into Edge::uses
  bool outer = false;
};

struct Face {
  std::unique_ptr<FaceGeometry> geometry;
  std::vector<Loop> loops;
  int surface = -1;  ///< id of the distinct underlying surface
};

struct Edge {
  std::unique_ptr<CurveGeometry> geometry;  ///< null for a degenerate edge
  int v0 = -1, v1 = -1;
  bool degenerate = false;
  int curve = -1;  ///< id of the distinct underlying 3D curve (-1 when degenerate)
  double length = 0;
  /// The CAD's own tolerance of the edge (BRep_Tool::Tolerance): its 3D curve and the images of
  /// its pcurves lie within this distance of each other. Files can be far looser than nefem.
  double tolerance = 0;
  /// Measured gap: the largest distance between C(t) and S_f(p_f(t)) over the edge's uses, at
  /// 17 samples each. Real files often exceed their stated tolerance a few times over.
  double gap = 0;
  std::vector<EdgeUse> uses;
};

struct Vertex {
  Vec3 x;
  double moved = 0;  ///< how far LoadOptions::heal_gaps moved it from the file's point
  std::vector<int> edges;
};

/// Reference figures: exact when closed form, else integrated (integrate_figures).
struct ReferenceFigures {
  double volume = 0;  ///< 0 when the model is not a closed volume
  double area = 0;
  bool closed_form = false;
  /// Estimated relative error of the integrated figures (0 for closed forms): the larger of
  /// area's and volume's; BRepGProp's own (its largest over the faces) where it took every
  /// face, else sum_f |e_f| over the faces' absolute error estimates / |total|.
  double estimate = 0;
  /// Each face's integrated area, indexed by face id (integrate_figures; kept when a closed
  /// form or a file's figures override the totals).
  std::vector<double> face_area{};
  /// How far the file itself defines each face's area (absolute, by face id): its loops' closure
  /// gaps times its extent (loop_closure_bound in heal.hpp); 0 where the loops close exactly.
  /// A tiling of face f is exact when it is within max(1e-12 face_area[f], face_area_bound[f]).
  std::vector<double> face_area_bound{};
  /// Faces integrated by nefem's tensor rule rather than BRepGProp's (see integrate_figures).
  int faces_by_tensor_rule = 0;
  /// Trimmed faces integrated by nefem's Green's-theorem rule rather than BRepGProp's.
  int faces_by_green_rule = 0;
  /// The volume is the sum of those faces' cones from one point (every face took one of nefem's
  /// rules and the faces meet within the model's tolerance), not BRepGProp's.
  bool volume_by_faces = false;
  /// A healed model's figures are its own (face_figures.hpp); these are the file's as it was
  /// read (0 when not healed). They differ by about the gaps that healing closed.
  double file_volume = 0, file_area = 0;
};

enum class ModelSource { File, Builtin, Farfield };

/// How LoadOptions::heal_gaps closed an edge (mesh/cad/heal.hpp).
enum class HealRule {
  Trace,         ///< face `kept`'s trace is the edge; the pcurve on `moved` is its projection
  Intersection,  ///< both pcurves and the curve follow the intersection of the two surfaces
  Curve,         ///< the two traces agree; only the 3D curve, off them, becomes face `kept`'s trace
  Trim,  ///< the edge agrees with its faces; its ends slide along its curve to moved vertices
};

/// An edge closed by LoadOptions::heal_gaps. `kept` and `moved` are -1 for an Intersection and
/// a Trim, `moved` for a Curve.
struct HealedEdge {
  int edge = -1, kept = -1, moved = -1;
  double gap_before = 0, gap_after = 0;  ///< Edge::gap before and after
  HealRule rule = HealRule::Trace;
  double shift = 0;  ///< largest |C_healed(t) - C_file(t)| at 65 samples
};

class Model {
 public:
  struct Impl;  // adapter state (OpenCASCADE shape); opaque to users
  Model();
  ~Model();
  Model(Model&&) noexcept;
  Model& operator=(Model&&) noexcept;

  const std::string& name() const { return name_; }
  ModelSource source() const { return source_; }

  int num_faces() const { return static_cast<int>(faces_.size()); }
  int num_edges() const { return static_cast<int>(edges_.size()); }
  int num_vertices() const { return static_cast<int>(vertices_.size()); }
  int num_surfaces() const { return num_surfaces_; }
  /// Curves as the paper's tables count them: the non-degenerate edges (each a trimmed curve).
  int num_curves() const { return num_curves_; }
  /// Distinct underlying 3D curves (two edges on one line count once).
  int num_distinct_curves() const { return num_distinct_curves_; }
  int num_solids() const { return num_solids_; }

  const Face& face(int i) const { return faces_.at(i); }
  const Edge& edge(int i) const { return edges_.at(i); }
  const Vertex& vertex(int i) const { return vertices_.at(i); }

  /// Edges of a face (each once, seams included once), sorted.
  std::vector<int> face_edges(int f) const;
  /// Faces adjacent to an edge (each once), sorted.
  std::vector<int> edge_faces(int e) const;
  /// Number of face uses of each non-degenerate edge is 2 on a closed shell; edges with one use
  /// are free (open boundary).
  std::vector<int> free_edges() const;

  /// A closed, consistently oriented shell (or set of shells) bounding a positive volume.
  bool closed() const { return closed_; }
  const ReferenceFigures& reference() const { return reference_; }
  Box3 bbox() const { return bbox_; }
  const Tolerances& tolerances() const { return tol_; }
  /// Min and max length of the non-degenerate edges.
  double min_curve_length() const;
  double max_curve_length() const;
  /// Largest measured edge gap of the model (see Edge::gap).
  double max_edge_gap() const;
  /// Edges closed by LoadOptions::heal_gaps, in edge order (empty when healing was off).
  const std::vector<HealedEdge>& healed_edges() const { return healed_; }
  /// Whether the model was loaded with LoadOptions::heal_gaps (a farfield domain inherits it).
  bool heal_gaps() const { return heal_gaps_; }

  /// The adapter's native shape (a const TopoDS_Shape*) for meshers that take it, e.g.
  /// gmsh::model::occ::importShapesNativePointer. Never null.
  const void* native_shape() const;

  /// Adapter access (mesh/cad only).
  Impl& impl() { return *impl_; }
  const Impl& impl() const { return *impl_; }

 private:
  friend class ModelBuilder;
  std::string name_;
  ModelSource source_ = ModelSource::File;
  std::vector<Face> faces_;
  std::vector<Edge> edges_;
  std::vector<Vertex> vertices_;
  int num_surfaces_ = 0, num_curves_ = 0, num_distinct_curves_ = 0, num_solids_ = 0;
  bool closed_ = false;
  ReferenceFigures reference_;
  Box3 bbox_;
  Tolerances tol_;
  std::vector<HealedEdge> healed_;
  bool heal_gaps_ = false;
  std::unique_ptr<Impl> impl_;
};

/// Farfield domain: the flow region between an outer boundary and the body.
enum class FarfieldShape { Box, Sphere };
struct FarfieldSpec {
  FarfieldShape shape = FarfieldShape::Box;
  /// The outer boundary is K times the body's size L = max bounding-box extent: a cube of side
  /// K L, or a sphere of diameter K L, centred at the bounding-box centre. K > 1.
  double factor = 10;
};
/// Parses "box:K" or "sphere:K"; throws BadUsage otherwise.
FarfieldSpec parse_farfield(const std::string& text);

struct LoadOptions {
  /// Convert every face and edge to NURBS (BRepBuilderAPI_NurbsConvert). Off by default: the
  /// native analytic geometry is already exact and cheaper to evaluate.
  bool convert_to_nurbs = false;
  /// Sewing tolerance, relative to the model size, for files of loose patches.
  double sew_rel_tolerance = 1e-6;
  /// Accept an open shell (no volume); otherwise loading one is a BadInput error.
  bool allow_open = false;
  /// Close the slits between faces that disagree on a shared edge (mesh/cad/heal.hpp): where one
  /// face's trace of the edge lies on the other face's surface (to 1e-12 of the model size) and
  /// the two traces are further apart than the model tolerance, that trace becomes the edge.
  /// Off by default: it moves the other face's boundary by up to the file's gap, so the file's
  /// own figures (BRepGProp, kept as the reference) no longer describe the model exactly.
  bool heal_gaps = false;
};

/// Loads a model from "builtin:NAME" or a .step/.stp/.iges/.igs/.brep/.brp file. Loose faces
/// are sewn, a closed shell becomes a solid, and solids are oriented outward.
/// Throws Error(BadInput) naming the file and the remedy.
Model load_model(const std::string& spec, const LoadOptions& options = {});

/// How integrate_figures integrates a face.
enum class FigureRule {
  Best,       ///< the tensor rule on untrimmed faces, Green's theorem on trimmed ones
  BRepGProp,  ///< BRepGProp's adaptive rule everywhere (to compare the two)
};

/// The figures of a model's shape, independent of any closed form: area = sum_f |F_f| and
/// volume = sum_f (1/3) int_F (x - o) . n dA (n outward).
/// - A face that is its whole parameter box (one loop of iso-lines around the box: an untrimmed
///   patch) is integrated by a tensor Gauss-Legendre rule on every knot span of its surface,
///   8, 16, 32 points per direction until two orders agree to 1e-13 relative: the integrand is
///   smooth on each span, so this converges exponentially. A face of more than 4096 span
///   rectangles keeps BRepGProp's figures (a bound on the work).
/// - A trimmed face is integrated by Green's theorem in its (u,v): with
///   H(u,v) = int_{u0}^{u} h(s,v) ds, h = |S_u x S_v| (area) or (S - o) . (S_u x S_v) (volume),
///   int_D h = +-oint H dv over its loops' pcurves. The inner integral is cut at the surface's u
///   knots; the loop at each pcurve's knots and where it crosses a knot line of the face, so
///   both integrands are smooth on every piece; Gauss-Legendre at 8, 16, 24, 32, 48 points until
///   two orders agree to 1e-13. A face too costly (over 2e5 pieces times u spans), one with an edge
///   without a pcurve or one that does not converge keeps BRepGProp's adaptive rule (eps 1e-12).
///   BRepGProp stalls: it reports 2.4e-5 as its own error on onera_m6_blunt_te.igs's 47-span
///   patches, is 9.3e-12 off the closed form of sphere_nurbs_face.igs while reporting 9e-16, and
///   1.7e-10 off the Green figure on crank_arm.brep's face 38 while reporting 1.7e-14.
/// - The volume is the sum of the faces' cones from one point o (the box centre) only when every
///   face took one of these rules (BRepGProp's parts are coned from other points) and the faces
///   meet within the model's tolerance (max_edge_gap <= tolerances().length(): otherwise the sum
///   depends on o); else BRepGProp's volume of the shape (ReferenceFigures::volume_by_faces).
/// ReferenceFigures::estimate sums the faces' own error estimates (the last two orders apart).
ReferenceFigures integrate_figures(const Model& m, FigureRule rule = FigureRule::Best);

/// The model's shape (or only the listed faces, as a compound) as OpenCASCADE BREP text.
std::string brep_text(const Model& m, const std::vector<int>& faces = {});

/// Rebuilds a model from BREP text written by brep_text() (the copy embedded in a .nefem.h5
/// file), with the same entity numbering. `name` is used in messages.
/// `reference`, when given, replaces BRepGProp's figures (a file keeps its exact ones).
Model load_brep_text(const std::string& text, const std::string& name,
                     const LoadOptions& options = {},
                     const std::optional<ReferenceFigures>& reference = std::nullopt);

/// The names accepted after "builtin:".
std::vector<std::string> builtin_names();

/// The flow domain between the farfield and a closed body; its reference volume is the
/// farfield's closed-form volume minus the body's reference volume.
Model make_farfield(const Model& body, const FarfieldSpec& spec);

}  // namespace nefem::cad
