// nefem — a Lagrange element's shape functions as monomials (see dealii_basis.hpp).
#include "solver_bridge/dealii_basis.hpp"

#include <deal.II/lac/full_matrix.h>

#include <algorithm>
#include <cmath>

namespace nefem::bridge::detail {

using dealii::Point;
using dealii::Tensor;

namespace {
/// pw[d][e] = xi_d^e, e <= p.
void powers(const Point<3>& xi, unsigned int p, double (*pw)[8]) {
  for (unsigned int d = 0; d < 3; ++d) {
    pw[d][0] = 1;
    for (unsigned int e = 1; e <= p; ++e) pw[d][e] = pw[d][e - 1] * xi[d];
  }
}

/// xi^a and its gradient, with pw[d][e] = xi_d^e precomputed.
double monomial(const std::array<unsigned int, 3>& a, const double (*pw)[8], Tensor<1, 3>* grad) {
  const double x = pw[0][a[0]], y = pw[1][a[1]], z = pw[2][a[2]];
  if (grad) {
    (*grad)[0] = a[0] ? a[0] * pw[0][a[0] - 1] * y * z : 0.0;
    (*grad)[1] = a[1] ? a[1] * x * pw[1][a[1] - 1] * z : 0.0;
    (*grad)[2] = a[2] ? a[2] * x * y * pw[2][a[2] - 1] : 0.0;
  }
  return x * y * z;
}
}  // namespace

ReferenceBasis::ReferenceBasis(const dealii::FiniteElement<3>& fe)
    : degree_(fe.degree), n_(fe.n_dofs_per_cell()) {
  const unsigned int p = degree_;
  if (p == 0 || p > 7 || fe.n_components() != 1) return;
  std::vector<Point<3>> lattice;
  for (unsigned int c = 0; c <= p; ++c)
    for (unsigned int b = 0; b + c <= p; ++b)
      for (unsigned int a = 0; a + b + c <= p; ++a) {
        exponents_.push_back({{a, b, c}});
        lattice.emplace_back(double(a) / p, double(b) / p, double(c) / p);
      }
  const unsigned int m = static_cast<unsigned int>(exponents_.size());
  if (m != n_) return;  // not P_p (enriched, or another family)
  dealii::FullMatrix<double> V(m, m), Vinv(m, m), Phi(m, n_), C(m, n_);
  double pw[3][8];
  for (unsigned int j = 0; j < m; ++j) {
    powers(lattice[j], p, pw);
    for (unsigned int k = 0; k < m; ++k) V(j, k) = monomial(exponents_[k], pw, nullptr);
    for (unsigned int i = 0; i < n_; ++i) Phi(j, i) = fe.shape_value(i, lattice[j]);
  }
  Vinv.invert(V);
  Vinv.mmult(C, Phi);
  coefficients_.resize(std::size_t(m) * n_);
  for (unsigned int k = 0; k < m; ++k)
    for (unsigned int i = 0; i < n_; ++i) coefficients_[std::size_t(k) * n_ + i] = C(k, i);

  // Check against the element, inside the tet and out (NEFEM points of a curved cell may lie
  // outside its straight tet).
  valid_ = true;
  const Point<3> probes[] = {
      {0.1, 0.2, 0.3}, {0.25, 0.25, 0.25}, {0.7, 0.05, 0.1}, {-0.1, 0.4, 0.5}, {0.6, 0.6, -0.05}};
  std::vector<double> v(n_);
  std::vector<Tensor<1, 3>> g(n_);
  for (const Point<3>& x : probes) {
    evaluate(x, v.data(), g.data());
    for (unsigned int i = 0; i < n_; ++i) {
      const double dv = std::abs(v[i] - fe.shape_value(i, x));
      const double dg = (g[i] - fe.shape_grad(i, x)).norm();
      if (!(dv <= 1e-10 && dg <= 1e-9)) valid_ = false;
    }
  }
}

void ReferenceBasis::evaluate(const Point<3>& xi, double* values,
                              Tensor<1, 3>* reference_gradients) const {
  double pw[3][8];
  powers(xi, degree_, pw);
  std::fill(values, values + n_, 0.0);
  std::fill(reference_gradients, reference_gradients + n_, Tensor<1, 3>());
  Tensor<1, 3> gk;
  for (std::size_t k = 0; k < exponents_.size(); ++k) {
    const double mk = monomial(exponents_[k], pw, &gk);
    const double* c = &coefficients_[k * n_];
    for (unsigned int i = 0; i < n_; ++i) {
      values[i] += c[i] * mk;
      reference_gradients[i] += c[i] * gk;
    }
  }
}

}  // namespace nefem::bridge::detail
