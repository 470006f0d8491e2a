// mesh/surface: Gmsh runs in a child process (child_process.hpp), so that its std::string thrown
// out of an OpenMP region (std::terminate, which no catch stops) is a MeshingFailure that names
// the stage instead of the end of nefem. What the robustness sweep caught: Gmsh 4.8 on
// builtin:blunt-wing, --method standard (docs/ROBUSTNESS.md).
#include <catch2/catch.hpp>

#include <csignal>
#include <string>

#include "core/error.hpp"
#include "mesh/surface/child_process.hpp"

using namespace nefem;
using Catch::Matchers::Contains;

namespace {

[[noreturn]] void throw_string(const std::string& s) {
  throw s;
}

// What Gmsh's OpenMP regions amount to: a region that must not throw, whose body throws a string.
void must_not_throw(const std::string& s) noexcept {
  throw_string(s);
}

std::string message_of(const std::function<void()>& f, ErrorKind& kind) {
  try {
    f();
  } catch (const Error& e) {
    kind = e.kind();
    return e.what();
  }
  kind = ErrorKind::Internal;
  return "nothing thrown";
}

}  // namespace

TEST_CASE("child process: the work's bytes come back, binary and large", "[surface][child]") {
  std::string big(3 << 20, '\0');  // past any pipe buffer
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>(i * 7919 % 251);
  const std::string got = surface::run_in_child([&] { return big; }, "test stage");
  CHECK(got == big);
  CHECK(surface::run_in_child([] { return std::string(); }, "test stage").empty());
}

TEST_CASE("child process: a nefem::Error keeps its kind and message", "[surface][child]") {
  ErrorKind kind{};
  const std::string msg = message_of(
      [] {
        surface::run_in_child(
            []() -> std::string { throw Error(ErrorKind::BadInput, "m.step: face 3: bad"); },
            "test stage");
      },
      kind);
  CHECK(kind == ErrorKind::BadInput);
  CHECK(msg == "m.step: face 3: bad");
}

TEST_CASE("child process: a std::string out of a must-not-throw region is a MeshingFailure",
          "[surface][child]") {
  ErrorKind kind{};
  const std::string msg = message_of(
      [] {
        surface::run_in_child(
            []() -> std::string {
              must_not_throw("Gmsh: no tetrahedra in volume 1");
              return "unreachable";
            },
            "wing.igs: Gmsh volume meshing (dim 3)");
      },
      kind);
  CHECK(kind == ErrorKind::MeshingFailure);
  CHECK_THAT(msg, Contains("wing.igs: Gmsh volume meshing (dim 3) crashed") &&
                      Contains("no tetrahedra in volume 1") && Contains("child process"));
  // The caller is untouched: the next run works.
  CHECK(surface::run_in_child([] { return std::string("ok"); }, "test stage") == "ok");
}

TEST_CASE("child process: a signal is a MeshingFailure naming it", "[surface][child]") {
  ErrorKind kind{};
  const std::string msg = message_of(
      [] {
        surface::run_in_child(
            []() -> std::string {
              // SIGKILL: no handler can take it (a sanitizer's or Catch's would take SIGSEGV in
              // the child and exit instead), so this is the path of any fatal signal.
              std::raise(SIGKILL);
              return "unreachable";
            },
            "test stage");
      },
      kind);
  CHECK(kind == ErrorKind::MeshingFailure);
  CHECK_THAT(msg, Contains("test stage crashed (signal SIGKILL"));
}
