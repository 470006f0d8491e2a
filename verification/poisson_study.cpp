#include "verification/poisson_study.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include "core/error.hpp"
#include "mesh/surface/standard_mesh.hpp"
#include "mesh/volume/metrics.hpp"
#include "quadrature/curved_mesh.hpp"
#include "quadrature/element_rules.hpp"
#include "solver_bridge/export_mesh.hpp"

namespace nefem::verification {
namespace {

Vec3 vec(const bridge::Point& p) {
  return {p[0], p[1], p[2]};
}
bridge::Point point(const Vec3& x) {
  return {x.x(), x.y(), x.z()};
}
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

}  // namespace

double Manufactured::u(const Vec3& x) const {
  const Vec3 p = k * (x - centre);
  return std::sin(p.x()) * std::cos(p.y()) * std::exp(0.5 * p.z());
}

Vec3 Manufactured::grad(const Vec3& x) const {
  const Vec3 p = k * (x - centre);
  const double e = std::exp(0.5 * p.z());
  return k * Vec3(std::cos(p.x()) * std::cos(p.y()) * e, -std::sin(p.x()) * std::sin(p.y()) * e,
                  0.5 * std::sin(p.x()) * std::cos(p.y()) * e);
}

double Manufactured::f(const Vec3& x) const {
  return 1.75 * k * k * u(x);
}

Manufactured Manufactured::for_model(const cad::Model& model) {
  Manufactured m;
  m.centre = model.bbox().centre();
  const double L = model.bbox().max_extent();
  m.k = L > 0 ? 2.0 / L : 1.0;
  return m;
}

bridge::PoissonProblem Manufactured::problem(const std::vector<int>& neumann_faces,
                                             const std::string& neumann_side) const {
  bridge::PoissonProblem p;
  if (!neumann_side.empty()) {
    const std::string axes = "xyz";
    const std::size_t axis = neumann_side.size() == 2 ? axes.find(neumann_side[1]) : axes.npos;
    if (axis == axes.npos || (neumann_side[0] != '+' && neumann_side[0] != '-'))
      throw_bad_usage("--neumann-side '" + neumann_side + "': expected +x, -x, +y, -y, +z or -z");
    const double sign = neumann_side[0] == '+' ? 1.0 : -1.0;
    const double c = centre[static_cast<int>(axis)];
    p.neumann_region = [axis, sign, c](const bridge::Point& x) { return sign * (x[axis] - c) > 0; };
  }
  p.name = "poisson";
  const Manufactured m = *this;
  p.u = [m](const bridge::Point& x) { return m.u(vec(x)); };
  p.f = [m](const bridge::Point& x) { return m.f(vec(x)); };
  p.grad_u = [m](const bridge::Point& x) { return point(m.grad(vec(x))); };
  p.neumann_faces = neumann_faces;
  return p;
}

std::string Manufactured::describe() const {
  char b[256];
  std::snprintf(b, sizeof b,
                "u = sin(X) cos(Y) exp(Z/2), (X,Y,Z) = %.6g (x - (%.6g, %.6g, %.6g)); f = -lap u = "
                "1.75 * %.6g^2 u",
                k, centre.x(), centre.y(), centre.z(), k);
  return b;
}

void fill_rates(std::vector<StudyRow>& rows) {
  for (std::size_t i = 0; i < rows.size(); ++i) {
    rows[i].rate_l2.reset();
    rows[i].rate_h1.reset();
    if (i == 0 || rows[i - 1].degree != rows[i].degree || rows[i - 1].geometry != rows[i].geometry)
      continue;
    const StudyRow& a = rows[i - 1];
    StudyRow& b = rows[i];
    const double dh = std::log(a.h_eff / b.h_eff);
    if (!(std::abs(dh) > 1e-12)) continue;
    if (a.l2_error > 0 && b.l2_error > 0) b.rate_l2 = std::log(a.l2_error / b.l2_error) / dh;
    if (a.h1_error > 0 && b.h1_error > 0) b.rate_h1 = std::log(a.h1_error / b.h1_error) / dh;
  }
}

StudyReport poisson_study(const cad::Model& model, const StudyOptions& o,
                          const PoissonSolver& solve,
                          const std::function<void(const std::string&)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  if (o.sizes.empty()) throw_bad_usage("study: give --sizes H1,H2,...");
  if (o.degrees.empty()) throw_bad_usage("study: give --degrees P1,P2,...");
  for (double h : o.sizes)
    if (!(h > 0)) throw_bad_usage("study: sizes must be > 0");
  for (int p : o.degrees)
    if (p < 1 || p > 3)
      throw_bad_usage("study: degrees must be 1, 2 or 3, got " + std::to_string(p));
  if (!solve) throw Error(ErrorKind::Internal, "study: no solver");
  auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };
  const Manufactured mf = Manufactured::for_model(model);
  const bridge::PoissonProblem problem = mf.problem(o.neumann_faces, o.neumann_side);
  StudyReport r;
  r.model = model.name();
  r.solution = mf.describe();
  // rows[degree index][size index], base[baseline index][degree index][size index]
  std::vector<std::vector<StudyRow>> rows(o.degrees.size());
  std::vector<std::vector<std::vector<StudyRow>>> base(
      o.baselines.size(), std::vector<std::vector<StudyRow>>(o.degrees.size()));
  for (bridge::Geometry g : o.baselines)
    if (g == bridge::Geometry::Nefem)
      throw_bad_usage("study: the baselines are straight and p2, not nefem");

  for (double H : o.sizes) {
    const auto tm = std::chrono::steady_clock::now();
    surface::Spacing spacing(H);
    surface::check_limits(model, spacing, o.limits, true);
    surface::GmshOptions gopt;
    gopt.cancel = o.cancel;
    const quad::CurvedStandardMesh cm =
        quad::curved_standard_mesh(model, spacing, gopt);  // as `nefem mesh`
    o.cancel.check("the element rules");
    if (cm.rules->validity().invalid_tets > 0)
      throw Error(ErrorKind::MeshingFailure,
                  model.name() + ": no valid NEFEM mesh at size " + fmt("%g", H) + " (" +
                      std::to_string(cm.rules->validity().invalid_tets) +
                      " invalid tets after 3 refinements: " + cm.rules->describe_invalid(3) +
                      "); try another size");
    surface::check_element_count(model, cm.mesh->tets.size(), o.limits, true);
    const volume::VolumeMesh& vm = *cm.mesh;
    const std::unique_ptr<quad::ElementRules>& rules = cm.rules;
    const int refined = cm.refined_tets;
    StudyMesh sm;
    sm.h = H;
    const double volume = model.reference().volume > 0
                              ? model.reference().volume
                              : volume::straight_volume(vm.boundary.nodes, vm.tets);
    sm.h_eff = std::cbrt(volume / static_cast<double>(vm.tets.size()));
    sm.nodes = vm.boundary.nodes.size();
    sm.tets = vm.tets.size();
    sm.curved_tets = rules->counts().face_cone + rules->counts().split;
    sm.boundary_faces = vm.boundary.faces.size();
    sm.refined_tets = refined;
    sm.seconds = since(tm);
    r.meshes.push_back(sm);
    say("H = " + fmt("%g", H) + ": " + std::to_string(sm.tets) + " tets (" +
        std::to_string(sm.curved_tets) + " curved)" +
        (refined ? ", refined around " + std::to_string(refined) + " tets" : std::string()));

    for (std::size_t di = 0; di < o.degrees.size(); ++di) {
      const int p = o.degrees[di];
      const bridge::Mesh bm =
          bridge::export_mesh(model, vm, *rules, o.order > 0 ? o.order : bridge::default_order(p));
      bridge::SolveOptions so;
      so.degree = p;
      so.penalty = o.penalty;
      so.preconditioner = o.preconditioner;
      auto run = [&](bridge::Geometry g, std::vector<StudyRow>& out) {
        so.geometry = g;
        o.cancel.check("the solves");
        const bridge::SolveResult s = solve(bm, problem, so);
        StudyRow row;
        row.h = H;
        row.h_eff = sm.h_eff;
        row.degree = p;
        row.geometry = bridge::to_string(g);
        row.tets = sm.tets;
        row.dofs = s.dofs;
        row.l2_error = s.l2_error;
        row.h1_error = s.h1_error;
        row.iterations = s.iterations;
        row.seconds = s.seconds;
        out.push_back(row);
        say("  p = " + std::to_string(p) + " " + bridge::to_string(g) + ": " +
            std::to_string(s.dofs) + " dofs, L2 " + fmt("%.3e", s.l2_error) + ", H1 " +
            fmt("%.3e", s.h1_error) + ", " + std::to_string(s.iterations) + " CG its, " +
            fmt("%.2f s", s.seconds));
      };
      run(bridge::Geometry::Nefem, rows[di]);
      for (std::size_t bi = 0; bi < o.baselines.size(); ++bi) run(o.baselines[bi], base[bi][di]);
    }
  }
  for (std::size_t di = 0; di < o.degrees.size(); ++di)
    r.rows.insert(r.rows.end(), rows[di].begin(), rows[di].end());
  for (const auto& b : base)
    for (const auto& d : b) r.baseline_rows.insert(r.baseline_rows.end(), d.begin(), d.end());
  fill_rates(r.rows);
  fill_rates(r.baseline_rows);
  r.seconds = since(t0);
  return r;
}

}  // namespace nefem::verification
