// mesh/cad: the geometry interface on every face and edge of every shared model —
// derivatives against finite differences, parameter inversion round trips, pcurve consistency.
#include <catch2/catch.hpp>

#include <algorithm>
#include <map>
#include <memory>

#include "mesh/cad/model.hpp"
#include "tests/support/cad_files.hpp"

using namespace nefem;

namespace {

const cad::Model& model(const std::string& file) {
  static std::map<std::string, std::unique_ptr<cad::Model>> cache;  // test-local memo
  auto& m = cache[file];
  if (!m) m = std::make_unique<cad::Model>(cad::load_model(test::cad_path(file)));
  return *m;
}

// Interior sample points of a face: a lattice over its box, shifted off the knot lines (surfaces
// may be only C0 there), kept where the face contains them.
std::vector<Vec2> samples(const cad::FaceGeometry& g, int n) {
  std::vector<Vec2> out;
  const auto b = g.bounds();
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const Vec2 uv(b.u.lo + b.u.length() * (i + 0.3183) / n, b.v.lo + b.v.length() * (j + 0.5772) / n);
      if (g.contains(uv)) out.push_back(uv);
    }
  return out;
}

std::vector<std::string> files() {
  std::vector<std::string> f;
  for (const auto& r : test::cad_references()) f.push_back(r.file);
  return f;
}

}  // namespace

TEST_CASE("surface derivatives agree with central finite differences", "[cad][geometry]") {
  const std::string file = GENERATE(from_range(files()));
  const cad::Model& m = model(file);
  const double L = m.tolerances().size;
  int checked = 0;
  for (int f = 0; f < m.num_faces(); ++f) {
    const auto& g = *m.face(f).geometry;
    const auto b = g.bounds();
    const double hu = 1e-5 * b.u.length(), hv = 1e-5 * b.v.length();
    for (const Vec2& uv : samples(g, 7)) {
      const auto p = g.eval(uv);
      const Vec3 fu = (g.eval(Vec2(uv.x() + hu, uv.y())).x - g.eval(Vec2(uv.x() - hu, uv.y())).x) / (2 * hu);
      const Vec3 fv = (g.eval(Vec2(uv.x(), uv.y() + hv)).x - g.eval(Vec2(uv.x(), uv.y() - hv)).x) / (2 * hv);
      INFO(file << " face " << f << " uv " << uv.transpose());
      // FD error ~ h^2 |S'''|; relative to the scale of the derivative times the box.
      CHECK((fu - p.du).norm() <= 1e-6 * (p.du.norm() + L / b.u.length()));
      CHECK((fv - p.dv).norm() <= 1e-6 * (p.dv.norm() + L / b.v.length()));
      ++checked;
    }
  }
  CHECK(checked >= m.num_faces());
}

TEST_CASE("parameter inversion round trips to 1e-10 relative", "[cad][geometry]") {
  const std::string file = GENERATE(from_range(files()));
  const cad::Model& m = model(file);
  const double L = m.tolerances().size;
  for (int f = 0; f < m.num_faces(); ++f) {
    const auto& g = *m.face(f).geometry;
    for (const Vec2& uv : samples(g, 5)) {
      const Vec3 x = g.eval(uv).x;
      INFO(file << " face " << f << " uv " << uv.transpose());
      const auto global = g.project(x);  // no guess: global search, then Newton
      CHECK(global.distance <= 1e-10 * L);
      CHECK((g.eval(global.uv).x - x).norm() <= 1e-10 * L);
      // Off-surface point along the normal projects back to the foot point.
      const Vec3 y = x + 1e-4 * L * g.normal(uv);
      const auto local = g.project(y, uv);
      CHECK((local.x - x).norm() <= 1e-9 * L);
    }
  }
}

TEST_CASE("edges: derivative, inversion, and pcurves that lie on their faces", "[cad][geometry]") {
  const std::string file = GENERATE(from_range(files()));
  const cad::Model& m = model(file);
  const double L = m.tolerances().size;
  for (int e = 0; e < m.num_edges(); ++e) {
    const cad::Edge& edge = m.edge(e);
    if (edge.degenerate) continue;
    const auto& c = *edge.geometry;
    const auto r = c.bounds();
    CHECK(edge.length > 0);
    for (int k = 0; k < 6; ++k) {
      // Off the knots (B-spline edges may be only C0 at knots, e.g. the ONERA M6's patches).
      const double t = r.lo + r.length() * (k + 0.3183) / 6.0, h = 1e-6 * r.length();
      const auto p = c.eval(t);
      const Vec3 fd = (c.eval(t + h).x - c.eval(t - h).x) / (2 * h);
      INFO(file << " edge " << e << " t " << t);
      CHECK((fd - p.dt).norm() <= 1e-6 * (p.dt.norm() + L / r.length()));
      CHECK(std::abs(c.invert(p.x) - t) <= 1e-9 * r.length() + 1e-12 * std::abs(t));
    }
    // Pcurves lie on their faces: S_f(p_f(t)) meets C(t) within the measured gap, and the gap of
    // a real file is a CAD defect of at most 2e-3 L here (simple_wing.brep: 0.65 on its wing
    // tips, within its stated tolerance 0.649); a wrong pcurve (face, seam side) is off by O(L).
    CHECK(edge.gap <= 2e-3 * L);
    for (const cad::EdgeUse& use : edge.uses) {
      REQUIRE(use.pcurve);
      for (int k = 0; k <= 16; ++k) {
        const double t = r.lo + r.length() * k / 16.0;
        const Vec3 on_face = m.face(use.face).geometry->eval(use.pcurve->eval(t)).x;
        CHECK((on_face - c.eval(t).x).norm() <= edge.gap);
      }
    }
    // Adjacency is symmetric: the edge is in the loops of every face that uses it.
    for (int f : m.edge_faces(e)) {
      const auto fe = m.face_edges(f);
      CHECK(std::binary_search(fe.begin(), fe.end(), e));
    }
  }
}

TEST_CASE("straightness and planarity detection", "[cad][geometry]") {
  const cad::Model& box = model("box.brep");
  for (int f = 0; f < box.num_faces(); ++f) CHECK(box.face(f).geometry->is_planar());
  for (int e = 0; e < box.num_edges(); ++e) CHECK(box.edge(e).geometry->is_straight());
  const cad::Model& cyl = model("cylinder.brep");
  int planar = 0, straight = 0;
  for (int f = 0; f < cyl.num_faces(); ++f) planar += cyl.face(f).geometry->is_planar();
  for (int e = 0; e < cyl.num_edges(); ++e) straight += cyl.edge(e).geometry->is_straight();
  CHECK(planar == 2);    // the caps
  CHECK(straight == 1);  // the seam
}

TEST_CASE("clean models have pcurves that meet their edges to round-off", "[cad][geometry]") {
  const std::string file = GENERATE("box.brep", "cylinder.brep", "cone.brep", "torus.brep",
                                    "sphere_bspline.brep", "onera_m6_blunt_te.igs", "pump_nut.brep");
  const cad::Model& m = model(file);
  INFO(file);
  CHECK(m.max_edge_gap() <= 1e-9 * m.tolerances().size);
}

TEST_CASE("built-ins have pcurves that meet their edges to round-off", "[cad][geometry]") {
  const std::string name = GENERATE("plate-cylinders", "blunt-wing", "sphere", "torus", "cylinder");
  const cad::Model m = cad::load_model("builtin:" + name);
  INFO(name);
  CHECK(m.max_edge_gap() <= 1e-9 * m.tolerances().size);
}
