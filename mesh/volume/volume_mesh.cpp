#include "mesh/volume/volume_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>

#include "core/error.hpp"
#include "mesh/volume/plc_check.hpp"

namespace nefem::volume {

const char* to_string(TetKind k) {
  switch (k) {
    case TetKind::Straight:
      return "straight";
    case TetKind::FaceCone:
      return "face-cone";
    case TetKind::Split:
      return "split";
  }
  return "straight";
}

namespace {

// Throws Error(BadInput) unless (a, b) are two distinct node ids of the mesh.
void check_edge_nodes(const VolumeMesh& mesh, int a, int b, const char* who) {
  const int n = static_cast<int>(mesh.boundary.nodes.size());
  if (a < 0 || b < 0 || a >= n || b >= n || a == b)
    throw_bad_input(std::string(who) + ": (" + std::to_string(a) + ", " + std::to_string(b) +
                    ") is not an edge of " + std::to_string(n) + " nodes");
}

// The tets holding both a and b (the edge's shell), ascending.
std::vector<int> tets_holding(const VolumeMesh& mesh, int a, int b) {
  std::vector<int> shell;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const auto& tet = mesh.tets[t];
    if (std::find(tet.begin(), tet.end(), a) != tet.end() &&
        std::find(tet.begin(), tet.end(), b) != tet.end())
      shell.push_back(static_cast<int>(t));
  }
  return shell;
}

}  // namespace

bool is_boundary_edge(const VolumeMesh& mesh, int a, int b) {
  const auto key = surface::edge_key(a, b);
  if (mesh.boundary.edges.count(key) || mesh.boundary.chains.count(key)) return true;
  for (const auto& f : mesh.boundary.faces) {
    const auto has = [&](int v) {
      return std::find(f.nodes.begin(), f.nodes.end(), v) != f.nodes.end();
    };
    if (has(a) && has(b)) return true;
  }
  return false;
}

int split_interior_edge(VolumeMesh& mesh, int a, int b) {
  auto& nodes = mesh.boundary.nodes;
  const int n = static_cast<int>(nodes.size());
  check_edge_nodes(mesh, a, b, "split_interior_edge");
  if (is_boundary_edge(mesh, a, b))
    throw_bad_input("split_interior_edge: (" + std::to_string(a) + ", " + std::to_string(b) +
                    ") is a boundary edge; splitting it would change the boundary");
  const std::size_t count = mesh.tets.size();
  int m = -1;
  for (std::size_t t = 0; t < count; ++t) {
    auto& tet = mesh.tets[t];
    const auto ia = std::find(tet.begin(), tet.end(), a), ib = std::find(tet.begin(), tet.end(), b);
    if (ia == tet.end() || ib == tet.end()) continue;
    if (m < 0) {
      m = n;
      nodes.push_back(0.5 * (nodes[a] + nodes[b]));
      mesh.boundary.classes.push_back({});
    }
    std::array<int, 4> other = tet;
    other[ib - tet.begin()] = m;
    *ia = m;
    mesh.tets.push_back(other);
  }
  return m;
}

std::optional<EdgeStar> edge_star(const VolumeMesh& mesh, int a, int b) {
  check_edge_nodes(mesh, a, b, "edge_star");
  const auto sorted = [](std::array<int, 3> f) {
    std::sort(f.begin(), f.end());
    return f;
  };
  std::vector<std::pair<std::array<int, 3>, int>> boundary;  // faces through (a, b), sorted
  for (std::size_t f = 0; f < mesh.boundary.faces.size(); ++f) {
    const auto& v = mesh.boundary.faces[f].nodes;
    if (std::find(v.begin(), v.end(), a) != v.end() && std::find(v.begin(), v.end(), b) != v.end())
      boundary.push_back({sorted(v), int(f)});
  }
  EdgeStar star;
  std::vector<std::array<int, 3>> through;  // the shell's faces through (a, b), with repeats
  star.shell = tets_holding(mesh, a, b);
  for (int t : star.shell) {
    const auto& tet = mesh.tets[t];
    for (int i = 0; i < 4; ++i) {
      std::array<int, 3> face{};
      for (int k = 0, j = 0; k < 4; ++k)
        if (k != i) face[j++] = tet[k];
      auto with_apex = tet;
      with_apex[i] = EdgeStar::kApex;
      if (tet[i] == a || tet[i] == b) {
        star.tets.push_back(with_apex);
        continue;
      }
      const auto key = sorted(face);
      through.push_back(key);
      for (const auto& [bf, id] : boundary)
        if (bf == key) {
          star.faces.push_back(id);
          star.face_tets.push_back(star.tets.size());
          star.tets.push_back(with_apex);
        }
    }
  }
  if (star.shell.empty()) return std::nullopt;
  std::sort(through.begin(), through.end());
  for (std::size_t i = 0; i < through.size();) {
    std::size_t j = i;
    while (j < through.size() && through[j] == through[i]) ++j;
    const bool on_boundary = std::any_of(boundary.begin(), boundary.end(),
                                         [&](const auto& bf) { return bf.first == through[i]; });
    if (j - i == 1 ? !on_boundary : (j - i > 2 || on_boundary)) return std::nullopt;
    i = j;
  }
  std::vector<std::pair<int, std::size_t>> by_face;
  for (std::size_t k = 0; k < star.faces.size(); ++k)
    by_face.push_back({star.faces[k], star.face_tets[k]});
  std::sort(by_face.begin(), by_face.end());
  for (std::size_t k = 0; k < by_face.size(); ++k)
    std::tie(star.faces[k], star.face_tets[k]) = by_face[k];
  return star;
}

namespace {

// Normalised volume 6 sqrt(2) V / l_rms^3: 1 on the regular tet, 0 flat, negative inverted.
double normalised_volume(const std::array<Vec3, 4>& y) {
  const double v = (y[1] - y[0]).dot((y[2] - y[0]).cross(y[3] - y[0])) / 6;
  double sq = 0;
  for (int i = 0; i < 4; ++i)
    for (int k = i + 1; k < 4; ++k) sq += (y[i] - y[k]).squaredNorm();
  const double rms = std::sqrt(sq / 6);
  return rms > 0 ? 6 * std::sqrt(2.0) * v / (rms * rms * rms) : 0;
}

// Every triangulation of the polygon i..j (indices into the link), as lists of index triples.
void triangulations(int i, int j, std::vector<std::vector<std::array<int, 3>>>& out) {
  out.clear();
  if (j - i < 2) {
    out.push_back({});
    return;
  }
  for (int m = i + 1; m < j; ++m) {
    std::vector<std::vector<std::array<int, 3>>> left, right;
    triangulations(i, m, left);
    triangulations(m, j, right);
    for (const auto& l : left)
      for (const auto& r : right) {
        auto t = l;
        t.insert(t.end(), r.begin(), r.end());
        t.push_back({i, m, j});
        out.push_back(std::move(t));
      }
  }
}

}  // namespace

std::optional<EdgeRemoval> edge_removal(const VolumeMesh& mesh, int c, int d, int max_link) {
  const auto& x = mesh.boundary.nodes;
  check_edge_nodes(mesh, c, d, "edge_removal");
  if (is_boundary_edge(mesh, c, d)) return std::nullopt;
  EdgeRemoval out;
  std::vector<std::pair<int, int>> link_edges;
  double shell_volume = 0;
  out.shell = tets_holding(mesh, c, d);
  for (int t : out.shell) {
    const auto& tet = mesh.tets[t];
    std::array<int, 2> uv{};
    int j = 0;
    for (int w : tet)
      if (w != c && w != d) uv[j++] = w;
    link_edges.push_back({uv[0], uv[1]});
    shell_volume +=
        (x[tet[1]] - x[tet[0]]).dot((x[tet[2]] - x[tet[0]]).cross(x[tet[3]] - x[tet[0]]));
  }
  const int k = static_cast<int>(link_edges.size());
  if (k < 3 || k > max_link) return std::nullopt;
  // The link as a cycle: every vertex in exactly two link edges.
  std::vector<int> ring{link_edges[0].first, link_edges[0].second};
  std::vector<char> used(k, 0);
  used[0] = 1;
  while (static_cast<int>(ring.size()) < k) {
    bool found = false;
    for (int e = 0; e < k && !found; ++e) {
      if (used[e]) continue;
      const auto [u, v] = link_edges[e];
      if (u == ring.back() || v == ring.back()) {
        const int next = u == ring.back() ? v : u;
        if (std::find(ring.begin(), ring.end(), next) != ring.end()) return std::nullopt;
        ring.push_back(next);
        used[e] = 1;
        found = true;
      }
    }
    if (!found) return std::nullopt;
  }
  {  // the last link edge closes the ring
    int e = 0;
    while (e < k && used[e]) ++e;
    const auto [u, v] = link_edges[e];
    if (!((u == ring.back() && v == ring.front()) || (v == ring.back() && u == ring.front())))
      return std::nullopt;
  }
  std::vector<std::vector<std::array<int, 3>>> all;
  triangulations(0, k - 1, all);
  bool any = false;
  for (const auto& tri : all) {
    std::vector<std::array<int, 4>> tets;
    double worst = 1e300, volume = 0;
    bool ok = true;
    for (const auto& t : tri) {
      std::array<int, 3> f{ring[t[0]], ring[t[1]], ring[t[2]]};
      const int sc = orientation(x[f[0]], x[f[1]], x[f[2]], x[c]);
      const int sd = orientation(x[f[0]], x[f[1]], x[f[2]], x[d]);
      if (sc == 0 || sd == 0 || sc == sd) {
        ok = false;
        break;
      }
      std::array<int, 4> tc{f[0], f[1], f[2], c}, td{f[0], f[1], f[2], d};
      if (sc < 0) std::swap(tc[1], tc[2]);
      if (sd < 0) std::swap(td[1], td[2]);
      for (const auto& tet : {tc, td}) {
        const std::array<Vec3, 4> y{x[tet[0]], x[tet[1]], x[tet[2]], x[tet[3]]};
        worst = std::min(worst, normalised_volume(y));
        volume += (y[1] - y[0]).dot((y[2] - y[0]).cross(y[3] - y[0]));
        tets.push_back(tet);
      }
    }
    // Positive tets of the shell's volume tile the shell (a triangulation that folds over
    // itself covers some of it twice).
    if (!ok || std::abs(volume - shell_volume) > 1e-9 * shell_volume) continue;
    if (!any || worst > out.quality) {
      out.tets = std::move(tets);
      out.quality = worst;
      any = true;
    }
  }
  if (!any) return std::nullopt;
  return out;
}

std::optional<FaceFlip> face_flip(const VolumeMesh& mesh, int t, int opposite) {
  if (t < 0 || t >= static_cast<int>(mesh.tets.size()) || opposite < 0 || opposite > 3)
    throw_bad_input("face_flip: tet " + std::to_string(t) + " vertex " + std::to_string(opposite) +
                    " of " + std::to_string(mesh.tets.size()) + " tets");
  const auto& x = mesh.boundary.nodes;
  const auto& tt = mesh.tets[t];
  const int a = tt[opposite];
  std::array<int, 3> f{};
  for (int i = 0, k = 0; i < 4; ++i)
    if (i != opposite) f[k++] = tt[i];
  int u = -1;
  for (int s : tets_holding(mesh, f[0], f[1])) {
    const auto& v = mesh.tets[s];
    if (s != t && std::find(v.begin(), v.end(), f[2]) != v.end()) u = s;
  }
  if (u < 0) return std::nullopt;  // a boundary face
  int b = -1;
  for (int v : mesh.tets[u])
    if (v != f[0] && v != f[1] && v != f[2]) b = v;
  const int s0 = orientation(x[a], x[b], x[f[0]], x[f[1]]);
  const int s1 = orientation(x[a], x[b], x[f[1]], x[f[2]]);
  const int s2 = orientation(x[a], x[b], x[f[2]], x[f[0]]);
  if (s0 == 0 || s0 != s1 || s1 != s2) return std::nullopt;
  FaceFlip out;
  out.shell = {std::min(t, u), std::max(t, u)};
  for (int k = 0; k < 3; ++k) {
    std::array<int, 4> n{a, b, f[k], f[(k + 1) % 3]};
    if (s0 < 0) std::swap(n[2], n[3]);
    out.tets.push_back(n);
  }
  return out;
}

std::vector<int> replace_tets(VolumeMesh& mesh, const std::vector<int>& old,
                              const std::vector<std::array<int, 4>>& tets,
                              const std::vector<Vec3>& points) {
  const int nodes = static_cast<int>(mesh.boundary.nodes.size());
  const int fresh = static_cast<int>(points.size());
  for (int t : old)
    if (t < 0 || t >= static_cast<int>(mesh.tets.size()))
      throw_bad_input("replace_tets: tet " + std::to_string(t) + " of " +
                      std::to_string(mesh.tets.size()));
  for (const auto& tet : tets)
    for (int v : tet)
      if (v >= nodes || v < -fresh)
        throw_bad_input("replace_tets: node " + std::to_string(v) + " (" + std::to_string(nodes) +
                        " nodes, " + std::to_string(fresh) + " new)");
  for (const Vec3& p : points) {
    mesh.boundary.nodes.push_back(p);
    mesh.boundary.classes.push_back({});
  }
  std::vector<int> ids;
  for (std::size_t k = 0; k < tets.size(); ++k) {
    auto tet = tets[k];
    for (int& v : tet)
      if (v < 0) v = nodes - v - 1;
    if (k < old.size()) {
      mesh.tets[old[k]] = tet;
      ids.push_back(old[k]);
    } else {
      ids.push_back(static_cast<int>(mesh.tets.size()));
      mesh.tets.push_back(tet);
    }
  }
  for (std::size_t k = tets.size(); k < old.size(); ++k) mesh.tets[old[k]] = kDeadTet;
  return ids;
}

std::vector<int> remove_dead_tets(VolumeMesh& mesh) {
  std::vector<int> map(mesh.tets.size(), -1);
  std::size_t kept = 0;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    if (mesh.tets[t] == kDeadTet) continue;
    map[t] = static_cast<int>(kept);
    mesh.tets[kept++] = mesh.tets[t];
  }
  mesh.tets.resize(kept);
  return map;
}

}  // namespace nefem::volume
