// nefem study MODEL --problem poisson --degrees 1,2,3 --sizes H1,H2,H3 [--order Q] [--penalty G]
//             [--preconditioner amg|ssor] [--baselines straight,p2 | --no-baseline]
//             [--neumann F1,F2] [--neumann-side +x|-x|+y|-y|+z|-z] [--json]
// Convergence study of the manufactured Poisson problem: NEFEM (exact geometry) and the
// isoparametric baselines, straight-sided and P2, on the same Gmsh meshes
// (verification/poisson_study.hpp). Under mpirun every process meshes, each solve is
// distributed (bridge.hpp), and process 0 alone prints.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "apps/commands.hpp"
#include "apps/common.hpp"
#include "apps/poisson.hpp"
#include "mesh/io/atomic_file.hpp"
#include "mesh/io/vtk_render.hpp"
#include "verification/poisson_study.hpp"

namespace nefem::app {
namespace {

struct StudyArgs {
  std::string model, problem = "poisson", preconditioner = "amg";
  std::vector<int> degrees{1, 2, 3};
  std::vector<double> sizes;
  std::vector<std::string> baselines{"straight", "p2"};
  int order = 0;
  double penalty = 10;
  std::vector<int> neumann;
  std::string neumann_side;
  std::string plot;  // --plot F.png
  bool no_baseline = false, json = false, quiet = false;
  double max_elements = surface::MeshLimits{}.max_elements;
};

nlohmann::json rows_json(const std::vector<verification::StudyRow>& rows) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& r : rows) {
    nlohmann::json j = {{"h", r.h}, {"h_eff", r.h_eff}, {"degree", r.degree}, {"baseline", r.geometry}, {"tets", r.tets}, {"dofs", r.dofs},
                        {"l2_error", r.l2_error}, {"h1_error", r.h1_error}, {"iterations", r.iterations},
                        {"seconds", r.seconds}};
    j["rate_l2"] = r.rate_l2 ? nlohmann::json(*r.rate_l2) : nlohmann::json(nullptr);
    j["rate_h1"] = r.rate_h1 ? nlohmann::json(*r.rate_h1) : nlohmann::json(nullptr);
    a.push_back(j);
  }
  return a;
}

void print_rows(const char* title, const std::vector<verification::StudyRow>& rows) {
  std::printf("%s\n  %-9s %-3s %-6s %-8s %-8s %-12s %-7s %-12s %-7s %s\n", title, "geometry", "p",
              "h", "h_eff", "dofs", "L2 error", "rate", "H1 error", "rate", "CG");
  for (const auto& r : rows) {
    char r2[16] = "-", r1[16] = "-";
    if (r.rate_l2) std::snprintf(r2, sizeof r2, "%.2f", *r.rate_l2);
    if (r.rate_h1) std::snprintf(r1, sizeof r1, "%.2f", *r.rate_h1);
    std::printf("  %-9s %-3d %-6g %-8.4f %-8zu %-12.4e %-7s %-12.4e %-7s %d\n", r.geometry.c_str(),
                r.degree, r.h, r.h_eff, r.dofs, r.l2_error, r2, r.h1_error, r1, r.iterations);
  }
}

// The convergence plot: L2 error against h_eff on log-log axes, one colour per degree p, NEFEM
// solid and each baseline geometry in its own dashed style.
template <class Row>
void add_series(std::vector<io::PlotSeries>& out, const std::vector<Row>& rows, const std::string& name, int style,
                bool by_geometry) {
  std::vector<std::pair<int, std::string>> keys;  // (degree, geometry), in order of first row
  auto geometry = [&](const Row& r) {
    if constexpr (requires { r.geometry; })  // rows that carry their geometry
      return by_geometry ? name + " " + r.geometry : name;
    else
      return name;
  };
  for (const Row& r : rows)
    if (std::find(keys.begin(), keys.end(), std::pair{r.degree, geometry(r)}) == keys.end())
      keys.emplace_back(r.degree, geometry(r));
  std::vector<std::string> seen;
  for (const auto& [p, g] : keys) {
    if (std::find(seen.begin(), seen.end(), g) == seen.end()) seen.push_back(g);
    io::PlotSeries s;
    s.label = g + ", p = " + std::to_string(p);
    s.colour = io::palette(p - 1);
    s.style = static_cast<io::LineStyle>(std::min<int>(style + static_cast<int>(std::find(seen.begin(), seen.end(), g) - seen.begin()), 3));
    for (const Row& r : rows)
      if (r.degree == p && geometry(r) == g) s.x.push_back(r.h_eff), s.y.push_back(r.l2_error);
    out.push_back(std::move(s));
  }
}

void write_plot(const StudyArgs& a, const verification::StudyReport& r) {
  io::Plot plot;
  plot.title = "Poisson on " + a.model + ": L2 error";
  plot.x_label = "h_eff = (volume / tets)^(1/3)";
  plot.y_label = "L2 error";
  add_series(plot.series, r.rows, "NEFEM", 0, false);
  add_series(plot.series, r.baseline_rows, "baseline", 1, true);
  io::write_plot_png(plot, a.plot);
}

int run_study(const StudyArgs& a) {
  const bool root = call_bridge([] { return bridge::mpi_processes(); }).rank == 0;
  Progress progress(a.quiet || !root);
  check_problem(a.problem);
  verification::StudyOptions so;
  so.sizes = a.sizes;
  so.degrees = a.degrees;
  so.order = a.order;
  so.baselines.clear();
  if (!a.no_baseline)
    for (const std::string& b : a.baselines) {
      const bridge::Geometry g = parse_geometry(b);
      if (g == bridge::Geometry::Nefem)
        throw_bad_usage("--baselines: expected straight and/or p2, got nefem");
      so.baselines.push_back(g);
    }
  so.penalty = a.penalty;
  so.preconditioner = parse_preconditioner(a.preconditioner);
  so.neumann_faces = a.neumann;
  so.neumann_side = a.neumann_side;
  so.limits.max_elements = a.max_elements;
  so.cancel = cancel_token();
  if (!(a.max_elements >= 1)) throw_bad_usage("--max-elements must be at least 1 (default 5e7)");
  if (!a.plot.empty()) io::check_output_path(a.plot);
  if (a.order < 0) throw_bad_usage("--order must be >= 1 (0: 2p + 2)");
  if (!(a.penalty > 0)) throw_bad_usage("--penalty must be > 0");
  if (a.sizes.empty()) throw_bad_usage("study: give --sizes H1,H2,...");
  const LoadedModel lm = load(a.model, "");
  const verification::PoissonSolver solver = [](const bridge::Mesh& m, const bridge::PoissonProblem& p,
                                                const bridge::SolveOptions& o) {
    return call_bridge([&] { return bridge::solve_poisson(m, p, o); });
  };
  const verification::StudyReport r = verification::poisson_study(
      lm.model(), so, solver, [&](const std::string& s) { progress.say("study", s); });
  nlohmann::json j;
  j["model"] = a.model;
  j["problem"] = a.problem;
  j["solution"] = r.solution;
  j["order"] = a.order > 0 ? nlohmann::json(a.order) : nlohmann::json("2p+2");
  j["penalty"] = a.penalty;
  j["preconditioner"] = a.preconditioner;
  j["neumann_faces"] = a.neumann;
  j["neumann_side"] = a.neumann_side;
  j["rate_against"] = "h_eff = (volume / tets)^(1/3)";
  j["rows"] = rows_json(r.rows);
  j["baseline_rows"] = rows_json(r.baseline_rows);
  j["baselines"] = nlohmann::json::object();
  for (bridge::Geometry g : so.baselines)
    j["baselines"][bridge::to_string(g)] =
        g == bridge::Geometry::Straight
            ? "straight tets: QGaussSimplex, straight faces and normals, "
              "Nitsche data u(closest boundary point)"
            : "P2 isoparametric: MappingFEField of FE_SimplexP<3>(2), boundary edge nodes on the "
              "B-rep, QGaussSimplex, P2 face normals, Nitsche data u(closest boundary point)";
  nlohmann::json meshes = nlohmann::json::array();
  for (const auto& m : r.meshes)
    meshes.push_back({{"h", m.h}, {"h_eff", m.h_eff}, {"nodes", m.nodes}, {"tets", m.tets}, {"curved_tets", m.curved_tets},
                      {"boundary_faces", m.boundary_faces}, {"refined_tets", m.refined_tets}, {"seconds", m.seconds}});
  j["meshes"] = meshes;
  j["dealii"] = bridge::dealii_version();
  j["seconds"] = r.seconds;
  if (!root) return 0;  // under mpirun process 0 alone writes and prints
  if (!a.plot.empty()) {
    write_plot(a, r);
    j["plot"] = a.plot;
    progress.say("study", "convergence plot -> " + a.plot);
  }
  if (a.json) {
    print_json(j);
  } else {
    std::printf("%s: Poisson, %s\n", a.model.c_str(), r.solution.c_str());
    print_rows("NEFEM (exact geometry)", r.rows);
    if (!r.baseline_rows.empty()) print_rows("isoparametric baselines", r.baseline_rows);
    std::printf("  total %.1f s\n", r.seconds);
  }
  return 0;
}

}  // namespace

void register_study(CLI::App& app, Commands& cmds) {
  auto a = std::make_shared<StudyArgs>();
  CLI::App* sub = app.add_subcommand(
      "study", "convergence study: NEFEM and the straight and P2 baselines (deal.II)");
  sub->add_option("model", a->model, "CAD file or builtin:NAME")->required();
  sub->add_option("--problem", a->problem, "poisson (default)");
  sub->add_option("--degrees", a->degrees, "FE degrees, e.g. 1,2,3 (default)")->delimiter(',');
  sub->add_option("--sizes", a->sizes, "mesh sizes H, e.g. 0.5,0.35,0.25")->delimiter(',')->required();
  sub->add_option("--order", a->order, "quadrature order (default 2p + 2)");
  sub->add_option("--penalty", a->penalty, "Nitsche penalty gamma (default 10)");
  sub->add_option("--preconditioner", a->preconditioner, "amg (default) or ssor");
  sub->add_option("--neumann", a->neumann, "CAD faces with Neumann data")->delimiter(',');
  sub->add_option("--neumann-side", a->neumann_side,
                  "Neumann data also on one side of the model's centre: +x, -x, +y, -y, +z, -z");
  sub->add_option("--baselines", a->baselines, "baselines: straight and/or p2 (default both)")
      ->delimiter(',');
  sub->add_flag("--no-baseline", a->no_baseline, "skip the baselines");
  sub->add_option("--plot", a->plot, "write the convergence plot (L2 error against h, log-log) as PNG");
  sub->add_option("--max-elements", a->max_elements,
                  "refuse a size whose mesh has more tets than this (estimated from the size "
                  "before meshing, counted after); exit 2 (bad usage: change --sizes or raise "
                  "the limit; default 5e7)");
  sub->add_flag("--json", a->json, "print one JSON object on stdout");
  sub->add_flag("--quiet", a->quiet, "no progress on stderr");
  sub->callback([a, &cmds] { cmds.run = [a] { return run_study(*a); }; });
}

}  // namespace nefem::app
