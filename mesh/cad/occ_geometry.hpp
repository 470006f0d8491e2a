// nefem — FaceGeometry, CurveGeometry and PCurve on OpenCASCADE (mesh/cad internals).
//
// Evaluation goes through Geom_Surface / Geom_Curve (exact NURBS or analytic geometry, with the
// face's location applied), which is safe to call from several threads.
#pragma once

#include <BRepTopAdaptor_FClass2d.hxx>
#include <Geom2d_Curve.hxx>
#include <Geom_Curve.hxx>
#include <Geom_Surface.hxx>
#include <TopoDS_Edge.hxx>
#include <TopoDS_Face.hxx>

#include <memory>

#include "mesh/cad/geometry.hpp"

namespace nefem::cad {

class OccFace final : public FaceGeometry {
 public:
  OccFace(const TopoDS_Face& face, double tolerance);
  SurfacePoint eval(const Vec2& uv) const override;
  using FaceGeometry::eval;
  ParamBox bounds() const override { return box_; }
  bool reversed() const override { return reversed_; }
  SurfaceKind kind() const override { return kind_; }
  bool is_planar() const override { return kind_ == SurfaceKind::Plane; }
  bool contains(const Vec2& uv) const override;
  SurfaceProjection project(const Vec3& x, const std::optional<Vec2>& guess) const override;
  std::vector<double> u_breaks() const override { return u_breaks_; }
  std::vector<double> v_breaks() const override { return v_breaks_; }

 private:
  SurfaceProjection newton(const Vec3& x, Vec2 uv) const;
  std::vector<double> u_breaks_, v_breaks_;
  TopoDS_Face face_;
  Handle(Geom_Surface) surface_;
  ParamBox box_;
  bool reversed_ = false;
  SurfaceKind kind_ = SurfaceKind::Other;
  double tol_ = 0;
  std::unique_ptr<BRepTopAdaptor_FClass2d> classifier_;
};

class OccCurve final : public CurveGeometry {
 public:
  explicit OccCurve(const TopoDS_Edge& edge);
  CurvePoint eval(double t) const override;
  Interval bounds() const override { return range_; }
  CurveKind kind() const override { return kind_; }
  double length() const override { return length_; }
  bool is_straight() const override { return straight_; }
  double invert(const Vec3& x, const std::optional<double>& guess) const override;
  std::vector<double> breaks() const override { return breaks_; }

 private:
  Handle(Geom_Curve) curve_;
  std::vector<double> breaks_;
  Interval range_;
  CurveKind kind_ = CurveKind::Other;
  double length_ = 0;
  bool straight_ = false;
};

class OccPCurve final : public PCurve {
 public:
  explicit OccPCurve(Handle(Geom2d_Curve) c);
  Vec2 eval(double t) const override;
  Vec2 deriv(double t) const override;
  std::vector<double> breaks() const override;
  bool is_line() const override { return line_; }

 private:
  Handle(Geom2d_Curve) curve_;
  bool line_ = false;
};

}  // namespace nefem::cad
