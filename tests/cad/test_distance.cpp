// mesh/cad: the sampled distance field used by spacing functions.
#include <catch2/catch.hpp>

#include <limits>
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

TEST_CASE("distance field: the tree search gives the nearest sample exactly, far points included",
          "[cad][distance]") {
  // The search skips the k-d tree's nodes whose boxes are farther than the best sample found
  // (distance.hpp); that bound must never skip the nearest one: the result equals a brute-force
  // minimum bit for bit, near the body, inside its holes and out to a farfield 50 times its size,
  // diagonals included, and at the samples themselves.
  const cad::Model m = cad::load_model("builtin:plate-cylinders");
  const cad::DistanceField d(m, 0.1);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 3000; ++i) {
    const double scale = i % 3 == 0 ? 1.5 : i % 3 == 1 ? 10 : 100;
    const Vec3 x = m.bbox().centre() + scale * Vec3(u(rng), u(rng), u(rng));
    double brute = std::numeric_limits<double>::infinity();
    for (const Vec3& p : d.sample_points()) brute = std::min(brute, (p - x).norm());
    INFO(x.transpose());
    CHECK(d(x) == brute);
  }
  for (std::size_t i = 0; i < d.sample_points().size(); i += 97)
    CHECK(d(d.sample_points()[i]) == 0);
}
