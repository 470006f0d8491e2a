// The small linear programme (core/lp.hpp) on problems whose answer is known in closed form.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "core/lp.hpp"

using nefem::LpStatus;
using nefem::Vec4;

namespace {

// The insphere of the corner tet x, y, z >= 0, x + y + z <= 1 as the Chebyshev centre:
// maximise t subject to n_k . p + t <= b_k, |n_k| = 1. Its radius is 1 / (3 + sqrt 3).
void add_corner_tet(std::vector<Vec4>& a, std::vector<double>& b) {
  a.push_back({-1, 0, 0, 1});
  a.push_back({0, -1, 0, 1});
  a.push_back({0, 0, -1, 1});
  const double s = 1 / std::sqrt(3.0);
  a.push_back({s, s, s, 1});
  b.insert(b.end(), {0, 0, 0, s});
}

}  // namespace

TEST_CASE("lp: the Chebyshev centre of a tet is its incentre") {
  std::vector<Vec4> a;
  std::vector<double> b;
  add_corner_tet(a, b);
  const auto r = nefem::maximize(a, b, Vec4(0, 0, 0, 1));
  REQUIRE(r.status == LpStatus::Optimal);
  const double radius = 1 / (3 + std::sqrt(3.0));
  CHECK(r.value == Approx(radius).margin(1e-14));
  for (int i = 0; i < 3; ++i) CHECK(r.x[i] == Approx(radius).margin(1e-14));
}

TEST_CASE("lp: redundant and degenerate rows through the optimum do not change it") {
  std::vector<Vec4> a;
  std::vector<double> b;
  add_corner_tet(a, b);
  // 200 further planes tangent to the insphere from outside the tet (redundant), shuffled in,
  // and every original row repeated (degenerate vertices).
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  const double radius = 1 / (3 + std::sqrt(3.0));
  const Vec4 centre(radius, radius, radius, 0);
  const auto original = a;
  const auto bounds = b;
  for (int k = 0; k < 200; ++k) {
    Eigen::Vector3d n(g(rng), g(rng), g(rng));
    n.normalize();
    // n . p + t <= n . centre + radius + 0.5: never tight at the centre with t = radius
    a.push_back({n.x(), n.y(), n.z(), 1});
    b.push_back(n.dot(centre.head<3>()) + radius + 0.5);
    a.push_back(original[k % 4]);
    b.push_back(bounds[k % 4]);
  }
  const auto r = nefem::maximize(a, b, Vec4(0, 0, 0, 1));
  REQUIRE(r.status == LpStatus::Optimal);
  CHECK(r.value == Approx(radius).margin(1e-13));
  for (std::size_t k = 0; k < a.size(); ++k) CHECK(a[k].dot(r.x) <= b[k] + 1e-12);
}

TEST_CASE("lp: a box's corner maximises a positive objective; the same rows give the same bits") {
  std::vector<Vec4> a;
  std::vector<double> b;
  for (int i = 0; i < 4; ++i) {
    Vec4 e = Vec4::Zero();
    e[i] = 1;
    a.push_back(e);
    b.push_back(i + 1.0);  // x_i <= i + 1
    a.push_back(-e);
    b.push_back(2.0);  // x_i >= -2
  }
  const Vec4 c(1, -2, 3, 0.5);
  const auto r = nefem::maximize(a, b, c);
  REQUIRE(r.status == LpStatus::Optimal);
  CHECK(r.x[0] == Approx(1));
  CHECK(r.x[1] == Approx(-2));
  CHECK(r.x[2] == Approx(3));
  CHECK(r.x[3] == Approx(4));
  CHECK(r.value == Approx(1 + 4 + 9 + 2));
  const auto again = nefem::maximize(a, b, c);
  CHECK(again.x == r.x);
}

TEST_CASE("lp: infeasible and unbounded programmes are told apart from optimal ones") {
  // x <= 0 and x >= 1: no point.
  std::vector<Vec4> a{{1, 0, 0, 0}, {-1, 0, 0, 0}};
  std::vector<double> b{0, -1};
  // y, z, w bounded so that only feasibility decides
  for (int i = 1; i < 4; ++i) {
    Vec4 e = Vec4::Zero();
    e[i] = 1;
    a.push_back(e);
    b.push_back(1);
    a.push_back(-e);
    b.push_back(1);
  }
  CHECK(nefem::maximize(a, b, Vec4(0, 1, 0, 0)).status == LpStatus::Infeasible);
  // Only x <= 0: maximising -x has no bound.
  std::vector<Vec4> half{{1, 0, 0, 0}};
  CHECK(nefem::maximize(half, {0.0}, Vec4(-1, 0, 0, 0)).status == LpStatus::Unbounded);
}
