// nefem — reference figures of a model's shape (OpenCASCADE adapter; see integrate_figures).
#include <BRepAdaptor_Surface.hxx>
#include <BRepBndLib.hxx>
#include <BRepGProp.hxx>
#include <BRep_Tool.hxx>
#include <Bnd_Box.hxx>
#include <GProp_GProps.hxx>
#include <Geom2d_Curve.hxx>
#include <TColStd_Array1OfReal.hxx>
#include <TopExp_Explorer.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Face.hxx>
#include <gp_Pnt.hxx>
#include <gp_Vec.hxx>
#include <math.hxx>
#include <math_Vector.hxx>

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "mesh/cad/occ_adapter.hpp"

namespace nefem::cad {
namespace {

constexpr double kAgree = 1e-13;         // two tensor orders agreeing this well are converged
constexpr std::size_t kMaxSpans = 4096;  // span rectangles of a face the tensor rule takes

struct FaceFigures {
  double area = 0, volume = 0;              // volume: (1/3) int (x - o) . n dA, n outward
  double area_error = 0, volume_error = 0;  // absolute estimates
};

// The face's (u,v) box if its only loop runs around it along its sides: every pcurve lies on
// one side (sampled), and their lengths add up to the box's perimeter. The box is that of the
// pcurves' own points (BRepTools::UVBounds widens it).
struct UvBox {
  double u0, u1, v0, v1;
};

std::optional<UvBox> whole_box(const TopoDS_Face& face) {
  int wires = 0;
  for (TopExp_Explorer w(face, TopAbs_WIRE); w.More(); w.Next()) ++wires;
  if (wires != 1) return std::nullopt;
  constexpr int kSamples = 9;
  std::vector<std::vector<gp_Pnt2d>> curves;
  UvBox b{1e300, -1e300, 1e300, -1e300};
  for (TopExp_Explorer ex(face, TopAbs_EDGE); ex.More(); ex.Next()) {
    double t0 = 0, t1 = 0;
    const Handle(Geom2d_Curve) c =
        BRep_Tool::CurveOnSurface(TopoDS::Edge(ex.Current()), face, t0, t1);
    if (c.IsNull()) return std::nullopt;
    auto& pts = curves.emplace_back();
    for (int i = 0; i < kSamples; ++i) {
      const gp_Pnt2d p = c->Value(t0 + (t1 - t0) * i / (kSamples - 1));
      pts.push_back(p);
      b = {std::min(b.u0, p.X()), std::max(b.u1, p.X()), std::min(b.v0, p.Y()),
           std::max(b.v1, p.Y())};
    }
  }
  const double du = b.u1 - b.u0, dv = b.v1 - b.v0;
  if (!(du > 0 && dv > 0)) return std::nullopt;
  const double tol = 1e-9;
  double covered = 0;  // in units of the box's sides
  for (const auto& pts : curves) {
    bool on[4] = {true, true, true, true};  // u = u0, u = u1, v = v0, v = v1
    for (const gp_Pnt2d& p : pts) {
      on[0] = on[0] && std::abs(p.X() - b.u0) <= tol * du;
      on[1] = on[1] && std::abs(p.X() - b.u1) <= tol * du;
      on[2] = on[2] && std::abs(p.Y() - b.v0) <= tol * dv;
      on[3] = on[3] && std::abs(p.Y() - b.v1) <= tol * dv;
    }
    if (on[0] || on[1])
      covered += std::abs(pts.back().Y() - pts.front().Y()) / dv;
    else if (on[2] || on[3])
      covered += std::abs(pts.back().X() - pts.front().X()) / du;
    else
      return std::nullopt;
  }
  // The loop closes on the box's corners: plate_six_holes.stp's half-cylinders whose straight
  // edges stand at u = pi + 2e-11 while their arcs end at pi (a loop not closed by 6e-12 of its
  // width) are left to BRepGProp, which follows the arcs.
  if (std::abs(covered - 4) > 1e-13) return std::nullopt;
  return b;
}

// The surface's smooth spans within [lo, hi] along one direction.
std::vector<double> spans(const BRepAdaptor_Surface& s, bool u_dir, double lo, double hi) {
  const int n = u_dir ? s.NbUIntervals(GeomAbs_CN) : s.NbVIntervals(GeomAbs_CN);
  TColStd_Array1OfReal t(1, n + 1);
  if (u_dir)
    s.UIntervals(t, GeomAbs_CN);
  else
    s.VIntervals(t, GeomAbs_CN);
  std::vector<double> out{lo};
  for (int i = t.Lower(); i <= t.Upper(); ++i)
    if (t(i) > lo && t(i) < hi) out.push_back(t(i));
  out.push_back(hi);
  return out;
}

struct TensorFigures {
  double area = 0, volume = 0, radius = 0;  // radius: the largest |x - o| at a point
};

// Area and volume contribution of the face by an n-point Gauss-Legendre rule per direction on
// every span rectangle.
TensorFigures tensor_figures(const BRepAdaptor_Surface& s, const std::vector<double>& us,
                             const std::vector<double>& vs, int n, double sign,
                             const gp_Pnt& origin) {
  math_Vector x(1, n), w(1, n);
  math::GaussPoints(n, x);  // on [-1, 1]
  math::GaussWeights(n, w);
  TensorFigures f;
  for (std::size_t i = 0; i + 1 < us.size(); ++i)
    for (std::size_t j = 0; j + 1 < vs.size(); ++j) {
      const double hu = 0.5 * (us[i + 1] - us[i]), hv = 0.5 * (vs[j + 1] - vs[j]);
      for (int p = 1; p <= n; ++p)
        for (int q = 1; q <= n; ++q) {
          gp_Pnt pt;
          gp_Vec su, sv;
          s.D1(us[i] + hu * (1 + x(p)), vs[j] + hv * (1 + x(q)), pt, su, sv);
          const gp_Vec normal = su.Crossed(sv);
          const double wq = w(p) * w(q) * hu * hv;
          f.area += wq * normal.Magnitude();
          const gp_Vec r(origin, pt);
          f.volume += wq * sign * r.Dot(normal) / 3;
          f.radius = std::max(f.radius, r.Magnitude());
        }
    }
  return f;
}

// The face's figures by the tensor rule, if it is its whole parameter box and the rule
// converges; the error estimates are the last two orders' differences.
std::optional<FaceFigures> box_face_figures(const TopoDS_Face& face, const gp_Pnt& origin) {
  const std::optional<UvBox> b = whole_box(face);
  if (!b) return std::nullopt;
  const BRepAdaptor_Surface s(face);
  const std::vector<double> us = spans(s, true, b->u0, b->u1);
  const std::vector<double> vs = spans(s, false, b->v0, b->v1);
  // A bound on the work (8^2 + 16^2 points per span rectangle, 32^2 more if needed): a face of
  // more spans (a dense scanned patch) keeps BRepGProp's figures.
  if ((us.size() - 1) * (vs.size() - 1) > kMaxSpans) return std::nullopt;
  const double sign = face.Orientation() == TopAbs_REVERSED ? -1 : 1;
  auto prev = tensor_figures(s, us, vs, 8, sign, origin);
  for (int n = 16; n <= math::GaussPointsMax(); n *= 2) {
    const auto next = tensor_figures(s, us, vs, n, sign, origin);
    const FaceFigures f{next.area, next.volume, std::abs(next.area - prev.area),
                        std::abs(next.volume - prev.volume)};
    // The volume integrand is at most |x - o| per unit area, which scales its error.
    if (f.area_error <= kAgree * f.area && f.volume_error <= kAgree * f.area * next.radius)
      return f;
    prev = next;
  }
  return std::nullopt;
}

}  // namespace

ReferenceFigures integrate_figures(const Model& m, FigureRule rule) {
  const TopoDS_Shape& shape = m.impl().shape;
  const bool solid = m.num_solids() > 0;
  ReferenceFigures r;
  r.face_area.assign(m.num_faces(), 0.0);
  // Areas add up face by face: each untrimmed face takes the tensor rule (FigureRule::Best), the
  // others BRepGProp's. Volumes do not (BRepGProp cones each lone face from its own rough
  // barycentre), so the volume takes the tensor rule only when every face can, all coned from
  // one point o.
  gp_Pnt o;
  if (rule == FigureRule::Best) {
    Bnd_Box box;
    BRepBndLib::Add(shape, box);
    double x0 = 0, y0 = 0, z0 = 0, x1 = 0, y1 = 0, z1 = 0;
    box.Get(x0, y0, z0, x1, y1, z1);
    o = gp_Pnt(0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (z0 + z1));
  }
  double area_error = 0, area_estimate = 0, volume = 0, volume_error = 0;
  for (TopExp_Explorer ex(shape, TopAbs_FACE); ex.More(); ex.Next()) {
    const TopoDS_Face& face = TopoDS::Face(ex.Current());
    const int id = m.impl().faces.FindIndex(face) - 1;
    const std::optional<FaceFigures> own =
        rule == FigureRule::Best ? box_face_figures(face, o) : std::nullopt;
    double a = 0;
    if (own) {
      ++r.faces_by_tensor_rule;
      a = own->area;
      area_error += own->area_error;
      volume += own->volume;
      volume_error += own->volume_error;
    } else {
      GProp_GProps fa;  // as BRepGProp::SurfaceProperties of the shape takes each face
      const double ea = std::abs(BRepGProp::SurfaceProperties(face, fa, 1e-12));
      a = fa.Mass();
      area_estimate = std::max(area_estimate, ea);
      area_error += ea * a;
    }
    if (id >= 0) r.face_area[id] += a;
    r.area += a;
  }
  const bool tensor = r.faces_by_tensor_rule > 0;
  const bool tensor_volume = tensor && r.faces_by_tensor_rule == m.num_faces();
  double volume_estimate = 0;
  if (solid && tensor_volume) {
    r.volume = volume;
    volume_estimate = volume != 0 ? volume_error / std::abs(volume) : 0.0;
  } else if (solid) {
    GProp_GProps vp;
    volume_estimate = std::abs(BRepGProp::VolumeProperties(shape, vp, 1e-12));
    r.volume = vp.Mass();
  }
  // BRepGProp's own estimate is the largest over the faces; with tensor faces, the summed one.
  r.estimate = std::max(tensor ? area_error / std::abs(r.area) : area_estimate, volume_estimate);
  return r;
}
}  // namespace nefem::cad
