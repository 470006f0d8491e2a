// nefem CLI: shared pieces of the subcommands — progress on stderr, timers, model loading.
#pragma once

#include <chrono>
#include <optional>
#include <string>

#include "core/cancel.hpp"
#include "mesh/cad/model.hpp"

namespace nefem::app {

/// Progress lines on stderr ("[nefem] stage: message (1.23 s)"); silent with --quiet.
class Progress {
 public:
  explicit Progress(bool quiet = false) : quiet_(quiet) {}
  void say(const std::string& stage, const std::string& message) const;
  /// Seconds since the last call (or construction).
  double lap();

 private:
  bool quiet_;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

/// The body and, with a farfield, the flow domain around it (`domain` is then set).
struct LoadedModel {
  cad::Model body;
  std::optional<cad::Model> domain;
  const cad::Model& model() const { return domain ? *domain : body; }
};

/// Installs the SIGINT and SIGTERM handlers: the first signal only sets the flag that
/// cancel_token() reads (long stages stop at their next check, remove their temporaries and
/// the command exits 130); a second one stops the process at once (the default action).
void install_signal_handlers();
/// The token of the process's interruption flag.
CancelToken cancel_token();

LoadedModel load(const std::string& spec, const std::string& farfield, const cad::LoadOptions& options = {});

}  // namespace nefem::app
