// mesh/cad: the sampled distance field used by spacing functions.
#include <catch2/catch.hpp>

#include <random>

#include "mesh/cad/distance.hpp"

using namespace nefem;

TEST_CASE("distance field to the unit sphere is within one sample spacing", "[cad][distance]") {
  const cad::Model m = cad::load_model("builtin:sphere");
  const double s = 0.05;
  const cad::DistanceField d(m, s);
  CHECK(d.samples() > 100);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-30, 30);
  for (int i = 0; i < 2000; ++i) {
    const Vec3 x(u(rng) / (1 + i % 10), u(rng) / (1 + i % 10), u(rng) / (1 + i % 10));
    const double exact = std::abs(x.norm() - 1.0);
    const double got = d(x);
    INFO(x.transpose());
    CHECK(got >= exact - 1e-12);
    CHECK(got <= exact + s);
  }
}
