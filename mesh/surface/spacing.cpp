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
  if (!(h > 0) || !(r > 0) || !(ratio >= 1))
    throw_bad_input(what + ": need h > 0, radius > 0 and ratio >= 1");
}

}  // namespace

Spacing::Spacing(double background) : background_(background) {
  if (!(background > 0) || !std::isfinite(background))
    throw_bad_usage("spacing: the size H must be a positive number (got " +
                    std::to_string(background) + ")");
}

void Spacing::add(const PointSource& s) {
  check_source(s.h, s.radius, s.ratio, "point source");
  points_.push_back(s);
}

void Spacing::add(const LineSource& s) {
  check_source(s.h, s.radius, s.ratio, "line source");
  lines_.push_back(s);
}

void Spacing::set_growth(Growth g) {
  growth_ = std::move(g);
  has_growth_ = static_cast<bool>(growth_.distance);
}

double Spacing::operator()(const Vec3& x) const {
  double h = background_;
  for (const PointSource& s : points_)
    h = std::min(h, source_size((x - s.centre).norm(), s.h, s.radius, s.ratio));
  for (const LineSource& s : lines_) {
    const Vec3 ab = s.b - s.a;
    const double t = std::clamp((x - s.a).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
    h = std::min(h, source_size((x - (s.a + t * ab)).norm(), s.h, s.radius, s.ratio));
  }
  if (has_growth_)
    h = std::min(h, std::min(growth_.size + growth_.rate * growth_.distance(x), growth_.far));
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
  auto vec = [&](const nlohmann::json& v, const std::string& field) {
    if (!v.is_array() || v.size() != 3)
      throw_bad_input(path + ": '" + field + "' must be [x, y, z]");
    return Vec3(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
  };
  try {
    if (!j.contains("background")) throw_bad_input(path + ": missing 'background' (the size H)");
    Spacing s(j.at("background").get<double>());
    for (const auto& p : j.value("point_sources", nlohmann::json::array()))
      s.add(PointSource{vec(p.at("centre"), "centre"), p.at("h").get<double>(),
                        p.at("radius").get<double>(), p.value("ratio", 2.0)});
    for (const auto& l : j.value("line_sources", nlohmann::json::array()))
      s.add(LineSource{vec(l.at("a"), "a"), vec(l.at("b"), "b"), l.at("h").get<double>(),
                       l.at("radius").get<double>(), l.value("ratio", 2.0)});
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw_bad_input(path + ": bad spacing field (" + std::string(e.what()) + ")");
  }
}

}  // namespace nefem::surface
