#include "mesh/surface/child_process.hpp"

#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <exception>

#include "core/error.hpp"

namespace nefem::surface {
namespace {

// The child's reply: one tag byte, an 8-byte length, the payload. A reply that is cut short
// (the child died while writing) is no reply.
enum class Tag : char { Result = 'R', Error = 'E', Terminate = 'T', Other = 'X' };

bool write_all(int fd, const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

void reply(int fd, Tag tag, const std::string& payload) {
  const char t = static_cast<char>(tag);
  const std::uint64_t n = payload.size();
  write_all(fd, &t, 1);
  write_all(fd, reinterpret_cast<const char*>(&n), sizeof n);
  write_all(fd, payload.data(), payload.size());
}

// The child's end of the pipe, for its terminate handler (which takes no arguments). Set in the
// child process only, right after the fork, and read only there: the parent never sees it set.
int& child_reply_fd() {
  static int fd = -1;
  return fd;
}

[[noreturn]] void on_terminate() {
  std::string what = "std::terminate without an active exception";
  if (const std::exception_ptr e = std::current_exception()) {
    try {
      std::rethrow_exception(e);
    } catch (const std::string& s) {
      what = "uncaught std::string exception \"" + s + "\"";
    } catch (const char* s) {
      what = std::string("uncaught exception \"") + s + "\"";
    } catch (const std::exception& x) {
      what = std::string("uncaught exception \"") + x.what() + "\"";
    } catch (...) {
      what = "uncaught exception of an unknown type";
    }
  }
  reply(child_reply_fd(), Tag::Terminate, what);
  ::_exit(125);
}

std::string first_line(std::string s) {
  const auto nl = s.find('\n');
  if (nl != std::string::npos) s.resize(nl);
  return s;
}

}  // namespace

std::string run_in_child(const std::function<std::string()>& work, const std::string& stage) {
  int fds[2];
  if (::pipe(fds) != 0)
    throw Error(ErrorKind::Internal,
                stage + ": no pipe for the child process (" + std::strerror(errno) + ")");
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int err = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    throw Error(ErrorKind::Internal, stage + ": cannot start a child process (" +
                                         std::strerror(err) + "); free memory or processes");
  }
  if (pid == 0) {  // the child: do the work, reply, and leave without running the parent's exit
    ::close(fds[0]);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive the parent
    child_reply_fd() = fds[1];
    std::set_terminate(on_terminate);
    try {
      reply(fds[1], Tag::Result, work());
    } catch (const Error& e) {
      reply(fds[1], Tag::Error,
            std::string(1, static_cast<char>(exit_code(e.kind()))) + first_line(e.what()));
    } catch (const std::exception& e) {
      reply(fds[1], Tag::Other, first_line(e.what()));
    } catch (const std::string& s) {
      reply(fds[1], Tag::Other, first_line(s));
    } catch (...) {
      reply(fds[1], Tag::Other, "an exception of an unknown type");
    }
    ::_exit(0);
  }
  ::close(fds[1]);
  std::string bytes;
  char buf[1 << 16];
  for (;;) {
    const ssize_t r = ::read(fds[0], buf, sizeof buf);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) break;
    bytes.append(buf, static_cast<std::size_t>(r));
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  // A complete reply?
  std::uint64_t n = 0;
  const bool complete =
      bytes.size() >= 1 + sizeof n &&
      (std::memcpy(&n, bytes.data() + 1, sizeof n), bytes.size() == 1 + sizeof n + n);
  const Tag tag = complete ? static_cast<Tag>(bytes[0]) : Tag::Other;
  std::string payload = complete ? bytes.substr(1 + sizeof n) : std::string();
  if (complete && tag == Tag::Terminate)
    throw Error(ErrorKind::MeshingFailure,
                stage + " crashed (" + payload +
                    "; contained in a child process); try another --size, or report the model");
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* name = sigabbrev_np(sig);
    throw Error(ErrorKind::MeshingFailure,
                stage + " crashed (signal SIG" + (name ? name : std::to_string(sig)) +
                    ", contained in a child process); try another --size, or report the model");
  }
  if (!complete || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw Error(ErrorKind::MeshingFailure,
                stage + " ended without a result (exit status " +
                    std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
                    ", contained in a child process); try another --size, or report the model");
  switch (tag) {
    case Tag::Result:
      return payload;
    case Tag::Error: {
      const int code = payload.empty() ? 1 : payload[0];
      const ErrorKind kind = code == 2   ? ErrorKind::BadUsage
                             : code == 3 ? ErrorKind::BadInput
                             : code == 4 ? ErrorKind::MeshingFailure
                                         : ErrorKind::Internal;
      throw Error(kind, payload.substr(payload.empty() ? 0 : 1));
    }
    default:
      throw Error(ErrorKind::Internal, stage + ": " + payload);
  }
}

}  // namespace nefem::surface
