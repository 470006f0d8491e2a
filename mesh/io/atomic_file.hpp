// nefem — atomic output files: every writer of mesh/io goes through AtomicFile.
//
// A file is written under a temporary name beside its target, PATH.tmp.<pid>, and moved onto
// PATH by commit() (a rename within one directory). Until then PATH is untouched, and an
// AtomicFile destroyed before its commit (an error, an exception, a cancelled run) removes its
// temporary: a failed or interrupted write leaves neither a partial file nor a stray temporary,
// and an existing PATH keeps its old content. Several outputs of one run are staged first and
// committed together at the end (mesh/io/nefem_file.hpp: stage()).
//
// Every failure is Error(BadUsage): what the user must change is the output path (or the space
// on its file system), as for any other argument of the command line. The message names PATH,
// the reason (missing directory, a directory in the way, read-only file system, permission,
// file system full, with the bytes free) and the remedy.
#pragma once

#include <cstdio>
#include <string>
#include <string_view>

namespace nefem::io {

class AtomicFile {
 public:
  /// Refuses (Error(BadUsage)) a path that exists and is not a regular file: a directory, a
  /// device such as /dev/full, a socket. Creates nothing yet.
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(AtomicFile&& other) noexcept;
  AtomicFile& operator=(AtomicFile&&) = delete;
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::string& path() const { return path_; }
  const std::string& temporary() const { return tmp_; }

  /// Creates the temporary and opens it for write(); for writers that produce bytes.
  void open();
  /// Appends bytes to the temporary opened by open().
  void write(std::string_view bytes);
  /// For writers that create the temporary themselves (HDF5, VTK): once it exists it is this
  /// object's to remove.
  void adopt();
  /// Flushes, syncs and closes the temporary, then renames it onto path(). Nothing to do twice.
  void commit();
  bool committed() const { return committed_; }

  /// Throws Error(BadUsage) "PATH: <what> (<reason>); <remedy>; nothing written"; `err` is the
  /// errno of the failed call (0: unknown, the file system is then inspected).
  [[noreturn]] void fail(const std::string& what, int err = 0) const;

 private:
  void close_file(bool check);
  std::string path_, tmp_;
  std::FILE* file_ = nullptr;
  bool owned_ = false;  ///< the temporary exists and is ours
  bool committed_ = false;
};

/// Checks, before any work is done, that `path` can be written: it is not a directory or
/// another non-regular file, its directory exists and takes a new file (a probe file is created
/// and removed at once). Throws Error(BadUsage) as AtomicFile::fail does.
void check_output_path(const std::string& path);

/// The error of a failed write at `path`: "PATH: <what> (<reason>); <remedy>; nothing written".
std::string write_failure_message(const std::string& path, const std::string& what, int err);

}  // namespace nefem::io
