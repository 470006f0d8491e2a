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

/// Prints a JSON object on stdout (the --json contract: one object, nothing else on stdout).
void print_json(const nlohmann::json& j);

}  // namespace nefem::app
