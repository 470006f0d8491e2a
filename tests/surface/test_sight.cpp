// mesh/surface: the visibility test's second way, sight_margin (remesh.hpp): the largest m with
// some unit d such that d . n >= m for every normal n.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <vector>

#include "mesh/surface/remesh.hpp"
#include "mesh/surface/standard_mesh.hpp"
#include "quadrature/cells.hpp"
#include "quadrature/element_rules.hpp"
#include "tests/support/cad_files.hpp"
#include "verification/verify.hpp"

using namespace nefem;

TEST_CASE("sight margin: closed forms of small sets of normals", "[surface][remesh]") {
  // One normal: d = n, margin 1.
  CHECK(surface::sight_margin({Vec3(0, 0, 1)}, 2.0) == Approx(1.0));
  // Three orthogonal normals (a cube's corner): d = (1, 1, 1) / sqrt 3.
  const std::vector<Vec3> corner{Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  CHECK(surface::sight_margin(corner, 2.0) == Approx(1 / std::sqrt(3.0)).epsilon(1e-6));
  // Two normals an angle a apart: cos(a / 2), also beyond 90 degrees.
  for (double deg : {30.0, 91.0, 150.0}) {
    const double a = deg * std::numbers::pi / 180;
    const std::vector<Vec3> two{Vec3(0, 0, -1), Vec3(std::sin(a), 0, -std::cos(a))};
    INFO(deg << " degrees");
    CHECK(surface::sight_margin(two, 2.0) == Approx(std::cos(a / 2)).epsilon(1e-9));
  }
  // Opposite normals, or normals around a circle: no direction sees them all.
  CHECK(surface::sight_margin({Vec3(0, 0, 1), Vec3(0, 0, -1)}, 0.05) <= 0);
  std::vector<Vec3> ring;
  for (int k = 0; k < 7; ++k) {
    const double t = 2 * std::numbers::pi * k / 7;
    ring.emplace_back(std::cos(t), std::sin(t), 0.0);
  }
  CHECK(surface::sight_margin(ring, 0.05) < 0.05);
  // A cap of normals within 40 degrees of (0, 0, 1) around it: cos 40.
  std::vector<Vec3> cap{Vec3(0, 0, 1)};
  const double c = std::cos(40 * std::numbers::pi / 180), s = std::sin(40 * std::numbers::pi / 180);
  for (int k = 0; k < 12; ++k) {
    const double t = 2 * std::numbers::pi * k / 12;
    cap.emplace_back(s * std::cos(t), s * std::sin(t), c);
  }
  CHECK(surface::sight_margin(cap, 2.0) == Approx(c).epsilon(1e-3));
  // Stopping at `enough`: the bound returned certifies it.
  CHECK(surface::sight_margin(cap, 0.1) >= 0.1);
}

TEST_CASE("regression: crank_arm's short edges at 4 go where some direction sees every cell",
          "[surface][remesh]") {
  // `nefem mesh crank_arm.brep --size 4 --stage surface`: the retries' collapses of its shortest
  // edges (0.0755 long, between CAD vertices) made triangles whose straight normal does not see
  // every cell, though another direction does by more than 3 degrees (measured 0.0189 -> 0.0961
  // on 2026-12-21).
  const cad::Model m = cad::load_model(test::cad_path("crank_arm.brep"));
  surface::GmshOptions g;
  g.dim = 2;
  const surface::RawSurface raw = surface::gmsh_mesh_raw(m, surface::Spacing(4), g);
  surface::RemeshOptions o;  // with the cell check `nefem mesh` passes
  o.cell_check = [&m](const surface::CellSpec& c) {
    return quad::orientation(quad::make_cell(m, c), 8).negative_points == 0;
  };
  surface::RemeshOptions strict = o;
  strict.sight_margin = 0;
  surface::RemeshReport before, after;
  surface::remesh(m, raw, surface::Spacing(4), strict, &before);
  const surface::BoundaryMesh b = surface::remesh(m, raw, surface::Spacing(4), o, &after);
  CHECK(before.min_normalized_edge < 0.02);
  CHECK(after.min_normalized_edge > 0.09);
  const auto report = verification::verify_surface(m, b);
  CHECK(report.valid());
  CHECK(report.max_face_error_ratio <= 1);  // the file's loop gaps (issue 3's per-face figure)
}
