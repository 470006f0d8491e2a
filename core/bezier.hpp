// nefem — cubic Bezier curves in a parameter plane (the CubicUV sides and sub-edges).
//   B(s) = (1-s)^3 b0 + 3 (1-s)^2 s b1 + 3 (1-s) s^2 b2 + s^3 b3,  s in [0,1].
#pragma once

#include <array>

#include "core/vec.hpp"

namespace nefem {

using Bezier2 = std::array<Vec2, 4>;

inline Vec2 bezier(const Bezier2& b, double s) {
  const double r = 1 - s;
  return r * r * r * b[0] + 3 * r * r * s * b[1] + 3 * r * s * s * b[2] + s * s * s * b[3];
}

/// B'(s).
inline Vec2 bezier_deriv(const Bezier2& b, double s) {
  const double r = 1 - s;
  return 3 * (r * r * (b[1] - b[0]) + 2 * r * s * (b[2] - b[1]) + s * s * (b[3] - b[2]));
}

/// The sub-arc over [0, s] by de Casteljau (exact), as a cubic over [0, 1].
inline Bezier2 bezier_head(const Bezier2& b, double s) {
  const Vec2 b01 = (1 - s) * b[0] + s * b[1], b12 = (1 - s) * b[1] + s * b[2],
             b23 = (1 - s) * b[2] + s * b[3];
  const Vec2 b012 = (1 - s) * b01 + s * b12, b123 = (1 - s) * b12 + s * b23;
  return {b[0], b01, b012, (1 - s) * b012 + s * b123};
}

/// The same curve run from b3 to b0.
inline Bezier2 bezier_reversed(const Bezier2& b) {
  return {b[3], b[2], b[1], b[0]};
}

/// The sub-arc over [s, 1], as a cubic over [0, 1].
inline Bezier2 bezier_tail(const Bezier2& b, double s) {
  return bezier_reversed(bezier_head(bezier_reversed(b), 1 - s));
}

/// The cubic from p0 to p3 through q1 at s = 1/3 and q2 at s = 2/3.
inline Bezier2 bezier_through(const Vec2& p0, const Vec2& q1, const Vec2& q2, const Vec2& p3) {
  const Vec2 r1 = 27 * q1 - 8 * p0 - p3, r2 = 27 * q2 - p0 - 8 * p3;
  return {p0, (2 * r1 - r2) / 18, (2 * r2 - r1) / 18, p3};
}

}  // namespace nefem
