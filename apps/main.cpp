// nefem — the command line (DESIGN.md §7). Exit codes: 0 ok, 2 bad usage, 3 bad input,
// 4 meshing or validity failure, 1 internal error. With --json, stdout holds one JSON object.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "apps/commands.hpp"
#include "apps/common.hpp"
#include "core/error.hpp"

int main(int argc, char** argv) {
  nefem::app::install_signal_handlers();  // first: a signal from now on is a clean stop
  CLI::App app{"nefem: NURBS-enhanced finite element meshing (version " NEFEM_VERSION ")"};
  app.require_subcommand(1);
  app.set_version_flag("--version", NEFEM_VERSION);
  nefem::app::Commands cmds;
  nefem::app::register_info(app, cmds);
  nefem::app::register_mesh(app, cmds);
  nefem::app::register_verify(app, cmds);
  nefem::app::register_solve(app, cmds);
  nefem::app::register_study(app, cmds);
  nefem::app::register_render(app, cmds);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  try {
    return cmds.run();
  } catch (const nefem::Error& e) {
    std::cerr << (e.kind() == nefem::ErrorKind::Cancelled ? "nefem: " : "nefem: error: ")
              << e.what() << "\n";
    return nefem::exit_code(e.kind());
  } catch (const std::exception& e) {
    std::cerr << "nefem: internal error: " << e.what() << "\n";
    return 1;
  } catch (const std::string& e) {  // some third-party code throws strings
    std::cerr << "nefem: internal error: " << e << "\n";
    return 1;
  } catch (...) {
    std::cerr
        << "nefem: internal error: an unknown exception; please report it with the command line\n";
    return 1;
  }
}
