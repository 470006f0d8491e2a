// nefem — the deal.II half of the bridge, internal: a Lagrange element's shape functions as
// plain polynomials, evaluated at a curved cell's own points without an FEValues (C++17;
// included only by solver_bridge/dealii_*.cpp).
#pragma once

#include <deal.II/base/point.h>
#include <deal.II/base/tensor.h>
#include <deal.II/fe/fe.h>

#include <array>
#include <vector>

namespace nefem::bridge::detail {

/// The shape functions of a finite element whose span is P_p on the reference tet (the
/// FE_SimplexP family and the bridge's cubic), written in monomials:
///   phi_i(xi) = sum_k C_ki xi^a_k,   |a_k| <= p,   C = V^{-1} Phi,
/// with V_jk = xi_j^a_k and Phi_ji = phi_i(xi_j) taken from the element itself at the degree-p
/// lattice xi_j (unisolvent for P_p). The construction checks values and gradients against the
/// element at points inside and outside the tet; `valid()` is false when the element is not P_p
/// or the check fails. One evaluation costs 4 n^2 flops for n shape functions, and
/// no pow: a NEFEM cell's points are new for every cell, so deal.II would rebuild its shape
/// tables (BarycentricPolynomial, pow) each time.
class ReferenceBasis {
 public:
  explicit ReferenceBasis(const dealii::FiniteElement<3>& fe);
  bool valid() const { return valid_; }
  /// phi_i(xi) and grad_xi phi_i(xi), i < n_dofs_per_cell; xi anywhere (the polynomials extend).
  void evaluate(const dealii::Point<3>& xi, double* values,
                dealii::Tensor<1, 3>* reference_gradients) const;

 private:
  unsigned int degree_ = 0, n_ = 0;
  bool valid_ = false;
  std::vector<std::array<unsigned int, 3>> exponents_;  // a_k
  std::vector<double> coefficients_;                    // C, k-major: C[k * n + i]
};

}  // namespace nefem::bridge::detail
