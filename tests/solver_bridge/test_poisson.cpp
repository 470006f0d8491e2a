// solver_bridge: deal.II on NEFEM rules — the quadrature path, polynomial reproduction, and the
// convergence of the manufactured Poisson problem (small sizes: the whole file runs in seconds).
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "mesh/cad/model.hpp"
#include "mesh/surface/standard_mesh.hpp"
#include "quadrature/curved_mesh.hpp"
#include "quadrature/element_rules.hpp"
#include "solver_bridge/bridge.hpp"
#include "solver_bridge/export_mesh.hpp"
#include "tests/support/run_cli.hpp"
#include "verification/poisson_study.hpp"
#include "verification/verify.hpp"

using namespace nefem;

namespace {

struct Fixture {
  cad::Model model;
  volume::VolumeMesh mesh;
  std::unique_ptr<quad::ElementRules> rules;
};

std::unique_ptr<Fixture> make(const std::string& name, double h) {
  auto f = std::make_unique<Fixture>();
  f->model = cad::load_model(name);
  surface::Spacing spacing(h);  // as `nefem mesh`: refined around tets with no valid geometry
  quad::CurvedStandardMesh cm = quad::curved_standard_mesh(f->model, spacing);
  f->mesh = std::move(*cm.mesh);
  f->rules = std::make_unique<quad::ElementRules>(f->model, f->mesh);
  REQUIRE(f->rules->validity().invalid_tets == 0);
  return f;
}

double rel(double a, double b) {
  return std::abs(a - b) / std::abs(b);
}

// A polynomial of degree p (in physical coordinates) and its data.
bridge::PoissonProblem polynomial(int p) {
  bridge::PoissonProblem pb;
  pb.u = [p](const bridge::Point& x) {
    const double a = 0.3 + x[0] - 0.5 * x[1] + 0.25 * x[2];
    return p == 1   ? a
           : p == 2 ? a + x[0] * x[1] - 0.5 * x[2] * x[2]
                    : a + x[0] * x[1] * x[2] + x[0] * x[0] * x[0] - x[1] * x[2] * x[2];
  };
  pb.grad_u = [p](const bridge::Point& x) {
    bridge::Point g{{1.0, -0.5, 0.25}};
    if (p == 2) {
      g[0] += x[1];
      g[1] += x[0];
      g[2] -= x[2];
    } else if (p == 3) {
      g[0] += x[1] * x[2] + 3 * x[0] * x[0];
      g[1] += x[0] * x[2] - x[2] * x[2];
      g[2] += x[0] * x[1] - 2 * x[1] * x[2];
    }
    return g;
  };
  pb.f = [p](const bridge::Point& x) { return p == 1 ? 0.0 : p == 2 ? 1.0 : -6 * x[0] + 2 * x[1]; };
  return pb;
}

}  // namespace

TEST_CASE("volume area and flux through deal.II FEValues match nefem verify and the exact figures",
          "[bridge][quadrature]") {
  // The divergence theorem for verify's test field (verification/verify.hpp), F in scaled
  // coordinates (X, Y, Z) = (x - lo) / L: through the bridge, int div F over the cells' deal.II
  // quadrature points and JxW, and int F . n over the exact face rules.
  for (const auto& [name, h] :
       {std::pair{"builtin:sphere", 0.5}, std::pair{"builtin:torus", 0.28}}) {
    const auto f = make(name, h);
    const int order = 24;
    const bridge::Mesh m = bridge::export_mesh(f->model, f->mesh, *f->rules, order);
    const Vec3 lo = f->model.bbox().lo;
    const double L = f->model.bbox().max_extent();
    auto scaled = [lo, L](const bridge::Point& x) {
      return Vec3((x[0] - lo.x()) / L, (x[1] - lo.y()) / L, (x[2] - lo.z()) / L);
    };
    const bridge::ScalarFunction div = [&](const bridge::Point& x) {
      const Vec3 p = scaled(x);
      return (std::cos(p.x()) * p.y() * p.y() - std::sin(p.y()) * p.z() +
              3 * p.x() * p.y() * p.z() * p.z()) /
             L;
    };
    const bridge::VectorFunction F = [&](const bridge::Point& x) {
      const Vec3 p = scaled(x);
      return bridge::Point{std::sin(p.x()) * p.y() * p.y(), std::cos(p.y()) * p.z(),
                           p.x() * p.y() * p.z() * p.z() * p.z()};
    };
    const bridge::Integrals in = bridge::integrate(m, div, bridge::Geometry::Nefem, F);
    verification::VerifyOptions vo;
    vo.order = order;
    const verification::VerifyReport v = verification::verify(f->model, f->mesh, vo);
    INFO(std::setprecision(16) << name << " h " << h << " order " << order << ": bridge volume "
                               << in.volume << ", area " << in.area << ", div " << in.integral
                               << ", flux " << in.flux << "; verify volume " << v.volume_nefem
                               << ", area " << v.area_nefem << ", div " << v.flux_volume
                               << ", flux " << v.flux_surface << "; exact volume " << v.volume_exact
                               << ", area " << v.area_exact);
    CHECK(rel(in.volume, v.volume_nefem) <= 1e-12);
    CHECK(rel(in.area, v.area_nefem) <= 1e-12);
    CHECK(rel(in.integral, v.flux_volume) <= 1e-12);
    CHECK(rel(in.flux, v.flux_surface) <= 1e-12);
    CHECK(rel(in.volume, v.volume_exact) <= 1e-12);
    CHECK(rel(in.area, v.area_exact) <= 1e-12);
    CHECK(rel(in.integral, in.flux) <= 1e-12);  // the divergence theorem on the exact geometry
    // The baselines measure their own domains: the polyhedron, and the P2 geometry, whose error
    // is far smaller (O(h^4) against O(h^2)) but not round-off.
    const bridge::Integrals straight = bridge::integrate(m, div, bridge::Geometry::Straight, F);
    const bridge::Integrals p2 = bridge::integrate(m, div, bridge::Geometry::P2, F);
    const double e_straight = rel(straight.volume, v.volume_exact),
                 e_p2 = rel(p2.volume, v.volume_exact);
    INFO(std::setprecision(3) << "volume rel. error: straight " << e_straight << ", p2 " << e_p2
                              << "; area: straight " << rel(straight.area, v.area_exact) << ", p2 "
                              << rel(p2.area, v.area_exact));
    CHECK(e_straight > 1e-3);
    CHECK(e_p2 < 0.1 * e_straight);
    CHECK(e_p2 > 1e-8);
    CHECK(rel(p2.area, v.area_exact) < 0.1 * rel(straight.area, v.area_exact));
  }
}

TEST_CASE("NEFEM reproduces polynomials of the FE degree exactly on the curved domain",
          "[bridge][poisson]") {
  // u in V_h: with exact geometry, exact normals and the interior-penalty terms on the curved
  // interior faces the method is consistent, so u_h = u up to quadrature and round-off. (Without
  // those terms the error here was 1e-2; the straight baseline cannot do it with boundary data
  // from the true boundary.)
  const auto f = make("builtin:sphere", 0.6);
  const bridge::Mesh m = bridge::export_mesh(f->model, f->mesh, *f->rules, 20);
  CHECK(!m.interior_faces.empty());
  for (int p = 1; p <= 3; ++p) {
    for (auto pc : {bridge::Preconditioner::AMG, bridge::Preconditioner::SSOR}) {
      bridge::SolveOptions o;
      o.degree = p;
      o.preconditioner = pc;
      const bridge::SolveResult r = bridge::solve_poisson(m, polynomial(p), o);
      INFO("p = " << p << " " << bridge::to_string(pc) << ": L2 " << r.l2_error << ", H1 "
                  << r.h1_error);
      CHECK(r.l2_error <= 1e-10 * r.l2_norm);
      CHECK(r.h1_error <= 1e-9 * r.h1_seminorm);
      CHECK(r.max_point_error <= 1e-12);
      CHECK(r.curved_cells == r.cells);  // h = 0.6: every tet touches the sphere
      CHECK(r.interior_faces == m.interior_faces.size());
    }
    // The straight path on the polyhedron with data u(x) there: exact as well.
    bridge::SolveOptions o;
    o.degree = p;
    o.geometry = bridge::Geometry::Straight;
    o.project_boundary_data = false;
    const bridge::SolveResult r = bridge::solve_poisson(m, polynomial(p), o);
    CHECK(r.l2_error <= 1e-10 * r.l2_norm);
  }
}

TEST_CASE("NEFEM reproduces polynomials with Neumann data on one side of the sphere",
          "[bridge][poisson][neumann]") {
  // The mixed problem on a model of one CAD face: Neumann data grad u . n (exact normals) where
  // z > 0, Nitsche below. Consistent, so u_h = u for u in V_h. A Neumann term with a wrong normal
  // or a point on the wrong side of the split would show.
  const auto f = make("builtin:sphere", 0.6);
  const bridge::Mesh m = bridge::export_mesh(f->model, f->mesh, *f->rules, 20);
  const verification::Manufactured mf = verification::Manufactured::for_model(f->model);
  CHECK_THROWS_AS(mf.problem({}, "z"), Error);
  const bridge::PoissonProblem side = mf.problem({}, "+z");
  REQUIRE(side.neumann_region);
  CHECK(side.neumann_region({0.0, 0.0, 1.0}));
  CHECK(!side.neumann_region({0.0, 0.0, -1.0}));
  for (int p = 1; p <= 3; ++p) {
    bridge::PoissonProblem pb = polynomial(p);
    pb.neumann_region = side.neumann_region;
    bridge::SolveOptions o;
    o.degree = p;
    const bridge::SolveResult r = bridge::solve_poisson(m, pb, o);
    INFO("p = " << p << ": L2 " << r.l2_error << ", H1 " << r.h1_error);
    CHECK(r.l2_error <= 1e-10 * r.l2_norm);
    CHECK(r.h1_error <= 1e-9 * r.h1_seminorm);
  }
}

TEST_CASE("Poisson P2 on the sphere converges at rate > 2.5 in L2",
          "[bridge][poisson][convergence]") {
  double e[2], h[2], straight[2], p2[2];
  const double sizes[2] = {0.5, 0.25};  // Gmsh meshes both validly without local refinement
  for (int k = 0; k < 2; ++k) {
    const auto f = make("builtin:sphere", sizes[k]);
    const bridge::Mesh m =
        bridge::export_mesh(f->model, f->mesh, *f->rules, bridge::default_order(2));
    bridge::SolveOptions o;
    o.degree = 2;
    const bridge::SolveResult r =
        bridge::solve_poisson(m, verification::Manufactured::for_model(f->model).problem(), o);
    e[k] = r.l2_error;
    h[k] = std::cbrt(f->model.reference().volume / f->mesh.tets.size());
    CHECK(r.iterations > 0);
    o.geometry = bridge::Geometry::Straight;
    straight[k] =
        bridge::solve_poisson(m, verification::Manufactured::for_model(f->model).problem(), o)
            .l2_error;
    o.geometry = bridge::Geometry::P2;
    p2[k] = bridge::solve_poisson(m, verification::Manufactured::for_model(f->model).problem(), o)
                .l2_error;
  }
  const double rate = std::log(e[0] / e[1]) / std::log(h[0] / h[1]);
  const double straight_rate = std::log(straight[0] / straight[1]) / std::log(h[0] / h[1]);
  INFO("L2 errors " << e[0] << ", " << e[1] << "; h_eff " << h[0] << ", " << h[1] << "; rate "
                    << rate << "; straight baseline " << straight[0] << ", " << straight[1]
                    << ", rate " << straight_rate << "; p2 baseline " << p2[0] << ", " << p2[1]);
  CHECK(rate > 2.5);
  CHECK(straight_rate < 2.5);  // the geometric error of straight faces caps it near 2
  CHECK(e[1] < 0.25 * straight[1]);
  // The P2 geometry's error is O(h^3) at the boundary: P2 elements keep their rate there, and
  // beat the straight baseline, but NEFEM is better still.
  CHECK(p2[1] < 0.25 * straight[1]);
  CHECK(std::log(p2[0] / p2[1]) / std::log(h[0] / h[1]) > 2.5);
  CHECK(e[1] < p2[1]);
}

TEST_CASE("to_boundary gives the closest point and outward normal, also at the sphere's poles",
          "[bridge][projection]") {
  // The baselines' boundary data come from Mesh::to_boundary. Newton seeded at a cell's (u,v)
  // centroid used to stop at a pole of the sphere's parametrisation (S_u = 0), 0.2 away from the
  // closest point, or to cross it onto the other sheet, where S_u x S_v points inwards: 11 of
  // 10000 points wrong at H = 0.25, which made the P2 baseline's errors erratic.
  const auto f = make("builtin:sphere", 0.25);
  const bridge::Mesh m = bridge::export_mesh(f->model, f->mesh, *f->rules, 4);
  double worst_x = 0, worst_n = 0, polar = 0;
  for (std::size_t fi = 0; fi < m.faces.size(); ++fi) {
    const bridge::BoundaryFace& b = m.faces[fi];
    for (int i = 0; i <= 4; ++i)  // a lattice on the straight triangle, corners included
      for (int j = 0; i + j <= 4; ++j) {
        Vec3 x = Vec3::Zero();
        const double l[3] = {(4.0 - i - j) / 4, i / 4.0, j / 4.0};
        for (int k = 0; k < 3; ++k)
          x += l[k] * Vec3(m.nodes[b.nodes[k]][0], m.nodes[b.nodes[k]][1], m.nodes[b.nodes[k]][2]);
        const bridge::BoundaryPoint bp = m.to_boundary(static_cast<int>(fi), {x.x(), x.y(), x.z()});
        const Vec3 exact = x.normalized();
        worst_x = std::max(worst_x, (Vec3(bp.x[0], bp.x[1], bp.x[2]) - exact).norm());
        worst_n =
            std::max(worst_n, (Vec3(bp.normal[0], bp.normal[1], bp.normal[2]) - exact).norm());
        polar = std::max(polar, std::abs(exact.z()));
      }
  }
  INFO("worst point error " << worst_x << ", worst normal error " << worst_n);
  CHECK(polar > 0.999);  // the lattice reaches the poles
  CHECK(worst_x < 1e-8);
  CHECK(worst_n < 1e-8);
}

TEST_CASE("P2 baseline with boundary data projected near the poles converges monotonically",
          "[bridge][poisson][convergence]") {
  // Regression for the erratic P2 baseline (p = 3 L2 errors 2.1e-4, 5.9e-5, 3.0e-4 on these three
  // sphere meshes, from Dirichlet data taken at wrong closest points near the poles): with the
  // data right, its error falls at every refinement at a rate above 2.5 (theory: min(p + 1, 3)
  // asymptotically, P2 geometry), and stays far below the straight baseline's.
  const double sizes[3] = {0.5, 0.35, 0.25};
  double h[3], nefem[3], p2[3], straight[3];
  for (int k = 0; k < 3; ++k) {
    const auto f = make("builtin:sphere", sizes[k]);
    const bridge::Mesh m =
        bridge::export_mesh(f->model, f->mesh, *f->rules, bridge::default_order(3));
    const bridge::PoissonProblem pb = verification::Manufactured::for_model(f->model).problem();
    bridge::SolveOptions o;
    o.degree = 3;
    h[k] = std::cbrt(f->model.reference().volume / f->mesh.tets.size());
    nefem[k] = bridge::solve_poisson(m, pb, o).l2_error;
    o.geometry = bridge::Geometry::P2;
    const bridge::SolveResult r = bridge::solve_poisson(m, pb, o);
    p2[k] = r.l2_error;
    CHECK(r.folded_cells == 0);
    o.geometry = bridge::Geometry::Straight;
    straight[k] = bridge::solve_poisson(m, pb, o).l2_error;
  }
  for (int k = 1; k < 3; ++k) {
    const double rate = std::log(p2[k - 1] / p2[k]) / std::log(h[k - 1] / h[k]);
    INFO("H = " << sizes[k] << ": P2 L2 " << p2[k - 1] << " -> " << p2[k] << " (rate " << rate
                << "), NEFEM " << nefem[k] << ", straight " << straight[k]);
    CHECK(p2[k] < p2[k - 1]);
    CHECK(rate > 2.5);
    CHECK(p2[k] < 0.01 * straight[k]);
    CHECK(nefem[k] < p2[k]);
  }
}

TEST_CASE("the bridge rejects a mesh whose faces do not match its tets", "[bridge][errors]") {
  const auto f = make("builtin:sphere", 0.6);
  bridge::Mesh m = bridge::export_mesh(f->model, f->mesh, *f->rules, 4);
  m.faces.front().local_face = (m.faces.front().local_face + 1) % 4;
  std::swap(m.faces.front().nodes[0], m.faces.back().nodes[0]);
  bridge::SolveOptions o;
  CHECK_THROWS_AS(bridge::solve_poisson(m, polynomial(1), o), bridge::Error);
  o.degree = 4;
  CHECK_THROWS_AS(
      bridge::solve_poisson(bridge::export_mesh(f->model, f->mesh, *f->rules, 4), polynomial(1), o),
      bridge::Error);
}

TEST_CASE("nefem solve and nefem study print the JSON contract", "[bridge][cli]") {
  namespace fs = std::filesystem;
  const std::string mesh = (fs::temp_directory_path() / "nefem_bridge_sphere.nefem.h5").string();
  REQUIRE(test::run_cli("mesh builtin:sphere --size 0.6 -o " + mesh + " --quiet").code == 0);
  const auto s = test::run_cli("solve " + mesh + " --problem poisson --degree 2 --json --quiet");
  INFO(s.err);
  REQUIRE(s.code == 0);
  const auto j = nlohmann::json::parse(s.out);
  for (const char* k : {"dofs", "l2_error", "h1_error", "iterations", "seconds"})
    CHECK(j.contains(k));
  CHECK(j["dofs"].get<int>() > 0);
  CHECK(j["l2_error"].get<double>() < 0.05);
  const auto bad = test::run_cli("solve " + mesh + " --degree 4 --json --quiet");
  CHECK(bad.code == 2);
  CHECK(bad.out.empty());
  CHECK(test::run_cli("solve " + mesh + " --problem heat --quiet").code == 2);
  CHECK(test::run_cli("solve /nonexistent.nefem.h5 --degree 1 --quiet").code == 3);
  fs::remove(mesh);

  const auto st = test::run_cli(
      "study builtin:sphere --problem poisson --degrees 1,2 --sizes 0.6,0.5 --json --quiet");
  INFO(st.err);
  REQUIRE(st.code == 0);
  const auto js = nlohmann::json::parse(st.out);
  REQUIRE(js["rows"].size() == 4);
  REQUIRE(js["baseline_rows"].size() == 8);  // straight and p2, each degree and size
  for (std::size_t i = 0; i < 8; ++i)
    CHECK(js["baseline_rows"][i]["baseline"] == (i < 4 ? "straight" : "p2"));
  CHECK(js["baselines"].contains("p2"));
  CHECK(js["baseline_rows"][5]["rate_l2"].is_number());
  for (const auto& r : js["rows"])
    for (const char* k : {"h", "degree", "dofs", "l2_error", "h1_error", "rate_l2"})
      CHECK(r.contains(k));
  CHECK(js["rows"][0]["rate_l2"].is_null());
  CHECK(js["rows"][1]["rate_l2"].is_number());
}
