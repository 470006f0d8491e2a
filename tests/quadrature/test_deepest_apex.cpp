// deepest_apex (quadrature/nefem_mesh.hpp): the point that sees every sampled cell with the
// largest margin, on samples whose answer is known in closed form.
#include <catch2/catch.hpp>

#include <cmath>

#include "quadrature/nefem_mesh.hpp"

using namespace nefem;

namespace {

using Faces = std::vector<const quad::CellSamples*>;

// Samples of the unit sphere's cap z >= z0 with n = x (the ball's outward normal): a sees them
// where n . a < n . x = 1, inside the ball.
quad::CellSamples cap(double z0) {
  quad::ConeBaseSamples s;
  for (int i = 0; i <= 8; ++i) {
    const double z = z0 + (1 - z0) * i / 8.0, r = std::sqrt(1 - z * z);
    for (int k = 0; k < 16; ++k) {
      const double phi = 2 * M_PI * k / 16;
      const Vec3 x(r * std::cos(phi), r * std::sin(phi), z);
      s.n.push_back(3.0 * x);  // |n| is not 1: the margin is a distance all the same
      s.x.push_back(x);
      s.nx.push_back(3.0 * x.dot(x));
    }
  }
  return {s};
}

}  // namespace

TEST_CASE("deepest_apex: a sphere's cap is seen best from the far side of the box",
          "[quadrature][deepest_apex]") {
  const quad::CellSamples c = cap(0.5);
  // distance from a = (0, 0, -s) to the tangent plane at x: 1 - x . a = 1 + s z, least at z0
  const auto best = quad::deepest_apex(Faces{&c}, Vec3::Zero(), 2.0);
  REQUIRE(best);
  CHECK(best->margin == Approx(2.0).margin(1e-12));
  CHECK((best->point - Vec3(0, 0, -2)).norm() == Approx(0).margin(1e-12));
  // A half-space z >= -1 (-z <= 1) stops it there.
  const auto held = quad::deepest_apex(Faces{&c}, Vec3::Zero(), 2.0, {{Vec3(0, 0, -1), 1.0}});
  REQUIRE(held);
  CHECK(held->margin == Approx(1.5).margin(1e-12));
  CHECK(held->point.z() == Approx(-1).margin(1e-12));
  // Every point it returns sees each sample: n . (x - a) >= margin |n|.
  for (const auto& s : c)
    for (std::size_t k = 0; k < s.n.size(); ++k)
      CHECK(s.nx[k] - s.n[k].dot(held->point) >= held->margin * s.n[k].norm() - 1e-12);
}

TEST_CASE("deepest_apex: cells that face each other are seen from no point",
          "[quadrature][deepest_apex]") {
  // The caps z >= 0.5 seen from outside (n = -x: a outside the ball) and z <= -0.5 likewise:
  // a would have to lie above the upper tangent plane z = 1 and below the lower one.
  quad::CellSamples both = cap(0.5);
  quad::CellSamples lower = cap(0.5);
  for (auto& s : both)
    for (std::size_t k = 0; k < s.n.size(); ++k) {
      s.n[k] = -s.n[k];
      s.nx[k] = -s.nx[k];
    }
  for (auto& s : lower)
    for (std::size_t k = 0; k < s.n.size(); ++k) {
      s.x[k].z() = -s.x[k].z();
      s.n[k] = -3.0 * s.x[k];
      s.nx[k] = s.n[k].dot(s.x[k]);
    }
  const auto best = quad::deepest_apex(Faces{&both, &lower}, Vec3::Zero(), 10.0);
  REQUIRE(best);
  CHECK(best->margin < 0);
  const quad::CellSamples none;
  CHECK_FALSE(quad::deepest_apex(Faces{&none}, Vec3::Zero(), 1.0));
}
