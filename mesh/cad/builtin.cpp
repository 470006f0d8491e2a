// Built-in models (DESIGN.md §8), built with OpenCASCADE.
#include <BRepAlgoAPI_Fuse.hxx>
#include <BRepBuilderAPI_MakeEdge.hxx>
#include <BRepBuilderAPI_MakeWire.hxx>
#include <BRepOffsetAPI_ThruSections.hxx>
#include <BRepPrimAPI_MakeBox.hxx>
#include <BRepPrimAPI_MakeCylinder.hxx>
#include <BRepPrimAPI_MakeSphere.hxx>
#include <BRepPrimAPI_MakeTorus.hxx>
#include <GeomAPI_Interpolate.hxx>
#include <Geom_BSplineCurve.hxx>
#include <TColgp_HArray1OfPnt.hxx>
#include <TopoDS.hxx>
#include <gp_Ax2.hxx>

#include <cmath>
#include <functional>
#include <map>
#include <numbers>

#include "core/error.hpp"
#include "mesh/cad/occ_adapter.hpp"

namespace nefem::cad {
namespace {
using std::numbers::pi;

TopoDS_Shape fuse(const TopoDS_Shape& a, const TopoDS_Shape& b) {
  BRepAlgoAPI_Fuse f(a, b);
  if (!f.IsDone() || f.HasErrors())
    throw Error(ErrorKind::Internal, "builtin: boolean fuse failed");
  return f.Shape();
}

// The paper's Table 1 model: plate 2.0 x 1.0 x 0.019 centred on z = 0, two cylinders r = 0.25,
// length 1.0, axes along z through (0.5, 0.5) and (1.5, 0.5), centred on the plate's mid-plane.
TopoDS_Shape plate_cylinders(std::optional<ReferenceFigures>& ref) {
  const double t = 0.019, r = 0.25, len = 1.0;
  TopoDS_Shape plate = BRepPrimAPI_MakeBox(gp_Pnt(0, 0, -t / 2), 2.0, 1.0, t).Shape();
  TopoDS_Shape c1 =
      BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0.5, 0.5, -len / 2), gp::DZ()), r, len).Shape();
  TopoDS_Shape c2 =
      BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(1.5, 0.5, -len / 2), gp::DZ()), r, len).Shape();
  ReferenceFigures f;
  f.volume = 2.0 * 1.0 * t + 2 * pi * r * r * (len - t);
  f.area = 2 * (2.0 - 2 * pi * r * r) + 2 * (2.0 + 1.0) * t +
           2 * (2 * pi * r * (len - t) + 2 * pi * r * r);
  f.closed_form = true;
  ref = f;
  return fuse(fuse(plate, c1), c2);
}

// Symmetric section with a blunt trailing edge: NACA 4-digit thickness (t = 9.8 %) plus a linear
// term that opens the trailing edge to a total thickness of `te` chords. x in [0,1].
double half_thickness(double x, double te) {
  const double t = 0.098;
  const double naca = 5 * t *
                      (0.2969 * std::sqrt(x) - 0.1260 * x - 0.3516 * x * x + 0.2843 * x * x * x -
                       0.1015 * x * x * x * x);
  const double naca_te = 5 * t * (0.2969 - 0.1260 - 0.3516 + 0.2843 - 0.1015);
  return naca + x * (0.5 * te - naca_te);
}

// One section wire at span station y: upper curve LE -> TE, trailing-edge segment, lower curve
// TE -> LE. Both curves leave the leading edge vertically, so the nose is smooth.
TopoDS_Wire wing_section(double x_le, double y, double chord, double te) {
  const int n = 40;
  auto curve = [&](double sign) {
    Handle(TColgp_HArray1OfPnt) pts = new TColgp_HArray1OfPnt(1, n + 1);
    for (int i = 0; i <= n; ++i) {
      const double s = 0.5 * (1 - std::cos(pi * i / n));  // cosine spacing towards both ends
      pts->SetValue(i + 1, gp_Pnt(x_le + chord * s, y, sign * chord * half_thickness(s, te)));
    }
    GeomAPI_Interpolate interp(pts, false, 1e-9);
    // Unit end tangents, not scaled: the parameter is the chord length, so |C'| is about 1.
    // (Scaling the last chord's vector instead made the curve loop past the trailing edge, to
    // x = 824 at the root: regression test in tests/cad/test_model.cpp.)
    const gp_Vec te_dir(pts->Value(n).XYZ(), pts->Value(n + 1).XYZ());
    interp.Load(gp_Vec(0, 0, sign), te_dir.Normalized(), false);
    interp.Perform();
    if (!interp.IsDone()) throw Error(ErrorKind::Internal, "builtin: wing section failed");
    return interp.Curve();
  };
  Handle(Geom_BSplineCurve) upper = curve(+1), lower = curve(-1);
  lower->Reverse();  // TE -> LE
  const TopoDS_Edge eu = BRepBuilderAPI_MakeEdge(upper);
  const TopoDS_Edge el = BRepBuilderAPI_MakeEdge(lower);
  const TopoDS_Edge ete = BRepBuilderAPI_MakeEdge(upper->EndPoint(), lower->StartPoint());
  return BRepBuilderAPI_MakeWire(eu, ete, el).Wire();
}

// The paper's Table 3 model: ONERA M6-like planform, blunt trailing edge 7.27 thick at the tip.
TopoDS_Shape blunt_wing() {
  const double root = 805.9, taper = 0.562, span = 1196.3, sweep = 30.0 * pi / 180;
  const double tip = root * taper;
  const double te = 7.27 / tip;  // trailing-edge thickness in chords (same at root and tip)
  BRepOffsetAPI_ThruSections loft(true, true, 1e-9);
  loft.AddWire(wing_section(0, 0, root, te));
  loft.AddWire(wing_section(span * std::tan(sweep), span, tip, te));
  loft.CheckCompatibility(false);
  loft.Build();
  if (!loft.IsDone()) throw Error(ErrorKind::Internal, "builtin: wing loft failed");
  return loft.Shape();
}

}  // namespace

std::vector<std::string> builtin_names() {
  return {"plate-cylinders", "blunt-wing", "sphere", "torus", "cylinder"};
}

TopoDS_Shape make_builtin_shape(const std::string& name, std::optional<ReferenceFigures>& ref) {
  ref.reset();
  if (name == "plate-cylinders") return plate_cylinders(ref);
  if (name == "blunt-wing") return blunt_wing();
  if (name == "sphere") {
    ref = ReferenceFigures{4.0 / 3.0 * pi, 4 * pi, true};
    return BRepPrimAPI_MakeSphere(1.0).Shape();
  }
  if (name == "torus") {
    const double R = 1.0, r = 0.4;
    ref = ReferenceFigures{2 * pi * pi * R * r * r, 4 * pi * pi * R * r, true};
    return BRepPrimAPI_MakeTorus(R, r).Shape();
  }
  if (name == "cylinder") {
    const double r = 0.5, h = 2.0;
    ref = ReferenceFigures{pi * r * r * h, 2 * pi * r * h + 2 * pi * r * r, true};
    return BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0, 0, -h / 2), gp::DZ()), r, h).Shape();
  }
  std::string names;
  for (const auto& n : builtin_names()) names += (names.empty() ? "" : ", ") + n;
  throw_bad_input("builtin:" + name + ": unknown built-in model; the built-ins are " + names);
}

}  // namespace nefem::cad
