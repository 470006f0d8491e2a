// Gmsh 4.1 ASCII export. Layout: the header comment of msh.hpp and docs/FORMAT.md ("Exports").
#include "mesh/io/msh.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string_view>
#include <utility>
#include <vector>

namespace nefem::io {
namespace {

/// Buffered text output into an AtomicFile (atomic_file.hpp), committed by commit().
class AtomicText {
 public:
  explicit AtomicText(const std::string& path) : file_(path) {
    file_.open();
    buf_.reserve(kChunk + 256);
  }
  AtomicText& operator<<(std::string_view s) {
    buf_.append(s);
    if (buf_.size() >= kChunk) flush();
    return *this;
  }
  AtomicText& operator<<(char c) { return *this << std::string_view(&c, 1); }
  AtomicText& operator<<(long long v) { return num(v); }
  AtomicText& operator<<(int v) { return num(static_cast<long long>(v)); }
  AtomicText& operator<<(size_t v) { return num(static_cast<long long>(v)); }
  /// Shortest text that reads back to the same double.
  AtomicText& operator<<(double v) {
    std::array<char, 32> b;
    const auto r = std::to_chars(b.data(), b.data() + b.size(), v);
    return *this << std::string_view(b.data(), static_cast<size_t>(r.ptr - b.data()));
  }
  /// The complete file, still under its temporary name.
  AtomicFile finish() {
    flush();
    return std::move(file_);
  }

 private:
  static constexpr size_t kChunk = size_t(1) << 20;
  template <class I>
  AtomicText& num(I v) {
    std::array<char, 24> b;
    const auto r = std::to_chars(b.data(), b.data() + b.size(), v);
    return *this << std::string_view(b.data(), static_cast<size_t>(r.ptr - b.data()));
  }
  void flush() {
    file_.write(buf_);
    buf_.clear();
  }

  AtomicFile file_;
  std::string buf_;
};

struct Box {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = Vec3::Constant(-std::numeric_limits<double>::infinity());
  bool empty() const { return lo[0] > hi[0]; }
  void add(const Vec3& x) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
};

void put_box(AtomicText& out, const Box& b) {
  const Vec3 lo = b.empty() ? Vec3::Zero() : b.lo, hi = b.empty() ? Vec3::Zero() : b.hi;
  out << ' ' << lo[0] << ' ' << lo[1] << ' ' << lo[2] << ' ' << hi[0] << ' ' << hi[1] << ' ' << hi[2];
}

}  // namespace

AtomicFile stage_msh(const NefemFile& f, const std::string& path) {
  validate(f, path, ErrorKind::Internal);
  const surface::BoundaryMesh& b = f.mesh.boundary;
  const size_t N = b.nodes.size(), T = f.mesh.tets.size(), F = b.faces.size();

  // Boundary faces by CAD face (that of the first cell), in face order within each.
  int n_faces = f.brep_counts.faces;
  for (const surface::BoundaryFace& bf : b.faces) n_faces = std::max(n_faces, bf.cells.front().face + 1);
  std::vector<std::vector<size_t>> by_face(static_cast<size_t>(n_faces));
  std::vector<Box> face_box(static_cast<size_t>(n_faces));
  for (size_t j = 0; j < F; ++j) {
    const int cf = b.faces[j].cells.front().face;
    by_face[cf].push_back(j);
    for (int n : b.faces[j].nodes) face_box[cf].add(b.nodes[n]);
  }
  // The volume entity carries the tets and the nodes; a mesh without tets puts its nodes on
  // surface 1 (or, with no CAD face at all, still on an empty volume).
  const bool volume = T > 0 || n_faces == 0;
  Box all;
  for (const Vec3& x : b.nodes) all.add(x);

  AtomicText out(path);
  out << "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n";

  out << "$PhysicalNames\n" << static_cast<long long>(n_faces + (volume ? 1 : 0)) << '\n';
  for (int i = 0; i < n_faces; ++i) out << "2 " << i + 1 << " \"cad_face_" << i << "\"\n";
  if (volume) out << "3 1 \"domain\"\n";
  out << "$EndPhysicalNames\n";

  out << "$Entities\n0 0 " << n_faces << ' ' << (volume ? 1 : 0) << '\n';
  for (int i = 0; i < n_faces; ++i) {
    out << i + 1;
    put_box(out, face_box[i]);
    out << " 1 " << i + 1 << " 0\n";
  }
  if (volume) {
    out << 1;
    put_box(out, all);
    out << " 1 1 " << n_faces;
    for (int i = 0; i < n_faces; ++i) out << ' ' << i + 1;
    out << '\n';
  }
  out << "$EndEntities\n";

  out << "$Nodes\n" << (N > 0 ? 1 : 0) << ' ' << N << ' ' << (N > 0 ? 1 : 0) << ' ' << N << '\n';
  if (N > 0) {
    out << (volume ? "3 1 0 " : "2 1 0 ") << N << '\n';
    for (size_t i = 0; i < N; ++i) out << i + 1 << '\n';
    for (const Vec3& x : b.nodes) out << x[0] << ' ' << x[1] << ' ' << x[2] << '\n';
  }
  out << "$EndNodes\n";

  size_t blocks = T > 0 ? 1 : 0;
  for (const auto& faces : by_face) blocks += faces.empty() ? 0 : 1;
  out << "$Elements\n" << blocks << ' ' << T + F << ' ' << (T + F > 0 ? 1 : 0) << ' ' << T + F << '\n';
  if (T > 0) {
    out << "3 1 4 " << T << '\n';
    for (size_t t = 0; t < T; ++t) {
      const auto& v = f.mesh.tets[t];
      out << t + 1 << ' ' << v[0] + 1 << ' ' << v[1] + 1 << ' ' << v[2] + 1 << ' ' << v[3] + 1 << '\n';
    }
  }
  for (int i = 0; i < n_faces; ++i) {
    if (by_face[i].empty()) continue;
    out << "2 " << i + 1 << " 2 " << by_face[i].size() << '\n';
    for (size_t j : by_face[i]) {
      const auto& v = b.faces[j].nodes;
      out << T + j + 1 << ' ' << v[0] + 1 << ' ' << v[1] + 1 << ' ' << v[2] + 1 << '\n';
    }
  }
  out << "$EndElements\n";
  return out.finish();
}

void write_msh(const NefemFile& f, const std::string& path) {
  stage_msh(f, path).commit();
}

}  // namespace nefem::io
