// Test support: the kind of nefem::Error a call throws (Internal when it throws none).
#pragma once

#include <functional>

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

}  // namespace nefem::test
