// nefem — a small dense linear programme in four unknowns.
//
//   maximise c . x   subject to   a_k . x <= b_k  (k = 0 .. m-1),   x in R^4 free.
//
// Solved by the two-phase simplex method on its dual,
//   minimise b . y   subject to   A^T y = c,  y >= 0,
// whose tableau has four rows whatever m is (m ~ 10^3 constraints cost O(m) per pivot). The
// optimal x is the vertex where the four constraints of the dual's final basis are tight.
// Dantzig's rule, and Bland's after 4 m pivots without progress (no cycling). Deterministic: the
// same rows in the same order give the same bits.
#pragma once

#include <Eigen/Dense>

#include <vector>

namespace nefem {

using Vec4 = Eigen::Vector4d;

enum class LpStatus {
  Optimal,     ///< x is a maximiser
  Infeasible,  ///< no x meets every constraint
  Unbounded,   ///< the dual has no feasible point: c . x is unbounded, or there is no x at all
  Stalled,     ///< the pivot limit (100 (m + 4)) was reached; Bland's rule makes this a bug
};

struct LpResult {
  LpStatus status = LpStatus::Infeasible;
  Vec4 x = Vec4::Zero();  ///< the maximiser (Optimal only)
  double value = 0;       ///< c . x (Optimal only)
};

/// `a` and `b` have the same size. Rows should be scaled to comparable norms (the pivots compare
/// entries against 1e-12 times the largest).
LpResult maximize(const std::vector<Vec4>& a, const std::vector<double>& b, const Vec4& c);

}  // namespace nefem
