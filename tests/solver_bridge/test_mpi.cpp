// solver_bridge under MPI: `mpirun -np 2 nefem solve` distributes the solve over a
// parallel::fullydistributed::Triangulation and must give the serial errors to 1e-10 relative.
#include <unistd.h>
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "tests/support/run_cli.hpp"

namespace {

namespace fs = std::filesystem;

/// Runs `mpirun -np N nefem ARGS` and returns its exit code; stdout goes to `out`.
int mpirun(int processes, const std::string& args, std::string& out) {
  const fs::path out_file =
      fs::temp_directory_path() / ("nefem_mpi_out_" + std::to_string(::getpid()) + ".json");
  // CI runs as root on 2 loaded cores: OpenMPI refuses root without the flag, and counts cores.
  const std::string root = ::geteuid() == 0 ? " --allow-run-as-root" : "";
  const std::string cmd = "mpirun -np " + std::to_string(processes) + " --oversubscribe" + root +
                          " " + NEFEM_CLI + " " + args + " > " + out_file.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  std::ifstream in(out_file);
  std::stringstream ss;
  ss << in.rdbuf();
  out = ss.str();
  fs::remove(out_file);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

double rel(double a, double b) {
  return std::abs(a - b) / std::abs(b);
}

}  // namespace

TEST_CASE("mpirun -np 2 nefem solve gives the serial errors to 1e-10", "[bridge][mpi]") {
  const std::string mesh =
      (fs::temp_directory_path() / ("nefem_mpi_" + std::to_string(::getpid()) + ".nefem.h5"))
          .string();
  REQUIRE(nefem::test::run_cli("mesh builtin:sphere --size 0.35 -o " + mesh + " --quiet").code ==
          0);
  for (const char* geometry : {"nefem", "p2"}) {
    for (int p = 1; p <= 3; ++p) {
      const std::string args = "solve " + mesh + " --problem poisson --degree " +
                               std::to_string(p) + " --geometry " + geometry + " --json --quiet";
      const auto serial = nefem::test::run_cli(args);
      INFO(serial.err);
      REQUIRE(serial.code == 0);
      std::string out;
      const int code = mpirun(2, args, out);
      INFO(geometry << " p = " << p << ": " << out);
      REQUIRE(code == 0);
      const auto s = nlohmann::json::parse(serial.out);
      const auto m = nlohmann::json::parse(out);  // one object: only process 0 prints
      CHECK(s["processes"] == 1);
      CHECK(m["processes"] == 2);
      CHECK(m["dofs"] == s["dofs"]);
      CHECK(m["partition"]["min_cells"].get<int>() > 0);
      CHECK(m["partition"]["max_cells"].get<int>() < s["cells"].get<int>());
      CHECK(m["partition"]["weight_imbalance"].get<double>() < 1.2);
      CHECK(m["iterations"].get<int>() > 0);
      CHECK(rel(m["l2_error"].get<double>(), s["l2_error"].get<double>()) <= 1e-10);
      CHECK(rel(m["h1_error"].get<double>(), s["h1_error"].get<double>()) <= 1e-10);
      CHECK(rel(m["volume"].get<double>(), s["volume"].get<double>()) <= 1e-12);
      CHECK(rel(m["area"].get<double>(), s["area"].get<double>()) <= 1e-12);
    }
  }
  fs::remove(mesh);
}
