// mesh/io: outputs that cannot be written — a missing directory, a directory or a device in the
// way, a read-only file system, a full one — give one clear error naming the path, the reason
// and the remedy; nothing partial is left and an earlier file at that path is untouched.
// The file system cases mount a tmpfs (the tests run as root); where mounting is not allowed
// they are skipped with a warning.
#include <catch2/catch.hpp>

#include <sys/mount.h>
#include <sys/stat.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "core/error.hpp"
#include "mesh/io/atomic_file.hpp"
#include "mesh/io/msh.hpp"
#include "mesh/io/nefem_file.hpp"
#include "mesh/io/xdmf.hpp"
#include "tests/support/errors.hpp"
#include "tests/support/run_cli.hpp"
#include "tests/support/temp_dir.hpp"

using namespace nefem;
using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string usage_error(const std::function<void()>& f) {
  return test::message_of_error(ErrorKind::BadUsage, f);
}

/// A tmpfs of `size` mounted at `dir` for the test's duration.
struct Tmpfs {
  std::string dir;
  bool mounted = false;
  Tmpfs(const std::string& where, const std::string& size) : dir(where) {
    fs::create_directories(dir);
    mounted = ::mount("tmpfs", dir.c_str(), "tmpfs", 0, ("size=" + size).c_str()) == 0;
    if (!mounted)
      WARN("cannot mount a tmpfs at " << dir << " (" << std::strerror(errno) << "): skipped");
  }
  bool read_only() {
    return ::mount(nullptr, dir.c_str(), nullptr, MS_REMOUNT | MS_RDONLY, nullptr) == 0;
  }
  ~Tmpfs() {
    if (mounted) ::umount2(dir.c_str(), MNT_DETACH);
  }
};

/// A real mesh file (builtin:sphere) read back.
const io::NefemFile& sphere_file(const test::TempDir& d) {
  static const io::NefemFile f = [&] {
    const std::string h5 = d / "sphere.nefem.h5";
    const auto r = test::run_cli("mesh builtin:sphere --size 0.5 -o " + h5 + " --quiet");
    INFO(r.err);
    REQUIRE(r.code == 0);
    return io::read(h5);
  }();
  return f;
}

}  // namespace

TEST_CASE("unwritable output paths are named with their reason before anything is written",
          "[io][limits]") {
  test::TempDir d("nefem_out_fail");
  const io::NefemFile& f = sphere_file(d);
  SECTION("a missing directory") {
    const std::string p = d / "no/such/out.nefem.h5";
    const std::string e = usage_error([&] { io::check_output_path(p); });
    CHECK_THAT(e, Contains(p) && Contains("does not exist") && Contains("create it"));
    CHECK_THAT(usage_error([&] { io::write(f, p); }), Contains("does not exist"));
    CHECK_FALSE(fs::exists(d.dir / "no"));
  }
  SECTION("a directory given as the output") {
    fs::create_directory(d.dir / "taken.nefem.h5");
    const std::string p = d / "taken.nefem.h5";
    for (auto write : {+[](const io::NefemFile&x, const std::string&q) { io::write(x, q); },
                       +[](const io::NefemFile&x, const std::string&q) { io::write_msh(x, q); }})
      CHECK_THAT(usage_error([&] { write(f, p); }), Contains(p) && Contains("is a directory"));
    CHECK_THAT(usage_error([&] { io::check_output_path(p); }), Contains("give a file name"));
    CHECK(fs::is_directory(p));
  }
  SECTION("a device: /dev/full is refused, never replaced") {
    struct stat before {};
    REQUIRE(::stat("/dev/full", &before) == 0);
    CHECK_THAT(usage_error([&] { io::check_output_path("/dev/full"); }),
               Contains("not a regular file"));
    CHECK_THAT(usage_error([&] { io::write(f, "/dev/full"); }), Contains("/dev/full"));
    struct stat after {};
    REQUIRE(::stat("/dev/full", &after) == 0);
    CHECK(S_ISCHR(after.st_mode));
    CHECK(after.st_rdev == before.st_rdev);
    CHECK_FALSE(fs::exists("/dev/full.tmp." + std::to_string(::getpid())));
  }
}

TEST_CASE("a read-only file system: a clear error and the old file kept", "[io][limits]") {
  test::TempDir d("nefem_out_ro");
  const io::NefemFile& f = sphere_file(d);
  Tmpfs ro(d / "ro", "1m");
  if (!ro.mounted) return;
  const std::string p = ro.dir + "/mesh.nefem.h5";
  std::ofstream(p) << "previous";
  if (!ro.read_only()) {
    WARN("cannot remount " << ro.dir << " read-only: skipped");
    return;
  }
  CHECK_THAT(usage_error([&] { io::check_output_path(p); }), Contains("read-only") && Contains(p));
  CHECK_THAT(usage_error([&] { io::write(f, p); }), Contains("read-only"));
  CHECK_THAT(usage_error([&] { io::write_xdmf(f, p); }), Contains("read-only"));
  CHECK(slurp(p) == "previous");
  CHECK(fs::directory_iterator(ro.dir) != fs::directory_iterator());
  int files = 0;
  for (const auto& e : fs::directory_iterator(ro.dir))
    files += e.path().filename() == "mesh.nefem.h5" ? 0 : 1;
  CHECK(files == 0);
}

TEST_CASE("a full file system: every writer says so, leaves nothing and keeps the old file",
          "[io][limits]") {
  test::TempDir d("nefem_out_full");
  const io::NefemFile& f = sphere_file(d);
  io::write(f, d / "copy.nefem.h5");
  const auto h5_bytes = fs::file_size(d / "copy.nefem.h5");
  // A file system smaller than a mesh file, then filled up.
  REQUIRE(h5_bytes > 64 * 1024);
  Tmpfs full(d / "full", std::to_string(h5_bytes / 4 / 1024) + "k");
  if (!full.mounted) return;
  const std::string p = full.dir + "/mesh.nefem.h5", x = full.dir + "/mesh.xdmf",
                    m = full.dir + "/mesh.msh";
  for (const auto& q : {p, m}) std::ofstream(q) << "previous";
  {  // the rest of the space taken
    std::FILE* filler = std::fopen((full.dir + "/filler").c_str(), "wb");
    REQUIRE(filler);
    const std::string chunk(4096, 'f');
    while (std::fwrite(chunk.data(), 1, chunk.size(), filler) == chunk.size() &&
           std::fflush(filler) == 0) {
    }
    std::fclose(filler);
  }
  const auto only_old_files = [&] {
    for (const auto& e : fs::directory_iterator(full.dir)) {
      const std::string name = e.path().filename().string();
      if (name != "mesh.nefem.h5" && name != "mesh.msh" && name != "filler") return false;
    }
    return slurp(p) == "previous" && slurp(m) == "previous";
  };
  CHECK_THAT(usage_error([&] { io::write(f, p); }),
             Contains(p) && Contains("is full") && Contains("free some space"));
  CHECK(only_old_files());
  CHECK_THAT(usage_error([&] { io::write_msh(f, m); }), Contains("is full"));
  CHECK(only_old_files());
  {  // the byte writer on its own
    io::AtomicFile a(full.dir + "/big.bin");
    a.open();
    const std::string chunk(1 << 16, 'x');
    CHECK_THAT(usage_error([&] {
                 a.write(chunk);
                 a.commit();
               }),
               Contains("is full"));
  }
  CHECK(only_old_files());
  CHECK_FALSE(fs::exists(x));

  // The command line: exit 2, one line, no HDF5 error stack, nothing left.
  const auto r = test::run_cli("mesh builtin:sphere --size 0.5 -o " + p + " --quiet");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains(p) && Contains("is full"));
  CHECK_THAT(r.err, !Contains("HDF5-DIAG"));
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK(only_old_files());
}
