// nefem — the spacing function h(x): one function object used by every stage and every metric.
//
//   h(x) = min( H_background, min_sources h_s(x), growth(x) )
// Point source (centre c) and line source (segment [a, b]), as FLITE's sources: with d the
// distance from x to the source,
//   h_s(x) = h0                               for d <= r,
//   h_s(x) = h0 * (1 + (ratio - 1) (d - r)/r) beyond: h grows by a factor `ratio` over each
//                                             further distance r (linear growth).
// Farfield growth (DESIGN.md §5): h(x) = min(H + g d_body(x), h_far) where d_body is the
// distance to the body, given as a callable (mesh/cad owns the geometry).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/vec.hpp"

namespace nefem::surface {

struct PointSource {
  Vec3 centre{0, 0, 0};
  double h = 1, radius = 1, ratio = 2;
};

struct LineSource {
  Vec3 a{0, 0, 0}, b{1, 0, 0};
  double h = 1, radius = 1, ratio = 2;
};

struct Growth {
  double size = 1;    ///< H: the spacing at the body
  double rate = 0.2;  ///< g: growth per unit distance (DESIGN.md default 0.2)
  double far = 1;     ///< h_far: the cap (farfield size / 10)
  std::function<double(const Vec3&)> distance;  ///< distance to the body
  /// Optional: the distance to the body where it is below the cap given, else any value >= cap
  /// (a search that stops early, cad::DistanceField::within). h(x) asks it only for the distance
  /// below which the growth can lower h, so h is the same bits with it or without it.
  std::function<double(const Vec3&, double)> distance_within;
};

class Spacing {
 public:
  /// Uniform spacing H > 0.
  explicit Spacing(double background);
  /// Reads a spacing file: {"background": H, "point_sources": [{"centre": [x,y,z], "h": ..,
  /// "radius": .., "ratio": ..}], "line_sources": [{"a": [..], "b": [..], "h": .., "radius": ..,
  /// "ratio": ..}]}. Throws Error(BadInput) naming the file and the field.
  static Spacing from_json_file(const std::string& path);

  void add(const PointSource& s);
  void add(const LineSource& s);
  /// Adds many sources at once (one rebuild of the index, not one per few sources).
  void add(const std::vector<PointSource>& points, const std::vector<LineSource>& lines = {});
  void set_growth(Growth g);
  /// Replaces the background size (same check as the constructor), keeping the sources. A
  /// farfield domain raises a spacing file's background (the body's size) to the cap h_far, so
  /// that h grows away from the body as with a uniform --size.
  void set_background(double background);

  double operator()(const Vec3& x) const;
  double background() const { return background_; }
  /// The smallest spacing anywhere (background or source).
  double min_size() const;
  /// A Lipschitz bound of h: |h(x) - h(y)| <= max_slope() |x - y| (each source grows by
  /// h (ratio - 1) / radius per unit distance, the farfield growth by its rate).
  double max_slope() const;

 private:
  double background_;
  std::vector<PointSource> points_;
  std::vector<LineSource> lines_;
  /// Per line source: its segment's midpoint and half length (a bound on its distance).
  struct Bound {
    Vec3 mid;
    double half;
  };
  std::vector<Bound> line_bounds_;
  /// A uniform grid over the sources' box, with each cell's candidates: the sources whose least
  /// size over the cell is below a bound U of h over the cell (the least, over the sources, of
  /// their largest size there). A source left out is at least U >= h(x) at every x of the cell,
  /// so h(x) is the same bits as over every source. Points outside the box, and the sources
  /// added since the last build (rebuilt once they outnumber an eighth of the indexed ones), are
  /// visited one by one.
  struct Grid {
    Vec3 lo{0, 0, 0};
    double cell = 1;
    int n[3] = {0, 0, 0};
    std::vector<std::uint32_t> start, items;  // cell c holds items[start[c] .. start[c + 1])
    std::size_t points = 0, lines = 0;        // the sources indexed: the first ones
  };
  Grid grid_;
  void index();
  double lower(std::uint32_t item, const Vec3& x, double h) const;
  Growth growth_;
  bool has_growth_ = false;
};

}  // namespace nefem::surface
