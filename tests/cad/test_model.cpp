// mesh/cad: loading, sewing, orientation, counts and reference figures.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>

#include "core/error.hpp"
#include "mesh/cad/model.hpp"
#include "tests/support/cad_files.hpp"

using namespace nefem;
using Catch::Matchers::Contains;

namespace {
double rel(double a, double b) {
  return std::abs(a - b) / std::abs(b);
}
}  // namespace

TEST_CASE("shared CAD files reproduce the README's counts, volume and area to 1e-9", "[cad]") {
  const auto& ref = GENERATE(from_range(test::cad_references()));
  INFO(ref.file);
  const cad::Model m = cad::load_model(test::cad_path(ref.file));
  CHECK(m.closed());
  CHECK(m.num_solids() == ref.solids);
  CHECK(m.num_faces() == ref.faces);
  CHECK(m.num_edges() == ref.edges);
  int degenerate = 0;
  for (int e = 0; e < m.num_edges(); ++e) degenerate += m.edge(e).degenerate;
  CHECK(degenerate == ref.degenerate);
  CHECK(rel(m.min_curve_length(), ref.min_edge) < 1e-8);  // README gives 10 digits
  CHECK(rel(m.max_curve_length(), ref.max_edge) < 1e-8);
  CHECK(rel(m.reference().volume, ref.volume) < 1e-9);
  CHECK(rel(m.reference().area, ref.area) < 1e-9);
  CHECK(m.free_edges().empty());
}

TEST_CASE("onera_m6_blunt_te.igs: 10 loose patches sew into one closed outward shell", "[cad]") {
  const cad::Model m = cad::load_model(test::cad_path("onera_m6_blunt_te.igs"));
  CHECK(m.closed());
  CHECK(m.num_solids() == 1);
  CHECK(m.reference().volume > 0);
  // Outward: at a face's centre the normal points away from the bounding-box centre for the
  // majority of faces of this convex-ish wing (an inward shell would give none).
  int outward = 0;
  for (int f = 0; f < m.num_faces(); ++f) {
    const auto& g = *m.face(f).geometry;
    const auto b = g.bounds();
    const Vec2 uv(0.5 * (b.u.lo + b.u.hi), 0.5 * (b.v.lo + b.v.hi));
    const Vec3 x = g.eval(uv).x;
    outward += g.normal(uv).dot(x - m.bbox().centre()) > 0;
  }
  CHECK(outward >= m.num_faces() / 2 + 1);
  // Every edge of the sewn shell is shared by two face uses.
  for (int e = 0; e < m.num_edges(); ++e)
    if (!m.edge(e).degenerate) CHECK(m.edge(e).uses.size() == 2);
}

TEST_CASE("regression: ONERA's reference figures are converged, not BRepGProp's stalled ones",
          "[cad][figures]") {
  // BRepGProp's adaptive rule reports 2.4e-5 (area) and 4.9e-5 (volume) as its own error on
  // this file: its figures were 3e-5 off every nefem tiling of the surface. Its ten patches are
  // untrimmed, so each is integrated span by span.
  const cad::Model m = cad::load_model(test::cad_path("onera_m6_blunt_te.igs"));
  CHECK(m.reference().faces_by_tensor_rule == m.num_faces());
  CHECK(m.reference().estimate <= 1e-12);
  CHECK(rel(m.reference().area, 1612586.55146518) > 1e-5);  // BRepGProp's, in the README
  CHECK(rel(m.reference().volume, 34213510.1874298) > 1e-5);
  // The per-face areas the verifier checks each face against add up to the total.
  REQUIRE(m.reference().face_area.size() == static_cast<std::size_t>(m.num_faces()));
  double sum = 0;
  for (double a : m.reference().face_area) {
    CHECK(a > 0);
    sum += a;
  }
  CHECK(rel(sum, m.reference().area) < 1e-14);
}

TEST_CASE("the tensor rule of untrimmed faces agrees with BRepGProp and with closed forms",
          "[cad][figures]") {
  // Where BRepGProp converges (box, torus) the two rules agree to round-off; on the unit NURBS
  // sphere the tensor rule gives 4 pi and 4 pi / 3 to 1e-14, where BRepGProp is 9.3e-12 off
  // while it reports an error below 1e-15.
  for (const char* file : {"box.brep", "torus.brep"}) {
    INFO(file);
    const cad::Model m = cad::load_model(test::cad_path(file));
    const cad::ReferenceFigures occ = cad::integrate_figures(m, cad::FigureRule::BRepGProp);
    const cad::ReferenceFigures own = cad::integrate_figures(m);
    CHECK(own.faces_by_tensor_rule == m.num_faces());
    CHECK(occ.faces_by_tensor_rule == 0);
    CHECK(rel(own.area, occ.area) < 1e-14);
    CHECK(rel(own.volume, occ.volume) < 1e-14);
  }
  const cad::Model sphere = cad::load_model(test::cad_path("sphere_nurbs_face.igs"));
  const cad::ReferenceFigures own = cad::integrate_figures(sphere);
  const cad::ReferenceFigures occ = cad::integrate_figures(sphere, cad::FigureRule::BRepGProp);
  const double pi = std::acos(-1.0);
  CHECK(own.faces_by_tensor_rule == 1);
  CHECK(rel(own.area, 4 * pi) < 1e-14);
  CHECK(rel(own.volume, 4 * pi / 3) < 1e-14);
  CHECK(own.estimate < 1e-13);
  CHECK(rel(occ.area, 4 * pi) > 1e-12);  // what the model's reference was before
  // Trimmed faces take the Green rule, and so do the half-cylinders whose loop does not close
  // (straight edges at u = pi + 2e-11, arcs ending at pi): their box would have added 2e-9
  // each. The plate's hole curves miss the cylinders by 4.5e-5, so the volume stays BRepGProp's.
  const cad::Model plate = cad::load_model(test::cad_path("plate_six_holes.stp"));
  const cad::ReferenceFigures mixed = cad::integrate_figures(plate);
  const cad::ReferenceFigures plate_occ = cad::integrate_figures(plate, cad::FigureRule::BRepGProp);
  CHECK(mixed.faces_by_tensor_rule > 0);
  CHECK(mixed.faces_by_tensor_rule < plate.num_faces());
  CHECK(mixed.faces_by_tensor_rule + mixed.faces_by_green_rule == plate.num_faces());
  CHECK(rel(mixed.area, plate_occ.area) < 1e-14);
  CHECK_FALSE(mixed.volume_by_faces);
  CHECK(mixed.volume == plate_occ.volume);
}

TEST_CASE("the Green rule of trimmed faces reaches closed forms and takes every shared file",
          "[cad][figures]") {
  // cylinder.brep and cone.brep (r = 100, h = 300): the discs are trimmed planes (Green), the
  // lateral faces untrimmed (tensor); the faces meet, so the volume is the faces' sum too.
  const double pi = std::acos(-1.0), r = 100, h = 300, slant = std::sqrt(r * r + h * h);
  const cad::ReferenceFigures cyl =
      cad::integrate_figures(cad::load_model(test::cad_path("cylinder.brep")));
  CHECK(cyl.faces_by_green_rule == 2);
  CHECK(cyl.volume_by_faces);
  CHECK(rel(cyl.area, 2 * pi * r * h + 2 * pi * r * r) < 1e-14);
  CHECK(rel(cyl.volume, pi * r * r * h) < 1e-14);
  const cad::ReferenceFigures cone =
      cad::integrate_figures(cad::load_model(test::cad_path("cone.brep")));
  CHECK(cone.faces_by_green_rule == 1);
  CHECK(cone.volume_by_faces);
  CHECK(rel(cone.area, pi * r * slant + pi * r * r) < 1e-14);
  CHECK(rel(cone.volume, pi * r * r * h / 3) < 1e-14);
  // Every face of every shared file takes one of nefem's rules, within 2e-12 by its own
  // estimate, and agrees with BRepGProp's per-face area to 1e-9 (crank_arm.brep's face 38:
  // BRepGProp 1.7e-10 off while it reports 1.7e-14), except where BRepGProp is erratic:
  // simple_wing.brep's B-spline faces (5.2e-8 and 1.8e-8 off at eps 1e-12, and off the other way
  // at 1e-14) and ONERA's 47-span patches.
  for (const auto& ref : test::cad_references()) {
    INFO(ref.file);
    const cad::Model m = cad::load_model(test::cad_path(ref.file));
    const cad::ReferenceFigures own = cad::integrate_figures(m);
    const cad::ReferenceFigures occ = cad::integrate_figures(m, cad::FigureRule::BRepGProp);
    CHECK(own.faces_by_tensor_rule + own.faces_by_green_rule == m.num_faces());
    CHECK(own.estimate <= 2e-12);
    for (int f = 0; f < m.num_faces(); ++f) {
      INFO("face " << f);
      const double tol = ref.file == "onera_m6_blunt_te.igs" ? 1e-4
                         : ref.file == "simple_wing.brep"    ? 1e-7
                                                             : 1e-9;
      CHECK(rel(own.face_area[f], occ.face_area[f]) < tol);
    }
    CHECK(own.volume_by_faces == (m.max_edge_gap() <= m.tolerances().length()));
  }
}

TEST_CASE("built-in plate-cylinders matches the paper's Table 1", "[cad][builtin]") {
  const cad::Model m = cad::load_model("builtin:plate-cylinders");
  CHECK(m.num_surfaces() == 12);
  CHECK(m.num_curves() == 24);
  CHECK(m.min_curve_length() == Approx(0.019).epsilon(1e-12));
  CHECK(m.max_curve_length() == Approx(2.0).epsilon(1e-12));
  CHECK(m.closed());
  const cad::ReferenceFigures integrated = cad::integrate_figures(m);
  CHECK(m.reference().closed_form);
  CHECK(rel(integrated.volume, m.reference().volume) < 1e-9);
  CHECK(rel(integrated.area, m.reference().area) < 1e-9);
}

TEST_CASE("built-in blunt-wing matches the paper's Table 3", "[cad][builtin]") {
  const cad::Model m = cad::load_model("builtin:blunt-wing");
  CHECK(m.num_surfaces() == 5);
  CHECK(m.num_curves() == 9);
  CHECK(m.max_curve_length() == Approx(1381.0).epsilon(0.002));  // the leading edge
  CHECK(m.min_curve_length() == Approx(7.27).epsilon(1e-6));     // the tip's trailing edge
  CHECK(m.closed());
  CHECK(m.reference().volume > 0);
}

TEST_CASE("regression: blunt-wing section curves do not loop past the trailing edge",
          "[cad][builtin]") {
  // The section's B-spline interpolation once scaled its end tangents and looped near the
  // trailing edge (x up to 824 at the root, whose trailing edge is at 805.9): Gmsh's cap
  // triangles there then had inverted cells. A section curve runs from the leading edge to the
  // trailing edge, so x along it is monotone and stays between the ends' x.
  const cad::Model m = cad::load_model("builtin:blunt-wing");
  int sections = 0;
  for (int e = 0; e < m.num_edges(); ++e) {
    const auto& g = *m.edge(e).geometry;
    if (m.edge(e).degenerate || g.is_straight()) continue;
    const auto r = g.bounds();
    const Vec3 a = g.eval(r.lo).x, b = g.eval(r.hi).x;
    if (std::abs(a.y() - b.y()) > 1e-6) continue;  // the leading edge runs root to tip
    ++sections;
    const double sign = b.x() > a.x() ? 1 : -1;
    double prev = a.x(), backwards = 0, outside = 0;
    for (int i = 1; i <= 4000; ++i) {
      const double x = g.eval(r.lo + (r.hi - r.lo) * i / 4000).x.x();
      backwards = std::max(backwards, sign * (prev - x));
      outside = std::max({outside, x - std::max(a.x(), b.x()), std::min(a.x(), b.x()) - x});
      prev = x;
    }
    INFO("edge " << e);
    CHECK(backwards <= 1e-9);
    CHECK(outside <= 1e-9);
  }
  CHECK(sections == 4);  // upper and lower, at the root and at the tip
}

TEST_CASE("analytic built-ins: closed-form figures agree with BRepGProp", "[cad][builtin]") {
  const std::string name = GENERATE("sphere", "torus", "cylinder");
  INFO(name);
  const cad::Model m = cad::load_model("builtin:" + name);
  CHECK(m.closed());
  CHECK(m.reference().closed_form);
  const cad::ReferenceFigures integrated = cad::integrate_figures(m);
  CHECK(rel(integrated.volume, m.reference().volume) < 1e-9);
  CHECK(rel(integrated.area, m.reference().area) < 1e-9);
}

TEST_CASE("farfield box and sphere: exact volume of the flow domain", "[cad][farfield]") {
  const std::string spec = GENERATE("box:10", "sphere:6");
  const std::string model = GENERATE("builtin:plate-cylinders", "builtin:sphere");
  INFO(model << " " << spec);
  const cad::Model body = cad::load_model(model);
  const cad::Model domain = cad::make_farfield(body, cad::parse_farfield(spec));
  CHECK(domain.closed());
  CHECK(domain.num_faces() > body.num_faces());
  const cad::ReferenceFigures integrated = cad::integrate_figures(domain);
  CHECK(rel(integrated.volume, domain.reference().volume) < 1e-9);
  CHECK(rel(integrated.area, domain.reference().area) < 1e-9);
  CHECK(domain.reference().volume < integrated.volume + body.reference().volume);
}

TEST_CASE("farfield parsing rejects malformed specifications", "[cad][farfield]") {
  const std::string bad = GENERATE("cube:10", "box", "box:", "box:abc", "box:0.5", "sphere:1");
  INFO(bad);
  try {
    (void)cad::parse_farfield(bad);
    FAIL("accepted");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::BadUsage);
    CHECK_THAT(e.what(), Contains("--farfield"));
  }
}

TEST_CASE("an open shell is refused where a volume is needed, and summarised with allow_open",
          "[cad]") {
  // Three faces of the cube, written by the library itself as BREP text.
  const cad::Model box = cad::load_model(test::cad_path("box.brep"));
  const std::string path = "open_shell_test.brep";
  { std::ofstream(path) << cad::brep_text(box, {0, 1, 2}); }
  try {
    (void)cad::load_model(path);
    FAIL("open shell accepted");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::BadInput);
    CHECK_THAT(e.what(), Contains("open shell") && Contains("free edge"));
  }
  cad::LoadOptions lo;
  lo.allow_open = true;
  const cad::Model open = cad::load_model(path, lo);
  CHECK_FALSE(open.closed());
  CHECK(open.num_faces() == 3);
  CHECK(open.reference().area == Approx(0.03).epsilon(1e-12));
  CHECK(!open.free_edges().empty());
  CHECK_THROWS_AS(cad::make_farfield(open, cad::parse_farfield("box:5")), Error);
  std::remove(path.c_str());
}

TEST_CASE("NURBS conversion keeps the figures of analytic models", "[cad]") {
  cad::LoadOptions lo;
  lo.convert_to_nurbs = true;
  const cad::Model m = cad::load_model(test::cad_path("cylinder.brep"), lo);
  for (int f = 0; f < m.num_faces(); ++f)
    CHECK(m.face(f).geometry->kind() == cad::SurfaceKind::BSpline);
  CHECK(rel(m.reference().volume, 9424777.96076938) < 1e-9);
  CHECK(rel(m.reference().area, 251327.412287183) < 1e-9);
}

TEST_CASE("unknown built-in names and bad files give BadInput naming the entity", "[cad]") {
  CHECK_THROWS_WITH(cad::load_model("builtin:nope"),
                    Contains("builtin:nope") && Contains("plate-cylinders"));
  CHECK_THROWS_WITH(cad::load_model("/nonexistent/x.step"),
                    Contains("/nonexistent/x.step") && Contains("no such file"));
  CHECK_THROWS_WITH(cad::load_model(test::cad_path("README.md")), Contains("unknown extension"));
}
