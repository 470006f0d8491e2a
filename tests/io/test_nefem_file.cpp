// mesh/io: the .nefem.h5 file — round trip, determinism, damaged files, atomic writes.
#include <catch2/catch.hpp>

#include "tests/support/temp_dir.hpp"

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "mesh/cad/model.hpp"
#include "mesh/io/nefem_file.hpp"

using namespace nefem;
using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {

struct TempDir : test::TempDir {
  TempDir() : test::TempDir("nefem_io_test") {}
};

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
void spit(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}
std::string le32(std::initializer_list<int> v) {
  std::string s;
  for (int x : v) {
    char b[4];
    std::memcpy(b, &x, 4);  // little-endian host (x86_64)
    s.append(b, 4);
  }
  return s;
}
const cad::Model& cylinder() {
  static const cad::Model m = cad::load_model("builtin:cylinder");
  return m;
}

surface::CellSideSpec straight() {
  return {};
}
surface::CellSideSpec cad_side(int edge, int use, double t0, double t1) {
  surface::CellSideSpec s;
  s.kind = surface::SideKind::CadEdge;
  s.edge = edge;
  s.use = use;
  s.t0 = t0;
  s.t1 = t1;
  return s;
}
surface::CellSideSpec cubic_side() {
  surface::CellSideSpec s;
  s.kind = surface::SideKind::CubicUV;
  s.cubic = {Vec2(0.1, 0.2), Vec2(0.3, 0.25), Vec2(0.5, 0.3), Vec2(0.7, 0.35)};
  return s;
}

/// Two tets over five nodes (one of each NodeOn kind, plus a second face node), two boundary
/// faces: the first traversing (two cells, with CadEdge and CubicUV sides), the second ordinary.
io::NefemFile sample() {
  const cad::Model& m = cylinder();
  io::NefemFile f;
  surface::BoundaryMesh& b = f.mesh.boundary;
  b.nodes = {Vec3(0, 0, 1), Vec3(0.5, 0, 1), Vec3(0, 0.5, 0.75), Vec3(0.5, 0.5, 0.5),
             Vec3(0.1, 0.1, 0.2)};
  b.classes = {
      {surface::NodeOn::Vertex, 0, 0, Vec2(0, 0)},
      {surface::NodeOn::Edge, 1, 1.25, Vec2(0, 0)},
      {surface::NodeOn::Face, 2, 0, Vec2(0.25, 0.75)},
      {surface::NodeOn::Face, 0, 0, Vec2(1.5, -0.5)},
      {surface::NodeOn::Volume, -1, 0, Vec2(0, 0)},
  };
  f.mesh.tets = {{0, 1, 2, 4}, {1, 3, 2, 4}};
  f.tet_kinds = {static_cast<std::int8_t>(volume::TetKind::Split),
                 static_cast<std::int8_t>(volume::TetKind::FaceCone)};

  surface::BoundaryFace f0;
  f0.nodes = {0, 1, 2};
  surface::CellSpec c0;
  c0.face = 1;
  c0.uv = {Vec2(0, 0), Vec2(0.5, 0), Vec2(0.25, 0.25)};
  c0.sides = {cad_side(1, 0, 0.0, 1.25), cubic_side(), straight()};
  surface::CellSpec c1;
  c1.face = 0;
  c1.uv = {Vec2(1, 0.5), Vec2(1.25, 0.5), Vec2(1.1, 0.7)};
  c1.sides = {straight(), cad_side(0, 1, 2.5, 3.0), straight()};
  f0.cells = {c0, c1};
  surface::BoundaryFace f1;
  f1.nodes = {1, 3, 2};
  surface::CellSpec c2;
  c2.face = 2;
  c2.uv = {Vec2(0.5, 0.5), Vec2(0.75, 0.5), Vec2(0.5, 0.75)};
  f1.cells = {c2};
  b.faces = {f0, f1};

  auto straight_edge = [](int face, Vec2 a, Vec2 z) {
    surface::EdgeCurveSpec e;
    e.face = face;
    e.uv0 = a;
    e.uv1 = z;
    return e;
  };
  surface::EdgeCurveSpec along;
  along.kind = surface::SideKind::CadEdge;
  along.edge = 1;
  along.t0 = 0;
  along.t1 = 1.25;
  b.edges[{0, 1}] = along;
  b.edges[{0, 2}] = straight_edge(1, Vec2(0, 0), Vec2(0.25, 0.25));
  b.edges[{1, 2}] = straight_edge(2, Vec2(0.5, 0), Vec2(0.25, 0.25));
  b.edges[{1, 3}] = straight_edge(2, Vec2(0.5, 0.5), Vec2(0.75, 0.5));
  b.edges[{2, 3}] = straight_edge(2, Vec2(0.5, 0.75), Vec2(0.75, 0.5));
  // A traversing edge: one GS-point on CAD edge 1, a sub-edge on each side of it.
  b.gs_points = {{1, 0.75, Vec3(0.25, 0, 1)}};
  surface::EdgeChain chain;
  chain.gs = {0};
  chain.s = {0.4};
  surface::SubEdgeSpec p0, p1;
  p0.face = 1;
  p0.uv0 = Vec2(0, 0);
  p0.uv1 = Vec2(0.3, 0);
  p1.face = 2;
  p1.uv0 = Vec2(0.3, 0.1);
  p1.uv1 = Vec2(0.6, 0.4);
  chain.pieces = {p0, p1};
  b.chains[{0, 3}] = chain;

  f.brep_text = cad::brep_text(m);
  f.brep_counts = io::counts_of(m);
  f.ref_volume = m.reference().volume;
  f.ref_area = m.reference().area;
  f.closed_form = m.reference().closed_form;
  f.size_h = 0.25;
  f.spacing_json = R"({"background": 0.25, "point_sources": []})";
  f.provenance = {"0.1.0", "builtin:cylinder", io::fnv1a64_hex("builtin:cylinder"),
                  "--size 0.25 --order 2"};

  io::PrecomputedRules q;
  q.order = 2;
  q.element_offsets = {0, 2, 3};
  q.element_points = {Vec3(0.1, 0.1, 0.8), Vec3(0.2, 0.1, 0.7), Vec3(0.3, 0.3, 0.5)};
  q.element_weights = {0.01, 0.02, 0.03};
  q.face_offsets = {0, 1, 1};
  q.face_points = {Vec3(0.1, 0.1, 1)};
  q.face_weights = {0.05};
  q.face_normals = {Vec3(0, 0, 1)};
  f.rules = {q};
  return f;
}

void check_equal(const io::NefemFile& a, const io::NefemFile& b) {
  const surface::BoundaryMesh &x = a.mesh.boundary, &y = b.mesh.boundary;
  CHECK(x.nodes == y.nodes);
  REQUIRE(x.classes.size() == y.classes.size());
  for (size_t i = 0; i < x.classes.size(); ++i) {
    CHECK(x.classes[i].on == y.classes[i].on);
    CHECK(x.classes[i].entity == y.classes[i].entity);
    CHECK(x.classes[i].t == y.classes[i].t);
    CHECK(x.classes[i].uv == y.classes[i].uv);
  }
  CHECK(a.mesh.tets == b.mesh.tets);
  CHECK(a.tet_kinds == b.tet_kinds);
  REQUIRE(x.faces.size() == y.faces.size());
  for (size_t i = 0; i < x.faces.size(); ++i) {
    CHECK(x.faces[i].nodes == y.faces[i].nodes);
    REQUIRE(x.faces[i].cells.size() == y.faces[i].cells.size());
    for (size_t c = 0; c < x.faces[i].cells.size(); ++c) {
      const surface::CellSpec &p = x.faces[i].cells[c], &q = y.faces[i].cells[c];
      CHECK(p.face == q.face);
      CHECK(p.uv == q.uv);
      for (int k = 0; k < 3; ++k) {
        CHECK(p.sides[k].kind == q.sides[k].kind);
        CHECK(p.sides[k].edge == q.sides[k].edge);
        CHECK(p.sides[k].use == q.sides[k].use);
        CHECK(p.sides[k].t0 == q.sides[k].t0);
        CHECK(p.sides[k].t1 == q.sides[k].t1);
        CHECK(p.sides[k].cubic == q.sides[k].cubic);
      }
    }
  }
  REQUIRE(x.edges.size() == y.edges.size());
  for (auto i = x.edges.begin(), j = y.edges.begin(); i != x.edges.end(); ++i, ++j) {
    CHECK(i->first == j->first);
    CHECK(i->second.kind == j->second.kind);
    CHECK(i->second.face == j->second.face);
    CHECK(i->second.uv0 == j->second.uv0);
    CHECK(i->second.uv1 == j->second.uv1);
    CHECK(i->second.edge == j->second.edge);
    CHECK(i->second.t0 == j->second.t0);
    CHECK(i->second.t1 == j->second.t1);
  }
  REQUIRE(x.gs_points.size() == y.gs_points.size());
  for (size_t i = 0; i < x.gs_points.size(); ++i) {
    CHECK(x.gs_points[i].edge == y.gs_points[i].edge);
    CHECK(x.gs_points[i].t == y.gs_points[i].t);
    CHECK(x.gs_points[i].x == y.gs_points[i].x);
  }
  REQUIRE(x.chains.size() == y.chains.size());
  for (auto i = x.chains.begin(), j = y.chains.begin(); i != x.chains.end(); ++i, ++j) {
    CHECK(i->first == j->first);
    CHECK(i->second.gs == j->second.gs);
    CHECK(i->second.s == j->second.s);
    REQUIRE(i->second.pieces.size() == j->second.pieces.size());
    for (size_t k = 0; k < i->second.pieces.size(); ++k) {
      const auto &p = i->second.pieces[k], &q = j->second.pieces[k];
      CHECK((p.kind == q.kind && p.face == q.face && p.uv0 == q.uv0 && p.uv1 == q.uv1 &&
             p.edge == q.edge && p.t0 == q.t0 && p.t1 == q.t1));
    }
  }
  CHECK(a.brep_text == b.brep_text);
  CHECK(a.brep_counts == b.brep_counts);
  CHECK(a.ref_volume == b.ref_volume);
  CHECK(a.ref_area == b.ref_area);
  CHECK(a.closed_form == b.closed_form);
  CHECK(a.size_h == b.size_h);
  CHECK(a.spacing_json == b.spacing_json);
  CHECK(a.provenance == b.provenance);
  REQUIRE(a.rules.size() == b.rules.size());
  for (size_t r = 0; r < a.rules.size(); ++r) {
    CHECK(a.rules[r].order == b.rules[r].order);
    CHECK(a.rules[r].element_offsets == b.rules[r].element_offsets);
    CHECK(a.rules[r].element_points == b.rules[r].element_points);
    CHECK(a.rules[r].element_weights == b.rules[r].element_weights);
    CHECK(a.rules[r].face_offsets == b.rules[r].face_offsets);
    CHECK(a.rules[r].face_points == b.rules[r].face_points);
    CHECK(a.rules[r].face_weights == b.rules[r].face_weights);
    CHECK(a.rules[r].face_normals == b.rules[r].face_normals);
  }
}

/// read(path) throws Error(BadInput) whose message names the file and contains `what`.
void require_bad_input(const std::string& path, const std::string& what) {
  try {
    io::read(path);
    FAIL("read() accepted " << path);
  } catch (const Error& e) {
    INFO(e.what());
    CHECK(e.kind() == ErrorKind::BadInput);
    CHECK_THAT(e.what(), Contains(path));
    CHECK_THAT(e.what(), Contains(what));
  }
}

/// Tries replacing each occurrence of `from` in `bytes` by `to` (same length), at most `window`
/// bytes after `anchor`'s occurrences if given. Returns whether one of them makes read() throw
/// BadInput naming `path` and containing `what`; that damaged file is left at `path`. The bytes
/// are not parsed: the test stays correct whatever the layout, and fails if none matches.
bool some_patch_reports(const std::string& bytes, const std::string& from, const std::string& to,
                        const std::string& path, const std::string& what,
                        const std::string& anchor = "", size_t window = 0) {
  std::vector<size_t> starts{0};
  if (!anchor.empty()) {
    starts.clear();
    for (size_t a = bytes.find(anchor); a != std::string::npos; a = bytes.find(anchor, a + 1))
      starts.push_back(a);
  }
  for (size_t s : starts) {
    for (size_t p = bytes.find(from, s);
         p != std::string::npos && (anchor.empty() || p < s + window);
         p = bytes.find(from, p + 1)) {
      std::string bad = bytes;
      bad.replace(p, from.size(), to);
      spit(path, bad);
      try {
        io::read(path);
      } catch (const Error& e) {
        const std::string m = e.what();
        if (e.kind() == ErrorKind::BadInput && m.find(path) != std::string::npos &&
            m.find(what) != std::string::npos)
          return true;
      }
    }
  }
  return false;
}

bool leftovers(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().string().find(".tmp.") != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_CASE("a written file reads back field by field and rewrites byte-identically", "[io]") {
  TempDir tmp;
  const io::NefemFile f = sample();
  io::write(f, tmp / "a.nefem.h5");
  const io::NefemFile g = io::read(tmp / "a.nefem.h5");
  check_equal(f, g);
  io::write(g, tmp / "b.nefem.h5");
  CHECK(slurp(tmp / "a.nefem.h5") == slurp(tmp / "b.nefem.h5"));
  CHECK_FALSE(leftovers(tmp.dir));

  // The embedded B-rep reloads with the recorded counts and figures.
  const cad::Model m = io::load_model(g, tmp / "a.nefem.h5");
  CHECK(io::counts_of(m) == g.brep_counts);
  CHECK(m.reference().volume == g.ref_volume);
  CHECK(m.reference().area == g.ref_area);
  CHECK(m.reference().closed_form == g.closed_form);
}

TEST_CASE("an empty mesh and no rules round-trip too", "[io]") {
  TempDir tmp;
  io::NefemFile f = sample();
  f.mesh = {};
  f.tet_kinds.clear();
  f.rules.clear();
  f.spacing_json.clear();
  f.provenance = {};
  io::write(f, tmp / "empty.nefem.h5");
  check_equal(f, io::read(tmp / "empty.nefem.h5"));
}

TEST_CASE("the same content gives byte-identical files", "[io]") {
  TempDir tmp;
  io::write(sample(), tmp / "1.nefem.h5");
  io::write(sample(), tmp / "2.nefem.h5");
  io::write(sample(), tmp / "1.nefem.h5");  // overwriting an existing file
  const std::string a = slurp(tmp / "1.nefem.h5");
  CHECK(a.size() > 1000);
  CHECK(a == slurp(tmp / "2.nefem.h5"));
}

TEST_CASE("damaged files are rejected with BadInput naming the file", "[io]") {
  TempDir tmp;
  const std::string good = tmp / "good.nefem.h5";
  io::write(sample(), good);
  const std::string bytes = slurp(good);

  SECTION("missing file") {
    require_bad_input(tmp / "missing.nefem.h5", "no such file");
  }
  SECTION("random bytes") {
    std::mt19937 rng(7);
    std::string noise(4096, '\0');
    for (char& c : noise) c = static_cast<char>(rng());
    spit(tmp / "noise.nefem.h5", noise);
    require_bad_input(tmp / "noise.nefem.h5", "not an HDF5 file");
  }
  SECTION("truncated file") {
    for (size_t keep : {bytes.size() / 2, bytes.size() - 1, size_t(600)}) {
      spit(tmp / "cut.nefem.h5", bytes.substr(0, keep));
      require_bad_input(tmp / "cut.nefem.h5", "");
    }
  }
  SECTION("wrong version attribute") {
    // The version is an int32 3 shortly after the attribute's name (no metadata checksums).
    REQUIRE(some_patch_reports(bytes, le32({3}), le32({7}), tmp / "v7.nefem.h5",
                               "format version 7 is not supported (this nefem reads 1 to 3)",
                               std::string("version\0", 8), 96));
    require_bad_input(tmp / "v7.nefem.h5", "format version 7 is not supported");
  }
  SECTION("out-of-range node index") {
    REQUIRE(some_patch_reports(bytes, le32({0, 1, 2, 4, 1, 3, 2, 4}),
                               le32({0, 1, 2, 4, 1, 3, 99, 4}), tmp / "node.nefem.h5",
                               "/mesh/tets[1][2] = 99 is not a node id (there are 5)"));
  }
  SECTION("out-of-range face id") {
    // /boundary/cells/face = {1, 0, 2}
    REQUIRE(some_patch_reports(bytes, le32({1, 0, 2}), le32({1, 3, 2}), tmp / "face.nefem.h5",
                               "/boundary/cells/face[1] = 3 is not a CAD face id (there are 3)"));
  }
  SECTION("out-of-range CAD entity of a node class") {
    // /mesh/node_class/entity = {0, 1, 2, 0, -1}
    REQUIRE(some_patch_reports(bytes, le32({0, 1, 2, 0, -1}), le32({0, 1, 2, 0, 5}),
                               tmp / "class.nefem.h5",
                               "/mesh/node_class/entity[4] = 5, expected -1"));
  }
  SECTION("out-of-range CAD edge of a cell side") {
    // /boundary/cells/side_edge = {1, -1, -1,  -1, 0, -1,  -1, -1, -1}
    REQUIRE(some_patch_reports(bytes, le32({1, -1, -1, -1, 0, -1}), le32({1, -1, -1, -1, 8, -1}),
                               tmp / "edge.nefem.h5",
                               "/boundary/cells/side_edge[1][1] = 8 is not a CAD edge id"));
  }
  SECTION("a dataset of the wrong shape") {
    // /mesh/tets is [2, 4]: its dataspace stores the dimensions as 64-bit sizes.
    auto le64 = [](std::uint64_t a, std::uint64_t b) {
      std::string s(16, '\0');
      std::memcpy(s.data(), &a, 8);
      std::memcpy(s.data() + 8, &b, 8);
      return s;
    };
    REQUIRE(some_patch_reports(bytes, le64(2, 4), le64(2, 3), tmp / "shape.nefem.h5",
                               "dataset /mesh/tets has shape [2,3], expected [*,4]"));
  }
  SECTION("an invalid enum code") {
    // /mesh/tet_kinds = {2, 1} as int8
    REQUIRE(some_patch_reports(bytes, std::string("\x02\x01", 2), std::string("\x02\x05", 2),
                               tmp / "kind.nefem.h5",
                               "/mesh/tet_kinds[1] = 5 is not a valid TetKind code (0..2)"));
  }
  SECTION("blocks of random bytes anywhere: an Error, never a crash") {
    std::mt19937 rng(11);
    for (int trial = 0; trial < 40; ++trial) {
      std::string bad = bytes;
      const size_t at = rng() % (bad.size() - 64);
      for (size_t k = 0; k < 64; ++k) bad[at + k] = static_cast<char>(rng());
      spit(tmp / "fuzz.nefem.h5", bad);
      try {
        io::read(tmp / "fuzz.nefem.h5");  // damage in unused bytes or in values may pass
      } catch (const Error& e) {
        INFO("offset " << at << ": " << e.what());
        CHECK(e.kind() == ErrorKind::BadInput);
        CHECK_THAT(e.what(), Contains(tmp / "fuzz.nefem.h5"));
      }
    }
  }
}

TEST_CASE("inconsistent content is refused on write and on load_model", "[io]") {
  TempDir tmp;
  io::NefemFile f = sample();
  f.mesh.boundary.faces[1].nodes[0] = 17;
  try {
    io::write(f, tmp / "x.nefem.h5");
    FAIL("write() accepted a bad node index");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Internal);
    CHECK_THAT(e.what(), Contains("/boundary/faces[1][0] = 17"));
  }
  CHECK(fs::is_empty(tmp.dir));

  io::NefemFile g = sample();
  g.brep_counts.faces = 4;
  io::write(g, tmp / "counts.nefem.h5");
  const io::NefemFile h = io::read(tmp / "counts.nefem.h5");
  CHECK_THROWS_MATCHES(io::load_model(h, "counts.nefem.h5"), Error,
                       Catch::Matchers::Predicate<Error>([](const Error& e) {
                         return e.kind() == ErrorKind::BadInput &&
                                std::string(e.what()).find("counts.nefem.h5") != std::string::npos;
                       }));
}

TEST_CASE("writes are atomic: a failed write leaves nothing and clobbers nothing", "[io]") {
  TempDir tmp;
  SECTION("a missing directory") {
    const std::string path = tmp / "no/such/dir/out.nefem.h5";
    CHECK_THROWS_AS(io::write(sample(), path), Error);
    CHECK_FALSE(fs::exists(tmp.dir / "no"));
    CHECK(fs::is_empty(tmp.dir));
  }
  SECTION("an existing file survives a failed write") {
    const std::string path = tmp / "keep.nefem.h5";
    spit(path, "precious");
    // The temporary file cannot be created: a directory occupies its name.
    const std::string blocker = path + ".tmp." + std::to_string(::getpid());
    fs::create_directory(blocker);
    CHECK_THROWS_AS(io::write(sample(), path), Error);
    CHECK(fs::is_directory(blocker));
    fs::remove(blocker);
    CHECK(slurp(path) == "precious");
    // Invalid content is refused before anything is touched.
    io::NefemFile bad = sample();
    bad.tet_kinds[0] = 9;
    CHECK_THROWS_AS(io::write(bad, path), Error);
    CHECK(slurp(path) == "precious");
    CHECK_FALSE(leftovers(tmp.dir));
  }
  SECTION("a directory in the way of the final rename") {
    fs::create_directory(tmp.dir / "taken.nefem.h5");
    fs::create_directory(tmp.dir / "taken.nefem.h5" / "child");
    CHECK_THROWS_AS(io::write(sample(), tmp / "taken.nefem.h5"), Error);
    CHECK(fs::is_directory(tmp.dir / "taken.nefem.h5" / "child"));
    CHECK_FALSE(leftovers(tmp.dir));
  }
}

TEST_CASE("fnv1a64_hex matches the published test vectors", "[io]") {
  CHECK(io::fnv1a64_hex("") == "cbf29ce484222325");
  CHECK(io::fnv1a64_hex("a") == "af63dc4c8601ec8c");
  CHECK(io::fnv1a64_hex("foobar") == "85944171f73967e8");
  TempDir tmp;
  spit(tmp / "f.txt", "foobar");
  CHECK(io::hash_file(tmp / "f.txt") == "85944171f73967e8");
  CHECK_THROWS_AS(io::hash_file(tmp / "missing"), Error);
}
