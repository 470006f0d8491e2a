#include "apps/common.hpp"

#include <csignal>
#include <cstdio>

namespace nefem::app {
namespace {

// The only process-wide state of the command line: written by the signal handler alone.
std::atomic<bool> g_interrupted{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the handler needs a lock-free flag");

extern "C" void on_signal(int) {
  g_interrupted.store(true);
}

}  // namespace

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND | SA_RESTART;  // a second signal: the default action
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

CancelToken cancel_token() {
  return CancelToken(&g_interrupted);
}

void Progress::say(const std::string& stage, const std::string& message) const {
  if (!quiet_) std::fprintf(stderr, "[nefem] %-10s %s\n", (stage + ":").c_str(), message.c_str());
}

double Progress::lap() {
  const auto now = std::chrono::steady_clock::now();
  const double s = std::chrono::duration<double>(now - last_).count();
  last_ = now;
  return s;
}

LoadedModel load(const std::string& spec, const std::string& farfield, const cad::LoadOptions& options) {
  std::optional<cad::FarfieldSpec> ff;
  if (!farfield.empty()) ff = cad::parse_farfield(farfield);  // usage errors before any work
  LoadedModel lm{cad::load_model(spec, options), std::nullopt};
  if (ff) lm.domain = cad::make_farfield(lm.body, *ff);
  return lm;
}

}  // namespace nefem::app
