// mesh/volume: the TetGen adapter, the PLC check, and the NEFEM volume mesh (layer + interior).
#include <catch2/catch.hpp>

#include <cmath>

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
}

TEST_CASE(
    "nefem_volume: plate-cylinders in a box at 0.4: layer tets, valid, conforming, exact volume") {
  // The paper's Table 2 setting, end to end through the command line (the farfield growth of h).
  test::TempDir dir;
  const std::string mesh = dir / "plate.nefem.h5";
  const auto r = test::run_cli(
      "mesh builtin:plate-cylinders --method nefem --farfield box:10 --size 0.4 --json --quiet "
      "-o " +
      mesh);
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.out);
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
  const auto v = test::run_cli("verify " + mesh + " --json");
  REQUIRE(v.code == 0);
  const auto k = nlohmann::json::parse(v.out);
  CHECK(k["volume"]["rel_error"].get<double>() <= 1e-12);
  CHECK(k["area"]["rel_error"].get<double>() <= 1e-12);
  CHECK(k["jacobians"]["negative"].get<int>() == 0);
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
