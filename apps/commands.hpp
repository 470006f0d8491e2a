// nefem CLI: each subcommand registers its options and a runner.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <nlohmann/json.hpp>
#include <string>

namespace nefem::app {

struct Commands {
  std::function<int()> run;  ///< set by the subcommand that was parsed
};

void register_info(CLI::App& app, Commands& cmds);
void register_mesh(CLI::App& app, Commands& cmds);
void register_verify(CLI::App& app, Commands& cmds);
void register_solve(CLI::App& app, Commands& cmds);
void register_study(CLI::App& app, Commands& cmds);
void register_render(CLI::App& app, Commands& cmds);

/// --threads N, the element rules' workers (0 to 256; 0, the default: one per core); `same`
/// says what comes out the same for any count.
inline CLI::Option* add_threads_option(CLI::App* sub, int& threads, const std::string& same) {
  return sub
      ->add_option("--threads", threads,
                   "workers that build the element rules (default 0: one per core); " + same)
      ->check(CLI::Range(0, 256));
}

/// Prints a JSON object on stdout (the --json contract: one object, nothing else on stdout).
void print_json(const nlohmann::json& j);

}  // namespace nefem::app
