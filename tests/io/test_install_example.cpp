// The install and package export: `cmake --install` of this build into a temporary prefix, then
// examples/cpp configured with find_package(nefem) against it, built, and run on two meshes (with
// and without precomputed rules). About 10 s here, mostly compiling the example; tagged [slow].
// Skipped (with a warning) when cmake or the build tree is not at hand.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "mesh/io/nefem_file.hpp"
#include "tests/support/run_cli.hpp"

namespace fs = std::filesystem;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

/// Runs a shell command with its output in `log`; returns whether it exited 0.
bool sh(const std::string& cmd, const fs::path& log) {
  return std::system((cmd + " > " + q(log) + " 2>&1").c_str()) == 0;
}

std::string field(const std::string& text, const std::string& key) {
  std::smatch m;
  return std::regex_search(text, m, std::regex("(^|\n)" + key + ": ([^\n]*)")) ? m[2].str() : std::string();
}

}  // namespace

TEST_CASE("installed nefem: examples/cpp finds it, builds and integrates 1 over a mesh", "[io][install][slow]") {
  const auto start = std::chrono::steady_clock::now();
  const fs::path build = fs::path(NEFEM_CLI).parent_path().parent_path();
  const fs::path source = NEFEM_SOURCE_DIR;
  if (!fs::exists(build / "CMakeCache.txt") || std::system("cmake --version > /dev/null 2>&1") != 0) {
    WARN("no cmake or no build tree at " << build << ": install test not run");
    return;
  }
  const fs::path d = fs::temp_directory_path() / ("nefem_install_test_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  struct Cleanup {
    fs::path dir;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  } cleanup{d};  // also when a REQUIRE fails
  const fs::path prefix = d / "prefix", example = d / "example", log = d / "log.txt";

  {
    const bool ok = sh("cmake --install " + q(build) + " --prefix " + q(prefix), log);
    INFO(slurp(log.string()));
    REQUIRE(ok);
  }
  fs::path config;
  for (const auto& e : fs::recursive_directory_iterator(prefix))
    if (e.path().filename() == "nefemConfig.cmake") config = e.path().parent_path();
  REQUIRE(!config.empty());

  const std::string generator = std::system("ninja --version > /dev/null 2>&1") == 0 ? " -G Ninja" : "";
  {
    const bool ok = sh("cmake -S " + q(source / "examples/cpp") + " -B " + q(example) + generator +
                           " -DCMAKE_BUILD_TYPE=Debug -DCMAKE_PREFIX_PATH=" + q(prefix),
                       log);
    INFO(slurp(log.string()));
    REQUIRE(ok);
  }
  // It found the installed package, not the build tree.
  CHECK_THAT(slurp((example / "CMakeCache.txt").string()), Catch::Contains("nefem_DIR:PATH=" + config.string()));
  {
    const bool ok = sh("cmake --build " + q(example) + " --parallel 1", log);
    INFO(slurp(log.string()));
    REQUIRE(ok);
  }

  const fs::path with = d / "with.nefem.h5", without = d / "without.nefem.h5";
  REQUIRE(nefem::test::run_cli("mesh builtin:sphere --size 0.5 --order 4 -o " + with.string() + " --quiet").code == 0);
  REQUIRE(nefem::test::run_cli("mesh builtin:sphere --size 0.5 -o " + without.string() + " --quiet").code == 0);
  const fs::path out_with = d / "with.txt", out_without = d / "without.txt";
  REQUIRE(sh(q(example / "integrate_one") + " " + q(with), out_with));
  REQUIRE(sh(q(example / "integrate_one") + " " + q(without), out_without));
  const std::string a = slurp(out_with.string()), b = slurp(out_without.string());
  INFO(a << "\n" << b);
  CHECK_THAT(field(a, "rules"), Catch::StartsWith("precomputed order 4"));
  CHECK_THAT(field(b, "rules"), Catch::StartsWith("built order 4"));
  // Same rules either way: the same sum, to the last digit.
  CHECK(field(a, "volume") == field(b, "volume"));
  const double volume = std::stod(field(a, "volume")), reference = std::stod(field(a, "reference_volume"));
  CHECK(reference == nefem::io::read(with.string()).ref_volume);
  CHECK(std::abs(volume - reference) / reference <= 1e-5);  // order 4 on this mesh: 2.7e-6

  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (seconds > 60) WARN("the install test took " << seconds << " s (budget 60 s)");
}
