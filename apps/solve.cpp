// nefem solve MESH.nefem.h5 --problem poisson --degree P [--order Q] [--geometry nefem|straight|p2]
//             [--penalty G] [--preconditioner amg|ssor] [--tolerance T] [--neumann F1,F2]
//             [--neumann-side +x|-x|+y|-y|+z|-z] [--json]
// Solves the manufactured Poisson problem (verification/poisson_study.hpp) on a mesh file with
// deal.II through the bridge, and reports its errors against the exact solution. Under mpirun
// every process reads the mesh and builds its rules, the bridge distributes the solve
// (bridge.hpp), and process 0 alone prints.
#include <chrono>
#include <cstdio>
#include <memory>

#include "apps/commands.hpp"
#include "apps/common.hpp"
#include "apps/poisson.hpp"
#include "mesh/io/nefem_file.hpp"
#include "quadrature/element_rules.hpp"
#include "solver_bridge/export_mesh.hpp"
#include "verification/poisson_study.hpp"

namespace nefem::app {
namespace {

struct SolveArgs {
  std::string mesh, problem = "poisson", geometry = "nefem", preconditioner = "amg";
  int degree = 1, order = 0;
  int threads = 0;  // --threads: the element rules' workers (0: one per core)
  double penalty = 10, tolerance = 1e-14;
  std::vector<int> neumann;
  std::string neumann_side;
  bool no_projection = false, json = false, quiet = false;
};

int run_solve(const SolveArgs& a) {
  const auto start = std::chrono::steady_clock::now();
  const bridge::Processes procs = call_bridge([] { return bridge::mpi_processes(); });
  const bool root = procs.rank == 0;
  Progress progress(a.quiet || !root);
  check_problem(a.problem);
  if (a.degree < 1 || a.degree > 3) throw_bad_usage("--degree must be 1, 2 or 3");
  if (a.order < 0) throw_bad_usage("--order must be >= 1 (0: 2p + 2)");
  if (!(a.penalty > 0)) throw_bad_usage("--penalty must be > 0");
  if (!(a.tolerance > 0 && a.tolerance < 1)) throw_bad_usage("--tolerance must be in (0, 1)");
  bridge::SolveOptions so;
  so.degree = a.degree;
  so.geometry = parse_geometry(a.geometry);
  so.tolerance = a.tolerance;
  so.penalty = a.penalty;
  so.preconditioner = parse_preconditioner(a.preconditioner);
  so.project_boundary_data = !a.no_projection;
  const int order = a.order > 0 ? a.order : bridge::default_order(a.degree);

  nlohmann::json timings;
  const io::NefemFile f = io::read(a.mesh);
  const cad::Model model = io::load_model(f, a.mesh);
  timings["read"] = progress.lap();
  quad::ElementRulesOptions ropt;
  ropt.threads = a.threads;
  const quad::ElementRules rules(model, f.mesh, ropt);
  if (rules.validity().invalid_tets > 0)
    throw Error(ErrorKind::MeshingFailure,
                a.mesh + ": " + std::to_string(rules.validity().invalid_tets) +
                    " tets have no valid NEFEM decomposition; mesh again (nefem mesh)");
  const bridge::Mesh bm = bridge::export_mesh(model, f.mesh, rules, order);
  timings["rules"] = progress.lap();
  const verification::Manufactured mf = verification::Manufactured::for_model(model);
  progress.say("solve", a.mesh + ": " + std::to_string(bm.tets.size()) + " tets, P" +
                            std::to_string(a.degree) + ", " + a.geometry + " geometry, order " +
                            std::to_string(order) + ", " + std::to_string(procs.size) +
                            " MPI process" + (procs.size > 1 ? "es" : ""));
  const bridge::SolveResult r = call_bridge(
      [&] { return bridge::solve_poisson(bm, mf.problem(a.neumann, a.neumann_side), so); });
  timings["solve"] = progress.lap();
  timings["total"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  nlohmann::json j = to_json(r);
  j["mesh"] = a.mesh;
  j["problem"] = a.problem;
  j["solution"] = mf.describe();
  j["order"] = order;
  j["penalty"] = a.penalty;
  j["tolerance"] = a.tolerance;
  j["neumann_faces"] = a.neumann;
  j["neumann_side"] = a.neumann_side;
  j["volume_exact"] = bm.exact_volume;
  j["area_exact"] = bm.exact_area;
  j["dealii"] = bridge::dealii_version();
  j["timings"] = timings;
  j["seconds"] = timings["total"];
  progress.say("done", "L2 error " + std::to_string(r.l2_error) + ", " +
                           std::to_string(r.iterations) + " CG iterations");
  if (!root) return 0;
  if (a.json) {
    print_json(j);
  } else {
    std::printf("%s: Poisson, P%d, %s geometry, quadrature order %d\n", a.mesh.c_str(), a.degree,
                a.geometry.c_str(), order);
    std::printf("  %-22s %zu (%zu cells, %zu curved)\n", "dofs", r.dofs, r.cells, r.curved_cells);
    std::printf("  %-22s %.6e (relative %.3e)\n", "L2 error", r.l2_error,
                j["l2_rel_error"].get<double>());
    std::printf("  %-22s %.6e (relative %.3e)\n", "H1 seminorm error", r.h1_error,
                j["h1_rel_error"].get<double>());
    std::printf("  %-22s %d (%s, residual %.2e)\n", "CG iterations", r.iterations,
                r.preconditioner.c_str(), r.residual);
    std::printf("  %-22s %d (cells per process %zu..%zu)\n", "MPI processes", r.processes,
                r.min_owned_cells, r.max_owned_cells);
    std::printf("  %-22s %.15g (exact %.15g)\n", "volume", r.volume, bm.exact_volume);
    std::printf("  %-22s %.2f s\n", "time", timings["total"].get<double>());
  }
  return 0;
}

}  // namespace

void register_solve(CLI::App& app, Commands& cmds) {
  auto a = std::make_shared<SolveArgs>();
  CLI::App* sub =
      app.add_subcommand("solve", "solve a problem with an exact solution on a mesh (deal.II)");
  sub->add_option("mesh", a->mesh, "a .nefem.h5 file")->required();
  sub->add_option("--problem", a->problem, "poisson (default)");
  sub->add_option("--degree", a->degree, "FE_SimplexP degree 1..3 (default 1)");
  sub->add_option("--order", a->order, "quadrature order (default 2p + 2)");
  sub->add_option("--geometry", a->geometry,
                  "nefem (exact, default), straight (straight-sided baseline) or p2 (isoparametric "
                  "P2 baseline)");
  add_threads_option(sub, a->threads, "the same rules for any count");
  sub->add_option("--penalty", a->penalty, "Nitsche penalty gamma: gamma p^2 / h (default 10)");
  sub->add_option("--preconditioner", a->preconditioner, "amg (Trilinos ML, default) or ssor");
  sub->add_option("--tolerance", a->tolerance,
                  "CG tolerance relative to the right-hand side (default 1e-14)");
  sub->add_option("--neumann", a->neumann,
                  "CAD faces with Neumann data (others: Dirichlet by Nitsche)")
      ->delimiter(',');
  sub->add_option("--neumann-side", a->neumann_side,
                  "Neumann data also on one side of the model's centre: +x, -x, +y, -y, +z, -z");
  sub->add_flag("--no-projection", a->no_projection,
                "baselines: Dirichlet data u(x) on their own faces instead of u at the closest "
                "boundary point");
  sub->add_flag("--json", a->json, "print one JSON object on stdout");
  sub->add_flag("--quiet", a->quiet, "no progress on stderr");
  sub->callback([a, &cmds] { cmds.run = [a] { return run_solve(*a); }; });
}

}  // namespace nefem::app
