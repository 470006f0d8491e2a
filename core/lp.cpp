#include "core/lp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace nefem {

LpResult maximize(const std::vector<Vec4>& a, const std::vector<double>& b, const Vec4& c) {
  const int m = static_cast<int>(a.size());
  const int n = m + 4;  // the dual's y_0 .. y_{m-1}, then four artificials
  double scale = 1;
  for (const Vec4& r : a) scale = std::max(scale, r.cwiseAbs().maxCoeff());
  const double eps = 1e-12 * scale;
  // Tableau B^-1 [A^T | I | c] in four rows, each row's sign making its right side >= 0.
  std::vector<double> t(4 * (n + 1), 0.0);
  const auto at = [&](int i, int j) -> double& { return t[i * (n + 1) + j]; };
  for (int i = 0; i < 4; ++i) {
    const double s = c[i] < 0 ? -1.0 : 1.0;
    for (int k = 0; k < m; ++k) at(i, k) = s * a[k][i];
    at(i, m + i) = 1;
    at(i, n) = s * c[i];
  }
  int basis[4] = {m, m + 1, m + 2, m + 3};
  const auto pivot = [&](int r, int e) {
    const double p = at(r, e);
    for (int j = 0; j <= n; ++j) at(r, j) /= p;
    for (int i = 0; i < 4; ++i) {
      if (i == r) continue;
      const double f = at(i, e);
      if (f == 0) continue;
      for (int j = 0; j <= n; ++j) at(i, j) -= f * at(r, j);
      at(i, e) = 0;
    }
    basis[r] = e;
  };
  // Minimises cost . y over the columns below `columns`; false when unbounded below.
  const auto run = [&](const std::vector<double>& cost, int columns, LpStatus& status) {
    const long limit = 100L * n;
    int stalled = 0;
    double last = std::numeric_limits<double>::infinity();
    for (long it = 0; it < limit; ++it) {
      double objective = 0;
      for (int i = 0; i < 4; ++i) objective += cost[basis[i]] * at(i, n);
      stalled = objective < last - eps ? 0 : stalled + 1;
      last = std::min(last, objective);
      const bool bland = stalled > 4 * n;
      int enter = -1;
      double best = -eps;
      for (int j = 0; j < columns; ++j) {
        double d = cost[j];
        for (int i = 0; i < 4; ++i) d -= cost[basis[i]] * at(i, j);
        if (d < best) {
          enter = j;
          best = d;
          if (bland) break;
        }
      }
      if (enter < 0) return true;
      int leave = -1;
      double ratio = 0;
      for (int i = 0; i < 4; ++i) {
        if (!(at(i, enter) > eps)) continue;
        const double r = at(i, n) / at(i, enter);
        if (leave < 0 || r < ratio || (r == ratio && basis[i] < basis[leave])) {
          leave = i;
          ratio = r;
        }
      }
      if (leave < 0) {
        status = LpStatus::Infeasible;  // the dual is unbounded below
        return false;
      }
      pivot(leave, enter);
    }
    status = LpStatus::Stalled;
    return false;
  };
  LpResult out;
  // Phase 1: the artificials' sum to zero.
  std::vector<double> cost(n, 0.0);
  for (int i = 0; i < 4; ++i) cost[m + i] = 1;
  if (!run(cost, n, out.status)) {
    if (out.status == LpStatus::Infeasible) out.status = LpStatus::Stalled;  // cannot happen
    return out;
  }
  double artificial = 0;
  for (int i = 0; i < 4; ++i)
    if (basis[i] >= m) artificial += at(i, n);
  if (artificial > 1e-9 * std::max(1.0, c.cwiseAbs().maxCoeff())) {
    out.status = LpStatus::Unbounded;
    return out;
  }
  for (int i = 0; i < 4; ++i) {  // artificials at zero leave the basis where a column allows
    if (basis[i] < m) continue;
    int best = -1;
    for (int j = 0; j < m; ++j)
      if (std::abs(at(i, j)) > eps && (best < 0 || std::abs(at(i, j)) > std::abs(at(i, best))))
        best = j;
    if (best >= 0) pivot(i, best);
  }
  // Phase 2: b . y over the original columns.
  std::fill(cost.begin(), cost.end(), 0.0);
  for (int k = 0; k < m; ++k) cost[k] = b[k];
  if (!run(cost, m, out.status)) return out;
  // x is where the basic constraints are tight.
  Eigen::Matrix4d rows = Eigen::Matrix4d::Zero();
  Vec4 rhs = Vec4::Zero();
  for (int i = 0; i < 4; ++i)
    if (basis[i] < m) {
      rows.row(i) = a[basis[i]].transpose();
      rhs[i] = b[basis[i]];
    }
  out.x = rows.fullPivLu().solve(rhs);
  out.value = c.dot(out.x);
  out.status = LpStatus::Optimal;
  return out;
}

}  // namespace nefem
