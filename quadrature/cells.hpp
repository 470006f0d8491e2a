// nefem — integration cells: curvilinear surface triangles on one CAD face, the cones over them
// (paper Eq. (1)), straight tetrahedra, and the physical quadratures they carry (DESIGN.md §3-4).
//
// Reference triangle T = {(xi,eta) >= 0, xi+eta <= 1}; barycentrics l0 = 1-xi-eta, l1 = xi,
// l2 = eta. Corner i has reference barycentric e_i. Side k runs from corner a = k to b = k+1 mod 3
// (side 0: 0->1, side 1: 1->2, side 2: 2->0), parametrised by s in [0,1], s = l_b/(l_a+l_b).
//
// Surface cell map (edge blending, linear blending of the curved sides' corrections):
//   U(l) = sum_i l_i U_i + sum_k (l_a+l_b) c_k(l_b/(l_a+l_b)),
//   c_k(s) = g_k(s) - ((1-s) g_k(0) + s g_k(1)),                 (zero for a straight side)
// with U_i the corner (u,v) and g_k the side's curve in (u,v). The term vanishes where
// l_a+l_b = 0 (the corner opposite side k). Corners are interpolated exactly; side k is
// g_k(s) plus the linear interpolant of its endpoint mismatch (<= the validation tolerance,
// zero when the endpoints coincide with the corners). Then x(xi,eta) = S(U(xi,eta)) and
//   dx/dxi x dx/deta = det(dU/d(xi,eta)) (S_u x S_v).
// Orientation: sigma = -1 if the face is reversed in its shell, else +1. A cell is positively
// oriented where sigma * det(dU/d(xi,eta)) > 0; then dx/dxi x dx/deta points along the exact
// outward normal n = sigma (S_u x S_v)/|S_u x S_v|.
//
// Surface rule: x_q = S(U(p_q)), w_q = w_ref,q |det dU/d(xi,eta)| |S_u x S_v|, n_q exact.
// The reference rule depends on the cell (CellRules::for_cell), because the blend term of a
// curved side k is smooth everywhere but at the corner opposite it, where it is homogeneous of
// degree 1 in (l_a,l_b) (its Jacobian depends on the direction of approach):
//   - no curved side:  triangle_rule(q) (symmetric, fewest points);
//   - one curved side: collapsed (Duffy) rule with its collapse vertex at the opposite corner,
//     Gauss-Jacobi(0,1) x Gauss-Legendre, ceil((q+1)/2)^2 points; the map is smooth in the
//     collapsed coordinates, so convergence stays exponential;
//   - two or three:    the triangle is cut at its edge midpoints; the three corner pieces take
//     collapsed rules at their corner, the middle piece triangle_rule(q).
// Each of these is exact for polynomials of degree q in (xi,eta). All sides straight on a planar
// face (is_planar()) is affine: three evaluations of S, no per-point evaluation.
//
// Blended triangle (an interior face with curved edges, DESIGN §3): corners x_i and, per side k,
// an optional space curve g_k(s) from corner a = k to b = k+1 (s = l_b/(l_a+l_b)):
//   X(l) = sum_i l_i x_i + sum_{k curved} (l_a+l_b) [g_k(s) - ((1-s) g_k(0) + s g_k(1))].
// Same blend as the surface cell's, in R^3: corners exact, side k is g_k(s) (plus the linear
// interpolant of its endpoint mismatch, zero when the curve ends at the corners); a face with one
// curved side is the ruled surface from the opposite corner. A curve may be given in either
// direction (BlendSide::reversed: g_k(s) = C(1-s)). Its rule selection is the surface cell's
// (collapsed rules for curved sides, CellRules::for_sides), for the same corner non-smoothness.
//
// Cone cell (paper Eq. (1)): base map F(xi,eta) (a surface cell, a blended triangle, or a flat
// triangle F = x0 + xi (x1-x0) + eta (x2-x0)) and apex a:
//   Psi(xi,eta,theta) = (1-theta) F(xi,eta) + theta a,   theta in [0,1],
//   det dPsi/d(xi,eta,theta) = (1-theta)^2 (F_xi x F_eta) . (a - F).
// SIGN CONVENTION: nefem uses the volume element
//   J(xi,eta,theta) = (1-theta)^2 j(xi,eta),   j = (F_xi x F_eta) . (F - a) = -det dPsi,
// which is positive when the base is oriented outward (dF_xi x dF_eta along the outward
// normal: a positively oriented surface cell, or a flat triangle counter-clockwise seen from
// outside) and the apex lies on its inner side. Weights are SIGNED: w = w_base w_theta j, so a
// closed oriented surface coned from any point gives the exact (signed) enclosed volume, and an
// invalid cell shows up as negative weights (see validity()).
// Cone rule: base reference rule (as for the surface rule, exact to degree q) times
// Gauss-Jacobi(2,0) in theta with n = ceil((q+1)/2) points, which absorbs (1-theta)^2 and is
// exact for (1-theta)^k, k <= q. For a flat base, f(Psi) for f of degree q is
// sum_k (1-theta)^k Q_k(xi,eta) with deg Q_k <= q and j is constant, so straight cones are exact
// to degree q. A flat cone (flat base, an affine surface cell, or a blended triangle without a
// curved side) uses tet_rule(q) instead.
//
// Validity: j depends only on the base point, so it is sampled on the base only: at the base
// quadrature points and on a lattice of (2q+4) nodes per direction of T (nodes pulled towards
// the centroid by a relative 1e-6, so that corners are approached along the bisector). The
// report gives min j / mean |j| and the number of samples with j <= 0. Surface orientation
// (sigma det dU/d(xi,eta)) is reported the same way.
//
// Lifetimes: a SurfaceCell holds a non-owning pointer to its FaceGeometry (owned by the Model)
// and shares ownership of its pcurves. Everything here is stateless and thread-safe; nothing
// prints. Bad data throws nefem::Error(ErrorKind::BadInput), a negative order BadUsage.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <variant>
#include <vector>

#include "core/vec.hpp"
#include "mesh/cad/geometry.hpp"
#include "quadrature/reference_rules.hpp"

namespace nefem::quad {

using Mat2 = Eigen::Matrix2d;

enum class SideKind { Straight, Cubic, PCurve };

/// One side of a surface cell, from corner a to corner b, as a curve g(s), s in [0,1], in (u,v).
struct CellSide {
  SideKind kind = SideKind::Straight;
  std::array<Vec2, 4> control{};  ///< Cubic: Bezier control points b0..b3 (b0, b3 = corners)
  std::shared_ptr<const cad::PCurve> pcurve;  ///< PCurve: g(s) = p(t0 + s (t1 - t0))
  double t0 = 0, t1 = 0;
  /// A pcurve that is a line in (u,v) (cad::PCurve::is_line): g(s) is its chord, so the edge
  /// blend adds nothing and map_uv() skips it. The side keeps its kind (and its rules).
  bool linear = false;

  static CellSide straight() { return {}; }
  static CellSide cubic(const Vec2& b0, const Vec2& b1, const Vec2& b2, const Vec2& b3);
  static CellSide on_pcurve(std::shared_ptr<const cad::PCurve> p, double t0, double t1);
  bool curved() const { return kind != SideKind::Straight; }
  /// g(s), g'(s) of a curved side (not for straight ones: their chord is the cell's).
  Vec2 curve_point(double s) const;
  Vec2 curve_deriv(double s) const;
  /// The piece s in [s0, s1] reparametrised over [0,1]: the pcurve's range [t(s0), t(s1)], a
  /// cubic's de Casteljau sub-arc (exact), a straight side stays straight.
  CellSide restricted(double s0, double s1) const;
};

/// The blended map to (u,v) at one reference point.
struct UvMap {
  Vec2 uv;
  Mat2 jac;  ///< d(u,v)/d(xi,eta): column 0 = d/dxi, column 1 = d/deta
};

/// The full map at one reference point.
struct CellPoint {
  Vec2 uv;
  Mat2 jac;           ///< d(u,v)/d(xi,eta)
  Vec3 x, dxi, deta;  ///< S(U), dx/dxi, dx/deta
  Vec3 normal;        ///< exact outward unit normal (zero where S_u x S_v = 0, e.g. at a pole)
  double area_density = 0;  ///< |dx/dxi x dx/deta| = |det jac| |S_u x S_v|
};

class SurfaceCell {
 public:
  /// Default endpoint tolerance, relative: |g_k(0) - U_a| <= tol max(1, max_i |U_i|_inf).
  static constexpr double kDefaultTol = 1e-7;

  /// Validates that every curved side's endpoints are its corners within the tolerance, and
  /// that `face` is not null; throws Error(BadInput) otherwise. Orientation is not enforced
  /// (see orientation()).
  SurfaceCell(const cad::FaceGeometry* face, const std::array<Vec2, 3>& corners,
              const std::array<CellSide, 3>& sides = {}, double tol = kDefaultTol);

  const cad::FaceGeometry& face() const { return *face_; }
  const cad::FaceGeometry* face_ptr() const { return face_; }
  const std::array<Vec2, 3>& corners() const { return corners_; }
  const Vec2& corner(int i) const { return corners_[i]; }
  const CellSide& side(int k) const { return sides_[k]; }
  double sigma() const { return sigma_; }
  int curved_sides() const;
  /// All sides straight in (u,v) and the face an affine plane: x is affine in (xi,eta).
  bool affine() const { return affine_; }
  /// The (u,v) tolerance the sides' ends were checked with (relative, as the constructor's);
  /// pieces of the cell (breaks.hpp) are checked with it too.
  double tolerance() const { return tol_; }

  /// g_k(s) and g_k'(s) (straight sides: the chord).
  Vec2 side_point(int k, double s) const;
  Vec2 side_tangent(int k, double s) const;

  UvMap map_uv(double xi, double eta) const;
  CellPoint map(double xi, double eta) const;

 private:
  const cad::FaceGeometry* face_ = nullptr;
  std::array<Vec2, 3> corners_;
  std::array<CellSide, 3> sides_;
  std::array<std::array<Vec2, 2>, 3> ends_;  // g_k(0), g_k(1)
  double sigma_ = 1;
  bool affine_ = false;
  double tol_ = kDefaultTol;
};

/// Physical quadrature on a piece of boundary: points, weights, exact outward unit normals.
struct FaceRule {
  std::vector<Vec3> points;
  std::vector<double> weights;
  std::vector<Vec3> normals;
  std::size_t size() const { return points.size(); }
  void append(const FaceRule& other);
};

/// Physical quadrature on a volume: points and weights.
struct VolumeRule {
  std::vector<Vec3> points;
  std::vector<double> weights;
  std::size_t size() const { return points.size(); }
  void append(const VolumeRule& other);
};

/// Min of the sampled Jacobian over its mean absolute value, and how many samples had J <= 0.
struct JacobianReport {
  double min_ratio = 0;
  int negative_points = 0;
  int samples = 0;
  bool valid() const { return negative_points == 0 && min_ratio > 0; }
};

/// The reference rules of one order q, built once and reused for many cells.
class CellRules {
 public:
  explicit CellRules(int order);
  int order() const { return order_; }
  /// The reference rule for a cell's set of curved sides (see the header comment).
  const TriangleRule& for_cell(const SurfaceCell& cell) const;
  /// The same selection from the set of curved sides.
  const TriangleRule& for_sides(const std::array<bool, 3>& curved) const;
  /// The rule for a map smooth on T but at the corners flagged (homogeneous of degree 1 there):
  /// straight() for none, collapsed(i) for corner i alone, split() for two or three.
  const TriangleRule& for_corners(const std::array<bool, 3>& singular) const;
  const TriangleRule& straight() const { return straight_; }
  const TriangleRule& collapsed(int corner) const { return collapsed_[corner]; }
  const TriangleRule& split() const { return split_; }
  const Rule1D& theta() const { return theta_; }  ///< Gauss-Jacobi(2,0), ceil((q+1)/2) points
  const TetRule& tet() const { return tet_; }

 private:
  int order_ = 0;
  TriangleRule straight_, split_;
  std::array<TriangleRule, 3> collapsed_;
  Rule1D theta_;
  TetRule tet_;
};

FaceRule surface_rule(const SurfaceCell& cell, const CellRules& rules);
/// Appends the cell's rule to `out` (no temporary rule: a face's cells fill one FaceRule).
void append_surface_rule(const SurfaceCell& cell, const CellRules& rules, FaceRule& out);
FaceRule surface_rule(const SurfaceCell& cell, int order);
double area(const SurfaceCell& cell, int order);
/// The same with the reference rules built once (a loop over many cells).
double area(const SurfaceCell& cell, const CellRules& rules);
/// sigma det d(u,v)/d(xi,eta) sampled at the quadrature points and the lattice.
JacobianReport orientation(const SurfaceCell& cell, const CellRules& rules);
JacobianReport orientation(const SurfaceCell& cell, int order);

/// Flat triangle base; its orientation is the vertex order (x1-x0) x (x2-x0).
struct FlatTriangle {
  std::array<Vec3, 3> x;
};

struct ConeBasePoint {
  Vec3 x, dxi, deta;
};

/// A curve in R^3 over s in [0,1]: eval(s) = {C(s), C'(s)} (CurvePoint::dt is d/ds).
/// Implementations are immutable and thread-safe.
class SpaceCurve {
 public:
  virtual ~SpaceCurve() = default;
  virtual cad::CurvePoint eval(double s) const = 0;
};

/// One side of a blended triangle: straight (no curve), or a curve run forward (g(s) = C(s)) or
/// reversed (g(s) = C(1-s), g'(s) = -C'(1-s)).
struct BlendSide {
  std::shared_ptr<const SpaceCurve> curve;
  bool reversed = false;
  bool curved() const { return static_cast<bool>(curve); }
};

class BlendedTriangle {
 public:
  static constexpr double kDefaultTol = 1e-7;
  /// Validates that every curved side's ends are its corners within
  /// tol * max(1, max_i |x_i|_inf); throws Error(BadInput) otherwise.
  BlendedTriangle(const std::array<Vec3, 3>& corners, const std::array<BlendSide, 3>& sides = {},
                  double tol = kDefaultTol);

  const std::array<Vec3, 3>& corners() const { return corners_; }
  const BlendSide& side(int k) const { return sides_[k]; }
  int curved_sides() const;
  std::array<bool, 3> curved() const;
  /// g_k(s) and g_k'(s) (straight sides: the chord).
  Vec3 side_point(int k, double s) const;
  Vec3 side_tangent(int k, double s) const;
  /// X, dX/dxi, dX/deta at a reference point (of the piece, for a piece).
  ConeBasePoint map(double xi, double eta) const;

  /// The restriction to the sub-triangle `ref` of T (corners in (xi,eta), counter-clockwise):
  /// its map is X(A(xi,eta)), A the affine map of T onto `ref`, with the chain-rule derivatives.
  /// Used to integrate X piecewise where a side's curve has breaks (its knots, or the knot lines
  /// it crosses): X is smooth off the rays from each curved side's opposite corner through its
  /// breaks, so pieces cut along those rays are smooth. corners() and side() stay the whole's.
  BlendedTriangle piece(const std::array<Vec2, 3>& ref) const;
  bool is_piece() const { return piece_.has_value(); }
  /// The corners of the map's domain where X is not smooth (homogeneous of degree 1): the whole
  /// triangle's corner opposite each curved side, as a corner of the piece.
  std::array<bool, 3> singular_corners() const;

 private:
  ConeBasePoint map_whole(double xi, double eta) const;
  std::array<Vec3, 3> corners_;
  std::array<BlendSide, 3> sides_;
  std::array<std::array<Vec3, 2>, 3> ends_;  // g_k(0), g_k(1)
  std::optional<std::array<Vec2, 3>> piece_;
};

struct ConeCell {
  std::variant<FlatTriangle, SurfaceCell, BlendedTriangle> base;
  Vec3 apex = Vec3::Zero();

  /// Flat base (a FlatTriangle, an affine surface cell, a blended triangle with no curved side):
  /// the cone is a straight tet.
  bool flat() const;
  ConeBasePoint base_point(double xi, double eta) const;
  Vec3 map(double xi, double eta, double theta) const;
  /// j(xi,eta) = (F_xi x F_eta) . (F - a); the volume element is (1-theta)^2 j.
  double base_jacobian(double xi, double eta) const;
};

VolumeRule cone_rule(const ConeCell& cone, const CellRules& rules);
VolumeRule cone_rule(const ConeCell& cone, int order);
double volume(const ConeCell& cone, int order);
JacobianReport validity(const ConeCell& cone, const CellRules& rules);
/// The base reference points (xi,eta) at which validity() samples j: the base rule's points, then
/// the lattice. j is affine in the apex, j = n.F - n.a with n = F_xi x F_eta, so callers that
/// search for an apex sample n and F there once (ConeBaseSamples).
std::vector<std::array<double, 2>> validity_points(const ConeCell& cone, const CellRules& rules);
JacobianReport validity(const ConeCell& cone, int order);

/// A cone's base sampled once at validity_points: n = F_xi x F_eta, F, and n.F. For any apex a,
/// validity(samples, a) is validity(cone with apex a, rules), bit for bit (j = n.(F - a) both
/// ways), without evaluating the base again; j_affine(i, a) = n.F - n.a is the cheaper form that
/// an apex search compares (equal up to round-off).
struct ConeBaseSamples {
  std::vector<Vec3> n, x;
  std::vector<double> nx;
  /// `lift_poles`: a sample whose area density |n| is below 1e-3 of the cell's mean (at a pole,
  /// where S_u x S_v vanishes and every cone's Jacobian ratio with it) counts as if it had the
  /// mean, in its own direction (no sign changes). For the layer's choice of tops; the element
  /// rules' own apex search keeps the plain samples.
  ConeBaseSamples(const ConeCell& cone, const CellRules& rules, bool lift_poles = false);
  ConeBaseSamples() = default;  ///< no samples
  double j_affine(std::size_t i, const Vec3& a) const { return nx[i] - n[i].dot(a); }
};
JacobianReport validity(const ConeBaseSamples& samples, const Vec3& apex);

/// The point a of the box |a_i - centre_i| <= reach that sees every sample with the largest
/// margin: it maximises t subject to n_k . a + t |n_k| <= n_k . F_k (the distance from a to each
/// sample's tangent plane, on the side where j > 0) and n . a <= bound for each of `also`
/// (core/lp.hpp). The point and its margin t; nothing when there is no sample or the programme
/// fails. t > 0: every cone from a over these samples is valid; t <= 0: none of the box is.
struct DeepestApex {
  Vec3 point;
  double margin = 0;
};
struct HalfSpace {  ///< n . a <= bound
  Vec3 n;
  double bound = 0;
};
std::optional<DeepestApex> deepest_apex(const std::vector<const ConeBaseSamples*>& samples,
                                        const Vec3& centre, double reach,
                                        const std::vector<HalfSpace>& also = {});

/// Standard rule on a straight tetrahedron: x = v0 + xi (v1-v0) + eta (v2-v0) + zeta (v3-v0),
/// w = w_ref |det| (unsigned: any vertex order), exact to degree rules.order().
VolumeRule straight_tet_rule(const std::array<Vec3, 4>& v, const CellRules& rules);
VolumeRule straight_tet_rule(const std::array<Vec3, 4>& v, int order);

}  // namespace nefem::quad
