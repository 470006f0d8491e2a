// solver_bridge on a NEFEM volume mesh (`nefem mesh --method nefem`): traversing boundary edges
// are piecewise curves (EdgeChain), and the bridge must build the same curved interior faces and
// P2 nodes from them as the element rules do.
#include <catch2/catch.hpp>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/support/run_cli.hpp"
#include "tests/support/temp_dir.hpp"

TEST_CASE(
    "regression: nefem solve on a mesh with traversing edges (was: curved edge has no curve)") {
  nefem::test::TempDir dir;
  const std::string mesh = dir / "pump_nut.nefem.h5";
  const auto m =
      nefem::test::run_cli("mesh " + std::string(NEFEM_CAD_DIR) +
                           "/pump_nut.brep --method nefem --size 8 --json --quiet -o " + mesh);
  REQUIRE(m.code == 0);
  REQUIRE(nlohmann::json::parse(m.out)["nefem_surface"]["traversing"].get<int>() > 0);
  double previous = 0;
  for (int p : {1, 2}) {
    const auto s = nefem::test::run_cli("solve " + mesh + " --problem poisson --degree " +
                                        std::to_string(p) + " --json");
    REQUIRE(s.code == 0);
    const auto j = nlohmann::json::parse(s.out);
    CHECK(j["folded_cells"].get<int>() == 0);
    CHECK(j["curved_cells"].get<int>() > 0);
    // The volume through FEValues on the NEFEM rules, at the solver's own (moderate) order.
    CHECK(std::abs(j["volume"].get<double>() - j["volume_exact"].get<double>()) <=
          1e-6 * j["volume_exact"].get<double>());
    const double l2 = j["l2_rel_error"].get<double>();
    CHECK(l2 < 0.05);
    if (p == 2) CHECK(l2 < 0.2 * previous);  // p = 2 is well below p = 1 on the same mesh
    previous = l2;
  }
}
