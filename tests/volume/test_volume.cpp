// mesh/volume: the TetGen adapter, the PLC check, and the NEFEM volume mesh (layer + interior).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "mesh/cad/model.hpp"
#include "mesh/volume/conformity.hpp"
#include "mesh/volume/metrics.hpp"
#include "mesh/volume/nefem_volume.hpp"
#include "mesh/volume/plc_check.hpp"
#include "mesh/volume/tetgen_adapter.hpp"
#include "quadrature/nefem_mesh.hpp"
#include "tests/support/errors.hpp"
#include "tests/support/run_cli.hpp"
#include "tests/support/temp_dir.hpp"

#include <nlohmann/json.hpp>

using namespace nefem;

namespace {

// `nefem verify` on a written mesh: it passes, with the volume exact and no negative Jacobian;
// returns its JSON for further checks.
nlohmann::json verified(const std::string& mesh) {
  const auto v = test::run_cli("verify " + mesh + " --json");
  REQUIRE(v.code == 0);
  const auto k = nlohmann::json::parse(v.out);
  CHECK(k["volume"]["rel_error"].get<double>() <= 1e-12);
  CHECK(k["jacobians"]["negative"].get<int>() == 0);
  return k;
}

// The 12 triangles of the box [lo, hi]^3; `outward` says whether they point away from the box.
void add_box(volume::Plc& plc, double lo, double hi, bool outward) {
  const int base = static_cast<int>(plc.nodes.size());
  for (int k = 0; k < 8; ++k)
    plc.nodes.emplace_back(k & 1 ? hi : lo, k & 2 ? hi : lo, k & 4 ? hi : lo);
  // Quads of the box, each counter-clockwise seen from outside.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    std::array<int, 3> a{base + q[0], base + q[1], base + q[2]},
        b{base + q[0], base + q[2], base + q[3]};
    if (!outward) {
      std::swap(a[1], a[2]);
      std::swap(b[1], b[2]);
    }
    plc.triangles.push_back(a);
    plc.triangles.push_back(b);
  }
}

// The unit cube's surface as an n x n grid of squares per side, two triangles each, outward.
volume::Plc grid_cube(int n) {
  volume::Plc plc;
  std::map<std::array<int, 3>, int> id;
  const auto node = [&](std::array<int, 3> k) {
    const auto [it, fresh] = id.emplace(k, static_cast<int>(plc.nodes.size()));
    if (fresh) plc.nodes.emplace_back(double(k[0]) / n, double(k[1]) / n, double(k[2]) / n);
    return it->second;
  };
  const Vec3 centre(0.5, 0.5, 0.5);
  for (int axis = 0; axis < 3; ++axis)
    for (int side : {0, n})
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          std::array<int, 4> q;
          for (int c = 0; c < 4; ++c) {
            std::array<int, 3> k;
            k[axis] = side;
            k[(axis + 1) % 3] = i + (c == 1 || c == 2);
            k[(axis + 2) % 3] = j + (c >= 2);
            q[c] = node(k);
          }
          for (std::array<int, 3> t : {std::array<int, 3>{q[0], q[1], q[2]}, {q[0], q[2], q[3]}}) {
            const Vec3 &a = plc.nodes[t[0]], &b = plc.nodes[t[1]], &c = plc.nodes[t[2]];
            if ((b - a).cross(c - a).dot((a + b + c) / 3 - centre) < 0) std::swap(t[1], t[2]);
            plc.triangles.push_back(t);
          }
        }
  return plc;
}

}  // namespace

TEST_CASE(
    "tetgen: a cube is filled with positive tets, its 8 nodes kept first, volume 1 to 1e-14") {
  volume::Plc plc;
  add_box(plc, 0, 1, true);
  plc.sizes.assign(plc.nodes.size(), 0.3);
  const volume::TetgenResult r = volume::tetgen_mesh(plc);
  REQUIRE(r.nodes.size() > 8);  // -q and the sizes add interior points
  for (int i = 0; i < 8; ++i) CHECK(r.nodes[i] == plc.nodes[i]);
  CHECK(volume::tet_quality(r.nodes, r.tets).min_volume > 0);
  CHECK(std::abs(volume::straight_volume(r.nodes, r.tets) - 1.0) < 1e-14);
  CHECK(r.kept_regions == 1);
}

TEST_CASE("tetgen: the region outside an inner box (a flow domain) is kept, the hole is not") {
  volume::Plc plc;
  add_box(plc, 0, 3, true);
  add_box(plc, 1, 2, false);  // the body: its triangles point out of the domain, into the body
  const volume::TetgenResult r = volume::tetgen_mesh(plc);
  CHECK(r.regions == 2);
  CHECK(r.kept_regions == 1);
  CHECK(std::abs(volume::straight_volume(r.nodes, r.tets) - 26.0) < 1e-12);
  CHECK(volume::tet_quality(r.nodes, r.tets).min_volume > 0);
}

TEST_CASE("tetgen: a malformed PLC is bad input, intersecting facets a meshing failure") {
  volume::Plc plc;
  add_box(plc, 0, 1, true);
  volume::Plc bad = plc;
  bad.triangles[3][1] = 99;
  CHECK(test::kind_of_error([&] { volume::tetgen_mesh(bad); }) == ErrorKind::BadInput);
  bad = plc;
  bad.sizes.assign(3, 1.0);
  CHECK(test::kind_of_error([&] { volume::tetgen_mesh(bad); }) == ErrorKind::BadInput);
  volume::Plc crossing = plc;
  add_box(crossing, 0.5, 1.5, true);  // two boxes through each other
  CHECK(test::kind_of_error([&] { volume::tetgen_mesh(crossing); }) == ErrorKind::MeshingFailure);
}

TEST_CASE(
    "plc_check: a closed box passes; crossing boxes, an open box and a flipped triangle fail") {
  volume::Plc plc;
  add_box(plc, 0, 1, true);
  CHECK(volume::check_plc(plc.nodes, plc.triangles).valid());
  volume::Plc crossing = plc;
  add_box(crossing, 0.5, 1.5, true);
  const auto r = volume::check_plc(crossing.nodes, crossing.triangles);
  CHECK(r.manifold);
  CHECK_FALSE(r.intersections.empty());
  auto open = plc.triangles;
  open.pop_back();
  CHECK_FALSE(volume::check_plc(plc.nodes, open).manifold);
  auto flipped = plc.triangles;
  std::swap(flipped[0][1], flipped[0][2]);
  const auto f = volume::check_plc(plc.nodes, flipped);
  CHECK_FALSE(f.manifold);
  CHECK(f.bad_triangle >= 0);
  // The problem named is the first one in triangle order: the first triangle that uses a
  // directed edge a triangle before it used.
  std::set<std::pair<int, int>> seen;
  int first_twice = -1;
  for (std::size_t t = 0; t < flipped.size() && first_twice < 0; ++t)
    for (int k = 0; k < 3 && first_twice < 0; ++k)
      if (!seen.insert({flipped[t][k], flipped[t][(k + 1) % 3]}).second) first_twice = int(t);
  REQUIRE(first_twice > 0);
  CHECK(f.bad_triangle == first_twice);
  CHECK(f.problem.find("used twice in the same direction") != std::string::npos);
  // An open box: the edge reported bounds one triangle, which is the one named.
  const auto o = volume::check_plc(plc.nodes, open);
  CHECK(o.problem.find("bounds one triangle only") != std::string::npos);
  REQUIRE(o.bad_triangle >= 0);
  int shared = 0;  // nodes it shares with the removed triangle
  for (int v : open[o.bad_triangle])
    shared += int(std::count(plc.triangles.back().begin(), plc.triangles.back().end(), v));
  CHECK(shared >= 2);
}

TEST_CASE(
    "nefem_volume: plate-cylinders in a box at 0.4: layer tets, valid, conforming, exact volume") {
  // The paper's Table 2 setting, end to end through the command line (the farfield growth of h).
  test::TempDir dir;
  const std::string mesh = dir / "plate.nefem.h5";
  const auto r = test::run_cli(
      "mesh builtin:plate-cylinders --method nefem --farfield box:10 --size 0.4 --baseline --json "
      "--quiet -o " +
      mesh);
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.out);
  // The figures (the paper: 0.458 and 10.18 against FLITE's standard mesh).
  CHECK(j["volume"]["min_normalized_edge"].get<double>() >= 0.5);
  CHECK(j["increase_factor"].get<double>() >= 10.5);
  const auto& layer = j["layer"];
  CHECK(layer["traversing"].get<int>() > 0);
  CHECK(layer["unplaced"].get<int>() == 0);
  CHECK(layer["layer_tets"].get<int>() >=
        layer["traversing"].get<int>() - 2 * layer["closing_tets"].get<int>());
  CHECK(layer["kept_regions"].get<int>() == 1);
  CHECK(j["volume"]["layer_tets"] == layer["layer_tets"]);
  CHECK(j["validity"]["conforming"].get<bool>());
  CHECK(j["validity"]["negative_jacobian_cells"].get<int>() == 0);
  CHECK(j["nefem_surface"]["traversing"].get<int>() > 0);
  CHECK(verified(mesh)["area"]["rel_error"].get<double>() <= 1e-12);
}

TEST_CASE(
    "nefem_volume: the blunt wing in a box with the paper's line sources reaches its figures") {
  // The paper's §5.2 (0.46 and 7.67 against FLITE's standard mesh), end to end through the
  // command line: the layer tops in the band where h grows at slope 4 off the leading edge go
  // by collapse (quadrature/collapse.hpp), 0.4067 before it.
  test::TempDir dir;
  const std::string mesh = dir / "wing.nefem.h5";
  const auto r =
      test::run_cli("mesh builtin:blunt-wing --method nefem --farfield box:5 --spacing " +
                    std::string(NEFEM_SOURCE_DIR) +
                    "/examples/spacing/blunt_wing.json --baseline --json --quiet -o " + mesh);
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["volume"]["min_normalized_edge"].get<double>() >= 0.5);
  CHECK(j["increase_factor"].get<double>() >= 8);
  CHECK(j["validity"]["conforming"].get<bool>());
  CHECK(j["validity"]["negative_jacobian_cells"].get<int>() == 0);
  verified(mesh);
}

TEST_CASE(
    "nefem_volume: regression: Gmsh's own TetGen does not capture libtet's calls in one process") {
  // Gmsh exports a different TetGen under the same names; without deep binding the adapter's
  // call corrupted the heap right after a Gmsh meshing.
  const cad::Model model = cad::load_model("builtin:cylinder");
  surface::Spacing h(0.5);
  surface::GmshOptions o;
  o.dim = 3;
  (void)surface::gmsh_mesh(model, h, o);
  volume::Plc plc;
  add_box(plc, 0, 1, true);
  const volume::TetgenResult r = volume::tetgen_mesh(plc);
  CHECK(std::abs(volume::straight_volume(r.nodes, r.tets) - 1) < 1e-14);
}

TEST_CASE("collapse: TetGen's short interior edges go, the cube stays tiled and bounded as it was",
          "[volume][collapse]") {
  volume::Plc plc = grid_cube(6);
  plc.sizes.assign(plc.nodes.size(), 0.1);  // below the grid's 1/6: TetGen adds many points
  const volume::TetgenResult r = volume::tetgen_mesh(plc);
  const auto h = [](const Vec3&) { return 0.25; };
  const int fixed = static_cast<int>(plc.nodes.size());
  REQUIRE(int(r.nodes.size()) > fixed + 10);
  // The shortest edge with a free end, against h.
  const auto shortest_free = [&](const std::vector<Vec3>& x,
                                 const std::vector<std::array<int, 4>>& t) {
    double s = 1e300;
    for (const auto& v : t)
      for (int i = 0; i < 4; ++i)
        for (int j = i + 1; j < 4; ++j)
          if (v[i] >= fixed && v[j] >= fixed) s = std::min(s, (x[v[i]] - x[v[j]]).norm() / 0.25);
    return s;
  };
  volume::CollapseOptions opt;
  opt.min_edge = 0.9;  // far above TetGen's edges here: many candidates
  std::vector<Vec3> x = r.nodes;
  std::vector<std::array<int, 4>> t = r.tets;
  const volume::CollapseReport rep = volume::collapse_short_edges(x, t, fixed, h, opt);
  REQUIRE(rep.candidates > 0);
  REQUIRE(rep.collapsed > 0);
  CHECK(x.size() == r.nodes.size() - rep.collapsed);
  for (int i = 0; i < fixed; ++i) REQUIRE(x[i] == r.nodes[i]);
  for (const auto& v : t) REQUIRE(volume::orientation(x[v[0]], x[v[1]], x[v[2]], x[v[3]]) > 0);
  CHECK(std::abs(volume::straight_volume(x, t) - 1.0) < 1e-14);
  CHECK(shortest_free(x, t) >= shortest_free(r.nodes, r.tets));
  // Conformity: every face in one or two tets; the faces in one are the cube's triangles.
  std::map<std::array<int, 3>, int> uses;
  for (const auto& v : t)
    for (int i = 0; i < 4; ++i) {
      std::array<int, 3> f{v[(i + 1) % 4], v[(i + 2) % 4], v[(i + 3) % 4]};
      std::sort(f.begin(), f.end());
      ++uses[f];
    }
  std::set<std::array<int, 3>> outer;
  for (const auto& [f, n] : uses) {
    REQUIRE(n <= 2);
    if (n == 1) outer.insert(f);
  }
  std::set<std::array<int, 3>> box;
  for (auto f : plc.triangles) {
    std::sort(f.begin(), f.end());
    box.insert(f);
  }
  CHECK(outer == box);
  // Deterministic: the same input gives the same nodes and tets.
  std::vector<Vec3> x2 = r.nodes;
  std::vector<std::array<int, 4>> t2 = r.tets;
  volume::collapse_short_edges(x2, t2, fixed, h, opt);
  CHECK(x2 == x);
  CHECK(t2 == t);
  // Off: nothing changes.
  std::vector<Vec3> x3 = r.nodes;
  std::vector<std::array<int, 4>> t3 = r.tets;
  opt.enabled = false;
  CHECK(volume::collapse_short_edges(x3, t3, fixed, h, opt).collapsed == 0);
  CHECK(t3 == r.tets);
}

TEST_CASE("collapse: a slope bound of h skips edges by their end sizes, with the same result",
          "[volume][collapse]") {
  volume::Plc plc = grid_cube(6);
  plc.sizes.assign(plc.nodes.size(), 0.1);
  const volume::TetgenResult r = volume::tetgen_mesh(plc);
  const int fixed = static_cast<int>(plc.nodes.size());
  // A graded h, 0.1 at the corner (0,0,0) growing at slope 0.3: Lipschitz with L = 0.3.
  int evaluations = 0;
  const auto h = [&](const Vec3& x) {
    ++evaluations;
    return 0.1 + 0.3 * x.norm();
  };
  volume::CollapseOptions opt;
  opt.min_edge = 0.5;
  std::vector<Vec3> x1 = r.nodes, x2 = r.nodes;
  std::vector<std::array<int, 4>> t1 = r.tets, t2 = r.tets;
  const auto plain = volume::collapse_short_edges(x1, t1, fixed, h, opt);
  const int plain_evaluations = evaluations;
  evaluations = 0;
  const auto screened = volume::collapse_short_edges(x2, t2, fixed, h, opt, 0.3);
  REQUIRE(plain.collapsed > 0);
  CHECK(screened.collapsed == plain.collapsed);
  CHECK(screened.candidates == plain.candidates);
  CHECK(x2 == x1);
  CHECK(t2 == t1);
  INFO("h evaluations: " << plain_evaluations << " plain, " << evaluations << " screened");
  CHECK(evaluations < plain_evaluations);
}

TEST_CASE("collapse: the mean ratio is 1 on the regular tet, 0 flat, negative inverted",
          "[volume][collapse]") {
  const Vec3 a(1, 1, 1), b(1, -1, -1), c(-1, 1, -1), d(-1, -1, 1);
  CHECK(volume::mean_ratio(a, b, d, c) == Approx(1.0).epsilon(1e-14));
  CHECK(volume::mean_ratio(a, b, c, d) == Approx(-1.0).epsilon(1e-14));
  CHECK(volume::mean_ratio(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0)) == 0);
}
