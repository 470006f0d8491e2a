// mesh/cad/heal: closing the slits between faces that disagree on a shared edge.
#include <catch2/catch.hpp>

#include <set>

#include "mesh/cad/model.hpp"
#include "tests/support/cad_files.hpp"

using namespace nefem;

namespace {
/// Largest distance between the two faces' traces S_f(p_f(t)) of a two-use edge.
double trace_gap(const cad::Model& m, int e, int samples = 64) {
  const cad::Edge& E = m.edge(e);
  double d = 0;
  for (int k = 0; k <= samples; ++k) {
    const double t = E.uses[0].range.lo + E.uses[0].range.length() * k / samples;
    const Vec3 a = m.face(E.uses[0].face).geometry->eval(E.uses[0].pcurve->eval(t)).x;
    const Vec3 b = m.face(E.uses[1].face).geometry->eval(E.uses[1].pcurve->eval(t)).x;
    d = std::max(d, (a - b).norm());
  }
  return d;
}
}  // namespace

TEST_CASE(
    "plate_six_holes.stp: the plate's hole curves miss the cylinders; healing closes the 12 slits",
    "[cad][heal]") {
  const std::string path = test::cad_path("plate_six_holes.stp");
  const cad::Model file = cad::load_model(path);
  CHECK(file.healed_edges().empty());
  CHECK(file.max_edge_gap() > 4e-5);  // the file's own slit, measured: 5.1e-5

  cad::LoadOptions lo;
  lo.heal_gaps = true;
  const cad::Model m = cad::load_model(path, lo);
  const double L = m.tolerances().size;
  REQUIRE(m.healed_edges().size() == 12);
  CHECK(m.closed());
  CHECK(m.max_edge_gap() <= 1e-12 * L);
  for (const cad::HealedEdge& h : m.healed_edges()) {
    INFO("edge " << h.edge);
    const cad::Edge& E = m.edge(h.edge);
    CHECK(trace_gap(file, h.edge) > 4e-5);
    CHECK(trace_gap(m, h.edge) <= 1e-12 * L);
    // The cylinders are exact, the plate's curves approximate: the cylinder's trace is kept.
    CHECK(m.face(h.kept).geometry->kind() == cad::SurfaceKind::Cylinder);
    CHECK(m.face(h.moved).geometry->kind() == cad::SurfaceKind::Plane);
    CHECK(h.gap_before > 4e-5);
    CHECK(h.gap_after == E.gap);
    // The vertices sit at the healed curve's ends.
    const cad::Interval r = E.geometry->bounds();
    CHECK((m.vertex(E.v0).x - E.geometry->eval(r.lo).x).norm() <= 1e-12 * L);
    CHECK((m.vertex(E.v1).x - E.geometry->eval(r.hi).x).norm() <= 1e-12 * L);
    // Derivatives of the new curve and pcurve agree with central differences.
    for (double s : {0.2, 0.5, 0.8}) {
      const double t = r.lo + s * r.length(), dt = 1e-6 * r.length();
      const Vec3 fd = (E.geometry->eval(t + dt).x - E.geometry->eval(t - dt).x) / (2 * dt);
      CHECK((E.geometry->eval(t).dt - fd).norm() <= 1e-6 * fd.norm());
      for (const cad::EdgeUse& u : E.uses) {
        const Vec2 pd = (u.pcurve->eval(t + dt) - u.pcurve->eval(t - dt)) / (2 * dt);
        CHECK((u.pcurve->deriv(t) - pd).norm() <= 1e-6 * pd.norm());
      }
      // Inversion finds the parameter of a point on the curve.
      CHECK(std::abs(E.geometry->invert(E.geometry->eval(t).x, t + 0.01 * r.length()) - t) <=
            1e-9 * r.length());
    }
  }
  // The healed boundary is the exact circle: the closed form 67200 + 900 pi of the drawing, not
  // the file's BRepGProp figure (which the unhealed model keeps as its reference).
  CHECK(std::abs(m.edge(m.healed_edges()[0].edge).length - 5 * M_PI) <= 1e-9 * 5 * M_PI);
}

TEST_CASE("healing leaves a watertight model alone", "[cad][heal]") {
  cad::LoadOptions lo;
  lo.heal_gaps = true;
  for (const char* f : {"cylinder.brep", "torus.brep", "sphere_bspline.brep"}) {
    INFO(f);
    CHECK(cad::load_model(test::cad_path(f), lo).healed_edges().empty());
  }
}

TEST_CASE(
    "screw.step and pump_nut.brep: faces that both miss their edge meet on their surfaces' "
    "intersection once healed",
    "[cad][heal]") {
  // Regression: the trace rule needs one face's trace on the other surface; these files'
  // B-spline faces both leave theirs (screw: 1.1e-3 on edge 6), so --heal left them open and
  // their volumes stopped at 3.4e-7 and 5.7e-11 (docs/RESULTS.md).
  cad::LoadOptions lo;
  lo.heal_gaps = true;
  for (const char* name : {"screw.step", "pump_nut.brep"}) {
    INFO(name);
    const cad::Model file = cad::load_model(test::cad_path(name));
    const cad::Model m = cad::load_model(test::cad_path(name), lo);
    const double L = m.tolerances().size;
    int by_intersection = 0;
    double widest = 0;
    for (const cad::HealedEdge& h : m.healed_edges()) {
      if (h.rule != cad::HealRule::Intersection) continue;
      ++by_intersection;
      INFO("edge " << h.edge);
      const cad::Edge& E = m.edge(h.edge);
      widest = std::max(widest, trace_gap(file, h.edge));
      CHECK(trace_gap(m, h.edge) <= 1e-12 * L);
      CHECK(h.gap_after <= 1e-12 * L);
      const cad::Interval r = E.geometry->bounds();
      CHECK((m.vertex(E.v0).x - E.geometry->eval(r.lo).x).norm() <= 1e-11 * L);
      CHECK((m.vertex(E.v1).x - E.geometry->eval(r.hi).x).norm() <= 1e-11 * L);
      for (double s : {0.3, 0.7}) {
        const double t = r.lo + s * r.length(), dt = 1e-5 * r.length();
        const Vec3 fd = (E.geometry->eval(t + dt).x - E.geometry->eval(t - dt).x) / (2 * dt);
        CHECK((E.geometry->eval(t).dt - fd).norm() <= 1e-6 * fd.norm());
        for (const cad::EdgeUse& u : E.uses) {
          const Vec2 pd = (u.pcurve->eval(t + dt) - u.pcurve->eval(t - dt)) / (2 * dt);
          CHECK((u.pcurve->deriv(t) - pd).norm() <= 1e-6 * pd.norm() + 1e-12);
        }
      }
    }
    CHECK(by_intersection >= 7);
    CHECK(widest > 1e-8);  // the file's traces were apart
    CHECK(m.max_edge_gap() <= 1e-12 * L);
    CHECK(file.max_edge_gap() > 1e-8);
    // Its figures are its own (the faces meet now), within the file's own definition of them:
    // the slits' area is at most sum_e gap_e len_e, a cone moves by L/3 times that.
    const cad::ReferenceFigures& ref = m.reference();
    CHECK(ref.volume_by_faces);
    CHECK(ref.file_volume == file.reference().volume);
    CHECK(ref.file_area == file.reference().area);
    double slits = 0;
    for (int e = 0; e < file.num_edges(); ++e) slits += file.edge(e).gap * file.edge(e).length;
    CHECK(std::abs(ref.area - ref.file_area) <= slits);
    CHECK(std::abs(ref.volume - ref.file_volume) <= L * slits / 3);
    CHECK(std::abs(ref.volume - ref.file_volume) > 1e-13 * ref.volume);  // they are not the file's
  }
}

TEST_CASE(
    "healing by intersections is all or nothing: a model it cannot close keeps the file's faces",
    "[cad][heal]") {
  // t20_part's chamfer cone meets the hexagon's faces in hyperbolae that touch the top circle at
  // the six corners (vertices of four faces whose normals are coplanar): the surfaces' point
  // there is not fixed, so no vertex moves and no edge follows an intersection (moving some
  // faces and not the others would open the model further).
  cad::LoadOptions lo;
  lo.heal_gaps = true;
  const cad::Model m = cad::load_model(test::cad_path("t20_part.step"), lo);
  for (const cad::HealedEdge& h : m.healed_edges()) CHECK(h.rule != cad::HealRule::Intersection);
  CHECK(m.max_edge_gap() > 1e-3);
}

TEST_CASE(
    "simple_wing.brep: where the upper and lower faces are tangent, the caps' corners slide along "
    "the leading and trailing edges",
    "[cad][heal]") {
  // Regression: the wing's faces 0 and 3 are tangent along its rounded leading and trailing edges
  // (edges 1 and 3), so the point where they and a cap's plane meet is ill-posed; the caps'
  // edges (0.65 and 0.33 off the wing) could not heal and the volume stopped at 1.2e-3. The
  // corner now goes where the edge's own curve crosses the cap's plane, and the edge follows.
  const std::string path = test::cad_path("simple_wing.brep");
  const cad::Model file = cad::load_model(path);
  cad::LoadOptions lo;
  lo.heal_gaps = true;
  const cad::Model m = cad::load_model(path, lo);
  const double L = m.tolerances().size;
  CHECK(file.max_edge_gap() > 0.6);
  CHECK(m.max_edge_gap() <= 1e-12 * L);
  std::set<int> intersections, trims;
  for (const cad::HealedEdge& h : m.healed_edges()) {
    INFO("edge " << h.edge);
    const cad::Edge& E = m.edge(h.edge);
    CHECK(trace_gap(m, h.edge) <= 1e-12 * L);
    const cad::Interval r = E.geometry->bounds();
    CHECK((m.vertex(E.v0).x - E.geometry->eval(r.lo).x).norm() <= 1e-11 * L);
    CHECK((m.vertex(E.v1).x - E.geometry->eval(r.hi).x).norm() <= 1e-11 * L);
    if (h.rule == cad::HealRule::Intersection) intersections.insert(h.edge);
    if (h.rule != cad::HealRule::Trim) continue;
    trims.insert(h.edge);
    // The same curve over a new interval, and the pcurves' ranges with it.
    const cad::Edge& F = file.edge(h.edge);
    for (double s : {0.25, 0.5, 0.75}) {
      const double t = r.lo + s * r.length();
      CHECK((E.geometry->eval(t).x - F.geometry->eval(t).x).norm() == 0);
    }
    for (const cad::EdgeUse& u : E.uses) {
      CHECK(u.range.lo == r.lo);
      CHECK(u.range.hi == r.hi);
    }
  }
  CHECK(intersections == std::set<int>{0, 2, 4, 5});  // the caps' edges
  CHECK(trims.count(3) == 1);                         // the trailing edge, 0.235 longer
  // Every corner lies on its three surfaces.
  for (int v = 0; v < m.num_vertices(); ++v)
    for (int e : m.vertex(v).edges)
      for (const cad::EdgeUse& u : m.edge(e).uses)
        CHECK(m.face(u.face).geometry->project(m.vertex(v).x).distance <= 1e-11 * L);
  CHECK(m.reference().volume_by_faces);
}

TEST_CASE("t20_part.step: tangent faces whose traces agree take the trace as the edge's curve",
          "[cad][heal]") {
  // Regression: on edges 14 and 18 faces 3 and 20 are tangent and both traces lie on the other
  // surface (they agree to 1.8e-13), but the file's 3D curve is 4.3e-3 off them. The trace rule
  // skipped them (neither trace is the odd one out), so the edges kept a curve off both faces.
  const std::string path = test::cad_path("t20_part.step");
  const cad::Model file = cad::load_model(path);
  cad::LoadOptions lo;
  lo.heal_gaps = true;
  const cad::Model m = cad::load_model(path, lo);
  const double L = m.tolerances().size;
  int curves = 0;
  for (const cad::HealedEdge& h : m.healed_edges()) {
    if (h.rule != cad::HealRule::Curve) continue;
    ++curves;
    INFO("edge " << h.edge);
    CHECK((h.edge == 14 || h.edge == 18));
    CHECK(h.moved == -1);
    CHECK(h.gap_before > 1e-3);
    CHECK(h.gap_after <= 1e-12 * L);
    CHECK(trace_gap(m, h.edge) <= 1e-12 * L);
    const cad::Edge& E = m.edge(h.edge);
    const cad::Edge& F = file.edge(h.edge);
    // The pcurves are the file's; only the 3D curve changed, and now lies on the faces.
    for (int u = 0; u < 2; ++u)
      for (double s : {0.0, 0.25, 0.5, 0.75, 1.0}) {
        const double t = F.uses[u].range.lo + s * F.uses[u].range.length();
        CHECK((E.uses[u].pcurve->eval(t) - F.uses[u].pcurve->eval(t)).norm() == 0);
        const Vec3 x = m.face(E.uses[u].face).geometry->eval(E.uses[u].pcurve->eval(t)).x;
        CHECK((E.geometry->eval(t).x - x).norm() <= 1e-12 * L);
      }
  }
  CHECK(curves == 2);
}
