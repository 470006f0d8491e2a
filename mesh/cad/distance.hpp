// nefem — approximate distance to a model's boundary, for spacing functions.
//
// The boundary is sampled at a spacing s (faces on a (u,v) lattice kept inside their trimming,
// edges by arc length); distance(x) is the distance to the nearest sample, so it errs by at most
// about s/2 near the surface. Queries use a uniform bucket grid, searched in Chebyshev rings of
// buckets around x until no unvisited bucket can hold a nearer sample: such a bucket is at least
// r cells away along some axis d0 and inside the samples' box along the others, so
//   |x - p|^2 >= max(r c, g_d0)^2 + sum_{d != d0} g_d^2,   g_d = x's distance to that box along d
// (far points, e.g. in a farfield, stop after a few rings). Immutable, thread-safe.
#pragma once

#include <vector>

#include "core/vec.hpp"
#include "mesh/cad/model.hpp"

namespace nefem::cad {

class DistanceField {
 public:
  DistanceField(const Model& model, double sample_spacing);
  double operator()(const Vec3& x) const;
  std::size_t samples() const { return points_.size(); }
  const std::vector<Vec3>& sample_points() const { return points_; }

 private:
  std::vector<Vec3> points_;
  Vec3 lo_, hi_;  // the samples' bounding box
  Vec3 origin_;
  double cell_ = 1;
  int n_[3] = {1, 1, 1};
  std::vector<int> start_;  // CSR: bucket -> points
  std::vector<int> items_;
  int bucket(int i, int j, int k) const { return (k * n_[1] + j) * n_[0] + i; }
};

}  // namespace nefem::cad
