// Fuzz harness support: the input as a file, and the line between an expected error and a finding.
//
// nefem's readers take a path, so each input is written to a temporary file of this process
// (its pid in the name: libFuzzer's -fork and -jobs workers never share one). An expected
// error is the typed error the reader documents: nefem::Error of kind BadInput whose message
// names the file. Anything else is a finding: another exception escapes (std::terminate, which
// libFuzzer reports as a crash), a wrong error kind or an anonymous message aborts here, and
// crashes, leaks, UB and hangs are the sanitizers' and libFuzzer's.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.hpp"

namespace nefem::fuzz {

/// Reports a finding on stderr and aborts (libFuzzer saves the input as a crash artifact).
[[noreturn]] inline void finding(const std::string& what) {
  std::fprintf(stderr, "nefem fuzz finding: %s\n", what.c_str());
  std::abort();
}

class InputFile {
 public:
  /// `stem` names the harness, `ext` is the extension the reader dispatches on (".nefem.h5").
  InputFile(const std::string& stem, const std::string& ext)
      : path_((std::filesystem::temp_directory_path() /
               ("nefem_fuzz_" + stem + "_" + std::to_string(::getpid()) + ext))
                  .string()) {}
  ~InputFile() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  /// Writes the bytes (replacing the previous input) and returns the path.
  const std::string& write(const std::uint8_t* data, std::size_t size) {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    out.close();
    if (!out) finding("cannot write the fuzz input to " + path_);
    return path_;
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// An error the reader documents: BadInput, naming the file. Anything else is a finding.
inline void expect_documented(const Error& e, const std::string& path) {
  const std::string what = e.what();
  if (e.kind() != ErrorKind::BadInput)
    finding("error of kind " + std::to_string(exit_code(e.kind())) +
            " (exit code), expected BadInput (3): " + what);
  if (what.find(path) == std::string::npos) finding("error does not name the file: " + what);
}

}  // namespace nefem::fuzz
