// nefem — benchmark of quadrature rule construction, in quadrature points per second, against the
// raw rate of the CAD surface evaluation (S, S_u, S_v) it rests on, measured in the same run.
//
// For each model (meshed once per process: quad::curved_standard_mesh without remeshing, i.e. the
// Gmsh standard mesh with the interior edges of its invalid tets split -> ElementRules):
//   BM_RawSurfaceEval/<model>/q:Q      FaceGeometry::eval (batched, per run of points on one
//                                      face) at exactly the (u,v) of the boundary cells'
//                                      quadrature points at order Q; items = evaluations.
//   BM_FaceRules/<model>/q:Q           uncached boundary face rules (what boundary_face_rule
//                                      computes: the union of surface_rule over the face's cells)
//                                      for every boundary face; items = quadrature points.
//   BM_ElementRules/<model>/curved/q:Q compute_element_rule (uncached) for every valid curved tet.
//   BM_ElementRules/<model>/straight/q:Q  the same for the straight tets.
// The figure is raw eval rate / face-rule point rate (goal <= 2); bench/run_benchmarks.sh
// turns the JSON output into that table. Timing lives here, never in a unit test.
#include <benchmark/benchmark.h>

#include <array>
#include <cstdlib>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "mesh/cad/model.hpp"
#include "mesh/surface/standard_mesh.hpp"
#include "mesh/volume/volume_mesh.hpp"
#include "quadrature/curved_mesh.hpp"
#include "quadrature/element_rules.hpp"

using namespace nefem;

namespace {

constexpr double kMinTime = 0.2;
const std::vector<int> kFaceOrders = {4, 8, 16};
const std::vector<int> kElementOrders = {4, 8};

struct ModelSpec {
  const char* key;   // benchmark name component
  std::string spec;  // load_model argument
  double size;       // uniform Gmsh spacing H
};

std::string cad_dir() {
  if (const char* d = std::getenv("NEFEM_CAD_DIR")) return d;
  return std::string(NEFEM_SOURCE_DIR) + "/tests/data/cad";
}

const std::vector<ModelSpec>& specs() {
  static const std::vector<ModelSpec> s = {
      {"builtin_torus", "builtin:torus", 0.2},
      {"sphere_bspline", cad_dir() + "/sphere_bspline.brep", 1.4},
      {"torus_brep", cad_dir() + "/torus.brep", 80},
  };
  return s;
}

/// One meshed model with its element rules, built on first use and kept for the process.
struct Case {
  cad::Model model;
  std::unique_ptr<volume::VolumeMesh> mesh;
  std::unique_ptr<quad::ElementRules> rules;
  std::vector<int> curved, straight;  // valid tets by kind
  int cells = 0, invalid = 0;

  explicit Case(const ModelSpec& s) : model(cad::load_model(s.spec)) {
    // As `nefem mesh` makes it, but with no remeshing: invalid tets get their interior edges split.
    surface::Spacing h(s.size);
    quad::CurvedStandardMesh cm = quad::curved_standard_mesh(model, h, {}, 0);
    mesh = std::move(cm.mesh);
    rules = std::move(cm.rules);
    for (int t = 0; t < rules->num_tets(); ++t) {
      if (!rules->valid(t)) {
        ++invalid;
        continue;
      }
      (rules->kind(t) == volume::TetKind::Straight ? straight : curved).push_back(t);
    }
    for (int f = 0; f < rules->num_boundary_faces(); ++f) cells += int(rules->face_cells(f).size());
  }
};

Case& get_case(std::size_t i) {
  static std::vector<std::unique_ptr<Case>> cases(specs().size());
  if (!cases[i]) cases[i] = std::make_unique<Case>(specs()[i]);
  return *cases[i];
}

void mesh_counters(benchmark::State& state, const Case& c) {
  state.counters["boundary_faces"] = c.rules->num_boundary_faces();
  state.counters["cells"] = c.cells;
  state.counters["curved_tets"] = double(c.curved.size());
  state.counters["straight_tets"] = double(c.straight.size());
  state.counters["invalid_tets"] = c.invalid;
}

void rate_counters(benchmark::State& state, double per_iteration) {
  state.SetItemsProcessed(int64_t(per_iteration) * state.iterations());
  state.counters["points"] = per_iteration;
  state.counters["points_per_second"] =
      benchmark::Counter(per_iteration, benchmark::Counter::kIsIterationInvariantRate);
}

/// The (u,v) at which the boundary face rules of order q evaluate their surfaces, in the order
/// they do, as runs of consecutive points on one face.
struct EvalSet {
  struct Run {
    const cad::FaceGeometry* face;
    std::size_t begin, end;
  };
  std::vector<Vec2> uv;
  std::vector<Run> runs;
};

EvalSet face_rule_points(const Case& c, int order) {
  const quad::CellRules& r = c.rules->rules(order);
  EvalSet s;
  for (int f = 0; f < c.rules->num_boundary_faces(); ++f)
    for (const quad::SurfaceCell& cell : c.rules->face_cells(f)) {
      const quad::TriangleRule& ref = cell.affine() ? r.straight() : r.for_cell(cell);
      const std::size_t begin = s.uv.size();
      for (const auto& p : ref.points) s.uv.push_back(cell.map_uv(p[0], p[1]).uv);
      if (!s.runs.empty() && s.runs.back().face == cell.face_ptr() && s.runs.back().end == begin)
        s.runs.back().end = s.uv.size();
      else
        s.runs.push_back({cell.face_ptr(), begin, s.uv.size()});
    }
  return s;
}

void BM_RawSurfaceEval(benchmark::State& state, std::size_t model) {
  const Case& c = get_case(model);
  const EvalSet s = face_rule_points(c, int(state.range(0)));
  std::vector<cad::SurfacePoint> out(s.uv.size());
  for (auto _ : state) {
    for (const auto& run : s.runs)
      run.face->eval(std::span<const Vec2>(s.uv.data() + run.begin, run.end - run.begin),
                     std::span<cad::SurfacePoint>(out.data() + run.begin, run.end - run.begin));
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  mesh_counters(state, c);
  rate_counters(state, double(s.uv.size()));
}

void BM_FaceRules(benchmark::State& state, std::size_t model) {
  const Case& c = get_case(model);
  const quad::CellRules& r = c.rules->rules(int(state.range(0)));
  std::size_t points = 0;
  for (auto _ : state) {
    points = 0;
    for (int f = 0; f < c.rules->num_boundary_faces(); ++f) {
      // boundary_face_rule without its cache.
      quad::FaceRule rule;
      for (const quad::SurfaceCell& cell : c.rules->face_cells(f))
        quad::append_surface_rule(cell, r, rule);
      points += rule.size();
      benchmark::DoNotOptimize(rule.points.data());
    }
  }
  mesh_counters(state, c);
  rate_counters(state, double(points));
}

void BM_ElementRules(benchmark::State& state, std::size_t model, bool curved) {
  const Case& c = get_case(model);
  const std::vector<int>& tets = curved ? c.curved : c.straight;
  const int order = int(state.range(0));
  c.rules->rules(order);  // reference rules built outside the timing
  std::size_t points = 0;
  for (auto _ : state) {
    points = 0;
    for (int t : tets) {
      const quad::VolumeRule rule = c.rules->compute_element_rule(t, order);
      points += rule.size();
      benchmark::DoNotOptimize(rule.points.data());
    }
  }
  mesh_counters(state, c);
  rate_counters(state, double(points));
}

void register_all() {
  for (std::size_t m = 0; m < specs().size(); ++m) {
    const std::string key = specs()[m].key;
    auto* raw =
        benchmark::RegisterBenchmark(("BM_RawSurfaceEval/" + key).c_str(), BM_RawSurfaceEval, m);
    auto* face = benchmark::RegisterBenchmark(("BM_FaceRules/" + key).c_str(), BM_FaceRules, m);
    for (auto* b : {raw, face})
      for (int q : kFaceOrders) b->Arg(q);
    auto* curved = benchmark::RegisterBenchmark(("BM_ElementRules/" + key + "/curved").c_str(),
                                                BM_ElementRules, m, true);
    auto* straight = benchmark::RegisterBenchmark(("BM_ElementRules/" + key + "/straight").c_str(),
                                                  BM_ElementRules, m, false);
    for (auto* b : {curved, straight})
      for (int q : kElementOrders) b->Arg(q);
    for (auto* b : {raw, face, curved, straight})
      b->ArgName("q")->MinTime(kMinTime)->Unit(benchmark::kMillisecond);
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
