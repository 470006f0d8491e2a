#define TETLIBRARY
#include "mesh/volume/tetgen_adapter.hpp"

#include <dlfcn.h>
#include <tetgen.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <string>

#include "core/error.hpp"
#include "mesh/volume/plc_check.hpp"

namespace nefem::volume {
namespace {

// Sends stdout to stderr for its lifetime (TetGen prints on stdout).
class StdoutToStderr {
 public:
  StdoutToStderr() {
    std::fflush(stdout);
    saved_ = dup(STDOUT_FILENO);
    if (saved_ >= 0) dup2(STDERR_FILENO, STDOUT_FILENO);
  }
  ~StdoutToStderr() {
    std::fflush(stdout);
    if (saved_ >= 0) {
      dup2(saved_, STDOUT_FILENO);
      close(saved_);
    }
  }
  StdoutToStderr(const StdoutToStderr&) = delete;
  StdoutToStderr& operator=(const StdoutToStderr&) = delete;

 private:
  int saved_ = -1;
};

// TetGen is loaded with RTLD_DEEPBIND: Gmsh's library carries its own, different TetGen under
// the same symbol names (tetgenmesh::...), and without deep binding libtet's internal calls would
// resolve to Gmsh's copy and corrupt the heap. The handle is opened once and never closed.
using Tetrahedralize = void (*)(char*, tetgenio*, tetgenio*, tetgenio*, tetgenio*);

#if defined(__SANITIZE_ADDRESS__)
#define NEFEM_ADDRESS_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define NEFEM_ADDRESS_SANITIZER 1
#endif
#endif

// AddressSanitizer's dlopen refuses RTLD_DEEPBIND (a deep-bound library's own malloc calls bypass
// the sanitizer's allocator). libtet is not instrumented and keeps its internal pools to itself,
// and tetgenio's arrays are new[]-ed through libstdc++, which is bound to the sanitizer's
// allocator, so a sanitized build (build-asan) opens TetGen with glibc's dlopen itself.
void* open_deep(const char* name) {
#ifdef NEFEM_ADDRESS_SANITIZER
  using Dlopen = void* (*)(const char*, int);
  static const auto real = reinterpret_cast<Dlopen>(dlsym(RTLD_NEXT, "dlopen"));
  if (!real) return nullptr;
  return real(name, RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND);
#else
  return dlopen(name, RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND);
#endif
}

Tetrahedralize tetgen_entry() {
  static const Tetrahedralize entry = []() -> Tetrahedralize {
    void* lib = nullptr;
    for (const char* name : {"libtet.so.1.5", NEFEM_TETGEN_LIBRARY})
      if ((lib = open_deep(name))) break;
    if (!lib) return nullptr;
    return reinterpret_cast<Tetrahedralize>(dlsym(lib, "_Z14tetrahedralizePcP8tetgenioS1_S1_S1_"));
  }();
  if (!entry)
    throw Error(ErrorKind::Internal, std::string("cannot load TetGen (libtet.so.1.5, ") +
                                         NEFEM_TETGEN_LIBRARY +
                                         "): install libtet1.5-dev (./run deps)");
  return entry;
}

std::string tetgen_failure(int code) {
  switch (code) {
    case 1:
      return "out of memory; use a coarser spacing";
    case 3:
      return "the boundary facets intersect each other; the surface mesh is not a valid closed "
             "surface";
    case 4:
      return "an input feature is smaller than TetGen's tolerance; the surface mesh has a "
             "near-degenerate facet";
    case 5:
      return "two boundary facets are too close to be meshed without points on the boundary";
    default:
      return "internal error " + std::to_string(code);
  }
}

}  // namespace

TetgenResult tetgen_mesh(const Plc& plc, const TetgenOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const int n = static_cast<int>(plc.nodes.size());
  if (n < 4 || plc.triangles.size() < 4)
    throw_bad_input("tetgen: a closed surface needs at least 4 nodes and 4 triangles");
  if (!plc.sizes.empty() && plc.sizes.size() != plc.nodes.size())
    throw_bad_input("tetgen: " + std::to_string(plc.sizes.size()) + " sizes for " +
                    std::to_string(n) + " nodes");
  for (const auto& t : plc.triangles)
    for (int v : t)
      if (v < 0 || v >= n)
        throw_bad_input("tetgen: a triangle's node id " + std::to_string(v) + " is out of range");

  // TetGen 1.5's own failure path can crash (its clean-up frees twice after a detected
  // self-intersection), so it is never given a PLC that fails the exact check.
  const PlcReport check =
      options.check_input ? check_plc(plc.nodes, plc.triangles, 1) : PlcReport{};
  if (!check.manifold)
    throw TetgenFailure("tetgen: the surface is not a closed manifold: " + check.problem, {}, {});
  if (!check.intersections.empty())
    throw TetgenFailure("tetgen: facets " + std::to_string(check.intersections[0].first) + " and " +
                            std::to_string(check.intersections[0].second) + " intersect",
                        {}, {check.intersections[0].first, check.intersections[0].second});

  tetgenio in, out;
  in.firstnumber = 0;
  in.numberofpoints = n;
  in.pointlist = new REAL[3 * n];
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) in.pointlist[3 * i + k] = plc.nodes[i][k];
  if (!plc.sizes.empty()) {
    in.numberofpointmtrs = 1;
    in.pointmtrlist = new REAL[n];
    for (int i = 0; i < n; ++i) {
      if (!(plc.sizes[i] > 0))
        throw_bad_input("tetgen: size at node " + std::to_string(i) + " is not positive");
      in.pointmtrlist[i] = plc.sizes[i];
    }
  }
  const int nf = static_cast<int>(plc.triangles.size());
  in.numberoffacets = nf;
  in.facetlist = new tetgenio::facet[nf];
  in.facetmarkerlist = new int[nf];
  for (int f = 0; f < nf; ++f) {
    tetgenio::facet& fc = in.facetlist[f];
    tetgenio::init(&fc);
    fc.numberofpolygons = 1;
    fc.polygonlist = new tetgenio::polygon[1];
    tetgenio::init(&fc.polygonlist[0]);
    fc.polygonlist[0].numberofvertices = 3;
    fc.polygonlist[0].vertexlist = new int[3];
    for (int k = 0; k < 3; ++k) fc.polygonlist[0].vertexlist[k] = plc.triangles[f][k];
    in.facetmarkerlist[f] = f + 1;
  }

  char eps[64], quality[64], steiner[64];
  std::snprintf(quality, sizeof quality, "q%.6g/%.6g", options.radius_edge, options.min_dihedral);
  std::snprintf(eps, sizeof eps, "T%.3g", options.epsilon);
  std::string switches = std::string("pYAQz") + quality + eps + (plc.sizes.empty() ? "" : "m");
  if (options.max_steiner >= 0) {
    std::snprintf(steiner, sizeof steiner, "S%ld", options.max_steiner);
    switches += steiner;
  }
  options.cancel.check("the interior mesh (TetGen)");
  {
    StdoutToStderr redirect;
    try {
      tetgen_entry()(switches.data(), &in, &out, nullptr, nullptr);
    } catch (int code) {
      throw TetgenFailure("tetgen -" + switches + ": " + tetgen_failure(code), {}, {});
    }
  }
  options.cancel.check("the interior mesh (TetGen)");

  TetgenResult r;
  if (out.numberofpoints < n)
    throw TetgenFailure("tetgen: " + std::to_string(out.numberofpoints) + " nodes out for " +
                            std::to_string(n) +
                            " in: input nodes were merged (duplicate or too close nodes)",
                        {}, {});
  r.nodes.resize(out.numberofpoints);
  for (int i = 0; i < out.numberofpoints; ++i)
    r.nodes[i] = Vec3(out.pointlist[3 * i], out.pointlist[3 * i + 1], out.pointlist[3 * i + 2]);
  for (int i = 0; i < n; ++i)
    if (r.nodes[i] != plc.nodes[i])
      throw TetgenFailure(
          "tetgen: input node " + std::to_string(i) + " at (" + std::to_string(plc.nodes[i].x()) +
              ", " + std::to_string(plc.nodes[i].y()) + ", " + std::to_string(plc.nodes[i].z()) +
              ") was dropped or renumbered (a duplicate or a node on no facet)",
          {i}, {});

  // Regions: keep those whose boundary tets lie inside the (outward) facets.
  std::map<std::array<int, 3>, int> facet_of;
  for (int f = 0; f < nf; ++f) {
    auto key = plc.triangles[f];
    std::sort(key.begin(), key.end());
    facet_of.emplace(key, f);
  }
  const int nt = out.numberoftetrahedra;
  const int corners = out.numberofcorners;
  const bool attributes = out.numberoftetrahedronattributes > 0;
  std::map<int, int> votes;  // region -> inside minus outside boundary faces
  std::vector<int> region(nt, 0);
  std::vector<std::pair<int, int>> hits;  // (facet, tet) for every tet face that is a facet
  for (int t = 0; t < nt; ++t) {
    const int* v = out.tetrahedronlist + corners * t;
    region[t] =
        attributes
            ? static_cast<int>(out.tetrahedronattributelist[t * out.numberoftetrahedronattributes])
            : 0;
    votes.emplace(region[t], 0);
    for (int i = 0; i < 4; ++i) {
      std::array<int, 3> key{};
      for (int k = 0, m = 0; k < 4; ++k)
        if (k != i) key[m++] = v[k];
      std::sort(key.begin(), key.end());
      const auto it = facet_of.find(key);
      if (it == facet_of.end()) continue;
      hits.emplace_back(it->second, t);
      const auto& f = plc.triangles[it->second];
      const int s = orientation(r.nodes[f[0]], r.nodes[f[1]], r.nodes[f[2]], r.nodes[v[i]]);
      votes[region[t]] += s < 0 ? 1 : (s > 0 ? -1 : 0);
    }
  }
  r.regions = static_cast<int>(votes.size());
  for (const auto& [reg, vote] : votes) r.kept_regions += vote > 0 ? 1 : 0;
  std::vector<char> kept(nf, 0);  // facets that a kept tet has as a face
  for (const auto& [f, t] : hits)
    if (votes[region[t]] > 0) kept[f] = 1;
  for (int t = 0; t < nt; ++t) {
    if (!(votes[region[t]] > 0)) continue;
    const int* v = out.tetrahedronlist + corners * t;
    std::array<int, 4> tet{v[0], v[1], v[2], v[3]};
    if (orientation(r.nodes[tet[0]], r.nodes[tet[1]], r.nodes[tet[2]], r.nodes[tet[3]]) < 0)
      std::swap(tet[2], tet[3]);
    r.tets.push_back(tet);
  }
  if (r.tets.empty())
    throw TetgenFailure("tetgen: no region lies inside the oriented surface", {}, {});
  // -Y keeps the facets unless boundary recovery gives up on a segment: TetGen then leaves a
  // Steiner point on it, and the facets there are no faces of the mesh (a hole at the seam).
  std::vector<int> lost;
  for (int f = 0; f < nf; ++f)
    if (!kept[f]) lost.push_back(f);
  if (!lost.empty()) {
    const std::string what = "tetgen: " + std::to_string(lost.size()) + " of " +
                             std::to_string(nf) +
                             " PLC triangles are not faces of the mesh (a Steiner point left on "
                             "the boundary)";
    throw TetgenBoundaryLost(what, std::move(lost));
  }
  // Steiner points of the regions left out (inside a body) belong to no kept tet: they go, the
  // others keeping their order.
  std::vector<char> used(r.nodes.size(), 0);
  for (const auto& t : r.tets)
    for (int v : t) used[v] = 1;
  std::vector<int> id(r.nodes.size(), -1);
  int next = 0;
  for (std::size_t v = 0; v < r.nodes.size(); ++v)
    if (int(v) < n || used[v]) {
      r.nodes[next] = r.nodes[v];
      id[v] = next++;
    }
  r.nodes.resize(next);
  for (auto& t : r.tets)
    for (int& v : t) v = id[v];
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace nefem::volume
