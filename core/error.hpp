// nefem — typed errors shared by every stage.
//
// The library never exits and never prints to stdout. It throws nefem::Error, whose kind maps
// one-to-one onto the command line's exit codes (DESIGN.md §7):
//   BadUsage -> 2, BadInput -> 3, MeshingFailure -> 4, Internal -> 1,
//   Cancelled -> 130 (the shell's code for SIGINT: the user stopped the run; core/cancel.hpp).
// A message names the file, the entity and the remedy, on one line.
#pragma once

#include <stdexcept>
#include <string>

namespace nefem {

enum class ErrorKind { BadUsage, BadInput, MeshingFailure, Internal, Cancelled };

class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  ErrorKind kind() const noexcept { return kind_; }

 private:
  ErrorKind kind_;
};

/// Exit code of the command line for an error kind.
constexpr int exit_code(ErrorKind kind) noexcept {
  switch (kind) {
    case ErrorKind::BadUsage: return 2;
    case ErrorKind::BadInput: return 3;
    case ErrorKind::MeshingFailure: return 4;
    case ErrorKind::Internal: return 1;
    case ErrorKind::Cancelled: return 130;
  }
  return 1;
}

[[noreturn]] inline void throw_bad_input(const std::string& msg) {
  throw Error(ErrorKind::BadInput, msg);
}
[[noreturn]] inline void throw_bad_usage(const std::string& msg) {
  throw Error(ErrorKind::BadUsage, msg);
}

}  // namespace nefem
