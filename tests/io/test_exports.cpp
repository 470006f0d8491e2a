// mesh/io exports: the .xdmf sidecar and the Gmsh 4.1 .msh, from `nefem mesh` end to end.
//
// The .msh is read back by Gmsh itself. test_io does not link Gmsh (only mesh/surface may use it,
// DESIGN.md §2), so its C API (gmshc.h) is reached with dlsym in libgmsh, which libnefem already
// loads; gmshc.h supplies the function types only.
#include <catch2/catch.hpp>

#include "tests/support/temp_dir.hpp"

#include <dlfcn.h>
#include <gmshc.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "core/error.hpp"
#include "mesh/cad/model.hpp"
#include "mesh/io/msh.hpp"
#include "mesh/io/nefem_file.hpp"
#include "mesh/io/xdmf.hpp"
#include "quadrature/element_rules.hpp"
#include "tests/support/run_cli.hpp"

using namespace nefem;
using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {

struct TempDir : test::TempDir {
  TempDir() : test::TempDir("nefem_export_test") {}
};

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

/// Meshes `model` with the CLI; returns its JSON.
nlohmann::json mesh(const std::string& args) {
  const auto r = test::run_cli("mesh " + args + " --json --quiet");
  INFO("nefem mesh " << args << "\n" << r.err);
  REQUIRE(r.code == 0);
  return nlohmann::json::parse(r.out);
}

// ---------------------------------------------------------------------------------------------
// docs/FORMAT.md: every documented dataset path with its dtype ("/mesh/nodes" -> "float64").
std::map<std::string, std::string> documented_datasets() {
  std::istringstream in(slurp(std::string(NEFEM_SOURCE_DIR) + "/docs/FORMAT.md"));
  const std::regex heading(R"(^### `(/[^`]*)`.*)"), row(R"(^\| `([^`@]+)` \| [^|]*\| ([a-z0-9]+) \|.*)");
  std::map<std::string, std::string> out;
  std::string group, line;
  std::smatch m;
  while (std::getline(in, line)) {
    if (line.rfind("#", 0) == 0) group = std::regex_match(line, m, heading) ? m[1].str() : std::string();
    else if (!group.empty() && std::regex_match(line, m, row)) out[group + "/" + m[1].str()] = m[2].str();
  }
  return out;
}

struct XdmfItem {
  std::string dims, type, precision, format, body;
};
std::vector<XdmfItem> xdmf_items(const std::string& text) {
  const std::regex item(
      R"re(<DataItem Dimensions="([^"]*)" NumberType="([^"]*)" Precision="([^"]*)" Format="([^"]*)">([^<]*)</DataItem>)re");
  std::vector<XdmfItem> out;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), item); it != std::sregex_iterator(); ++it)
    out.push_back({(*it)[1], (*it)[2], (*it)[3], (*it)[4], (*it)[5]});
  return out;
}

/// Checks the sidecar of `f` (stored at h5): every HDF reference names the .h5 next to it and a
/// dataset documented in FORMAT.md, with that dataset's shape (from `f`) and dtype.
void check_xdmf(const io::NefemFile& f, const std::string& h5, const std::string& xdmf) {
  REQUIRE(fs::is_regular_file(xdmf));
  const std::string text = slurp(xdmf);
  INFO(text.substr(0, 4000));
  const auto docs = documented_datasets();
  REQUIRE(docs.size() > 25);  // the parser found FORMAT.md's tables
  const size_t N = f.mesh.boundary.nodes.size(), T = f.mesh.tets.size(), F = f.mesh.boundary.faces.size();
  size_t C = 0;
  std::vector<int> first_cell_face;
  for (const auto& bf : f.mesh.boundary.faces) {
    C += bf.cells.size();
    first_cell_face.push_back(bf.cells.front().face);
  }
  const auto S = [](size_t n) { return std::to_string(n); };
  const std::map<std::string, std::string> shape = {
      {"/mesh/nodes", S(N) + " 3"},    {"/mesh/tets", S(T) + " 4"},     {"/mesh/tet_kinds", S(T)},
      {"/mesh/node_class/on", S(N)},   {"/boundary/faces", S(F) + " 3"}, {"/boundary/cells/face", S(C)}};
  const std::map<std::string, std::pair<std::string, std::string>> xdmf_type = {
      {"float64", {"Float", "8"}}, {"int32", {"Int", "4"}}, {"int8", {"Char", "1"}}, {"int64", {"Int", "8"}}};

  std::set<std::string> referenced;
  int inline_items = 0;
  for (const XdmfItem& it : xdmf_items(text)) {
    if (it.format == "XML") {
      // The only inline item: cad_face when some face has several cells.
      ++inline_items;
      std::istringstream v(it.body);
      std::vector<int> values{std::istream_iterator<int>(v), std::istream_iterator<int>()};
      CHECK(it.dims == S(F));
      CHECK(values == first_cell_face);
      CHECK(C > F);
      continue;
    }
    REQUIRE(it.format == "HDF");
    const auto colon = it.body.find(':');
    REQUIRE(colon != std::string::npos);
    const std::string file = it.body.substr(0, colon), dataset = it.body.substr(colon + 1);
    INFO(it.body);
    CHECK(file == fs::path(h5).filename().string());
    CHECK(fs::is_regular_file(fs::path(xdmf).parent_path() / file));
    REQUIRE(docs.count(dataset) == 1);
    REQUIRE(shape.count(dataset) == 1);
    CHECK(it.dims == shape.at(dataset));
    REQUIRE(xdmf_type.count(docs.at(dataset)) == 1);
    CHECK(it.type == xdmf_type.at(docs.at(dataset)).first);
    CHECK(it.precision == xdmf_type.at(docs.at(dataset)).second);
    referenced.insert(dataset);
  }
  for (const char* ds : {"/mesh/nodes", "/boundary/faces"}) CHECK(referenced.count(ds) == 1);
  CHECK(inline_items + static_cast<int>(referenced.count("/boundary/cells/face")) == 1);
  CHECK_THAT(text, Contains("TopologyType=\"Triangle\"") && Contains("Name=\"cad_face\"") &&
                       Contains("Center=\"Cell\"") && Contains("<Xdmf Version=\"3.0\""));
  // The volume grid only when there are tets.
  for (const char* ds : {"/mesh/tets", "/mesh/tet_kinds"}) CHECK(referenced.count(ds) == (T > 0 ? 1u : 0u));
  CHECK((text.find("TopologyType=\"Tetrahedron\"") != std::string::npos) == (T > 0));
  CHECK((text.find("Name=\"tet_kind\"") != std::string::npos) == (T > 0));
}

// ---------------------------------------------------------------------------------------------
// The Gmsh C API, found at run time.
struct Gmsh {
  decltype(&::gmshInitialize) initialize = nullptr;
  decltype(&::gmshFinalize) finalize = nullptr;
  decltype(&::gmshOpen) open = nullptr;
  decltype(&::gmshOptionSetNumber) set_number = nullptr;
  decltype(&::gmshFree) free = nullptr;
  decltype(&::gmshModelMeshGetElements) get_elements = nullptr;
  decltype(&::gmshModelMeshGetNodes) get_nodes = nullptr;
  decltype(&::gmshModelGetPhysicalGroups) get_physical_groups = nullptr;
  decltype(&::gmshModelGetPhysicalName) get_physical_name = nullptr;
  decltype(&::gmshModelGetEntities) get_entities = nullptr;

  static const Gmsh& api() {
    static const Gmsh g = [] {
      Gmsh g;
      void* h = RTLD_DEFAULT;  // (a null handle in glibc)
      if (!::dlsym(h, "gmshOpen")) {
        h = ::dlopen("libgmsh.so", RTLD_NOW | RTLD_GLOBAL);
        INFO("dlopen libgmsh.so: " << (h ? "" : ::dlerror()));
        REQUIRE(h != nullptr);
      }
      const auto sym = [h](auto& fn, const char* name) {
        fn = reinterpret_cast<std::remove_reference_t<decltype(fn)>>(::dlsym(h, name));
        INFO(name);
        REQUIRE(fn != nullptr);
      };
      sym(g.initialize, "gmshInitialize");
      sym(g.finalize, "gmshFinalize");
      sym(g.open, "gmshOpen");
      sym(g.set_number, "gmshOptionSetNumber");
      sym(g.free, "gmshFree");
      sym(g.get_elements, "gmshModelMeshGetElements");
      sym(g.get_nodes, "gmshModelMeshGetNodes");
      sym(g.get_physical_groups, "gmshModelGetPhysicalGroups");
      sym(g.get_physical_name, "gmshModelGetPhysicalName");
      sym(g.get_entities, "gmshModelGetEntities");
      return g;
    }();
    return g;
  }
};

struct GmshMesh {
  std::map<int, std::vector<size_t>> element_tags, element_nodes;  // by element type, dim = -1
  std::map<int, size_t> triangles_on_surface;                      // surface tag -> count
  std::vector<size_t> node_tags;
  std::vector<double> coords;
  std::set<std::pair<int, int>> physical_groups;
  std::map<std::pair<int, int>, std::string> physical_names;
  std::set<std::pair<int, int>> entities;
};

/// Opens a .msh in a fresh Gmsh session and reads back what the checks need.
GmshMesh gmsh_read(const std::string& path) {
  const Gmsh& g = Gmsh::api();
  int ierr = 0;
  g.initialize(0, nullptr, 0, &ierr);
  REQUIRE(ierr == 0);
  g.set_number("General.Terminal", 0, &ierr);
  g.open(path.c_str(), &ierr);
  INFO("gmsh open " << path);
  REQUIRE(ierr == 0);
  GmshMesh out;

  const auto elements = [&](int dim, int tag, auto&& sink) {
    int* types = nullptr;
    size_t n_types = 0, **etags = nullptr, *etags_n = nullptr, etags_nn = 0, **ntags = nullptr, *ntags_n = nullptr,
           ntags_nn = 0;
    g.get_elements(&types, &n_types, &etags, &etags_n, &etags_nn, &ntags, &ntags_n, &ntags_nn, dim, tag, &ierr);
    REQUIRE(ierr == 0);
    for (size_t k = 0; k < n_types; ++k) {
      sink(types[k], std::vector<size_t>(etags[k], etags[k] + etags_n[k]),
           std::vector<size_t>(ntags[k], ntags[k] + ntags_n[k]));
      g.free(etags[k]);
      g.free(ntags[k]);
    }
    g.free(types);
    g.free(etags);
    g.free(etags_n);
    g.free(ntags);
    g.free(ntags_n);
  };
  elements(-1, -1, [&](int type, std::vector<size_t> e, std::vector<size_t> n) {
    out.element_tags[type] = std::move(e);
    out.element_nodes[type] = std::move(n);
  });

  int* dimtags = nullptr;
  size_t n_dimtags = 0;
  g.get_entities(&dimtags, &n_dimtags, -1, &ierr);
  REQUIRE(ierr == 0);
  for (size_t k = 0; k + 1 < n_dimtags; k += 2) out.entities.insert({dimtags[k], dimtags[k + 1]});
  g.free(dimtags);
  for (const auto& [dim, tag] : out.entities)
    if (dim == 2)
      elements(2, tag, [&, tag = tag](int type, std::vector<size_t> e, std::vector<size_t>) {
        if (type == 2) out.triangles_on_surface[tag] += e.size();
      });

  size_t *tags = nullptr, n_tags = 0, n_coord = 0, n_param = 0;
  double *coord = nullptr, *param = nullptr;
  g.get_nodes(&tags, &n_tags, &coord, &n_coord, &param, &n_param, -1, -1, 0, 0, &ierr);
  REQUIRE(ierr == 0);
  out.node_tags.assign(tags, tags + n_tags);
  out.coords.assign(coord, coord + n_coord);
  g.free(tags);
  g.free(coord);
  g.free(param);

  g.get_physical_groups(&dimtags, &n_dimtags, -1, &ierr);
  REQUIRE(ierr == 0);
  for (size_t k = 0; k + 1 < n_dimtags; k += 2) out.physical_groups.insert({dimtags[k], dimtags[k + 1]});
  g.free(dimtags);
  for (const auto& [dim, tag] : out.physical_groups) {
    char* name = nullptr;
    g.get_physical_name(dim, tag, &name, &ierr);
    REQUIRE(ierr == 0);
    out.physical_names[{dim, tag}] = name ? name : "";
    g.free(name);
  }
  g.finalize(&ierr);
  return out;
}

/// Gmsh's reading of the .msh agrees with the .nefem.h5 content: nodes bitwise, tets and
/// triangles by tag, one surface (and physical group) per CAD face.
void check_msh(const io::NefemFile& f, const std::string& msh) {
  REQUIRE(fs::is_regular_file(msh));
  REQUIRE_THAT(slurp(msh), Catch::StartsWith("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"));
  const GmshMesh g = gmsh_read(msh);
  const auto& b = f.mesh.boundary;
  const size_t N = b.nodes.size(), T = f.mesh.tets.size(), F = b.faces.size();
  const int n_faces = f.brep_counts.faces;

  REQUIRE(g.node_tags.size() == N);
  REQUIRE(g.coords.size() == 3 * N);
  bool coords_equal = true;
  for (size_t k = 0; k < N; ++k)
    for (int d = 0; d < 3; ++d)
      coords_equal = coords_equal && g.coords[3 * k + d] == b.nodes[g.node_tags[k] - 1][d];
  CHECK(coords_equal);  // shortest round-trip text: bitwise

  REQUIRE(g.element_tags.count(4) == (T > 0 ? 1u : 0u));
  REQUIRE(g.element_tags.count(2) == 1);
  CHECK(g.element_tags.size() == (T > 0 ? 2u : 1u));  // tets and triangles only
  CHECK(g.element_tags.at(2).size() == F);
  bool tets_equal = T == 0 || (g.element_tags.at(4).size() == T && g.element_nodes.at(4).size() == 4 * T);
  for (size_t k = 0; tets_equal && k < T; ++k) {
    const size_t t = g.element_tags.at(4)[k] - 1;
    for (int i = 0; i < 4; ++i)
      tets_equal = tets_equal && t < T && g.element_nodes.at(4)[4 * k + i] == size_t(f.mesh.tets[t][i] + 1);
  }
  CHECK(tets_equal);
  bool tris_equal = g.element_nodes.at(2).size() == 3 * F;
  for (size_t k = 0; tris_equal && k < F; ++k) {
    const size_t j = g.element_tags.at(2)[k] - T - 1;
    for (int i = 0; i < 3; ++i)
      tris_equal = tris_equal && j < F && g.element_nodes.at(2)[3 * k + i] == size_t(b.faces[j].nodes[i] + 1);
  }
  CHECK(tris_equal);

  std::map<int, size_t> per_face;
  for (const auto& bf : b.faces) ++per_face[bf.cells.front().face + 1];
  CHECK(g.triangles_on_surface == per_face);
  CHECK(g.entities.count({3, 1}) == (T > 0 ? 1u : 0u));
  CHECK(g.physical_groups.size() == size_t(n_faces) + (T > 0 ? 1 : 0));
  if (T > 0) CHECK(g.physical_names.at({3, 1}) == "domain");
  for (int i = 0; i < n_faces; ++i) CHECK(g.physical_names.at({2, i + 1}) == "cad_face_" + std::to_string(i));
}

}  // namespace

TEST_CASE("mesh --order 4 --msh on builtin:sphere: the .xdmf and .msh match the .nefem.h5", "[io][exports][cli]") {
  TempDir d;
  const std::string h5 = d / "sphere.nefem.h5", msh = d / "sphere.msh";
  const auto j = mesh("builtin:sphere --size 0.5 --order 4 -o " + h5 + " --msh " + msh);
  CHECK(j["xdmf"] == d / "sphere.xdmf");
  CHECK(j["msh"] == msh);
  CHECK(d.files() == std::vector<std::string>{"sphere.msh", "sphere.nefem.h5", "sphere.xdmf"});  // no temporaries
  const io::NefemFile f = io::read(h5);
  REQUIRE(f.mesh.tets.size() > 100);

  check_xdmf(f, h5, d / "sphere.xdmf");
  check_msh(f, msh);

  // The precomputed order-4 rules: one rule per tet, the same weights as rebuilding them from
  // the file, and the volume to the order-4 accuracy on this mesh (2.7e-6 measured).
  REQUIRE(f.rules.size() == 1);
  const io::PrecomputedRules& r = f.rules.front();
  CHECK(r.order == 4);
  CHECK(r.element_offsets.size() == f.mesh.tets.size() + 1);
  double stored = 0;
  for (double w : r.element_weights) stored += w;
  const cad::Model model = io::load_model(f, h5);
  const quad::ElementRules rules(model, f.mesh);
  double rebuilt = 0;
  for (int t = 0; t < rules.num_tets(); ++t)
    for (double w : rules.element_rule(t, 4).weights) rebuilt += w;
  CHECK(rel(stored, rebuilt) <= 1e-14);
  CHECK(rel(stored, f.ref_volume) <= 1e-5);
  CHECK(rel(quad::total_volume(rules, 10), f.ref_volume) <= 1e-10);  // 8.3e-13 measured

  // Rewriting from the file read back gives the same bytes (deterministic, read-consistent).
  CHECK(io::write_xdmf(f, h5, d / "again.xdmf") == d / "again.xdmf");
  CHECK(slurp(d / "again.xdmf") == slurp(d / "sphere.xdmf"));
  io::write_msh(f, d / "again.msh");
  CHECK(slurp(d / "again.msh") == slurp(msh));
}

TEST_CASE("mesh --order 10: the precomputed weights sum to the reference volume within 1e-10", "[io][exports][cli]") {
  TempDir d;
  const std::string h5 = d / "sphere.nefem.h5";
  const auto j = mesh("builtin:sphere --size 0.5 --order 10 -o " + h5);
  CHECK(j["msh"].is_null());
  CHECK(fs::is_regular_file(d / "sphere.xdmf"));
  const io::NefemFile f = io::read(h5);
  REQUIRE(f.rules.size() == 1);
  double volume = 0, area = 0;
  for (double w : f.rules.front().element_weights) volume += w;
  for (double w : f.rules.front().face_weights) area += w;
  CHECK(rel(volume, f.ref_volume) <= 1e-10);  // 8.3e-13 measured
  CHECK(rel(area, f.ref_area) <= 1e-10);

  // examples/python/integrate_one.py does the same with h5py, when h5py is there.
  if (std::system("python3 -c 'import h5py' >/dev/null 2>&1") != 0) {
    WARN("h5py is not importable: examples/python/integrate_one.py not run");
    return;
  }
  const std::string out = d / "py.txt";
  REQUIRE(std::system(("python3 " + std::string(NEFEM_SOURCE_DIR) + "/examples/python/integrate_one.py " + h5 +
                       " > " + out).c_str()) == 0);
  const std::string text = slurp(out);
  INFO(text);
  std::smatch m;
  REQUIRE(std::regex_search(text, m, std::regex("volume: ([^\n]+)")));
  CHECK(rel(std::stod(m[1]), f.ref_volume) <= 1e-10);
}

TEST_CASE("mesh --msh on builtin:cylinder: one Gmsh surface and physical group per CAD face", "[io][exports][cli]") {
  TempDir d;
  const std::string h5 = d / "cyl.nefem.h5", msh = d / "cyl.msh";
  mesh("builtin:cylinder --size 0.3 -o " + h5 + " --msh " + msh);
  const io::NefemFile f = io::read(h5);
  REQUIRE(f.brep_counts.faces == 3);
  check_xdmf(f, h5, d / "cyl.xdmf");
  check_msh(f, msh);
}

TEST_CASE("mesh --stage surface --msh on builtin:cylinder: triangles only, no volume grid or entity", "[io][exports][cli]") {
  TempDir d;
  const std::string h5 = d / "cyl.nefem.h5", msh = d / "cyl.msh";
  mesh("builtin:cylinder --size 0.3 --stage surface -o " + h5 + " --msh " + msh);
  const io::NefemFile f = io::read(h5);
  REQUIRE(f.mesh.tets.empty());
  REQUIRE(!f.mesh.boundary.faces.empty());
  check_xdmf(f, h5, d / "cyl.xdmf");
  check_msh(f, msh);
}

TEST_CASE("export writers: sidecar names, the cad_face reference, refusals and atomicity", "[io][exports]") {
  CHECK(io::xdmf_path_for("out/part.nefem.h5") == "out/part.xdmf");
  CHECK(io::xdmf_path_for("part.h5") == "part.xdmf");
  CHECK(io::xdmf_path_for("part") == "part.xdmf");

  TempDir d;
  const std::string h5 = d / "sphere.nefem.h5";
  mesh("builtin:sphere --size 0.5 -o " + h5);
  io::NefemFile f = io::read(h5);

  // A sidecar elsewhere references the .h5 by its relative path.
  fs::create_directories(d.dir / "sub");
  io::write_xdmf(f, h5, d / "sub/other.xdmf");
  CHECK_THAT(slurp(d / "sub/other.xdmf"), Contains(">../sphere.nefem.h5:/mesh/nodes</DataItem>"));

  // With one cell per face, cad_face is /boundary/cells/face itself.
  for (auto& bf : f.mesh.boundary.faces) bf.cells.resize(1);
  io::write_xdmf(f, d / "one.nefem.h5");
  const std::string one = slurp(d / "one.xdmf");
  CHECK_THAT(one, Contains(">one.nefem.h5:/boundary/cells/face</DataItem>"));
  CHECK_THAT(one, !Contains("Format=\"XML\""));

  // ':' cannot be referenced from XDMF.
  try {
    io::write_xdmf(f, d / "a:b.nefem.h5");
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::BadUsage);
    CHECK_THAT(e.what(), Contains("':'"));
  }
  CHECK(!fs::exists(d / "a:b.xdmf"));

  // Unwritable targets: BadUsage naming the path, nothing left behind, nothing clobbered.
  for (const std::string& bad : {d / "missing/dir/x.msh", d / "sub"}) {
    const auto before = d.files();
    try {
      io::write_msh(f, bad);
      FAIL("no error");
    } catch (const Error& e) {
      CHECK(e.kind() == ErrorKind::BadUsage);
      CHECK_THAT(e.what(), Contains(bad));
    }
    try {
      io::write_xdmf(f, h5, bad);
      FAIL("no error");
    } catch (const Error& e) {
      CHECK(e.kind() == ErrorKind::BadUsage);
    }
    CHECK(d.files() == before);
    CHECK(fs::is_directory(d / "sub"));
  }

  // Inconsistent content is refused before anything is written.
  f.mesh.tets.front()[0] = static_cast<int>(f.mesh.boundary.nodes.size());
  CHECK_THROWS_AS(io::write_msh(f, d / "bad.msh"), Error);
  CHECK_THROWS_AS(io::write_xdmf(f, h5, d / "bad.xdmf"), Error);
  CHECK(!fs::exists(d / "bad.msh"));
  CHECK(!fs::exists(d / "bad.xdmf"));
}
