#include "mesh/surface/limits.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "core/error.hpp"

namespace nefem::surface {
namespace {

constexpr int kMaxCells = 200000;  // refinement budget of each integral
constexpr int kMaxDepth = 12;

std::string fmt(double v, const char* f = "%.3g") {
  char b[32];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

/// Whether h may vary by more than a factor 2 over a cell of radius rho around a point where it
/// is hc: its Lipschitz bound lets it fall to hc - slope * rho there.
bool varies(double hc, double slope, double rho) {
  return slope * rho > 0.5 * hc;
}

struct Cell3 {
  Vec3 lo, hi;
  int depth;
};

double volume_integral(const cad::Model& m, const Spacing& h) {
  const Box3 box = m.bbox();
  const Vec3 ext = box.extent();
  const double box_volume = ext.x() * ext.y() * ext.z();
  if (!(box_volume > 0)) return 0;
  const double slope = h.max_slope();
  const int n = 8;
  std::vector<Cell3> todo;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const Vec3 a = box.lo + Vec3(ext.x() * i / n, ext.y() * j / n, ext.z() * k / n);
        const Vec3 b =
            box.lo + Vec3(ext.x() * (i + 1) / n, ext.y() * (j + 1) / n, ext.z() * (k + 1) / n);
        todo.push_back({a, b, 0});
      }
  double sum = 0;
  int cells = static_cast<int>(todo.size());
  while (!todo.empty()) {
    const Cell3 c = todo.back();
    todo.pop_back();
    const Vec3 mid = 0.5 * (c.lo + c.hi);
    const double hc = h(mid);
    const double rho = 0.5 * (c.hi - c.lo).norm();
    if (c.depth < kMaxDepth && cells + 8 <= kMaxCells && varies(hc, slope, rho)) {
      cells += 8;
      for (int q = 0; q < 8; ++q) {
        Cell3 s{c.lo, mid, c.depth + 1};
        for (int d = 0; d < 3; ++d)
          if (q >> d & 1) s.lo[d] = mid[d], s.hi[d] = c.hi[d];
        todo.push_back(s);
      }
      continue;
    }
    const Vec3 e = c.hi - c.lo;
    sum += e.x() * e.y() * e.z() / (hc * hc * hc);
  }
  const double domain = m.reference().volume > 0 ? m.reference().volume : 0.0;
  return sum * domain / box_volume;
}

struct CellUV {
  int face;
  Vec2 lo, hi;
  int depth;
};

double surface_integral(const cad::Model& m, const Spacing& h) {
  const double slope = h.max_slope();
  const int n = 16;
  std::vector<CellUV> todo;
  for (int f = 0; f < m.num_faces(); ++f) {
    const cad::ParamBox b = m.face(f).geometry->bounds();
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        todo.push_back({f,
                        {b.u.lo + b.u.length() * i / n, b.v.lo + b.v.length() * j / n},
                        {b.u.lo + b.u.length() * (i + 1) / n, b.v.lo + b.v.length() * (j + 1) / n},
                        0});
  }
  double sum = 0, area = 0;
  int cells = static_cast<int>(todo.size());
  while (!todo.empty()) {
    const CellUV c = todo.back();
    todo.pop_back();
    const cad::FaceGeometry& g = *m.face(c.face).geometry;
    const Vec2 mid = 0.5 * (c.lo + c.hi);
    const Vec2 d = c.hi - c.lo;
    const cad::SurfacePoint p = g.eval(mid);
    const double rho = 0.5 * std::hypot(p.du.norm() * d.x(), p.dv.norm() * d.y());
    const double hc = h(p.x);
    if (c.depth < kMaxDepth && cells + 4 <= kMaxCells && varies(hc, slope, rho)) {
      cells += 4;
      for (int q = 0; q < 4; ++q) {
        CellUV s{c.face, c.lo, mid, c.depth + 1};
        for (int k = 0; k < 2; ++k)
          if (q >> k & 1) s.lo[k] = mid[k], s.hi[k] = c.hi[k];
        todo.push_back(s);
      }
      continue;
    }
    if (!g.contains(mid)) continue;
    const double da = p.du.cross(p.dv).norm() * d.x() * d.y();
    area += da;
    sum += da / (hc * hc);
  }
  const double ref = m.reference().area;
  return area > 0 && ref > 0 ? sum * ref / area : sum;
}

}  // namespace

ElementEstimate estimate_elements(const cad::Model& model, const Spacing& h) {
  ElementEstimate e;
  e.model_size = model.tolerances().size;
  e.min_size = h.min_size();
  e.tets = kTetsPerH3 * volume_integral(model, h);
  e.triangles = kTrianglesPerH2 * surface_integral(model, h);
  return e;
}

ElementEstimate check_limits(const cad::Model& model, const Spacing& h, const MeshLimits& limits,
                             bool volume) {
  const ElementEstimate e = estimate_elements(model, h);
  const char* what = volume ? " tets" : " triangles";
  const std::string estimate = "about " + fmt(e.elements(volume)) + what + " (estimate)";
  if (e.min_size < limits.min_size_rel * e.model_size)
    throw Error(ErrorKind::BadUsage,
                model.name() + ": the spacing reaches " + fmt(e.min_size) + ", below " +
                    fmt(limits.min_size_rel) + " times the model size " + fmt(e.model_size) + ": " +
                    estimate + "; give a larger --size (or source size in the spacing file)");
  if (e.elements(volume) > limits.max_elements)
    throw Error(ErrorKind::BadUsage, model.name() + ": the spacing (smallest " + fmt(e.min_size) +
                                         ") gives " + estimate + ", more than --max-elements " +
                                         fmt(limits.max_elements, "%.10g") +
                                         "; give a larger --size, or raise --max-elements");
  return e;
}

void check_element_count(const cad::Model& model, std::size_t count, const MeshLimits& limits,
                         bool volume) {
  if (static_cast<double>(count) > limits.max_elements)
    throw Error(ErrorKind::BadUsage,
                model.name() + ": the mesh has " + std::to_string(count) +
                    (volume ? " tets" : " triangles") + ", more than --max-elements " +
                    fmt(limits.max_elements, "%.10g") +
                    "; nothing written; give a larger --size, or raise --max-elements");
}

}  // namespace nefem::surface
