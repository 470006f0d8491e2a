#include "mesh/surface/spacing.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "core/error.hpp"

namespace nefem::surface {
namespace {

double source_size(double d, double h, double r, double ratio) {
  return d <= r ? h : h * (1 + (ratio - 1) * (d - r) / r);
}

void check_source(double h, double r, double ratio, const std::string& what) {
  if (!(h > 0 && std::isfinite(h)) || !(r > 0 && std::isfinite(r)) ||
      !(ratio >= 1 && std::isfinite(ratio)))
    throw_bad_input(what + ": need finite h > 0, radius > 0 and ratio >= 1 (got h " +
                    std::to_string(h) + ", radius " + std::to_string(r) + ", ratio " +
                    std::to_string(ratio) + ")");
}

}  // namespace

Spacing::Spacing(double background) {
  set_background(background);
}

void Spacing::set_background(double background) {
  if (!(background > 0) || !std::isfinite(background))
    throw_bad_usage("spacing: the size H must be a positive number (got " +
                    std::to_string(background) + ")");
  background_ = background;
  index();
}

void Spacing::add(const PointSource& s) {
  check_source(s.h, s.radius, s.ratio, "point source");
  points_.push_back(s);
  if (points_.size() + lines_.size() > 9 * (grid_.points + grid_.lines) / 8 + 16) index();
}

void Spacing::add(const LineSource& s) {
  check_source(s.h, s.radius, s.ratio, "line source");
  lines_.push_back(s);
  line_bounds_.push_back({0.5 * (s.a + s.b), 0.5 * (s.b - s.a).norm()});
  if (points_.size() + lines_.size() > 9 * (grid_.points + grid_.lines) / 8 + 16) index();
}

void Spacing::add(const std::vector<PointSource>& points, const std::vector<LineSource>& lines) {
  for (const PointSource& s : points) check_source(s.h, s.radius, s.ratio, "point source");
  for (const LineSource& s : lines) check_source(s.h, s.radius, s.ratio, "line source");
  points_.insert(points_.end(), points.begin(), points.end());
  for (const LineSource& s : lines) {
    lines_.push_back(s);
    line_bounds_.push_back({0.5 * (s.a + s.b), 0.5 * (s.b - s.a).norm()});
  }
  index();
}

void Spacing::set_growth(Growth g) {
  growth_ = std::move(g);
  has_growth_ = static_cast<bool>(growth_.distance);
}

namespace {
constexpr std::uint32_t kLine = 1u << 31;  // a grid item's flag: a line source
constexpr int kMaxCells = 16384;
}  // namespace

void Spacing::index() {
  Grid g;
  g.points = points_.size();
  g.lines = lines_.size();
  // Each source as a ball (centre c, half length l: 0 for a point) and its size at distance d
  // from c, between size(d + l) above and size(d - l) below.
  struct Ball {
    Vec3 c;
    double l, h, r, ratio;
    std::uint32_t item;
  };
  std::vector<Ball> balls;
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const PointSource& s = points_[i];
    if (s.h < background_)
      balls.push_back({s.centre, 0, s.h, s.radius, s.ratio, static_cast<std::uint32_t>(i)});
  }
  for (std::size_t i = 0; i < lines_.size(); ++i) {
    const LineSource& s = lines_[i];
    if (s.h < background_)
      balls.push_back({line_bounds_[i].mid, line_bounds_[i].half, s.h, s.radius, s.ratio,
                       static_cast<std::uint32_t>(i) | kLine});
  }
  if (balls.empty()) {
    grid_ = std::move(g);
    return;
  }
  // The box: the sources' own box, widened by their largest radius and a twentieth of its extent.
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  double widen = 0;
  for (const Ball& b : balls) {
    lo = lo.cwiseMin(b.c - Vec3::Constant(b.l));
    hi = hi.cwiseMax(b.c + Vec3::Constant(b.l));
    widen = std::max(widen, b.r);
  }
  widen += 0.05 * (hi - lo).maxCoeff();
  lo -= Vec3::Constant(widen);
  hi += Vec3::Constant(widen);
  const Vec3 ext = hi - lo;
  g.lo = lo;
  g.cell = std::max(std::cbrt(ext.prod() / kMaxCells), ext.maxCoeff() / 64);
  for (int k = 0; k < 3; ++k) g.n[k] = std::clamp(int(std::ceil(ext[k] / g.cell)), 1, 64);
  // Sizes at distances (source_size), rounded down (least) or up (largest) by a relative margin
  // far above the rounding of h(x)'s own arithmetic.
  auto size = [](const Ball& b, double d) { return source_size(d, b.h, b.r, b.ratio); };
  const std::size_t cells = std::size_t(g.n[0]) * g.n[1] * g.n[2];
  g.start.assign(cells + 1, 0);
  std::vector<double> least(balls.size());
  for (int i = 0; i < g.n[0]; ++i)
    for (int j = 0; j < g.n[1]; ++j)
      for (int k = 0; k < g.n[2]; ++k) {
        const Vec3 a = lo + g.cell * Vec3(i, j, k), z = a + Vec3::Constant(g.cell);
        double bound = background_;  // U: h at any point of the cell is at most this
        for (std::size_t m = 0; m < balls.size(); ++m) {
          const Ball& b = balls[m];
          const Vec3 near = b.c.cwiseMax(a).cwiseMin(z) - b.c;
          const Vec3 far = (b.c - a).cwiseAbs().cwiseMax((z - b.c).cwiseAbs());
          least[m] = size(b, std::max(0.0, near.norm() * (1 - 1e-9) - b.l)) * (1 - 1e-9);
          bound = std::min(bound, size(b, far.norm() * (1 + 1e-9) + b.l) * (1 + 1e-9));
        }
        for (std::size_t m = 0; m < balls.size(); ++m)
          if (least[m] < bound) g.items.push_back(balls[m].item);
        g.start[(std::size_t(i) * g.n[1] + j) * g.n[2] + k + 1] =
            static_cast<std::uint32_t>(g.items.size());
      }
  grid_ = std::move(g);
}

// min(h, the item's size at x), skipping a source that cannot go below h before its square root:
// its size is at least s.h, and at least h beyond d* = r (1 + (h / s.h - 1) / (ratio - 1)) (with
// a relative margin far above rounding, so the minimum is the same bits as with the root).
double Spacing::lower(std::uint32_t item, const Vec3& x, double h) const {
  if (item & kLine) {
    const std::size_t i = item & ~kLine;
    const LineSource& s = lines_[i];
    if (s.h >= h) return h;
    if (s.ratio > 1) {
      const double far = s.radius * (1 + (h / s.h - 1) / (s.ratio - 1)) * (1 + 1e-9) +
                         line_bounds_[i].half * (1 + 1e-9);
      if ((x - line_bounds_[i].mid).squaredNorm() > far * far) return h;
    }
    const Vec3 ab = s.b - s.a;
    const double t = std::clamp((x - s.a).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
    return std::min(h, source_size((x - (s.a + t * ab)).norm(), s.h, s.radius, s.ratio));
  }
  const PointSource& s = points_[item];
  if (s.h >= h) return h;
  const double d2 = (x - s.centre).squaredNorm();
  if (s.ratio > 1) {
    const double far = s.radius * (1 + (h / s.h - 1) / (s.ratio - 1)) * (1 + 1e-9);
    if (d2 > far * far) return h;
  }
  return std::min(h, source_size(std::sqrt(d2), s.h, s.radius, s.ratio));
}

double Spacing::operator()(const Vec3& x) const {
  double h = background_;
  const Grid& g = grid_;
  std::size_t c = 0;
  bool inside = g.start.size() > 1;
  for (int k = 0; k < 3 && inside; ++k) {
    const double q = std::floor((x[k] - g.lo[k]) / g.cell);
    inside = q >= 0 && q < g.n[k];
    c = c * g.n[k] + (inside ? std::size_t(q) : 0);
  }
  if (inside)
    for (std::uint32_t i = g.start[c]; i < g.start[c + 1]; ++i) h = lower(g.items[i], x, h);
  for (std::size_t i = inside ? g.points : 0; i < points_.size(); ++i)
    h = lower(static_cast<std::uint32_t>(i), x, h);
  for (std::size_t i = inside ? g.lines : 0; i < lines_.size(); ++i)
    h = lower(static_cast<std::uint32_t>(i) | kLine, x, h);
  // The growth term is at least min(H, h_far): the distance query is skipped below that.
  if (has_growth_ && !(growth_.rate >= 0 && h <= std::min(growth_.size, growth_.far))) {
    // Beyond d* = (min(h, h_far) - H) / g the growth is at least min(h, h_far), whatever d is:
    // with a relative margin far above rounding, size + rate d rounds to that or above for
    // every d >= the cap, so min() gives the same bits as with the whole distance.
    const double m = std::min(h, growth_.far);
    const bool capped = growth_.distance_within && growth_.rate > 0 && m > growth_.size;
    const double d =
        capped ? growth_.distance_within(x, (m - growth_.size) / growth_.rate * (1 + 1e-9))
               : growth_.distance(x);
    h = std::min(h, std::min(growth_.size + growth_.rate * d, growth_.far));
  }
  return h;
}

double Spacing::min_size() const {
  double h = background_;
  for (const auto& s : points_) h = std::min(h, s.h);
  for (const auto& s : lines_) h = std::min(h, s.h);
  if (has_growth_) h = std::min(h, growth_.size);
  return h;
}

double Spacing::max_slope() const {
  double L = 0;
  for (const auto& s : points_) L = std::max(L, s.h * (s.ratio - 1) / s.radius);
  for (const auto& s : lines_) L = std::max(L, s.h * (s.ratio - 1) / s.radius);
  if (has_growth_) L = std::max(L, growth_.rate);
  return L;
}

Spacing Spacing::from_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw_bad_input(path + ": cannot open the spacing file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw_bad_input(path + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  // Every error names the file and the source (e.g. "point_sources[2]"), never only the field.
  auto vec = [&](const nlohmann::json& v, const std::string& field) {
    if (!v.is_array() || v.size() != 3) throw_bad_input(path + ": " + field + " must be [x, y, z]");
    const Vec3 x(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
    if (!x.allFinite()) throw_bad_input(path + ": " + field + " must be finite");
    return x;
  };
  try {
    if (!j.is_object() || !j.contains("background"))
      throw_bad_input(path +
                      ": missing 'background' (the size H); a spacing file is an object "
                      "{\"background\": H, \"point_sources\": [...], \"line_sources\": [...]}");
    const double background = j.at("background").get<double>();
    if (!(background > 0) || !std::isfinite(background))
      throw_bad_input(path + ": 'background' must be a positive number (got " +
                      std::to_string(background) + ")");
    Spacing s(background);
    std::vector<PointSource> point_sources;
    std::vector<LineSource> line_sources;
    const auto points = j.value("point_sources", nlohmann::json::array());
    for (std::size_t i = 0; i < points.size(); ++i) {
      const nlohmann::json& p = points.at(i);
      const std::string where = path + ": point_sources[" + std::to_string(i) + "]";
      const PointSource src{vec(p.at("centre"), where + ".centre"), p.at("h").get<double>(),
                            p.at("radius").get<double>(), p.value("ratio", 2.0)};
      check_source(src.h, src.radius, src.ratio, where);
      point_sources.push_back(src);
    }
    const auto lines = j.value("line_sources", nlohmann::json::array());
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const nlohmann::json& l = lines.at(i);
      const std::string where = path + ": line_sources[" + std::to_string(i) + "]";
      const LineSource src{vec(l.at("a"), where + ".a"), vec(l.at("b"), where + ".b"),
                           l.at("h").get<double>(), l.at("radius").get<double>(),
                           l.value("ratio", 2.0)};
      check_source(src.h, src.radius, src.ratio, where);
      line_sources.push_back(src);
    }
    s.add(point_sources, line_sources);
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw_bad_input(path + ": bad spacing field (" + std::string(e.what()) + ")");
  }
}

}  // namespace nefem::surface
