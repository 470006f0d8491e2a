#include "mesh/io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <utility>

#include "core/error.hpp"

namespace nefem::io {
namespace {

namespace fs = std::filesystem;

std::string directory_of(const std::string& path) {
  const fs::path d = fs::path(path).parent_path();
  return d.empty() ? std::string(".") : d.string();
}

std::string bytes_text(unsigned long long b) {
  if (b < 10 * 1024ULL) return std::to_string(b) + " bytes";
  if (b < 10 * 1024ULL * 1024) return std::to_string(b / 1024) + " KiB";
  return std::to_string(b / (1024ULL * 1024)) + " MiB";
}

/// Free bytes for an unprivileged writer on the file system of `dir`, or -1 if unknown.
long long free_bytes(const std::string& dir) {
  struct statvfs s {};
  if (::statvfs(dir.c_str(), &s) != 0) return -1;
  return static_cast<long long>(s.f_bavail) * static_cast<long long>(s.f_frsize);
}

}  // namespace

std::string write_failure_message(const std::string& path, const std::string& what, int err) {
  const std::string dir = directory_of(path);
  std::error_code ec;
  std::string reason, remedy;
  if (err == 0 && !fs::is_directory(dir, ec)) err = ENOENT;
  if (err == 0) {  // an unknown cause (HDF5 may not keep errno): look at the file system
    const long long left = free_bytes(dir);
    if (left >= 0 && left < 1024 * 1024) err = ENOSPC;
  }
  switch (err) {
    case ENOSPC:
    case EDQUOT: {
      const long long left = free_bytes(dir);
      reason = "the file system holding " + dir + " is full" +
               (left >= 0 ? " (" + bytes_text(static_cast<unsigned long long>(left)) + " free)"
                          : std::string());
      remedy = "free some space there or write elsewhere";
      break;
    }
    case EROFS:
      reason = dir + " is on a read-only file system";
      remedy = "write to a writable directory";
      break;
    case EACCES:
    case EPERM:
      reason = "permission denied in " + dir;
      remedy = "write to a directory you may write to";
      break;
    case ENOENT:
      reason = "the directory " + dir + " does not exist";
      remedy = "create it first or fix the path";
      break;
    case ENOTDIR:
      reason = "a part of " + dir + " is not a directory";
      remedy = "fix the path";
      break;
    case EISDIR:
      reason = "it is a directory";
      remedy = "give a file name";
      break;
    default:
      reason = err != 0 ? std::string(std::strerror(err)) : std::string("unknown cause");
      remedy = "check that the directory exists, is writable and has space";
  }
  return path + ": " + what + " (" + reason + "); " + remedy + "; nothing written" +
         (fs::is_regular_file(path, ec) ? ", the existing file is unchanged" : "");
}

AtomicFile::AtomicFile(std::string path)
    : path_(std::move(path)), tmp_(path_ + ".tmp." + std::to_string(::getpid())) {
  std::error_code ec;
  const fs::file_status st = fs::status(path_, ec);
  if (fs::is_directory(st)) fail("cannot write the output", EISDIR);
  if (fs::exists(st) && !fs::is_regular_file(st))
    throw Error(ErrorKind::BadUsage,
                path_ +
                    ": not a regular file (a device, a pipe or a socket): nefem writes a "
                    "temporary file beside the target and renames it; give a file path");
}

AtomicFile::AtomicFile(AtomicFile&& o) noexcept
    : path_(std::move(o.path_)),
      tmp_(std::move(o.tmp_)),
      file_(std::exchange(o.file_, nullptr)),
      owned_(std::exchange(o.owned_, false)),
      committed_(o.committed_) {}

AtomicFile::~AtomicFile() {
  if (file_) std::fclose(file_);
  if (owned_ && !committed_) {
    std::error_code ec;
    fs::remove(tmp_, ec);
  }
}

void AtomicFile::fail(const std::string& what, int err) const {
  throw Error(ErrorKind::BadUsage, write_failure_message(path_, what, err));
}

void AtomicFile::open() {
  errno = 0;
  file_ = std::fopen(tmp_.c_str(), "wb");
  if (!file_) fail("cannot create the temporary file " + tmp_, errno);
  owned_ = true;
}

void AtomicFile::write(std::string_view bytes) {
  errno = 0;
  if (!file_) fail("internal: write before open");
  if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size())
    fail("cannot write " + tmp_, errno);
}

void AtomicFile::adopt() {
  std::error_code ec;
  owned_ = fs::exists(tmp_, ec);
}

void AtomicFile::close_file(bool check) {
  if (!file_) return;
  errno = 0;
  bool ok = std::fflush(file_) == 0 && ::fsync(::fileno(file_)) == 0;
  int err = errno;
  if (std::fclose(file_) != 0 && ok) ok = false, err = errno;
  file_ = nullptr;
  if (check && !ok) fail("cannot write " + tmp_, err);
}

void AtomicFile::commit() {
  if (committed_) return;
  if (file_) {
    close_file(true);
  } else {  // written by another library: sync it before the rename makes it visible
    errno = 0;
    const int fd = ::open(tmp_.c_str(), O_RDONLY);
    if (fd < 0) fail("cannot reopen the temporary file " + tmp_, errno);
    const bool ok = ::fsync(fd) == 0;
    const int err = errno;
    ::close(fd);
    if (!ok) fail("cannot write " + tmp_, err);
  }
  errno = 0;
  if (::rename(tmp_.c_str(), path_.c_str()) != 0)
    fail("cannot move the written file into place", errno);
  committed_ = true;
}

void check_output_path(const std::string& path) {
  if (path.empty()) throw Error(ErrorKind::BadUsage, "the output path is empty; give a file name");
  const AtomicFile target(path);  // refuses a directory or a device
  const std::string probe = path + ".probe." + std::to_string(::getpid());
  errno = 0;
  const int fd = ::open(probe.c_str(), O_CREAT | O_EXCL | O_WRONLY, 0644);
  if (fd < 0) {
    const int err = errno;
    if (err != EEXIST) target.fail("cannot create a file there", err);
    return;  // a file of that name exists: the directory takes files
  }
  ::close(fd);
  ::unlink(probe.c_str());
}

}  // namespace nefem::io
