// mesh/surface: validity check 2 (the paper's Figure 5). A sub-edge whose straight (u,v) segment
// would leave its face's trimming becomes the cubic through its plane section, if that stays
// inside (RemeshOptions::trim_cubics, off by default). plate-cylinders in its farfield box at 0.4
// keeps one such edge (measured 2026-12-23: `nefem mesh builtin:plate-cylinders --size 0.4
// --farfield box:10 --stage surface --trim-cubics --json`, nefem_surface.cubic_sub_edges = 1).
#include <catch2/catch.hpp>

#include <cmath>

#include "core/bezier.hpp"
#include "mesh/io/nefem_file.hpp"
#include "mesh/surface/remesh.hpp"
#include "tests/support/flow_domain.hpp"
#include "tests/support/remeshed.hpp"
#include "tests/support/surface_file.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/tiling.hpp"

using namespace nefem;

namespace {

// Checks one CubicUV curve on face f from x0 to x1: its ends are its first and last control
// points, which map to x0 and x1, and it stays inside the face's trimming (64 samples).
void check_cubic(const cad::Model& m, int f, const Bezier2& c, const Vec2& uv0, const Vec2& uv1,
                 const Vec3& x0, const Vec3& x1) {
  const double L = m.tolerances().size;
  const auto& g = *m.face(f).geometry;
  CHECK(c[0] == uv0);
  CHECK(c[3] == uv1);
  CHECK((g.eval(c[0]).x - x0).norm() <= 1e-9 * L);
  CHECK((g.eval(c[3]).x - x1).norm() <= 1e-9 * L);
  int outside = 0;
  for (int k = 1; k < 64; ++k) outside += !g.contains(bezier(c, k / 64.0));
  CHECK(outside == 0);
}

}  // namespace

TEST_CASE("validity check 2: sub-edges that would cut a trimming curve follow a cubic",
          "[surface][remesh][cubic]") {
  test::FlowDomain d = test::flow_domain("builtin:plate-cylinders", 10, 0.4);
  surface::RemeshOptions o;
  o.trim_cubics = true;
  const test::Remeshed r = test::remeshed(std::move(d.model), *d.h, o);
  const auto& b = r.nefem;
  int cubics = 0;
  for (const auto& [key, e] : b.edges)
    if (e.kind == surface::SideKind::CubicUV) {
      ++cubics;
      check_cubic(r.model, e.face, e.cubic, e.uv0, e.uv1, b.nodes[key.first], b.nodes[key.second]);
    }
  for (const auto& [key, ch] : b.chains)
    for (std::size_t i = 0; i < ch.pieces.size(); ++i) {
      const auto& q = ch.pieces[i];
      if (q.kind != surface::SideKind::CubicUV) continue;
      ++cubics;
      const Vec3 x0 = i == 0 ? b.nodes[key.first] : b.gs_points[ch.gs[i - 1]].x;
      const Vec3 x1 = i == ch.gs.size() ? b.nodes[key.second] : b.gs_points[ch.gs[i]].x;
      check_cubic(r.model, q.face, q.cubic, q.uv0, q.uv1, x0, x1);
    }
  CHECK(cubics == r.report.cubic_sub_edges);
  CHECK(cubics > 0);
  // The cells on them tile every face exactly, and no cell is inverted.
  const auto tiling = test::check_face_tiling(r.model, b, r.standard);
  const double A = r.model.reference().area;
  CHECK(std::abs(tiling.area_nefem - A) <= 1e-12 * A);
  CHECK(tiling.inverted_cells == 0);
  CHECK(tiling.problem.empty());
  INFO("min " << r.report.min_normalized_edge);
  CHECK(r.report.min_normalized_edge >= 0.5);  // measured 0.5336 (0.5123 without the cubics)
  // The cubics survive the file (format version 3): write, read, the same curves.
  const test::TempDir tmp;
  const io::NefemFile g = test::surface_round_trip(r.model, b, tmp / "c.nefem.h5", 0.4);
  CHECK(g.mesh.boundary.edges == b.edges);
  CHECK(g.mesh.boundary.chains == b.chains);
  CHECK(g.mesh.boundary.faces == b.faces);
}

TEST_CASE("bezier_through passes through its points at a third and two thirds",
          "[surface][cubic]") {
  const Vec2 p0(0, 0), q1(1, 2), q2(2, -1), p3(3, 0.5);
  const Bezier2 c = bezier_through(p0, q1, q2, p3);
  CHECK((bezier(c, 0) - p0).norm() < 1e-15);
  CHECK((bezier(c, 1.0 / 3) - q1).norm() < 1e-14);
  CHECK((bezier(c, 2.0 / 3) - q2).norm() < 1e-14);
  CHECK((bezier(c, 1) - p3).norm() < 1e-15);
  // Its halves by de Casteljau run over the same points.
  const Bezier2 head = bezier_head(c, 0.5), tail = bezier_tail(c, 0.5);
  for (double s : {0.0, 0.3, 0.7, 1.0}) {
    CHECK((bezier(head, s) - bezier(c, 0.5 * s)).norm() < 1e-14);
    CHECK((bezier(tail, s) - bezier(c, 0.5 + 0.5 * s)).norm() < 1e-14);
  }
}
