// nefem — the abstract geometry interface of a B-rep (after deal.II's Manifold and Gmsh's GFace).
//
// A face is a parametric surface S: (u,v) -> R^3 restricted by trimming loops; an edge is a
// curve C: t -> R^3 with one pcurve p_f: t -> (u,v) on each face it bounds, so that
// S_f(p_f(t)) = C(t) to within the model tolerance. Units are those of the CAD file (mm for most
// STEP/IGES files, model units for built-ins); nefem never rescales.
//
// Orientation: a face knows its orientation in the shell. Its outward unit normal is
//   n(u,v) = sigma * (S_u x S_v) / |S_u x S_v|,  sigma = -1 if the face is reversed, else +1.
// "Outward" means out of the solid (or out of the flow domain, for a farfield domain).
//
// Implementations are immutable after construction and safe to evaluate from several threads.
#pragma once

#include <optional>
#include <span>
#include <vector>

#include "core/vec.hpp"

namespace nefem::cad {

struct Interval {
  double lo = 0, hi = 0;
  double length() const { return hi - lo; }
  bool contains(double t, double eps = 0) const { return t >= lo - eps && t <= hi + eps; }
};

struct ParamBox {
  Interval u, v;
};

/// S, S_u, S_v at one (u,v).
struct SurfacePoint {
  Vec3 x, du, dv;
};

/// C, C' at one t.
struct CurvePoint {
  Vec3 x, dt;
};

enum class SurfaceKind { Plane, Cylinder, Cone, Sphere, Torus, BSpline, Bezier, Revolution, Extrusion, Offset, Other };
enum class CurveKind { Line, Circle, Ellipse, BSpline, Bezier, Other };

const char* to_string(SurfaceKind k);
const char* to_string(CurveKind k);

/// Result of a point inversion: parameters of the closest point and its distance.
struct SurfaceProjection {
  Vec2 uv;
  Vec3 x;
  double distance = 0;
};

class FaceGeometry {
 public:
  virtual ~FaceGeometry() = default;

  virtual SurfacePoint eval(const Vec2& uv) const = 0;
  /// Batched evaluation; out.size() must equal uv.size().
  virtual void eval(std::span<const Vec2> uv, std::span<SurfacePoint> out) const;
  /// Parameter box of the trimmed face (the bounding box of its loops in (u,v)).
  virtual ParamBox bounds() const = 0;
  /// True when the face is reversed in its shell: the outward normal is -(S_u x S_v).
  virtual bool reversed() const = 0;
  virtual SurfaceKind kind() const = 0;
  /// A plane with an affine parametrisation: S(u,v) = o + u a + v b exactly.
  virtual bool is_planar() const = 0;
  /// Whether (u,v) lies inside the trimming loops (on the boundary counts as inside).
  virtual bool contains(const Vec2& uv) const = 0;
  /// Closest point on the (untrimmed) surface near the face; `guess` seeds a local Newton
  /// search, without it a global search over the face's box is made first.
  virtual SurfaceProjection project(const Vec3& x, const std::optional<Vec2>& guess = {}) const = 0;
  /// Parameter values strictly inside bounds() where S is less smooth than C^infinity: the
  /// interior knots of a B-spline (every one: a knot of multiplicity m on degree p is only
  /// C^(p-m)), sorted and distinct. Across the line u = u_breaks()[i] (or v = v_breaks()[j]) S
  /// is piecewise polynomial/rational, so a quadrature must not straddle it. Default: none
  /// (analytic surfaces).
  virtual std::vector<double> u_breaks() const { return {}; }
  virtual std::vector<double> v_breaks() const { return {}; }

  /// Outward unit normal at (u,v).
  Vec3 normal(const Vec2& uv) const;
  /// Parameters of the closest point (shortcut of project()).
  Vec2 invert(const Vec3& x, const std::optional<Vec2>& guess = {}) const { return project(x, guess).uv; }
};

class CurveGeometry {
 public:
  virtual ~CurveGeometry() = default;
  virtual CurvePoint eval(double t) const = 0;
  virtual Interval bounds() const = 0;
  virtual CurveKind kind() const = 0;
  /// Arc length over bounds().
  virtual double length() const = 0;
  /// A segment of a straight line: C(t) = a + t b exactly (up to reparametrisation).
  virtual bool is_straight() const = 0;
  /// Parameter of the closest point on the curve within bounds().
  virtual double invert(const Vec3& x, const std::optional<double>& guess = {}) const = 0;
  /// Parameter values strictly inside bounds() where C is less smooth than C^infinity (the
  /// interior knots of a B-spline), sorted and distinct. Default: none.
  virtual std::vector<double> breaks() const { return {}; }
};

/// The trace of an edge in a face's parameter plane.
class PCurve {
 public:
  virtual ~PCurve() = default;
  /// p(t) and p'(t), t in the edge's parameter interval.
  virtual Vec2 eval(double t) const = 0;
  virtual Vec2 deriv(double t) const = 0;
  /// Parameter values where p is less smooth than C^infinity (the interior knots of a 2D
  /// B-spline), sorted and distinct; they may lie outside the edge's range. Default: none.
  virtual std::vector<double> breaks() const { return {}; }
  /// p is a straight line in (u,v) with p' constant (p(t) = a + t b): a side on it is the chord.
  virtual bool is_line() const { return false; }
};

}  // namespace nefem::cad
