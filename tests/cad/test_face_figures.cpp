// mesh/cad/face_figures: each face's area and cone by Green's theorem on nefem's own geometry.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "mesh/cad/face_figures.hpp"
#include "mesh/cad/model.hpp"
#include "tests/support/cad_files.hpp"

using namespace nefem;
using std::numbers::pi;

namespace {
double rel(double a, double b) {
  return std::abs(a - b) / std::abs(b);
}

struct ClosedForm {
  const char* file;
  double volume, area;
};

/// A face's surface with its orientation flag set (to reverse its normal) and all else the same.
class Oriented final : public cad::FaceGeometry {
 public:
  Oriented(const cad::FaceGeometry& g, bool reversed) : g_(g), reversed_(reversed) {}
  cad::SurfacePoint eval(const Vec2& uv) const override { return g_.eval(uv); }
  cad::ParamBox bounds() const override { return g_.bounds(); }
  bool reversed() const override { return reversed_; }
  cad::SurfaceKind kind() const override { return g_.kind(); }
  bool is_planar() const override { return g_.is_planar(); }
  bool contains(const Vec2& uv) const override { return g_.contains(uv); }
  cad::SurfaceProjection project(const Vec3& x, const std::optional<Vec2>& guess) const override {
    return g_.project(x, guess);
  }
  std::vector<double> u_breaks() const override { return g_.u_breaks(); }
  std::vector<double> v_breaks() const override { return g_.v_breaks(); }

 private:
  const cad::FaceGeometry& g_;
  bool reversed_;
};
}  // namespace

TEST_CASE("face figures by Green's theorem reproduce the closed forms to 1e-12",
          "[cad][face_figures]") {
  const double r = 100, h = 300;
  const ClosedForm forms[] = {
      {"box.brep", 0.001, 0.06},
      {"cylinder.brep", pi * r * r * h, 2 * pi * r * h + 2 * pi * r * r},
      {"cone.brep", pi * r * r * h / 3, pi * r * r + pi * r * std::hypot(r, h)},
      {"torus.brep", 2 * pi * pi * 300 * 100 * 100, 4 * pi * pi * 300 * 100},
      {"sphere_bspline.brep", 4 * pi * 343 / 3, 4 * pi * 49},
      {"sphere_nurbs_face.igs", 4 * pi / 3, 4 * pi},  // one face, two degenerate edges
  };
  for (const ClosedForm& c : forms) {
    INFO(c.file);
    const cad::Model m = cad::load_model(test::cad_path(c.file));
    const std::optional<cad::ReferenceFigures> own = cad::own_figures(m);
    REQUIRE(own);
    CHECK(rel(own->area, c.area) <= 1e-12);
    CHECK(rel(own->volume, c.volume) <= 1e-12);
    CHECK(own->estimate <= 1e-12);
    CHECK(own->faces_by_green_rule == m.num_faces());
    REQUIRE(own->face_area.size() == static_cast<std::size_t>(m.num_faces()));
  }
}

TEST_CASE("face figures by Green's theorem agree with the OpenCASCADE-based reference per face",
          "[cad][face_figures]") {
  for (const char* file : {"plate_six_holes.stp", "screw.step", "pump_nut.brep", "t20_part.step",
                           "crank_arm.brep", "simple_wing.brep", "onera_m6_blunt_te.igs"}) {
    INFO(file);
    const cad::Model m = cad::load_model(test::cad_path(file));
    const cad::ReferenceFigures& ref = m.reference();
    // Every face's reference is by nefem's tensor or Green rule (converged to 1e-13), not
    // BRepGProp's; face_area_bound covers the loops that do not close.
    REQUIRE(ref.faces_by_tensor_rule + ref.faces_by_green_rule == m.num_faces());
    const std::optional<cad::ReferenceFigures> own = cad::own_figures(m);
    REQUIRE(own);
    for (int f = 0; f < m.num_faces(); ++f) {
      INFO("face " << f);
      const double a = ref.face_area[f], d = std::abs(own->face_area[f] - a);
      CHECK(d <= std::max(1e-10 * a, ref.face_area_bound[f]));
    }
    // The cones add up to the solid's volume where the faces meet (else BRepGProp's is kept).
    if (ref.volume_by_faces) CHECK(rel(own->volume, ref.volume) <= 1e-12);
    CHECK(rel(own->area, ref.area) <= 1e-9);
  }
}

TEST_CASE("face figures: a face whose loops run backwards has the same area and cone",
          "[cad][face_figures]") {
  const cad::Model m = cad::load_model(test::cad_path("plate_six_holes.stp"));
  // The face with the most loops (a side of the plate with its six holes).
  int f = 0;
  for (int i = 0; i < m.num_faces(); ++i)
    if (m.face(i).loops.size() > m.face(f).loops.size()) f = i;
  REQUIRE(m.face(f).loops.size() == 7);
  const Box3 box = m.bbox();
  const Vec3 o = box.centre();
  const double radius = 0.5 * box.diagonal();
  const std::optional<cad::GreenFigures> ref = cad::green_figures(m, f, o, radius);
  REQUIRE(ref);
  CHECK(std::abs(ref->area - m.reference().face_area[f]) <= 1e-12 * ref->area);

  // A copy of face f with every loop reversed (order and uses), the edges' uses flipped.
  for (const bool flip : {false, true}) {
    INFO("reversed() flipped: " << flip);
    std::vector<cad::Face> faces(1);
    std::vector<cad::Edge> edges(m.num_edges());
    for (int e = 0; e < m.num_edges(); ++e) edges[e].uses = m.edge(e).uses;
    const bool rev = m.face(f).geometry->reversed();
    faces[0].geometry = std::make_unique<Oriented>(*m.face(f).geometry, flip ? !rev : rev);
    for (cad::Loop loop : m.face(f).loops) {
      std::reverse(loop.edges.begin(), loop.edges.end());
      std::reverse(loop.uses.begin(), loop.uses.end());
      for (std::size_t i = 0; i < loop.edges.size(); ++i) {
        cad::EdgeUse& use = edges[loop.edges[i]].uses[loop.uses[i]];
        use.forward = !use.forward;
      }
      faces[0].loops.push_back(std::move(loop));
    }
    const std::optional<cad::GreenFigures> back = cad::green_figures(faces, edges, 0, o, radius);
    REQUIRE(back);
    CHECK(std::abs(back->area - ref->area) <= 1e-13 * ref->area);
    // The loops' orientation is taken from the area; only the face's own flag turns the cone.
    CHECK(std::abs(back->volume - (flip ? -1 : 1) * ref->volume) <= 1e-13 * ref->area * radius);
  }
}

TEST_CASE("face figures of a healed model: plate_six_holes.stp meets the drawing's closed forms",
          "[cad][face_figures]") {
  cad::LoadOptions lo;
  lo.heal_gaps = true;
  const cad::Model m = cad::load_model(test::cad_path("plate_six_holes.stp"), lo);
  REQUIRE(m.healed_edges().size() == 12);
  const std::optional<cad::ReferenceFigures> own = cad::own_figures(m);
  REQUIRE(own);
  const double area = 67200 + 900 * pi, volume = 540000 - 3000 * pi;
  // The file's own figures (BRepGProp on the unhealed slits) are 9e-10 and 4e-10 off.
  CHECK(rel(own->area, area) <= 1e-12);
  CHECK(rel(own->volume, volume) <= 1e-12);
}
