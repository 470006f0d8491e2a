// nefem — small fixed-size vector types (Eigen) used across stages.
#pragma once

#include <Eigen/Dense>

namespace nefem {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

/// Axis-aligned box.
struct Box3 {
  Vec3 lo{0, 0, 0};
  Vec3 hi{0, 0, 0};
  Vec3 centre() const { return 0.5 * (lo + hi); }
  Vec3 extent() const { return hi - lo; }
  double diagonal() const { return (hi - lo).norm(); }
  double max_extent() const { return (hi - lo).maxCoeff(); }
};

}  // namespace nefem
