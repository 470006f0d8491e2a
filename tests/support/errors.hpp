// Test support: the kind of nefem::Error a call throws (Internal when it throws none).
#pragma once

#include <functional>
#include <string>

#include "core/error.hpp"

namespace nefem::test {

inline ErrorKind kind_of_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.kind();
  }
  return ErrorKind::Internal;  // nothing thrown
}

/// The message of the Error `f` throws when it is of `kind`; "" when it throws none or another
/// kind (so that a check of the message's content fails then too).
inline std::string message_of_error(ErrorKind kind, const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.kind() == kind ? e.what() : "";
  }
  return "";
}

}  // namespace nefem::test
