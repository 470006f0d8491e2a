// apps: `nefem info` — the JSON contract, the table, and one clear line for every bad input.
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "tests/support/cad_files.hpp"
#include "tests/support/run_cli.hpp"

using Catch::Matchers::Contains;
using nefem::test::run_cli;
namespace fs = std::filesystem;

namespace {

nlohmann::json info_json(const std::string& model) {
  const auto r = run_cli("info " + model + " --json");
  INFO(r.err);
  REQUIRE(r.code == 0);
  return nlohmann::json::parse(r.out);  // throws if anything else reached stdout
}

std::string temp_file(const std::string& name, const std::string& bytes) {
  const fs::path p = fs::temp_directory_path() / ("nefem_test_" + name);
  std::ofstream(p, std::ios::binary) << bytes;
  return p.string();
}

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

}  // namespace

TEST_CASE("info --json on plate-cylinders: 12 surfaces, 24 curves, 0.019 to 2.0", "[cli]") {
  const auto j = info_json("builtin:plate-cylinders");
  CHECK(j["surfaces"] == 12);
  CHECK(j["curves"] == 24);
  CHECK(j["min_curve_length"].get<double>() == Approx(0.019).epsilon(1e-12));
  CHECK(j["max_curve_length"].get<double>() == Approx(2.0).epsilon(1e-12));
  CHECK(j["closed"] == true);
  for (const char* key : {"faces", "edges", "vertices", "volume", "area"}) CHECK(j.contains(key));
}

TEST_CASE("info --json on blunt-wing: 5 surfaces, 9 curves, leading edge about 1381", "[cli]") {
  const auto j = info_json("builtin:blunt-wing");
  CHECK(j["surfaces"] == 5);
  CHECK(j["curves"] == 9);
  CHECK(j["max_curve_length"].get<double>() == Approx(1381).epsilon(0.002));
}

TEST_CASE("info --json reproduces every shared file's faces, volume and area", "[cli]") {
  const auto& ref = GENERATE(from_range(nefem::test::cad_references()));
  INFO(ref.file);
  const auto j = info_json(nefem::test::cad_path(ref.file));
  CHECK(j["faces"] == ref.faces);
  CHECK(j["closed"] == true);
  CHECK(j["volume"].get<double>() == Approx(ref.volume).epsilon(1e-9));
  CHECK(j["area"].get<double>() == Approx(ref.area).epsilon(1e-9));
  // The figures' own error estimate (the largest: t20_part.step, 1.2e-12, BRepGProp's).
  CHECK(j["reference_estimate"].get<double>() < 1e-11);
  CHECK(!j["reference"].get<std::string>().empty());
}

TEST_CASE("info --farfield gives the flow domain's exact volume", "[cli]") {
  const auto body = info_json("builtin:sphere");
  const auto r = run_cli("info builtin:sphere --farfield box:4 --json");
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["volume"].get<double>() ==
        Approx(8.0 * 8 * 8 - body["volume"].get<double>()).epsilon(1e-14));
}

TEST_CASE("info prints a human-readable table without --json", "[cli]") {
  const auto r = run_cli("info builtin:torus");
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Contains("NURBS surfaces") && Contains("volume") && Contains("closed"));
}

TEST_CASE("bad inputs exit non-zero with one clear line on stderr", "[cli]") {
  const std::string screw = read_all(nefem::test::cad_path("screw.step"));
  std::mt19937 rng(42);
  std::string noise(4096, '\0');
  std::generate(noise.begin(), noise.end(), [&] { return static_cast<char>(rng() & 0xff); });
  // Three faces of the cube: an open shell.
  const std::string box = read_all(nefem::test::cad_path("box.brep"));
  struct Case {
    std::string name, args;
    int code;
    std::string mentions;
  };
  const std::vector<Case> cases = {
      {"missing file", "info /nonexistent/part.step", 3, "no such file"},
      {"empty file", "info " + temp_file("empty.step", ""), 3, "empty"},
      {"truncated STEP", "info " + temp_file("trunc.step", screw.substr(0, screw.size() / 3)), 3,
       "trunc.step"},
      {"random bytes", "info " + temp_file("noise.step", noise), 3, "noise.step"},
      {"unknown extension", "info " + temp_file("part.xyz", "solid"), 3, "unknown extension"},
      {"unknown built-in", "info builtin:teapot", 3, "builtin:teapot"},
      {"open shell",
       "info " + std::string(NEFEM_SOURCE_DIR) + "/tests/data/open_shell_fixture.brep", 3,
       "open shell"},
      {"bad farfield", "info builtin:sphere --farfield cube:3", 2, "--farfield"},
      {"no model", "info", 2, "model"},
      {"unknown command", "frobnicate", 2, "subcommand"},
  };
  for (const auto& c : cases) {
    INFO(c.name << ": nefem " << c.args);
    const auto r = run_cli(c.args);
    INFO("stderr: " << r.err);
    CHECK(r.code == c.code);
    CHECK(r.out.empty());
    CHECK_THAT(r.err, Contains(c.mentions));
    // One line (CLI11's usage errors add a hint line; nefem's own errors are one line).
    if (c.code == 3) CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK_THAT(r.err, !Contains("terminate called") && !Contains("Segmentation"));
  }
}
