// mesh/surface: the limits of a run — the element estimate against real meshes, the refusal of
// a spacing far below the model size, and the element budget.
#include <catch2/catch.hpp>

#include <chrono>
#include <functional>
#include <string>

#include "core/error.hpp"
#include "mesh/cad/model.hpp"
#include "mesh/surface/limits.hpp"
#include "mesh/surface/standard_mesh.hpp"
#include "tests/support/cad_files.hpp"
#include "tests/support/errors.hpp"

using namespace nefem;
using Catch::Matchers::Contains;

namespace {

std::string usage_error(const std::function<void()>& f) {
  return test::message_of_error(ErrorKind::BadUsage, f);
}

}  // namespace

TEST_CASE("the element estimate follows Gmsh's real counts within a small factor",
          "[surface][limits]") {
  struct Case {
    std::string model;
    double h;
    bool source;
  };
  const std::vector<Case> cases = {{"builtin:sphere", 0.25, false},
                                   {"builtin:torus", 0.15, false},
                                   {"builtin:sphere", 0.5, true},
                                   {test::cad_path("plate_six_holes.stp"), 12, false},
                                   {test::cad_path("screw.step"), 1.5, false}};
  for (const auto& c : cases) {
    const cad::Model m = cad::load_model(c.model);
    surface::Spacing h(c.h);
    if (c.source) h.add(surface::PointSource{{1, 0, 0}, 0.1, 0.3, 2});
    const surface::ElementEstimate e = surface::estimate_elements(m, h);
    const surface::StandardMesh sm = surface::gmsh_mesh(m, h);
    const double tets = static_cast<double>(sm.tets.size());
    const double tris = static_cast<double>(sm.boundary.faces.size());
    INFO(c.model << " h " << c.h << (c.source ? " + source" : "") << ": estimate " << e.tets
                 << " tets, " << e.triangles << " triangles; Gmsh " << tets << " tets, " << tris
                 << " triangles");
    CHECK(e.tets / tets > 0.7);
    CHECK(e.tets / tets < 3.0);
    CHECK(e.triangles / tris > 0.7);
    CHECK(e.triangles / tris < 2.0);
  }
}

TEST_CASE("a spacing a million times smaller than the model is refused at once, with the estimate",
          "[surface][limits]") {
  const cad::Model m = cad::load_model(test::cad_path("plate_six_holes.stp"));
  const double L = m.tolerances().size;
  const surface::MeshLimits limits;
  const auto t0 = std::chrono::steady_clock::now();
  SECTION("uniform size") {
    const std::string e =
        usage_error([&] { surface::check_limits(m, surface::Spacing(1e-7 * L), limits, true); });
    CHECK_THAT(e, Contains("plate_six_holes") && Contains("below 1e-06 times the model size") &&
                      Contains("tets (estimate)") && Contains("e+2"));
  }
  SECTION("a source's inner size") {
    surface::Spacing h(0.05 * L);
    h.add(surface::PointSource{m.bbox().centre(), 0.5e-6 * L, 0.01 * L, 2});
    CHECK_THAT(usage_error([&] { surface::check_limits(m, h, limits, true); }),
               Contains("below 1e-06"));
  }
  SECTION("just above the bound it is the element budget that refuses") {
    const std::string e =
        usage_error([&] { surface::check_limits(m, surface::Spacing(2e-6 * L), limits, true); });
    CHECK_THAT(e, Contains("more than --max-elements 50000000"));
  }
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 5);
}

TEST_CASE("the element budget is checked on the estimate and on the real count",
          "[surface][limits]") {
  const cad::Model m = cad::load_model("builtin:sphere");
  surface::MeshLimits limits;
  const surface::Spacing h(0.25);
  const surface::ElementEstimate e = surface::check_limits(m, h, limits, true);
  CHECK(e.tets > 100);
  limits.max_elements = 0.5 * e.tets;
  CHECK_THAT(usage_error([&] { surface::check_limits(m, h, limits, true); }),
             Contains("sphere") && Contains("--max-elements"));
  limits.max_elements = 2 * e.triangles;  // the surface run makes triangles only
  CHECK_NOTHROW(surface::check_limits(m, h, limits, false));
  limits.max_elements = 1000;
  CHECK_NOTHROW(surface::check_element_count(m, 1000, limits, true));
  limits.max_elements = 999;
  CHECK_THAT(usage_error([&] { surface::check_element_count(m, 1000, limits, true); }),
             Contains("1000 tets") && Contains("nothing written"));
}
