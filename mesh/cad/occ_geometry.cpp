#include "mesh/cad/occ_geometry.hpp"

#include <BRepGProp.hxx>
#include <BRepTools.hxx>
#include <BRep_Tool.hxx>
#include <GProp_GProps.hxx>
#include <Geom2dAdaptor_Curve.hxx>
#include <Geom2d_BSplineCurve.hxx>
#include <GeomAPI_ProjectPointOnCurve.hxx>
#include <GeomAPI_ProjectPointOnSurf.hxx>
#include <GeomAdaptor_Curve.hxx>
#include <GeomAdaptor_Surface.hxx>
#include <Geom_BSplineCurve.hxx>
#include <Geom_BSplineSurface.hxx>
#include <TColStd_Array1OfReal.hxx>
#include <gp_Pnt.hxx>
#include <gp_Pnt2d.hxx>
#include <gp_Vec.hxx>
#include <gp_Vec2d.hxx>

#include <algorithm>
#include <cmath>

namespace nefem::cad {
namespace {

Vec3 to_vec(const gp_XYZ& p) { return {p.X(), p.Y(), p.Z()}; }

SurfaceKind surface_kind(GeomAbs_SurfaceType t) {
  switch (t) {
    case GeomAbs_Plane: return SurfaceKind::Plane;
    case GeomAbs_Cylinder: return SurfaceKind::Cylinder;
    case GeomAbs_Cone: return SurfaceKind::Cone;
    case GeomAbs_Sphere: return SurfaceKind::Sphere;
    case GeomAbs_Torus: return SurfaceKind::Torus;
    case GeomAbs_BSplineSurface: return SurfaceKind::BSpline;
    case GeomAbs_BezierSurface: return SurfaceKind::Bezier;
    case GeomAbs_SurfaceOfRevolution: return SurfaceKind::Revolution;
    case GeomAbs_SurfaceOfExtrusion: return SurfaceKind::Extrusion;
    case GeomAbs_OffsetSurface: return SurfaceKind::Offset;
    default: return SurfaceKind::Other;
  }
}

CurveKind curve_kind(GeomAbs_CurveType t) {
  switch (t) {
    case GeomAbs_Line: return CurveKind::Line;
    case GeomAbs_Circle: return CurveKind::Circle;
    case GeomAbs_Ellipse: return CurveKind::Ellipse;
    case GeomAbs_BSplineCurve: return CurveKind::BSpline;
    case GeomAbs_BezierCurve: return CurveKind::Bezier;
    default: return CurveKind::Other;
  }
}

// A B-spline whose poles are collinear within `tol` is geometrically straight.
bool collinear_poles(const Handle(Geom_BSplineCurve)& c, double tol) {
  const gp_Pnt a = c->Pole(1), b = c->Pole(c->NbPoles());
  const gp_Vec ab(a, b);
  const double len = ab.Magnitude();
  if (len <= tol) return false;
  const gp_Vec dir = ab / len;
  for (int i = 2; i < c->NbPoles(); ++i) {
    if (gp_Vec(a, c->Pole(i)).Crossed(dir).Magnitude() > tol) return false;
  }
  return true;
}

// The knots of a B-spline basis (every interior knot is a break: continuity C^(p-m) < C^inf)
// strictly inside (lo, hi), repeated over the period if the basis is periodic.
std::vector<double> knots_inside(const TColStd_Array1OfReal& knots, bool periodic, double lo,
                                 double hi) {
  std::vector<double> out;
  const double first = knots(knots.Lower()), last = knots(knots.Upper()), period = last - first;
  const double eps = 1e-12 * std::max({hi - lo, std::abs(lo), std::abs(hi), 1e-300});
  const auto add = [&](double k) {
    if (k > lo + eps && k < hi - eps) out.push_back(k);
  };
  for (int i = knots.Lower(); i <= knots.Upper(); ++i) {
    if (!periodic) {
      add(knots(i));
      continue;
    }
    if (i == knots.Upper() || !(period > 0)) continue;  // the last knot is the first shifted
    const double k = knots(i);
    for (double shift = std::floor((lo - k) / period) * period; k + shift < hi; shift += period)
      add(k + shift);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end(), [&](double a, double b) { return b - a <= eps; }),
            out.end());
  return out;
}

std::vector<double> curve_breaks(const Handle(Adaptor3d_Curve) & c, double lo, double hi) {
  if (c.IsNull() || c->GetType() != GeomAbs_BSplineCurve) return {};
  const Handle(Geom_BSplineCurve) b = c->BSpline();
  return knots_inside(b->Knots(), b->IsPeriodic(), lo, hi);
}

}  // namespace

// ------------------------------------------------------------------------------------------
OccFace::OccFace(const TopoDS_Face& face, double tolerance) : face_(face), tol_(tolerance) {
  surface_ = BRep_Tool::Surface(face_);
  BRepTools::UVBounds(face_, box_.u.lo, box_.u.hi, box_.v.lo, box_.v.hi);
  reversed_ = face_.Orientation() == TopAbs_REVERSED;
  kind_ = surface_kind(GeomAdaptor_Surface(surface_).GetType());
  classifier_ = std::make_unique<BRepTopAdaptor_FClass2d>(face_, tol_);
  // Knot lines inside the face's box: B-spline surfaces in both directions; surfaces of
  // extrusion (u = the basis curve's parameter) and revolution (v = the curve's parameter) on
  // a B-spline basis curve.
  GeomAdaptor_Surface adaptor(surface_);
  switch (adaptor.GetType()) {
    case GeomAbs_BSplineSurface: {
      const Handle(Geom_BSplineSurface) b = adaptor.BSpline();
      u_breaks_ = knots_inside(b->UKnots(), b->IsUPeriodic(), box_.u.lo, box_.u.hi);
      v_breaks_ = knots_inside(b->VKnots(), b->IsVPeriodic(), box_.v.lo, box_.v.hi);
      break;
    }
    case GeomAbs_SurfaceOfExtrusion:
      u_breaks_ = curve_breaks(adaptor.BasisCurve(), box_.u.lo, box_.u.hi);
      break;
    case GeomAbs_SurfaceOfRevolution:
      v_breaks_ = curve_breaks(adaptor.BasisCurve(), box_.v.lo, box_.v.hi);
      break;
    default:
      break;
  }
}

SurfacePoint OccFace::eval(const Vec2& uv) const {
  gp_Pnt p;
  gp_Vec du, dv;
  surface_->D1(uv.x(), uv.y(), p, du, dv);
  return {to_vec(p.XYZ()), to_vec(du.XYZ()), to_vec(dv.XYZ())};
}

bool OccFace::contains(const Vec2& uv) const {
  const TopAbs_State s = classifier_->Perform(gp_Pnt2d(uv.x(), uv.y()));
  return s == TopAbs_IN || s == TopAbs_ON;
}

// Newton on the distance squared, with the full Hessian (second derivatives of S).
SurfaceProjection OccFace::newton(const Vec3& x, Vec2 uv) const {
  const double du_span = box_.u.length(), dv_span = box_.v.length();
  for (int it = 0; it < 30; ++it) {
    gp_Pnt p;
    gp_Vec su, sv, suu, svv, suv;
    surface_->D2(uv.x(), uv.y(), p, su, sv, suu, svv, suv);
    const Vec3 r = to_vec(p.XYZ()) - x;
    const Vec3 Su = to_vec(su.XYZ()), Sv = to_vec(sv.XYZ());
    const Vec2 g(Su.dot(r), Sv.dot(r));
    Eigen::Matrix2d H;
    H << Su.dot(Su) + to_vec(suu.XYZ()).dot(r), Su.dot(Sv) + to_vec(suv.XYZ()).dot(r),
        Su.dot(Sv) + to_vec(suv.XYZ()).dot(r), Sv.dot(Sv) + to_vec(svv.XYZ()).dot(r);
    Eigen::Matrix2d G;  // Gauss-Newton fallback where H is not positive definite
    G << Su.dot(Su), Su.dot(Sv), Su.dot(Sv), Sv.dot(Sv);
    Vec2 step;
    if (H.determinant() > 1e-14 * G.determinant() && H(0, 0) > 0)
      step = H.ldlt().solve(-g);
    else
      step = G.ldlt().solve(-g);
    if (!step.allFinite()) break;
    // Keep the step bounded by the face's parameter box.
    const double scale = std::max({std::abs(step.x()) / (0.5 * du_span + 1e-300),
                                   std::abs(step.y()) / (0.5 * dv_span + 1e-300), 1.0});
    uv += step / scale;
    if (step.norm() <= 1e-15 * (std::abs(uv.x()) + std::abs(uv.y()) + du_span + dv_span)) break;
  }
  const Vec3 px = eval(uv).x;
  return {uv, px, (px - x).norm()};
}

SurfaceProjection OccFace::project(const Vec3& x, const std::optional<Vec2>& guess) const {
  if (guess) return newton(x, *guess);
  GeomAPI_ProjectPointOnSurf proj(gp_Pnt(x.x(), x.y(), x.z()), surface_, box_.u.lo, box_.u.hi,
                                  box_.v.lo, box_.v.hi, Extrema_ExtAlgo_Grad);
  Vec2 uv(0.5 * (box_.u.lo + box_.u.hi), 0.5 * (box_.v.lo + box_.v.hi));
  if (proj.NbPoints() > 0) {
    double u, v;
    proj.LowerDistanceParameters(u, v);
    uv = {u, v};
  }
  SurfaceProjection best = newton(x, uv);
  return best;
}

// ------------------------------------------------------------------------------------------
OccCurve::OccCurve(const TopoDS_Edge& edge) {
  double f = 0, l = 0;
  curve_ = BRep_Tool::Curve(edge, f, l);
  range_ = {f, l};
  GeomAdaptor_Curve adaptor(curve_, f, l);
  kind_ = curve_kind(adaptor.GetType());
  GProp_GProps props;
  BRepGProp::LinearProperties(edge, props);
  length_ = props.Mass();
  straight_ = kind_ == CurveKind::Line;
  if (kind_ == CurveKind::BSpline) {
    const Handle(Geom_BSplineCurve) b = adaptor.BSpline();
    straight_ = collinear_poles(b, 1e-12 * length_);
    breaks_ = knots_inside(b->Knots(), b->IsPeriodic(), f, l);
  }
}

CurvePoint OccCurve::eval(double t) const {
  gp_Pnt p;
  gp_Vec d;
  curve_->D1(t, p, d);
  return {to_vec(p.XYZ()), to_vec(d.XYZ())};
}

double OccCurve::invert(const Vec3& x, const std::optional<double>& guess) const {
  double t = 0.5 * (range_.lo + range_.hi);
  if (guess) {
    t = *guess;
  } else {
    GeomAPI_ProjectPointOnCurve proj(gp_Pnt(x.x(), x.y(), x.z()), curve_, range_.lo, range_.hi);
    if (proj.NbPoints() > 0) {
      t = proj.LowerDistanceParameter();
    } else {  // closest end point
      const double d0 = (eval(range_.lo).x - x).norm(), d1 = (eval(range_.hi).x - x).norm();
      t = d0 <= d1 ? range_.lo : range_.hi;
    }
  }
  for (int it = 0; it < 30; ++it) {  // Newton on (C - x) . C' = 0
    gp_Pnt p;
    gp_Vec d1, d2;
    curve_->D2(t, p, d1, d2);
    const Vec3 r = to_vec(p.XYZ()) - x, c1 = to_vec(d1.XYZ()), c2 = to_vec(d2.XYZ());
    double h = c1.dot(c1) + c2.dot(r);
    if (h <= 0) h = c1.dot(c1);
    const double step = -c1.dot(r) / h;
    if (!std::isfinite(step)) break;
    t = std::clamp(t + step, range_.lo, range_.hi);
    if (std::abs(step) <= 1e-15 * (std::abs(t) + range_.length())) break;
  }
  return t;
}

// ------------------------------------------------------------------------------------------
OccPCurve::OccPCurve(Handle(Geom2d_Curve) c) : curve_(std::move(c)) {
  line_ = Geom2dAdaptor_Curve(curve_).GetType() == GeomAbs_Line;
}

Vec2 OccPCurve::eval(double t) const {
  const gp_Pnt2d p = curve_->Value(t);
  return {p.X(), p.Y()};
}

std::vector<double> OccPCurve::breaks() const {
  Geom2dAdaptor_Curve adaptor(curve_);
  if (adaptor.GetType() != GeomAbs_BSplineCurve) return {};
  const Handle(Geom2d_BSplineCurve) b = adaptor.BSpline();
  const TColStd_Array1OfReal& k = b->Knots();
  return knots_inside(k, false, k(k.Lower()), k(k.Upper()));  // one period
}

Vec2 OccPCurve::deriv(double t) const {
  gp_Pnt2d p;
  gp_Vec2d d;
  curve_->D1(t, p, d);
  return {d.X(), d.Y()};
}

}  // namespace nefem::cad
