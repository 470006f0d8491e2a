// Reference quadrature rules, checked by invariants: exactness on every monomial up to the
// rule's degree (against closed-form integrals), tight degrees, points inside, positive weights,
// point counts, and argument validation.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "quadrature/reference_rules.hpp"

namespace {

using namespace nefem::quad;

constexpr double kRelTol = 1e-14;
const double kPi = std::acos(-1.0);

double binom(int n, int k) {
  double c = 1.0;
  for (int i = 1; i <= k; ++i) c = c * (n - k + i) / i;  // exact for the sizes used here
  return c;
}

// Integral over the reference triangle of x^a y^b = a! b! / (a+b+2)!.
double triangle_moment(int a, int b) {
  const int n = a + b;
  return 1.0 / ((n + 2.0) * (n + 1.0) * binom(n, a));
}

// Integral over the reference tetrahedron of x^a y^b z^c = a! b! c! / (a+b+c+3)!.
double tet_moment(int a, int b, int c) {
  const int n = a + b + c;
  return 1.0 / ((n + 3.0) * (n + 2.0) * (n + 1.0) * binom(n, a) * binom(n - a, b));
}

double rel_err(double got, double exact) {
  return std::abs(got - exact) / std::abs(exact);
}

// The checks accumulate in long double so that they measure the rules, not their own round-off.
using Acc = long double;

// Powers pw[i][d][k] = points[i][d]^k, k <= max_degree.
template <int Dim>
std::vector<std::array<std::vector<Acc>, Dim>> powers(const Rule<Dim>& rule, int max_degree) {
  std::vector<std::array<std::vector<Acc>, Dim>> pw(rule.size());
  for (std::size_t i = 0; i < rule.size(); ++i) {
    for (int d = 0; d < Dim; ++d) {
      pw[i][d].assign(max_degree + 1, Acc(1));
      for (int k = 1; k <= max_degree; ++k) pw[i][d][k] = pw[i][d][k - 1] * rule.points[i][d];
    }
  }
  return pw;
}

// Worst relative error over the monomials of total degree in [lo, hi].
double worst_triangle_error(const TriangleRule& rule, int lo, int hi) {
  const auto pw = powers(rule, hi);
  double worst = 0.0;
  for (int a = 0; a <= hi; ++a) {
    for (int b = 0; a + b <= hi; ++b) {
      if (a + b < lo) continue;
      Acc sum = 0;
      for (std::size_t i = 0; i < rule.size(); ++i) {
        sum += rule.weights[i] * pw[i][0][a] * pw[i][1][b];
      }
      worst = std::max(worst, rel_err(static_cast<double>(sum), triangle_moment(a, b)));
    }
  }
  return worst;
}

double worst_tet_error(const TetRule& rule, int lo, int hi) {
  const auto pw = powers(rule, hi);
  double worst = 0.0;
  for (int a = 0; a <= hi; ++a) {
    for (int b = 0; a + b <= hi; ++b) {
      for (int c = 0; a + b + c <= hi; ++c) {
        if (a + b + c < lo) continue;
        Acc sum = 0;
        for (std::size_t i = 0; i < rule.size(); ++i) {
          sum += rule.weights[i] * pw[i][0][a] * pw[i][1][b] * pw[i][2][c];
        }
        worst = std::max(worst, rel_err(static_cast<double>(sum), tet_moment(a, b, c)));
      }
    }
  }
  return worst;
}

// Moments of (1-x)^alpha x^beta: m_k = B(alpha+1, beta+1+k).
std::vector<double> jacobi_moments(double alpha, double beta, int max_k) {
  const Acc a = alpha, b = beta;
  std::vector<double> m(max_k + 1);
  Acc mk = std::exp(std::lgamma(a + 1) + std::lgamma(b + 1) - std::lgamma(a + b + 2));
  for (int k = 0; k <= max_k; ++k) {
    m[k] = static_cast<double>(mk);
    mk *= (b + 1 + k) / (a + b + 2 + k);
  }
  return m;
}

double worst_1d_error(const Rule1D& rule, const std::vector<double>& moments, int max_k) {
  double worst = 0.0;
  for (int k = 0; k <= max_k; ++k) {
    Acc sum = 0;
    for (std::size_t i = 0; i < rule.size(); ++i) {
      sum += rule.weights[i] * std::pow(static_cast<Acc>(rule.points[i]), k);
    }
    worst = std::max(worst, rel_err(static_cast<double>(sum), moments[k]));
  }
  return worst;
}

template <class AnyRule>
double weight_sum(const AnyRule& rule) {
  Acc s = 0;
  for (double w : rule.weights) s += w;
  return static_cast<double>(s);
}

bool strictly_inside(const std::array<double, 2>& p) {
  return p[0] > 0.0 && p[1] > 0.0 && p[0] + p[1] < 1.0;
}
bool strictly_inside(const std::array<double, 3>& p) {
  return p[0] > 0.0 && p[1] > 0.0 && p[2] > 0.0 && p[0] + p[1] + p[2] < 1.0;
}

template <int Dim>
void check_inside_positive(const Rule<Dim>& rule) {
  REQUIRE(rule.points.size() == rule.weights.size());
  for (std::size_t i = 0; i < rule.size(); ++i) {
    CAPTURE(i);
    CHECK(strictly_inside(rule.points[i]));
    CHECK(rule.weights[i] > 0.0);
  }
}

// True when the rule maps onto itself under the barycentric permutation `perm` (points mapped
// with their weights), to round-off.
template <int Dim>
bool invariant_under(const Rule<Dim>& rule, const std::array<int, Dim + 1>& perm) {
  for (std::size_t i = 0; i < rule.size(); ++i) {
    std::array<double, Dim + 1> l;
    l[Dim] = 1.0;
    for (int d = 0; d < Dim; ++d) {
      l[d] = rule.points[i][d];
      l[Dim] -= l[d];
    }
    std::array<double, Dim> q;
    for (int d = 0; d < Dim; ++d) q[d] = l[perm[d]];
    bool found = false;
    for (std::size_t j = 0; j < rule.size() && !found; ++j) {
      bool same = std::abs(rule.weights[j] - rule.weights[i]) <= 1e-15;
      for (int d = 0; d < Dim; ++d) same = same && std::abs(rule.points[j][d] - q[d]) <= 1e-14;
      found = same;
    }
    if (!found) return false;
  }
  return true;
}

std::size_t stroud_triangle_size(int degree) {
  const std::size_t n = degree / 2 + 1;
  return n * n;
}
std::size_t stroud_tet_size(int degree) {
  const std::size_t n = degree / 2 + 1;
  return n * n * n;
}

class IsBadUsage : public Catch::MatcherBase<nefem::Error> {
 public:
  bool match(const nefem::Error& e) const override {
    return e.kind() == nefem::ErrorKind::BadUsage;
  }
  std::string describe() const override { return "is an Error of kind BadUsage"; }
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// One-dimensional Gauss rules.

TEST_CASE("Gauss-Legendre with n points integrates every monomial of degree <= 2n-1 on [0,1]") {
  const int n = GENERATE(range(1, 41));
  CAPTURE(n);
  const Rule1D rule = gauss_legendre(n);
  REQUIRE(rule.size() == static_cast<std::size_t>(n));
  CHECK(rule.degree == 2 * n - 1);
  CHECK(worst_1d_error(rule, jacobi_moments(0.0, 0.0, 2 * n - 1), 2 * n - 1) <= kRelTol);
}

TEST_CASE("Gauss-Legendre degree 2n-1 is tight: x^(2n) and P_n^2 are not integrated exactly") {
  SECTION("the monomial x^(2n), for n small enough that the error is visible") {
    const int n = GENERATE(range(1, 9));
    CAPTURE(n);
    const Rule1D rule = gauss_legendre(n);
    const auto m = jacobi_moments(0.0, 0.0, 2 * n);
    double sum = 0.0;
    for (std::size_t i = 0; i < rule.size(); ++i) {
      sum += rule.weights[i] * std::pow(rule.points[i], 2 * n);
    }
    CHECK(rel_err(sum, m[2 * n]) > 1e-10);
  }
  SECTION("the degree-2n polynomial P_n(2x-1)^2, whose integral is 1/(2n+1), for any n") {
    const int n = GENERATE(range(1, 61));
    CAPTURE(n);
    const Rule1D rule = gauss_legendre(n);
    double sum = 0.0;
    for (std::size_t i = 0; i < rule.size(); ++i) {
      const double t = 2.0 * rule.points[i] - 1.0;
      double p_prev = 1.0, p = t;
      for (int k = 1; k < n; ++k) {
        const double p_next = ((2.0 * k + 1.0) * t * p - k * p_prev) / (k + 1.0);
        p_prev = p;
        p = p_next;
      }
      sum += rule.weights[i] * p * p;
    }
    CHECK(std::abs(sum - 1.0 / (2.0 * n + 1.0)) > 0.5 / (2.0 * n + 1.0));
  }
}

TEST_CASE("Gauss-Legendre matches its closed forms for n = 1, 2, 3") {
  const Rule1D g1 = gauss_legendre(1);
  CHECK(g1.points[0] == 0.5);
  CHECK(g1.weights[0] == Approx(1.0).epsilon(1e-15));

  const Rule1D g2 = gauss_legendre(2);
  const double d2 = 0.5 / std::sqrt(3.0);
  CHECK(std::abs(g2.points[0] - (0.5 - d2)) <= 1e-16);
  CHECK(std::abs(g2.points[1] - (0.5 + d2)) <= 1e-16);
  CHECK(std::abs(g2.weights[0] - 0.5) <= 1e-16);
  CHECK(std::abs(g2.weights[1] - 0.5) <= 1e-16);

  const Rule1D g3 = gauss_legendre(3);
  const double d3 = 0.5 * std::sqrt(0.6);
  CHECK(std::abs(g3.points[0] - (0.5 - d3)) <= 1e-16);
  CHECK(g3.points[1] == 0.5);
  CHECK(std::abs(g3.points[2] - (0.5 + d3)) <= 1e-16);
  CHECK(std::abs(g3.weights[0] - 5.0 / 18.0) <= 1e-16);
  CHECK(std::abs(g3.weights[1] - 8.0 / 18.0) <= 1e-16);
  CHECK(std::abs(g3.weights[2] - 5.0 / 18.0) <= 1e-16);
}

TEST_CASE("Gauss-Jacobi(-1/2,-1/2) and (1/2,1/2) match the Chebyshev closed forms to 1e-15") {
  const int n = GENERATE(1, 2, 5, 16, 33, 100, 257);
  CAPTURE(n);
  SECTION("first kind: x_k = cos^2(theta_k/2), theta_k = (2k-1)pi/(2n), w_k = pi/n") {
    const Rule1D rule = gauss_jacobi(n, -0.5, -0.5);
    REQUIRE(rule.size() == static_cast<std::size_t>(n));
    for (int k = 1; k <= n; ++k) {
      const double c = std::cos(0.5 * (2.0 * k - 1.0) * kPi / (2.0 * n));
      const int i = n - k;  // ascending nodes
      CAPTURE(k);
      CHECK(std::abs(rule.points[i] - c * c) <= 1e-15);
      CHECK(rel_err(rule.weights[i], kPi / n) <= 1e-14);
    }
  }
  SECTION("second kind: x_k = cos^2(theta_k/2), theta_k = k pi/(n+1), w_k = pi/(4(n+1)) sin^2") {
    const Rule1D rule = gauss_jacobi(n, 0.5, 0.5);
    REQUIRE(rule.size() == static_cast<std::size_t>(n));
    for (int k = 1; k <= n; ++k) {
      const double theta = k * kPi / (n + 1.0);
      const double c = std::cos(0.5 * theta);
      const double s = std::sin(std::min(k, n + 1 - k) * kPi / (n + 1.0));  // accurate near pi
      const int i = n - k;
      CAPTURE(k);
      CHECK(std::abs(rule.points[i] - c * c) <= 1e-15);
      CHECK(rel_err(rule.weights[i], kPi / (4.0 * (n + 1.0)) * s * s) <= 1e-14);
    }
  }
}

TEST_CASE("Gauss-Jacobi integrates x^k (1-x)^alpha x^beta exactly for k <= 2n-1") {
  const auto ab =
      GENERATE(std::make_pair(0.0, 0.0), std::make_pair(1.0, 0.0), std::make_pair(2.0, 0.0),
               std::make_pair(0.0, 1.0), std::make_pair(0.5, -0.5), std::make_pair(-0.5, -0.5),
               std::make_pair(-0.9, 2.5), std::make_pair(3.7, 1.2), std::make_pair(10.0, 0.0),
               std::make_pair(-0.99, -0.99));
  const int n = GENERATE(range(1, 21));
  CAPTURE(ab.first, ab.second, n);
  const Rule1D rule = gauss_jacobi(n, ab.first, ab.second);
  REQUIRE(rule.size() == static_cast<std::size_t>(n));
  CHECK(rule.degree == 2 * n - 1);
  CHECK(worst_1d_error(rule, jacobi_moments(ab.first, ab.second, 2 * n - 1), 2 * n - 1) <= kRelTol);
  for (std::size_t i = 0; i < rule.size(); ++i) {
    CHECK(rule.points[i] > 0.0);
    CHECK(rule.points[i] < 1.0);
    CHECK(rule.weights[i] > 0.0);
    if (i > 0) CHECK(rule.points[i] > rule.points[i - 1]);
  }
}

TEST_CASE("Gauss-Jacobi weights carry the total mass B(alpha+1, beta+1)") {
  const int n = GENERATE(1, 4, 13);
  CAPTURE(n);
  CHECK(rel_err(weight_sum(gauss_jacobi(n, 1.0, 0.0)), 1.0 / 2.0) <= 1e-15);
  CHECK(rel_err(weight_sum(gauss_jacobi(n, 2.0, 0.0)), 1.0 / 3.0) <= 1e-15);
  CHECK(rel_err(weight_sum(gauss_jacobi(n, 1.0, 1.0)), 1.0 / 6.0) <= 1e-15);
  CHECK(rel_err(weight_sum(gauss_jacobi(n, -0.5, -0.5)), kPi) <= 1e-15);
  CHECK(rel_err(weight_sum(gauss_jacobi(n, 0.5, 0.5)), kPi / 8.0) <= 1e-15);
}

// ---------------------------------------------------------------------------------------------
// Collapsed (Stroud) rules.

TEST_CASE("Stroud triangle rule integrates every monomial up to its degree, for degrees 0..20") {
  const int degree = GENERATE(range(0, 21));
  CAPTURE(degree);
  const TriangleRule rule = stroud_triangle(degree);
  const int n = degree / 2 + 1;
  CHECK(rule.size() == static_cast<std::size_t>(n * n));
  CHECK(rule.degree == 2 * n - 1);
  CHECK(rule.degree >= degree);
  CHECK(worst_triangle_error(rule, 0, rule.degree) <= kRelTol);
  CHECK(rel_err(weight_sum(rule), 0.5) <= kRelTol);
  check_inside_positive(rule);
}

TEST_CASE("Stroud tetrahedron rule integrates every monomial up to its degree, for degrees 0..20") {
  const int degree = GENERATE(range(0, 21));
  CAPTURE(degree);
  const TetRule rule = stroud_tet(degree);
  const int n = degree / 2 + 1;
  CHECK(rule.size() == static_cast<std::size_t>(n * n * n));
  CHECK(rule.degree == 2 * n - 1);
  CHECK(rule.degree >= degree);
  CHECK(worst_tet_error(rule, 0, rule.degree) <= kRelTol);
  CHECK(rel_err(weight_sum(rule), 1.0 / 6.0) <= kRelTol);
  check_inside_positive(rule);
}

TEST_CASE("Stroud rules' degree is tight for small n") {
  const int degree = GENERATE(range(0, 8));
  CAPTURE(degree);
  const TriangleRule tri = stroud_triangle(degree);
  CHECK(worst_triangle_error(tri, tri.degree + 1, tri.degree + 1) > 1e-10);
  const TetRule tet = stroud_tet(degree);
  CHECK(worst_tet_error(tet, tet.degree + 1, tet.degree + 1) > 1e-10);
}

// ---------------------------------------------------------------------------------------------
// Symmetric tables.

TEST_CASE("Symmetric triangle tables are exact to their degree, tight, interior, symmetric") {
  const int degree = GENERATE(range(0, 21));
  CAPTURE(degree);
  const TriangleRule rule = symmetric_triangle(degree);
  if (degree > 17) {
    CHECK(rule.size() == 0);
    CHECK(rule.degree == -1);
    return;
  }
  REQUIRE(rule.size() > 0);
  CAPTURE(rule.size(), rule.degree);
  CHECK(rule.degree >= degree);
  CHECK(worst_triangle_error(rule, 0, rule.degree) <= kRelTol);
  CHECK(worst_triangle_error(rule, rule.degree + 1, rule.degree + 1) > 1e-10);
  CHECK(rel_err(weight_sum(rule), 0.5) <= kRelTol);
  check_inside_positive(rule);
  CHECK(invariant_under<2>(rule, {1, 0, 2}));  // reflection
  CHECK(invariant_under<2>(rule, {1, 2, 0}));  // rotation
  if (degree > 0) CHECK(rule.size() >= symmetric_triangle(degree - 1).size());
}

TEST_CASE("Symmetric tetrahedron tables are exact to their degree, tight, interior, symmetric") {
  const int degree = GENERATE(range(0, 21));
  CAPTURE(degree);
  const TetRule rule = symmetric_tet(degree);
  if (degree > 8) {
    CHECK(rule.size() == 0);
    CHECK(rule.degree == -1);
    return;
  }
  REQUIRE(rule.size() > 0);
  CAPTURE(rule.size(), rule.degree);
  CHECK(rule.degree >= degree);
  CHECK(worst_tet_error(rule, 0, rule.degree) <= kRelTol);
  CHECK(worst_tet_error(rule, rule.degree + 1, rule.degree + 1) > 1e-10);
  CHECK(rel_err(weight_sum(rule), 1.0 / 6.0) <= kRelTol);
  check_inside_positive(rule);
  CHECK(invariant_under<3>(rule, {1, 0, 2, 3}));  // transposition
  CHECK(invariant_under<3>(rule, {1, 2, 3, 0}));  // 4-cycle
  if (degree > 0) CHECK(rule.size() >= symmetric_tet(degree - 1).size());
}

TEST_CASE("Symmetric tables have the expected sizes") {
  const std::vector<std::pair<int, std::size_t>> tri = {
      {1, 1},   {2, 3},   {3, 6},   {4, 6},   {5, 7},   {6, 12},  {7, 16},  {8, 16}, {9, 19},
      {10, 25}, {11, 33}, {12, 33}, {13, 37}, {14, 42}, {15, 61}, {16, 61}, {17, 61}};
  for (const auto& [degree, size] : tri) {
    CAPTURE(degree);
    CHECK(symmetric_triangle(degree).size() == size);
  }
  const std::vector<std::pair<int, std::size_t>> tet = {{1, 1},  {2, 4},  {3, 8},  {4, 14},
                                                        {5, 14}, {6, 24}, {7, 56}, {8, 56}};
  for (const auto& [degree, size] : tet) {
    CAPTURE(degree);
    CHECK(symmetric_tet(degree).size() == size);
  }
}

TEST_CASE("Symmetric rules have fewer points than Stroud at the same degree") {
  // Ties: degree 1 (one point each), the triangle's degree 7 (16 points each) and the
  // tetrahedron's degree 3 (8 each). The triangle's degree 3 takes 6 symmetric points with
  // positive weights against Stroud's 4.
  for (int degree : {2, 4, 5, 6, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17}) {
    CAPTURE(degree);
    CHECK(symmetric_triangle(degree).size() < stroud_triangle_size(degree));
  }
  for (int degree : {2, 4, 5, 6, 7, 8}) {
    CAPTURE(degree);
    CHECK(symmetric_tet(degree).size() < stroud_tet_size(degree));
  }
  CHECK(symmetric_triangle(7).size() == stroud_triangle_size(7));
  CHECK(symmetric_triangle(3).size() > stroud_triangle_size(3));
  CHECK(symmetric_tet(3).size() == stroud_tet_size(3));
}

// ---------------------------------------------------------------------------------------------
// Selection.

TEST_CASE("triangle_rule and tet_rule take the fewest points and stay exact") {
  const int degree = GENERATE(range(0, 21));
  CAPTURE(degree);

  const TriangleRule tri = triangle_rule(degree);
  const std::size_t sym_tri = symmetric_triangle(degree).size();
  const std::size_t want_tri =
      sym_tri > 0 ? std::min(sym_tri, stroud_triangle_size(degree)) : stroud_triangle_size(degree);
  CHECK(tri.size() == want_tri);
  CHECK(tri.degree >= degree);
  CHECK(worst_triangle_error(tri, 0, tri.degree) <= kRelTol);
  CHECK(rel_err(weight_sum(tri), 0.5) <= kRelTol);

  const TetRule tet = tet_rule(degree);
  const std::size_t sym_tet = symmetric_tet(degree).size();
  const std::size_t want_tet =
      sym_tet > 0 ? std::min(sym_tet, stroud_tet_size(degree)) : stroud_tet_size(degree);
  CHECK(tet.size() == want_tet);
  CHECK(tet.degree >= degree);
  CHECK(worst_tet_error(tet, 0, tet.degree) <= kRelTol);
  CHECK(rel_err(weight_sum(tet), 1.0 / 6.0) <= kRelTol);
}

// ---------------------------------------------------------------------------------------------
// Argument validation.

TEST_CASE("Bad quadrature arguments throw nefem::Error of kind BadUsage") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_MATCHES(gauss_legendre(0), nefem::Error, IsBadUsage());
  CHECK_THROWS_MATCHES(gauss_legendre(-3), nefem::Error, IsBadUsage());
  CHECK_THROWS_MATCHES(gauss_legendre(kMaxGaussPoints + 1), nefem::Error, IsBadUsage());
  CHECK_THROWS_MATCHES(gauss_jacobi(0, 0.0, 0.0), nefem::Error, IsBadUsage());
  CHECK_THROWS_MATCHES(gauss_jacobi(3, -1.0, 0.0), nefem::Error, IsBadUsage());
  CHECK_THROWS_MATCHES(gauss_jacobi(3, 0.0, -1.0), nefem::Error, IsBadUsage());
  CHECK_THROWS_MATCHES(gauss_jacobi(3, -2.5, 0.0), nefem::Error, IsBadUsage());
  CHECK_THROWS_MATCHES(gauss_jacobi(3, nan, 0.0), nefem::Error, IsBadUsage());
  CHECK_THROWS_MATCHES(gauss_jacobi(3, 0.0, nan), nefem::Error, IsBadUsage());
  CHECK_THROWS_MATCHES(stroud_triangle(-1), nefem::Error, IsBadUsage());
  CHECK_THROWS_MATCHES(stroud_tet(-1), nefem::Error, IsBadUsage());
  CHECK_THROWS_MATCHES(symmetric_triangle(-1), nefem::Error, IsBadUsage());
  CHECK_THROWS_MATCHES(symmetric_tet(-1), nefem::Error, IsBadUsage());
  CHECK_THROWS_MATCHES(triangle_rule(-1), nefem::Error, IsBadUsage());
  CHECK_THROWS_MATCHES(tet_rule(-1), nefem::Error, IsBadUsage());
  CHECK_THROWS_MATCHES(tet_rule(kMaxSimplexDegree + 1), nefem::Error, IsBadUsage());
  CHECK_NOTHROW(gauss_jacobi(2, -0.999, -0.999));
}
