#include "mesh/surface/spacing.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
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
}

void Spacing::add(const PointSource& s) {
  check_source(s.h, s.radius, s.ratio, "point source");
  points_.push_back(s);
}

void Spacing::add(const LineSource& s) {
  check_source(s.h, s.radius, s.ratio, "line source");
  lines_.push_back(s);
  line_bounds_.push_back({0.5 * (s.a + s.b), 0.5 * (s.b - s.a).norm()});
}

void Spacing::set_growth(Growth g) {
  growth_ = std::move(g);
  has_growth_ = static_cast<bool>(growth_.distance);
}

double Spacing::operator()(const Vec3& x) const {
  double h = background_;
  // A source that cannot go below h is skipped before its square root: its size is at least
  // s.h, and at least h beyond d* = r (1 + (h / s.h - 1) / (ratio - 1)) (with a relative margin
  // far above rounding, so the minimum is the same bits as over every source).
  for (const PointSource& s : points_) {
    if (s.h >= h) continue;
    const double d2 = (x - s.centre).squaredNorm();
    if (s.ratio > 1) {
      const double far = s.radius * (1 + (h / s.h - 1) / (s.ratio - 1)) * (1 + 1e-9);
      if (d2 > far * far) continue;
    }
    h = std::min(h, source_size(std::sqrt(d2), s.h, s.radius, s.ratio));
  }
  for (std::size_t i = 0; i < lines_.size(); ++i) {  // the same skip, beyond the segment's ball
    const LineSource& s = lines_[i];
    if (s.h >= h) continue;
    if (s.ratio > 1) {
      const double far = s.radius * (1 + (h / s.h - 1) / (s.ratio - 1)) * (1 + 1e-9) +
                         line_bounds_[i].half * (1 + 1e-9);
      if ((x - line_bounds_[i].mid).squaredNorm() > far * far) continue;
    }
    const Vec3 ab = s.b - s.a;
    const double t = std::clamp((x - s.a).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
    h = std::min(h, source_size((x - (s.a + t * ab)).norm(), s.h, s.radius, s.ratio));
  }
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
    const auto points = j.value("point_sources", nlohmann::json::array());
    for (std::size_t i = 0; i < points.size(); ++i) {
      const nlohmann::json& p = points.at(i);
      const std::string where = path + ": point_sources[" + std::to_string(i) + "]";
      const PointSource src{vec(p.at("centre"), where + ".centre"), p.at("h").get<double>(),
                            p.at("radius").get<double>(), p.value("ratio", 2.0)};
      check_source(src.h, src.radius, src.ratio, where);
      s.add(src);
    }
    const auto lines = j.value("line_sources", nlohmann::json::array());
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const nlohmann::json& l = lines.at(i);
      const std::string where = path + ": line_sources[" + std::to_string(i) + "]";
      const LineSource src{vec(l.at("a"), where + ".a"), vec(l.at("b"), where + ".b"),
                           l.at("h").get<double>(), l.at("radius").get<double>(),
                           l.value("ratio", 2.0)};
      check_source(src.h, src.radius, src.ratio, where);
      s.add(src);
    }
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw_bad_input(path + ": bad spacing field (" + std::string(e.what()) + ")");
  }
}

}  // namespace nefem::surface
