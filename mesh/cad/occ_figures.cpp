// nefem — reference figures of a model's shape (OpenCASCADE adapter; see integrate_figures).
#include <BRepAdaptor_Surface.hxx>
#include <BRepBndLib.hxx>
#include <BRepGProp.hxx>
#include <BRep_Tool.hxx>
#include <Bnd_Box.hxx>
#include <GProp_GProps.hxx>
#include <Geom2dAdaptor_Curve.hxx>
#include <Geom2d_Curve.hxx>
#include <TColStd_Array1OfReal.hxx>
#include <TopExp_Explorer.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Edge.hxx>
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

// Green's theorem on a trimmed face. With h(u,v) = |S_u x S_v| (area) or
// g(u,v) = (S - o) . (S_u x S_v) (volume), and H(u,v) = int_{u0}^{u} h(s,v) ds,
//   int_D h du dv = eps oint_{dD} H dv,
// eps = +-1 the loops' orientation in (u,v). The inner integral is cut at the surface's u knots,
// the outer one at each pcurve's own knots and where it crosses a knot line of the face (H is
// smooth between those), and both take n-point Gauss-Legendre on every piece.
class GreenRule {
 public:
  GreenRule(const TopoDS_Face& face, const gp_Pnt& origin) : s_(face), origin_(origin) {
    const BRepAdaptor_Surface& s = s_;
    u_knots_ = spans(s, true, -1e300, 1e300);
    v_knots_ = spans(s, false, -1e300, 1e300);
    u_knots_ = {u_knots_.begin() + 1, u_knots_.end() - 1};
    v_knots_ = {v_knots_.begin() + 1, v_knots_.end() - 1};
    for (TopExp_Explorer ex(face, TopAbs_EDGE); ex.More(); ex.Next()) {
      const TopoDS_Edge& e = TopoDS::Edge(ex.Current());
      double t0 = 0, t1 = 0;
      const Handle(Geom2d_Curve) c = BRep_Tool::CurveOnSurface(e, face, t0, t1);
      if (c.IsNull()) {
        ok_ = false;
        return;
      }
      if (e.Orientation() == TopAbs_REVERSED) std::swap(t0, t1);
      pieces_of(c, t0, t1);
    }
    ok_ = !pieces_.empty();
  }
  bool ok() const { return ok_; }
  /// Work of one integration per point squared: outer pieces times inner u spans (u_knots_
  /// holds the surface's span ends, its bounds included).
  std::size_t cost() const { return pieces_.size() * (u_knots_.size() - 1); }

  // {signed area integral, signed volume integral} of the loops at n points.
  std::pair<double, double> integrate(int n) const {
    math_Vector x(1, n), w(1, n);
    math::GaussPoints(n, x);
    math::GaussWeights(n, w);
    double area = 0, volume = 0;
    for (const Piece& p : pieces_) {
      const double ht = 0.5 * (p.t1 - p.t0);
      for (int i = 1; i <= n; ++i) {
        gp_Pnt2d uv;
        gp_Vec2d d;
        p.curve->D1(p.t0 + ht * (1 + x(i)), uv, d);
        const auto [ha, hv] = inner(uv.X(), uv.Y(), x, w);
        area += w(i) * ht * ha * d.Y();
        volume += w(i) * ht * hv * d.Y();
      }
    }
    return {area, volume};
  }

 private:
  struct Piece {
    Handle(Geom2d_Curve) curve;
    double t0, t1;
  };

  void pieces_of(const Handle(Geom2d_Curve) & c, double t0, double t1) {
    const Geom2dAdaptor_Curve a(c, std::min(t0, t1), std::max(t0, t1));
    const int n = a.NbIntervals(GeomAbs_CN);
    TColStd_Array1OfReal knots(1, n + 1);
    a.Intervals(knots, GeomAbs_CN);
    std::vector<double> ts{t0, t1};
    for (int i = knots.Lower(); i <= knots.Upper(); ++i)
      if (knots(i) > std::min(t0, t1) && knots(i) < std::max(t0, t1)) ts.push_back(knots(i));
    // Crossings of the face's knot lines: sign changes over 32 samples per span, bisected.
    std::sort(ts.begin(), ts.end());
    std::vector<double> cuts = ts;
    for (int axis = 0; axis < 2; ++axis)
      for (double k : axis == 0 ? u_knots_ : v_knots_)
        for (std::size_t j = 0; j + 1 < ts.size(); ++j) {
          const auto f = [&](double t) {
            const gp_Pnt2d p = c->Value(t);
            return (axis == 0 ? p.X() : p.Y()) - k;
          };
          constexpr int kSamples = 32;
          double a0 = ts[j], fa = f(a0);
          for (int q = 1; q <= kSamples; ++q) {
            const double b0 = ts[j] + (ts[j + 1] - ts[j]) * q / kSamples, fb = f(b0);
            if (fa != 0 && fb != 0 && (fa < 0) != (fb < 0)) {
              double lo = a0, hi = b0, flo = fa;
              for (int it = 0; it < 100 && hi - lo > 1e-15 * (std::abs(lo) + std::abs(hi)); ++it) {
                const double mid = 0.5 * (lo + hi), fm = f(mid);
                if ((fm < 0) == (flo < 0))
                  lo = mid, flo = fm;
                else
                  hi = mid;
              }
              cuts.push_back(0.5 * (lo + hi));
            }
            if (fb != 0) a0 = b0, fa = fb;
          }
        }
    std::sort(cuts.begin(), cuts.end());
    if (t0 > t1) std::reverse(cuts.begin(), cuts.end());
    for (std::size_t j = 0; j + 1 < cuts.size(); ++j)
      if (cuts[j + 1] != cuts[j]) pieces_.push_back({c, cuts[j], cuts[j + 1]});
    for (const gp_Pnt2d p : {c->Value(t0), c->Value(t1)}) u0_ = std::min(u0_, p.X());
  }

  // {int_{u0}^{u} h(s, v) ds, the same of g}, cut at the surface's u knots.
  std::pair<double, double> inner(double u, double v, const math_Vector& x,
                                  const math_Vector& w) const {
    std::vector<double> cuts{u0_};
    for (double k : u_knots_)
      if (k > std::min(u0_, u) && k < std::max(u0_, u)) cuts.push_back(k);
    if (u < u0_)
      std::sort(cuts.begin(), cuts.end(), std::greater<>());
    else
      std::sort(cuts.begin(), cuts.end());
    cuts.push_back(u);
    double a = 0, g = 0;
    for (std::size_t j = 0; j + 1 < cuts.size(); ++j) {
      const double hs = 0.5 * (cuts[j + 1] - cuts[j]);
      for (int i = x.Lower(); i <= x.Upper(); ++i) {
        gp_Pnt pt;
        gp_Vec su, sv;
        s_.D1(cuts[j] + hs * (1 + x(i)), v, pt, su, sv);
        const gp_Vec nrm = su.Crossed(sv);
        a += w(i) * hs * nrm.Magnitude();
        g += w(i) * hs * gp_Vec(origin_, pt).Dot(nrm);
      }
    }
    return {a, g};
  }

  BRepAdaptor_Surface s_;
  gp_Pnt origin_;
  std::vector<double> u_knots_, v_knots_;
  std::vector<Piece> pieces_;
  double u0_ = 1e300;
  bool ok_ = true;
};

// A trimmed face's figures by GreenRule at 8, 16, 24, 32, 48 points until two orders agree to
// kAgree; nothing if they do not, or if the face is too costly (more than kMaxGreen outer
// pieces times inner u spans).
constexpr std::size_t kMaxGreen = 200000;

std::optional<FaceFigures> green_face_figures(const TopoDS_Face& face, const gp_Pnt& origin,
                                              double radius) {
  const GreenRule g(face, origin);
  if (!g.ok()) return std::nullopt;
  if (g.cost() > kMaxGreen) return std::nullopt;
  const double sign = face.Orientation() == TopAbs_REVERSED ? -1 : 1;
  auto prev = g.integrate(8);
  for (int n : {16, 24, 32, 48}) {
    const auto next = g.integrate(n);
    // The loops' orientation in (u,v) is that of the area integral (h > 0).
    const double eps = next.first < 0 ? -1 : 1;
    const FaceFigures f{eps * next.first, eps * sign * next.second / 3,
                        std::abs(next.first - prev.first), std::abs(next.second - prev.second) / 3};
    if (f.area > 0 && f.area_error <= kAgree * f.area && f.volume_error <= kAgree * f.area * radius)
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
  // Areas add up face by face: an untrimmed face takes the tensor rule, a trimmed one the
  // Green rule (FigureRule::Best), any other BRepGProp's. The volume takes nefem's rules only
  // when every face does and they meet (see ReferenceFigures::volume_by_faces), all coned from
  // one point o.
  gp_Pnt o;
  double radius = 0;  // of the box around o: bounds |x - o| on the shape
  if (rule == FigureRule::Best) {
    Bnd_Box box;
    BRepBndLib::Add(shape, box);
    double x0 = 0, y0 = 0, z0 = 0, x1 = 0, y1 = 0, z1 = 0;
    box.Get(x0, y0, z0, x1, y1, z1);
    o = gp_Pnt(0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (z0 + z1));
    radius = 0.5 * gp_Pnt(x0, y0, z0).Distance(gp_Pnt(x1, y1, z1));
  }
  double area_error = 0, area_estimate = 0, volume = 0, volume_error = 0;
  for (TopExp_Explorer ex(shape, TopAbs_FACE); ex.More(); ex.Next()) {
    const TopoDS_Face& face = TopoDS::Face(ex.Current());
    const int id = m.impl().faces.FindIndex(face) - 1;
    std::optional<FaceFigures> own =
        rule == FigureRule::Best ? box_face_figures(face, o) : std::nullopt;
    if (own) ++r.faces_by_tensor_rule;
    if (!own && rule == FigureRule::Best) {
      own = green_face_figures(face, o, radius);
      if (own) ++r.faces_by_green_rule;
    }
    double a = 0;
    if (own) {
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
  const int own_faces = r.faces_by_tensor_rule + r.faces_by_green_rule;
  const bool tensor = own_faces > 0;
  // The volume is a sum over faces only where they meet: with edge gaps beyond the model's
  // tolerance, (1/3) sum_f int (x - o) . n dA depends on o (sum_f int n dA != 0), so such a
  // model keeps BRepGProp's figure (screw.step, t20_part.step: 4e-7 and 3e-6 apart).
  const bool tensor_volume =
      tensor && own_faces == m.num_faces() && m.max_edge_gap() <= m.tolerances().length();
  double volume_estimate = 0;
  r.volume_by_faces = solid && tensor_volume;
  if (r.volume_by_faces) {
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
