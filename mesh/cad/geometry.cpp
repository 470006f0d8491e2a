#include "mesh/cad/geometry.hpp"

#include <stdexcept>

namespace nefem::cad {

void FaceGeometry::eval(std::span<const Vec2> uv, std::span<SurfacePoint> out) const {
  if (uv.size() != out.size()) throw std::invalid_argument("FaceGeometry::eval: size mismatch");
  for (std::size_t i = 0; i < uv.size(); ++i) out[i] = eval(uv[i]);
}

Vec3 FaceGeometry::normal(const Vec2& uv) const {
  const SurfacePoint p = eval(uv);
  Vec3 n = p.du.cross(p.dv);
  const double len = n.norm();
  if (len > 0) n /= len;
  return reversed() ? Vec3(-n) : n;
}

const char* to_string(SurfaceKind k) {
  switch (k) {
    case SurfaceKind::Plane: return "plane";
    case SurfaceKind::Cylinder: return "cylinder";
    case SurfaceKind::Cone: return "cone";
    case SurfaceKind::Sphere: return "sphere";
    case SurfaceKind::Torus: return "torus";
    case SurfaceKind::BSpline: return "bspline";
    case SurfaceKind::Bezier: return "bezier";
    case SurfaceKind::Revolution: return "revolution";
    case SurfaceKind::Extrusion: return "extrusion";
    case SurfaceKind::Offset: return "offset";
    case SurfaceKind::Other: return "other";
  }
  return "other";
}

const char* to_string(CurveKind k) {
  switch (k) {
    case CurveKind::Line: return "line";
    case CurveKind::Circle: return "circle";
    case CurveKind::Ellipse: return "ellipse";
    case CurveKind::BSpline: return "bspline";
    case CurveKind::Bezier: return "bezier";
    case CurveKind::Other: return "other";
  }
  return "other";
}

}  // namespace nefem::cad
