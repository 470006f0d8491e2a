// mesh/surface: the spacing file (Spacing::from_json_file) — every rejection is BadInput naming
// the file and the source. The fuzz harness tests/fuzz/fuzz_spacing.cpp found these.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "mesh/cad/distance.hpp"
#include "mesh/surface/spacing.hpp"
#include "tests/support/temp_dir.hpp"

using namespace nefem;
using Catch::Matchers::Contains;

namespace {

/// The error from_json_file throws for a file, with its kind checked to be BadInput.
std::string bad_input_message(const std::string& path) {
  try {
    (void)surface::Spacing::from_json_file(path);
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::BadInput);
    return e.what();
  }
  FAIL("from_json_file accepted " << path);
  return {};
}

std::string write(const test::TempDir& d, const std::string& name, const std::string& text) {
  const std::string path = d / name;
  std::ofstream(path) << text;
  return path;
}

// A source's size at distance d, as the header states it (the reference the culling must match).
double source_size(double d, double h, double r, double ratio) {
  return d <= r ? h : h * (1 + (ratio - 1) * (d - r) / r);
}

}  // namespace

TEST_CASE(
    "regression (fuzz): a line source with ratio < 1 is BadInput naming the file and the source",
    "[surface][spacing][fuzz]") {
  // The fuzzer's input: the README's example with one ratio mutated to 0.2. The error came from
  // Spacing::add and named neither the file nor the source.
  const std::string path =
      std::string(NEFEM_SOURCE_DIR) + "/tests/data/fuzz/spacing_line_source_ratio_below_one.json";
  const std::string what = bad_input_message(path);
  CHECK_THAT(what, Contains(path) && Contains("line_sources[0]") && Contains("ratio 0.2"));
}

TEST_CASE("regression (fuzz): a bad background or source value is BadInput naming the file",
          "[surface][spacing][fuzz]") {
  const test::TempDir d("nefem_spacing_test");
  // background <= 0 was BadUsage without the file (the --size message).
  const std::string zero = write(d, "zero.json", R"({"background": 0})");
  CHECK_THAT(bad_input_message(zero), Contains(zero) && Contains("background"));
  // Numbers beyond double's range are refused by the JSON parser, still naming the file.
  const std::string inf = write(d, "inf.json", R"({"background": 1, "point_sources":
      [{"centre": [0, 0, 0], "h": 1e400, "radius": 1}]})");
  CHECK_THAT(bad_input_message(inf), Contains(inf));
  const std::string centre = write(d, "centre.json", R"({"background": 1, "line_sources":
      [{"a": [0, 0, 0], "b": [1, 0], "h": 0.1, "radius": 1}]})");
  CHECK_THAT(bad_input_message(centre), Contains(centre) && Contains("line_sources[0].b"));
  const std::string list = write(d, "list.json", R"([{"background": 1}])");
  CHECK_THAT(bad_input_message(list), Contains(list) && Contains("background"));
  const std::string radius = write(d, "radius.json", R"({"background": 1, "point_sources":
      [{"centre": [0, 0, 0], "h": 0.1, "radius": 0}, {"centre": [0, 0, 0], "h": 0.1, "radius": -1}]})");
  CHECK_THAT(bad_input_message(radius), Contains(radius) && Contains("point_sources[0]"));
}

TEST_CASE("spacing file: a valid file gives the documented h(x)", "[surface][spacing]") {
  const test::TempDir d("nefem_spacing_test");
  const std::string path = write(d, "ok.json", R"({"background": 0.5, "point_sources":
      [{"centre": [0, 0, 0], "h": 0.05, "radius": 0.2, "ratio": 1.5}]})");
  const surface::Spacing s = surface::Spacing::from_json_file(path);
  CHECK(s.background() == 0.5);
  CHECK(s.min_size() == 0.05);
  CHECK(s(Vec3(0.1, 0, 0)) == 0.05);
  // Beyond the radius h grows by the ratio over each further radius: 0.05 (1 + 0.5 (0.4/0.2)).
  CHECK(s(Vec3(0.6, 0, 0)) == Approx(0.1).epsilon(1e-14));
  CHECK(s(Vec3(100, 0, 0)) == 0.5);
}

TEST_CASE("spacing: sources that cannot lower h are skipped without changing a bit",
          "[surface][spacing]") {
  // h(x) = min(background, sources, growth) evaluated term by term, against Spacing, which skips
  // a point source above the running minimum and the distance query below min(H, h_far).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1), pos(0.05, 1);
  std::vector<surface::PointSource> sources;
  surface::Spacing h(2.0);
  for (int i = 0; i < 200; ++i) {
    const surface::PointSource s{Vec3(u(rng), u(rng), u(rng)), pos(rng), pos(rng),
                                 i % 10 == 0 ? 1.0 : 1 + 2 * pos(rng)};
    sources.push_back(s);
    h.add(s);
  }
  int distance_calls = 0;
  surface::Growth g;
  g.size = 0.3;
  g.rate = 0.2;
  g.far = 1.5;
  g.distance = [&](const Vec3& x) {
    ++distance_calls;
    return std::abs(x.norm() - 0.5);
  };
  h.set_growth(g);
  int below = 0;  // points where the growth was not needed
  for (int k = 0; k < 2000; ++k) {
    const Vec3 x(1.5 * u(rng), 1.5 * u(rng), 1.5 * u(rng));
    double ref = 2.0;
    for (const auto& s : sources) {
      const double d = (x - s.centre).norm();
      ref = std::min(ref, source_size(d, s.h, s.radius, s.ratio));
    }
    const double grown = std::min(g.size + g.rate * std::abs(x.norm() - 0.5), g.far);
    below += ref <= g.size;
    ref = std::min(ref, grown);
    const int calls = distance_calls;
    CHECK(h(x) == ref);                                 // the same bits
    if (distance_calls == calls) CHECK(ref <= g.size);  // skipped only where it cannot matter
  }
  CHECK(below > 0);  // the skip was exercised
  CHECK(distance_calls < 2000);
}

TEST_CASE("spacing: line sources beyond their segment's ball are skipped without changing a bit",
          "[surface][spacing]") {
  // The respacing of invalid tets adds a line source per CAD-edge chord (hundreds on ONERA),
  // and h(x) is evaluated everywhere: a source is skipped where its segment's ball is farther
  // than the distance at which it reaches the running minimum. Against every source in full:
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1), pos(0.02, 0.5);
  std::vector<surface::LineSource> lines;
  surface::Spacing h(1.0);
  for (int i = 0; i < 300; ++i) {
    const Vec3 a(u(rng), u(rng), u(rng));
    const surface::LineSource s{a, a + 0.3 * Vec3(u(rng), u(rng), u(rng)), pos(rng), pos(rng),
                                i % 7 == 0 ? 1.0 : 1 + 3 * pos(rng)};
    lines.push_back(s);
    h.add(s);
  }
  int lowered = 0;
  for (int k = 0; k < 3000; ++k) {
    const Vec3 x(1.5 * u(rng), 1.5 * u(rng), 1.5 * u(rng));
    double ref = 1.0;
    for (const auto& s : lines) {
      const Vec3 ab = s.b - s.a;
      const double t = std::clamp((x - s.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      const double d = (x - (s.a + t * ab)).norm();
      ref = std::min(ref, source_size(d, s.h, s.radius, s.ratio));
    }
    lowered += ref < 1.0;
    CHECK(h(x) == ref);  // the same bits
  }
  CHECK(lowered > 1000);
}

TEST_CASE("spacing: the source grid gives the same bits as every source, however it was built",
          "[surface][spacing]") {
  // The respacing passes add hundreds of sources around a body; h(x) visits only a grid cell's
  // candidates. Sources clustered on a shell (so the grid leaves most out), added one by one
  // (some not yet indexed), in batches, then the background raised (as a farfield does):
  // against every source in full, at points inside the grid and far outside it.
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(-1, 1), pos(0.01, 0.2);
  std::vector<surface::PointSource> points;
  std::vector<surface::LineSource> lines;
  surface::Spacing h(1.0);
  auto on_shell = [&] { return Vec3(u(rng), u(rng), u(rng)).normalized(); };
  auto reference = [&](const Vec3& x, double background) {
    double ref = background;
    for (const auto& s : points)
      ref = std::min(ref, source_size((x - s.centre).norm(), s.h, s.radius, s.ratio));
    for (const auto& s : lines) {
      const Vec3 ab = s.b - s.a;
      const double t = std::clamp((x - s.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      ref = std::min(ref, source_size((x - (s.a + t * ab)).norm(), s.h, s.radius, s.ratio));
    }
    return ref;
  };
  auto check_all = [&](double background) {
    int lowered = 0;
    for (int k = 0; k < 1500; ++k) {
      const double scale = k % 4 == 0 ? 40 : 1.3;
      const Vec3 x = scale * Vec3(u(rng), u(rng), u(rng));
      const double ref = reference(x, background);
      lowered += ref < background;
      INFO(x.transpose() << " after " << points.size() << " points, " << lines.size() << " lines");
      CHECK(h(x) == ref);
    }
    CHECK(lowered > 500);
  };
  for (int i = 0; i < 150; ++i) {  // one by one
    const surface::PointSource s{on_shell(), pos(rng), pos(rng),
                                 i % 9 == 0 ? 1.0 : 1 + 3 * pos(rng)};
    points.push_back(s);
    h.add(s);
  }
  check_all(1.0);
  std::vector<surface::PointSource> batch;
  std::vector<surface::LineSource> chords;
  for (int i = 0; i < 200; ++i) {
    batch.push_back({on_shell(), pos(rng), pos(rng), 1 + 2 * pos(rng)});
    const Vec3 a = on_shell();
    chords.push_back({a, a + 0.2 * Vec3(u(rng), u(rng), u(rng)), pos(rng), pos(rng),
                      i % 11 == 0 ? 1.0 : 1 + 2 * pos(rng)});
  }
  h.add(batch, chords);
  points.insert(points.end(), batch.begin(), batch.end());
  lines.insert(lines.end(), chords.begin(), chords.end());
  for (int i = 0; i < 20; ++i) {  // a tail the grid does not hold yet
    const surface::LineSource s{on_shell(), on_shell(), pos(rng), pos(rng), 1.5};
    lines.push_back(s);
    h.add(s);
  }
  check_all(1.0);
  h.set_background(30.0);
  check_all(30.0);
}

TEST_CASE("distance field: the capped query, and h(x) through it, are the same bits",
          "[surface][spacing]") {
  // within(x, cap) searches only nodes nearer than cap; h(x) asks it for the distance below which
  // the farfield growth can lower h (surface::Growth::distance_within). Both must match the
  // whole search: the distance below the cap, and h everywhere, bit for bit.
  const cad::Model m = cad::load_model("builtin:plate-cylinders");
  const cad::DistanceField d(m, 0.1);
  surface::Growth g;
  g.size = 0.2;
  g.rate = 0.2;
  g.far = 2.0;
  g.distance = [&](const Vec3& x) { return d(x); };
  surface::Spacing whole(3.0);
  whole.add(surface::PointSource{m.bbox().centre(), 0.1, 0.5, 3});
  surface::Spacing capped = whole;
  whole.set_growth(g);
  g.distance_within = [&](const Vec3& x, double cap) { return d.within(x, cap); };
  capped.set_growth(g);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  int below = 0, beyond = 0;
  for (int i = 0; i < 4000; ++i) {
    const double scale = i % 3 == 0 ? 1.5 : i % 3 == 1 ? 10 : 60;
    const Vec3 x = m.bbox().centre() + scale * Vec3(u(rng), u(rng), u(rng));
    const double cap = 0.5 + 4 * (u(rng) + 1);
    const double full = d(x), part = d.within(x, cap);
    INFO(x.transpose() << " cap " << cap);
    if (full < cap) {
      CHECK(part == full);
      ++below;
    } else {
      CHECK(part == cap);
      ++beyond;
    }
    CHECK(capped(x) == whole(x));
  }
  CHECK(below > 100);
  CHECK(beyond > 100);
}
