// apps: the limits and failure modes of `nefem mesh` and `nefem study` — the element budget,
// a spacing far below the model size, unwritable outputs refused before any work, and SIGINT /
// SIGTERM leaving neither the output nor a temporary behind (exit 130).
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "tests/support/cad_files.hpp"
#include "tests/support/run_cli.hpp"
#include "tests/support/temp_dir.hpp"

using Catch::Matchers::Contains;
using nefem::test::run_cli;
namespace fs = std::filesystem;

extern char** environ;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

struct Interrupted {
  int code = -1;       ///< exit code (-1: killed by a signal or not started)
  double seconds = 0;  ///< from the signal to the exit
  std::string err;
};

/// Runs `nefem ARGS`, sends `sig` `delay` seconds after its first progress line, waits for it
/// to end.
Interrupted interrupt(const std::vector<std::string>& args, double delay, int sig,
                      const std::string& err_file) {
  std::vector<std::string> argv_s{NEFEM_CLI};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 2, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  Interrupted r;
  const int rc = posix_spawn(&pid, NEFEM_CLI, &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return r;
  // The delay counts from the first progress line: the shared libraries take a while to load.
  const auto started = std::chrono::steady_clock::now();
  for (;;) {
    std::ifstream in(err_file);
    std::string line;
    if (std::getline(in, line) && line.find("[nefem]") != std::string::npos) break;
    if (seconds_since(started) > 60) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(delay));
  const auto t = std::chrono::steady_clock::now();
  ::kill(pid, sig);
  int status = 0;
  ::waitpid(pid, &status, 0);
  r.seconds = seconds_since(t);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err_file);
  std::stringstream ss;
  ss << in.rdbuf();
  r.err = ss.str();
  return r;
}

}  // namespace

TEST_CASE("mesh --max-elements: refused from the estimate before meshing, exit 2",
          "[cli][limits]") {
  nefem::test::TempDir d("nefem_limits");
  const auto t = std::chrono::steady_clock::now();
  const auto r =
      run_cli("mesh builtin:sphere --size 0.1 --max-elements 1000 -o " + d / "s.nefem.h5");
  CHECK(seconds_since(t) < 10);
  INFO(r.err);
  CHECK(r.code == 2);
  CHECK_THAT(r.err,
             Contains("sphere") && Contains("tets (estimate)") && Contains("--max-elements 1000"));
  CHECK(r.out.empty());
  CHECK(d.files().empty());
  // The surface stage counts triangles.
  const auto s = run_cli("mesh builtin:sphere --size 0.1 --stage surface --max-elements 1000 -o " +
                         d / "s.nefem.h5");
  CHECK(s.code == 2);
  CHECK_THAT(s.err, Contains("triangles (estimate)"));
  CHECK(d.files().empty());
  // Within the budget, --json reports the estimate next to the real count.
  const auto ok = run_cli("mesh builtin:sphere --size 0.4 --json --quiet -o " + d / "s.nefem.h5");
  REQUIRE(ok.code == 0);
  const auto j = nlohmann::json::parse(ok.out);
  const double est = j["estimate"]["tets"].get<double>(), real = j["volume"]["tets"].get<double>();
  CHECK(est / real > 0.5);
  CHECK(est / real < 4);
}

TEST_CASE("a spacing a million times below the model size is refused at once, farfield included",
          "[cli][limits]") {
  nefem::test::TempDir d("nefem_limits");
  for (const std::string args : {nefem::test::cad_path("plate_six_holes.stp") + " --size 1e-4",
                                 std::string("builtin:sphere --farfield box:10 --size 1e-6"),
                                 std::string("builtin:torus --size 1e-6 --stage surface")}) {
    INFO("nefem mesh " << args);
    const auto t = std::chrono::steady_clock::now();
    const auto r = run_cli("mesh " + args + " -o " + d / "x.nefem.h5");
    CHECK(seconds_since(t) < 10);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains("below 1e-06 times the model size") && Contains("(estimate)"));
    CHECK(d.files().empty());
  }
}

TEST_CASE("regression: a spacing file in a farfield grows away from the body as --size does",
          "[cli][spacing]") {
  // A spacing file's background used to stay the size everywhere, farfield included: the
  // blunt wing in a box with line sources gave 720k tets where it needs a few tens of thousands.
  nefem::test::TempDir d("nefem_limits");
  const std::string spacing = d / "uniform.json";
  std::ofstream(spacing) << R"({"background": 0.4})";
  nlohmann::json j[2];
  const std::string sizes[2] = {"--size 0.4", "--spacing " + spacing};
  for (int k = 0; k < 2; ++k) {
    const auto r = run_cli("mesh builtin:sphere --farfield box:10 --stage surface --json --quiet " +
                           sizes[k] + " -o " + d / "s.nefem.h5");
    REQUIRE(r.code == 0);
    j[k] = nlohmann::json::parse(r.out);
  }
  CHECK(j[1]["estimate"]["tets"] == j[0]["estimate"]["tets"]);
  CHECK(j[1]["fem_surface"]["triangles"] == j[0]["fem_surface"]["triangles"]);
  CHECK(j[0]["fem_surface"]["triangles"].get<int>() < 3000);
}

TEST_CASE("unwritable outputs are refused before any meshing, exit 2", "[cli][limits]") {
  nefem::test::TempDir d("nefem_limits");
  fs::create_directory(d.dir / "dir.nefem.h5");
  struct Case {
    std::string output, extra, says;
  };
  const std::vector<Case> cases = {
      {d / "missing/x.nefem.h5", "", "does not exist"},
      {d / "dir.nefem.h5", "", "is a directory"},
      {"/dev/full", "", "not a regular file"},
      {d / "x.nefem.h5", " --msh " + d / "missing/x.msh", "does not exist"},
  };
  for (const auto& c : cases) {
    INFO(c.output << c.extra);
    const auto t = std::chrono::steady_clock::now();
    // A run that would take minutes: the refusal comes first.
    const auto r = run_cli("mesh builtin:plate-cylinders --farfield box:10 --size 0.05 -o " +
                           c.output + c.extra);
    CHECK(seconds_since(t) < 5);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Contains(c.says));
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  }
  CHECK(d.files() == std::vector<std::string>{"dir.nefem.h5"});
  CHECK(fs::is_empty(d.dir / "dir.nefem.h5"));
}

TEST_CASE("SIGINT or SIGTERM stops mesh with exit 130 and leaves no output nor temporary",
          "[cli][limits][signal]") {
  nefem::test::TempDir d("nefem_limits"), logs("nefem_limits_log");
  const std::string out = d / "screw.nefem.h5";
  std::ofstream(out) << "previous";  // an earlier result at that path stays as it was
  // About 8 s of meshing on this (shared) machine: Gmsh, the remesher, the layer, TetGen.
  const std::vector<std::string> args = {
      "mesh", nefem::test::cad_path("screw.step"), "--size", "0.6", "-o", out};
  for (const auto& [delay, sig] :
       std::vector<std::pair<double, int>>{{0.5, SIGINT}, {2.0, SIGINT}, {1.0, SIGTERM}}) {
    INFO("signal " << sig << " after " << delay << " s");
    const Interrupted r = interrupt(args, delay, sig, logs / "err.txt");
    INFO(r.err);
    CHECK(r.code == 130);
    CHECK_THAT(r.err, Contains("interrupted during") && Contains("nothing written"));
    CHECK(d.files() == std::vector<std::string>{"screw.nefem.h5"});
    std::ifstream in(out);
    std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    CHECK(content == "previous");
    CHECK(r.seconds < 60);  // the next check between stages comes soon
  }
}

TEST_CASE("study --max-elements refuses a size before meshing it", "[cli][limits]") {
  const auto t = std::chrono::steady_clock::now();
  const auto r = run_cli(
      "study builtin:sphere --sizes 0.5,0.05 --degrees 1 --no-baseline --max-elements 20000");
  CHECK(seconds_since(t) < 120);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("--max-elements 20000") && Contains("tets (estimate)"));
}

TEST_CASE("meshing failures on real CAD name the file and the CAD entities involved, exit 4",
          "[cli][limits]") {
  nefem::test::TempDir d("nefem_limits");
  struct Case {
    std::string file, size, says, also, options;
  };
  // With the spacing not refined where a pass fails (--max-passes 0): the straight surface
  // crosses itself (a spacing far coarser than crank_arm's parts), or a tet is not valid (ONERA
  // in its farfield box at 200: a face-cone tet over a traversing triangle at the tip, whose
  // cells no top sees; the message names its curved edges and CAD faces); a seam edge gets two
  // different curves. (The solid cone.brep at 17.2, the case here before, meshes since its
  // apex's pole no longer keeps the layer's tops off: ConeBaseSamples; in its farfield box it
  // was mended in place since mend_invalid_tets.)
  const std::vector<Case> cases = {
      {"crank_arm.brep", "80", "intersects itself: ", "boundary triangle", " --max-passes 0"},
      {"onera_m6_blunt_te.igs", "200", "the mesh is not valid (", "curved edges [(",
       " --farfield box:5 --max-passes 0"},
      {"screw.step", "20", "two different curves from its triangles (CAD face 7 uv", "CAD face",
       ""},
  };
  for (const auto& c : cases) {
    const std::string path = nefem::test::cad_path(c.file);
    INFO(c.file << " at " << c.size << c.options);
    const auto r = run_cli("mesh " + path + " --size " + c.size + c.options + " --quiet -o " +
                           d / "x.nefem.h5");
    INFO(r.err);
    CHECK(r.code == 4);
    CHECK_THAT(r.err, Contains(path) && Contains(c.says) && Contains(c.also) &&
                          Contains("CAD face") && Contains("--size"));
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK(d.files().empty());
  }
}
