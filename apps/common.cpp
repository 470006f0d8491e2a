#include "apps/common.hpp"

#include <cstdio>

namespace nefem::app {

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
