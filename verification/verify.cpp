#include "verification/verify.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>

#include "core/error.hpp"
#include "mesh/volume/metrics.hpp"
#include "quadrature/breaks.hpp"
#include "quadrature/element_rules.hpp"

namespace nefem::verification {
namespace {

double rel(double a, double b) {
  return std::abs(a - b) / std::max(std::abs(b), 1e-300);
}

// The test field and its divergence, in scaled coordinates.
struct Field {
  Vec3 lo;
  double L;
  Vec3 F(const Vec3& x) const {
    const Vec3 p = (x - lo) / L;
    return {std::sin(p.x()) * p.y() * p.y(), std::cos(p.y()) * p.z(),
            p.x() * p.y() * p.z() * p.z() * p.z()};
  }
  double div(const Vec3& x) const {
    const Vec3 p = (x - lo) / L;
    return (std::cos(p.x()) * p.y() * p.y() - std::sin(p.y()) * p.z() +
            3 * p.x() * p.y() * p.z() * p.z()) /
           L;
  }
};

// Neumaier's compensated sum: millions of terms stay at round-off of the total.
struct Sum {
  double s = 0, c = 0;
  void add(double x) {
    const double t = s + x;
    c += std::abs(s) >= std::abs(x) ? (s - t) + x : (x - t) + s;
    s = t;
  }
  double value() const { return s + c; }
};

// The surface cell of a spec. A corner may miss the end of its pcurve side by the file's own
// gap (a corner at a CAD vertex where the pcurves of two edges do not meet): when the quadrature's
// default bound refuses it, the bound is widened to the miss, provided S maps it within the
// measured gap of that side's CAD edge. Anything farther off is still an error.
quad::SurfaceCell cell_within_gaps(const cad::Model& model, const surface::CellSpec& spec) {
  try {
    return quad::make_cell(model, spec);
  } catch (const Error&) {
    const auto& g = *model.face(spec.face).geometry;
    double scale = 1, miss = 0;
    for (const Vec2& c : spec.uv) scale = std::max(scale, c.cwiseAbs().maxCoeff());
    for (int k = 0; k < 3; ++k) {
      const surface::CellSideSpec& s = spec.sides[k];
      if (s.kind != surface::SideKind::CadEdge) continue;
      const cad::Edge& e = model.edge(s.edge);
      if (s.use < 0 || s.use >= static_cast<int>(e.uses.size())) throw;
      const double gap = std::max({e.gap, e.tolerance, model.tolerances().length()});
      const auto& pc = *e.uses[s.use].pcurve;
      for (auto [t, c] : {std::pair{s.t0, spec.uv[k]}, std::pair{s.t1, spec.uv[(k + 1) % 3]}}) {
        const Vec2 end = pc.eval(t);
        if ((g.eval(end).x - g.eval(c).x).norm() > gap) throw;
        miss = std::max(miss, (end - c).cwiseAbs().maxCoeff());
      }
    }
    return quad::make_cell(model, spec, 1.01 * miss / scale);
  }
}

}  // namespace

VerifyReport verify(const cad::Model& model, const volume::VolumeMesh& mesh,
                    const VerifyOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  VerifyReport r;
  r.order = opt.order;
  r.model_tolerance = model.tolerances().length();
  double cracks = 0;  // sum_e gap_e length_e
  for (int e = 0; e < model.num_edges(); ++e) {
    const cad::Edge& edge = model.edge(e);
    cracks += edge.gap * edge.length;
    if (edge.gap > r.max_edge_gap) r.max_edge_gap = edge.gap, r.gap_edge = e;
  }
  if (r.gap_edge >= 0)
    for (const cad::EdgeUse& u : model.edge(r.gap_edge).uses)
      if (std::find(r.gap_faces.begin(), r.gap_faces.end(), u.face) == r.gap_faces.end())
        r.gap_faces.push_back(u.face);
  r.conformity = volume::check_conformity(mesh);
  const quad::ElementRules rules(model, mesh);
  const auto& v = rules.validity();
  r.negative_cells = v.negative_cells + v.negative_surface_cells;
  r.invalid_tets = v.invalid_tets;
  r.min_jacobian_ratio = v.min_ratio;
  const auto counts = rules.counts();
  r.straight_tets = counts.straight;
  r.face_cone_tets = counts.face_cone;
  r.split_tets = counts.split;

  const Field field{model.bbox().lo, model.bbox().max_extent()};
  // Compensated sums in a fixed order: deterministic and at round-off of the totals.
  Sum vol, fv, area, fs;
  for (int t = 0; t < rules.num_tets(); ++t) {
    if (!rules.valid(t)) continue;
    const quad::VolumeRule q = rules.compute_element_rule(t, opt.order);
    for (std::size_t i = 0; i < q.size(); ++i) {
      vol.add(q.weights[i]);
      fv.add(q.weights[i] * field.div(q.points[i]));
    }
    r.volume_points += q.size();
  }
  for (int f = 0; f < rules.num_boundary_faces(); ++f) {
    const quad::FaceRule q = rules.boundary_face_rule(f, opt.order);
    for (std::size_t i = 0; i < q.size(); ++i) {
      area.add(q.weights[i]);
      fs.add(q.weights[i] * field.F(q.points[i]).dot(q.normals[i]));
    }
    r.surface_points += q.size();
  }
  r.volume_nefem = vol.value();
  r.flux_volume = fv.value();
  r.area_nefem = area.value();
  r.flux_surface = fs.value();
  r.volume_exact = model.reference().volume;
  r.volume_defined_to =
      model.tolerances().size * cracks / (3 * std::max(std::abs(r.volume_exact), 1e-300));
  r.area_exact = model.reference().area;
  r.volume_rel_error = rel(r.volume_nefem, r.volume_exact);
  r.area_rel_error = rel(r.area_nefem, r.area_exact);
  r.volume_straight = volume::straight_volume(mesh.boundary.nodes, mesh.tets);
  r.volume_straight_rel_error = rel(r.volume_straight, r.volume_exact);
  r.flux_rel_error = std::abs(r.flux_volume - r.flux_surface) /
                     std::max({std::abs(r.flux_volume), std::abs(r.flux_surface), 1e-300});
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

SurfaceReport verify_surface(const cad::Model& model, const surface::BoundaryMesh& b, int order) {
  SurfaceReport r;
  r.face_area.assign(model.num_faces(), 0.0);
  r.min_jacobian_ratio = 1e300;
  const quad::CellRules check(8), rules(order);  // built once, not per cell
  quad::CellSplitter splitter(check);            // pieces smooth between the faces' knot lines
  std::vector<quad::SurfaceCell> pieces;
  std::map<std::pair<int, int>, int> directed;
  for (const auto& face : b.faces) {
    std::set<int> faces;
    for (const auto& spec : face.cells) {
      const quad::SurfaceCell cell = cell_within_gaps(model, spec);
      const auto o = quad::orientation(cell, check);
      r.inverted_cells += o.negative_points > 0;
      r.min_jacobian_ratio = std::min(r.min_jacobian_ratio, o.min_ratio);
      pieces.clear();
      splitter.split(cell, pieces);
      for (const auto& piece : pieces) r.face_area[spec.face] += quad::area(piece, rules);
      faces.insert(spec.face);
    }
    r.traversing += faces.size() > 1;
    for (int k = 0; k < 3; ++k) ++directed[{face.nodes[k], face.nodes[(k + 1) % 3]}];
  }
  for (const auto& [e, n] : directed) {
    const auto key = surface::edge_key(e.first, e.second);
    const std::string name =
        "mesh edge (" + std::to_string(e.first) + ", " + std::to_string(e.second) + ")";
    if (n != 1 || !directed.count({e.second, e.first}))
      r.problem = name + " is not in exactly two triangles of opposite orientation";
    else if (b.edges.count(key) + b.chains.count(key) != 1)
      r.problem = name + " has no curve, or two";
    if (!r.problem.empty()) break;
  }
  for (double a : r.face_area) r.area_nefem += a;
  const std::vector<double>& exact = model.reference().face_area;
  const std::vector<double>& bound = model.reference().face_area_bound;
  if (exact.size() == r.face_area.size())
    for (std::size_t f = 0; f < exact.size(); ++f) {
      const double d = std::abs(r.face_area[f] - exact[f]);
      const double e = exact[f] > 0 ? d / exact[f] : 0.0;
      if (r.worst_face < 0 || e > r.max_face_rel_error) {
        r.max_face_rel_error = e;
        r.worst_face = static_cast<int>(f);
      }
      const double allowed = std::max(1e-12 * exact[f], f < bound.size() ? bound[f] : 0.0);
      const double ratio = allowed > 0 ? d / allowed : 0.0;
      if (r.worst_ratio_face < 0 || ratio > r.max_face_error_ratio) {
        r.max_face_error_ratio = ratio;
        r.worst_ratio_face = static_cast<int>(f);
      }
    }
  r.area_exact = model.reference().area;
  r.area_rel_error = std::abs(r.area_nefem - r.area_exact) / r.area_exact;
  return r;
}

}  // namespace nefem::verification
