// nefem — approximate distance to a model's boundary, for spacing functions.
//
// The boundary is sampled at a spacing s (faces on a (u,v) lattice kept inside their trimming,
// edges by arc length); distance(x) is the distance to the nearest sample, so it errs by at most
// about s/2 near the surface. Queries search a k-d tree of the samples (median splits along each
// node's longest axis, leaves of at most kLeaf samples, a box per node): nodes farther than the
// best sample found are skipped, so the result is the exact minimum over every sample, bit for
// bit. Immutable, thread-safe.
#pragma once

#include <vector>

#include "core/vec.hpp"
#include "mesh/cad/model.hpp"

namespace nefem::cad {

class DistanceField {
 public:
  DistanceField(const Model& model, double sample_spacing);
  double operator()(const Vec3& x) const;
  /// The same where it is below `cap`, else `cap`: the search skips every node farther than
  /// cap, so far points cost little. Where the distance is below cap, bit for bit operator()'s.
  double within(const Vec3& x, double cap) const;
  std::size_t samples() const { return points_.size(); }
  const std::vector<Vec3>& sample_points() const { return points_; }

 private:
  static constexpr int kLeaf = 8;
  struct Node {
    Vec3 lo, hi;             // the box of its samples
    int begin = 0, end = 0;  // its samples: sorted_[begin, end)
    int left = -1, right = -1;
  };
  int build(int begin, int end);  // the node of order_[begin, end); returns its id
  // The search from a best squared distance of start2: its root, or (not exact) cap where no
  // sample is nearer than that.
  double nearest2(const Vec3& x, double start2, bool exact, double cap = 0) const;

  std::vector<Vec3> points_;
  std::vector<int> order_;    // sample ids in tree order
  std::vector<Vec3> sorted_;  // the samples in tree order
  std::vector<Node> nodes_;
};

}  // namespace nefem::cad
