// nefem — cooperative cancellation: a long stage polls a token between its steps.
//
// The library holds no global state: the caller owns the flag (the command line sets it from
// its SIGINT/SIGTERM handler) and passes a CancelToken in the option structs. A token made
// without a flag never cancels. check() throws Error(Cancelled) naming the stage that stopped.
// Calls into Gmsh and TetGen cannot be interrupted from inside: they are checked before and
// after, so a run stops at the next boundary between stages.
#pragma once

#include <atomic>
#include <string>

#include "core/error.hpp"

namespace nefem {

class CancelToken {
 public:
  CancelToken() = default;
  explicit CancelToken(const std::atomic<bool>* flag) : flag_(flag) {}
  bool cancelled() const { return flag_ != nullptr && flag_->load(std::memory_order_relaxed); }
  /// Throws Error(Cancelled) "interrupted during <stage>; nothing written" once the flag is set.
  void check(const std::string& stage) const {
    if (cancelled())
      throw Error(ErrorKind::Cancelled, "interrupted during " + stage + "; nothing written");
  }

 private:
  const std::atomic<bool>* flag_ = nullptr;
};

}  // namespace nefem
