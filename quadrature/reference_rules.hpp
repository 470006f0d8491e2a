// nefem — reference quadrature rules of any order, built at run time.
//
// A rule is a value type: points, weights, and its degree of exactness (every polynomial of
// total degree <= degree is integrated exactly, up to round-off).
//
// Reference domains:
//   interval   [0,1]
//   triangle   T = {(xi,eta): xi,eta >= 0, xi+eta <= 1}, area 1/2
//   tetrahedron K = {(xi,eta,zeta) >= 0, xi+eta+zeta <= 1}, volume 1/6
//
// Gauss-Jacobi(alpha, beta) on [0,1] integrates f(x) (1-x)^alpha x^beta exactly for f of
// degree <= 2n-1 (n points). Gauss-Legendre is Gauss-Jacobi(0,0).
// Collapsed (Stroud conical) rules map a tensor rule through the Duffy transform; symmetric
// rules (fewer points) are used where a table covers the degree.
#pragma once

#include <array>
#include <vector>

namespace nefem::quad {

struct Rule1D {
  std::vector<double> points;
  std::vector<double> weights;
  int degree = 0;  ///< exact for the weight function times polynomials of this degree
  std::size_t size() const { return points.size(); }
};

template <int Dim>
struct Rule {
  std::vector<std::array<double, Dim>> points;
  std::vector<double> weights;
  int degree = 0;
  std::size_t size() const { return points.size(); }
};

using TriangleRule = Rule<2>;
using TetRule = Rule<3>;

/// Argument limits; beyond them the functions throw Error(BadUsage).
inline constexpr int kMaxGaussPoints = 10000;
inline constexpr int kMaxSimplexDegree = 255;

/// n-point Gauss-Legendre on [0,1]; degree 2n-1. n >= 1.
Rule1D gauss_legendre(int n);
/// n-point Gauss-Jacobi on [0,1] for the weight (1-x)^alpha x^beta; alpha, beta > -1.
Rule1D gauss_jacobi(int n, double alpha, double beta);

/// Collapsed (Stroud conical) rule on the reference triangle, exact to `degree`: n = degree/2 + 1
/// points per direction, so Rule::degree = 2n - 1 (one more than asked for even degrees).
TriangleRule stroud_triangle(int degree);
/// Collapsed rule on the reference tetrahedron, exact to `degree`; n^3 points as above.
TetRule stroud_tet(int degree);

/// The smallest tabulated fully symmetric rule exact to `degree` (its Rule::degree may exceed
/// it), else an empty rule (size() == 0, degree == -1). Interior points, positive weights.
TriangleRule symmetric_triangle(int degree);
TetRule symmetric_tet(int degree);

/// The rule with the fewest points among those above that is exact to `degree` (>= 0).
TriangleRule triangle_rule(int degree);
TetRule tet_rule(int degree);

}  // namespace nefem::quad
