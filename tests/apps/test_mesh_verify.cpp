// apps: `nefem mesh` then `nefem verify` end to end, and their errors.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/support/cad_files.hpp"
#include "tests/support/run_cli.hpp"

using Catch::Matchers::Contains;
using nefem::test::run_cli;
namespace fs = std::filesystem;

namespace {
std::string tmp(const std::string& name) {
  return (fs::temp_directory_path() / ("nefem_cli_" + name)).string();
}
std::string bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}
}  // namespace

TEST_CASE("mesh then verify builtin:sphere: exact volume, area and flux", "[cli][mesh][verify]") {
  const std::string out = tmp("sphere.nefem.h5");
  const auto m = run_cli("mesh builtin:sphere --size 0.5 --order 4 -o " + out + " --json --quiet");
  INFO(m.err);
  REQUIRE(m.code == 0);
  const auto jm = nlohmann::json::parse(m.out);
  CHECK(jm["validity"]["negative_jacobian_cells"] == 0);
  CHECK(jm["validity"]["conforming"] == true);
  CHECK(jm["volume"]["curved_tets"].get<int>() > 0);
  CHECK(jm["nefem_surface"]["area_rel_error"].get<double>() <= 1e-10);
  for (const char* k : {"cad", "surface", "remesh", "layer", "interior", "quadrature", "total"})
    CHECK(jm["timings"].contains(k));
  const auto v = run_cli("verify " + out + " --json --quiet");
  INFO(v.err);
  REQUIRE(v.code == 0);
  const auto jv = nlohmann::json::parse(v.out);
  CHECK(jv["volume"]["rel_error"].get<double>() <= 1e-12);
  CHECK(jv["area"]["rel_error"].get<double>() <= 1e-12);
  CHECK(jv["flux"]["rel_error"].get<double>() <= 1e-12);
  CHECK(jv["volume"]["straight_rel_error"].get<double>() >
        1e-3);  // the straight mesh is visibly off
  CHECK(jv["jacobians"]["negative"] == 0);
  CHECK(jv["model"]["open"] == false);  // the built-in's faces meet: nothing to explain
  CHECK(jv["model"]["volume_defined_to"].get<double>() <= 1e-12);
  fs::remove(out);
  fs::remove(tmp("sphere.xdmf"));
}

TEST_CASE("verify names the CAD edge whose gap keeps an open file's volume from round-off",
          "[cli][verify]") {
  // simple_wing.brep's faces leave gaps up to 0.648 between an edge's curve and the faces' traces:
  // its volume error is about 1e-3 whatever the mesh (docs/ROBUSTNESS.md). verify says why, names
  // the edge and its faces, and points to --heal; the JSON holds the same.
  const std::string out = tmp("simple_wing.nefem.h5");
  REQUIRE(run_cli("mesh " + nefem::test::cad_path("simple_wing.brep") + " --size 180 -o " + out +
                  " --quiet")
              .code == 0);
  const auto v = run_cli("verify " + out + " --json --quiet");
  INFO(v.err);
  REQUIRE(v.code == 0);
  const auto j = nlohmann::json::parse(v.out);
  CHECK(j["model"]["open"] == true);
  CHECK(j["model"]["max_edge_gap"].get<double>() > 0.5);
  CHECK(j["model"]["max_edge_gap"].get<double>() > 1e3 * j["model"]["tolerance"].get<double>());
  CHECK(j["model"]["gap_edge"].get<int>() >= 0);
  CHECK(j["model"]["gap_faces"].size() == 2);
  CHECK(j["volume"]["rel_error"].get<double>() > 1e-6);  // what the line explains,
  CHECK(j["volume"]["rel_error"].get<double>() <=        // within the file's own definition
        j["model"]["volume_defined_to"].get<double>());
  const auto text = run_cli("verify " + out + " --quiet");
  REQUIRE(text.code == 0);
  CHECK_THAT(text.out, Contains("the file's faces do not meet") && Contains("CAD edge") &&
                           Contains("--heal"));
  fs::remove(out);
  fs::remove(tmp("simple_wing.xdmf"));
}

TEST_CASE("regression: the stage timings sum every pass, so the passes respaced lie within them",
          "[cli][mesh][timings]") {
  // The stages once held the last pass alone: the passes thrown away for invalid tets were in no
  // stage. Each stage now sums every pass and layer round. plate-cylinders in its farfield box at
  // 0.4 respaces once (screw.step at 3, the case here before, is mended in place since
  // mend_invalid_tets).
  const std::string out = tmp("pc04.nefem.h5");
  const auto m = run_cli("mesh builtin:plate-cylinders --farfield box:10 --size 0.4 -o " + out +
                         " --json --quiet");
  INFO(m.err);
  REQUIRE(m.code == 0);
  const auto j = nlohmann::json::parse(m.out);
  REQUIRE(j["refined_tets"].get<int>() > 0);  // at least one pass respaced
  const auto& t = j["timings"];
  double stages = 0;
  for (const char* k : {"cad", "surface", "remesh", "layer", "interior", "quadrature", "write"}) {
    INFO(k);
    CHECK(t[k].get<double>() >= 0);
    stages += t[k].get<double>();
  }
  const double total = t["total"].get<double>(), respace = t["respace"].get<double>();
  CHECK(stages <= total * (1 + 1e-9));
  CHECK(respace > 0);
  // The passes thrown away are inside the stages' sums (the last pass adds its own).
  CHECK(respace < t["surface"].get<double>() + t["remesh"].get<double>() +
                      t["layer"].get<double>() + t["interior"].get<double>() +
                      t["quadrature"].get<double>());
  fs::remove(out);
  fs::remove(tmp("pc04.xdmf"));
}

TEST_CASE("mesh writes byte-identical files for the same command, whatever the thread count",
          "[cli][mesh][determinism]") {
  // libgmsh is built with OpenMP; nefem pins it to one thread, and every other stage runs on
  // one, so neither a rerun nor OMP_NUM_THREADS changes a byte.
  const char* before = std::getenv("OMP_NUM_THREADS");
  const std::string saved = before ? before : "";
  for (const std::string model : {std::string("builtin:torus --size 0.2"),
                                  std::string("builtin:torus --size 0.2 --method standard"),
                                  nefem::test::cad_path("screw.step") + " --size 1.5"}) {
    INFO("nefem mesh " << model);
    const std::string a = tmp("det_a.nefem.h5"), b = tmp("det_b.nefem.h5"),
                      c = tmp("det_c.nefem.h5");
    ::setenv("OMP_NUM_THREADS", "1", 1);
    REQUIRE(run_cli("mesh " + model + " -o " + a + " --quiet").code == 0);
    REQUIRE(run_cli("mesh " + model + " -o " + b + " --quiet").code == 0);
    ::setenv("OMP_NUM_THREADS", "2", 1);
    REQUIRE(run_cli("mesh " + model + " -o " + c + " --quiet").code == 0);
    CHECK(!bytes(a).empty());
    CHECK(bytes(a) == bytes(b));
    CHECK(bytes(a) == bytes(c));
    for (const auto& p : {a, b, c, tmp("det_a.xdmf"), tmp("det_b.xdmf"), tmp("det_c.xdmf")})
      fs::remove(p);
  }
  if (before)
    ::setenv("OMP_NUM_THREADS", saved.c_str(), 1);
  else
    ::unsetenv("OMP_NUM_THREADS");
}

TEST_CASE("mesh and verify reject bad usage and bad input with one clear line",
          "[cli][mesh][verify]") {
  const std::string corrupt = tmp("corrupt.nefem.h5");
  std::ofstream(corrupt) << "not an hdf5 file";
  struct Case {
    std::string args;
    int code;
    std::string mentions;
  };
  const std::vector<Case> cases = {
      {"mesh builtin:sphere --size -1 -o " + tmp("x.nefem.h5"), 2, "size"},
      {"mesh builtin:sphere --size 0.5", 2, "output"},
      {"mesh builtin:sphere --size 0.5 --stage foo -o " + tmp("x.nefem.h5"), 2, "--stage"},
      {"mesh builtin:sphere -o " + tmp("x.nefem.h5"), 2, "--size"},
      {"mesh builtin:nope --size 1 -o " + tmp("x.nefem.h5"), 3, "builtin:nope"},
      {"mesh builtin:sphere --size 0.5 --spacing /nonexistent.json -o " + tmp("x.nefem.h5"), 3,
       "/nonexistent.json"},
      {"verify /nonexistent.nefem.h5", 3, "/nonexistent.nefem.h5"},
      {"verify " + corrupt, 3, corrupt},
  };
  for (const auto& c : cases) {
    INFO("nefem " << c.args);
    const auto r = run_cli(c.args + " --quiet");
    INFO("stderr: " << r.err);
    CHECK(r.code == c.code);
    CHECK(r.out.empty());
    CHECK_THAT(r.err, Contains(c.mentions));
  }
  CHECK_FALSE(fs::exists(tmp("x.nefem.h5")));
  fs::remove(corrupt);
}

TEST_CASE(
    "plate_six_holes.stp --heal: the divergence theorem to 1e-12 once the file's slits are closed",
    "[cli][mesh][verify][heal]") {
  // Regression: the file's hole curves lie 5.1e-5 off its cylinders, so its faces do not meet and
  // the flux identity stopped at 5e-10 whatever the order (tests/cad/test_heal.cpp measures the
  // slits). Healed, the B-rep is the drawing's.
  const std::string healed = tmp("p6_heal.nefem.h5");
  const auto m = run_cli("mesh " + nefem::test::cad_path("plate_six_holes.stp") +
                         " --size 18 --heal -o " + healed + " --quiet");
  INFO(m.err);
  REQUIRE(m.code == 0);
  const auto v = run_cli("verify " + healed + " --order 12 --json --quiet");
  INFO(v.err);
  REQUIRE(v.code == 0);
  const auto jh = nlohmann::json::parse(v.out);
  CHECK(jh["flux"]["rel_error"].get<double>() <= 1e-12);
  CHECK(jh["jacobians"]["negative"] == 0);
  // The healed model is the drawing: 180 x 150 x 20 with six r = 5 holes, in closed form.
  const double volume = 540000 - 3000 * M_PI, area = 67200 + 900 * M_PI;
  CHECK(std::abs(jh["volume"]["nefem"].get<double>() - volume) <= 1e-12 * volume);
  CHECK(std::abs(jh["area"]["nefem"].get<double>() - area) <= 1e-12 * area);
  for (const auto& p : {healed, tmp("p6_heal.xdmf")}) fs::remove(p);
}

TEST_CASE("screw.step and pump_nut.brep --heal: the volume to 1e-12 once the faces meet",
          "[cli][mesh][verify][heal]") {
  // Regression: unhealed, their faces miss each other by up to 1.1e-3 and 1.3e-8 and their
  // volumes stop at 3.4e-7 and 5.7e-11 (docs/RESULTS.md); healed by intersections, they close.
  for (const auto& [name, size] : {std::pair{"screw.step", "3"}, {"pump_nut.brep", "8"}}) {
    INFO(name);
    const std::string out = tmp("healed.nefem.h5");
    const auto m = run_cli("mesh " + nefem::test::cad_path(name) + " --size " + size +
                           " --heal -o " + out + " --quiet");
    INFO(m.err);
    REQUIRE(m.code == 0);
    const auto v = run_cli("verify " + out + " --json --quiet");
    INFO(v.err);
    REQUIRE(v.code == 0);
    const auto j = nlohmann::json::parse(v.out);
    CHECK(j["volume"]["rel_error"].get<double>() <= 1e-12);
    CHECK(j["area"]["rel_error"].get<double>() <= 1e-12);
    CHECK(j["jacobians"]["negative"] == 0);
    CHECK(j["model"]["healed"] == true);
    for (const auto& p : {out, tmp("healed.xdmf")}) fs::remove(p);
  }
}

TEST_CASE(
    "simple_wing.brep --heal: the volume converges to 1e-12 with the order once the caps meet the "
    "wing",
    "[cli][mesh][verify][heal]") {
  // Regression: the caps' edges miss the wing by 0.65 and the volume stopped at 1.2e-3 with or
  // without --heal (the wing's faces are tangent along the edges at the caps' corners). Healed,
  // the geometry is exact: the error is the quadrature's, which goes to round-off with the order
  // (cells of 50 over the rounded trailing edge).
  const std::string out = tmp("wing.nefem.h5");
  const auto m = run_cli("mesh " + nefem::test::cad_path("simple_wing.brep") +
                         " --size 50.5 --heal -o " + out + " --quiet");
  INFO(m.err);
  REQUIRE(m.code == 0);
  double previous = 1;
  for (const char* order : {"20", "30", "40"}) {
    INFO("order " << order);
    const auto v = run_cli("verify " + out + " --order " + order + " --json --quiet");
    INFO(v.err);
    REQUIRE(v.code == 0);
    const auto j = nlohmann::json::parse(v.out);
    const double err = j["volume"]["rel_error"].get<double>();
    CHECK(err < previous / 10);
    previous = err;
    CHECK(j["jacobians"]["negative"] == 0);
    CHECK(j["model"]["healed"] == true);
    CHECK(j["model"]["max_edge_gap"].get<double>() <= 1e-12 * 404.1);
  }
  CHECK(previous <= 2e-12);
  for (const auto& p : {out, tmp("wing.xdmf")}) fs::remove(p);
}
