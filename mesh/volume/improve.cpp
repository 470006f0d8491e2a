#include "mesh/volume/improve.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <tuple>
#include <utility>

#include "mesh/surface/boundary_mesh.hpp"
#include "mesh/volume/plc_check.hpp"

namespace nefem::volume {

double mean_ratio(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const double v = (b - a).dot((c - a).cross(d - a)) / 6;
  const double l2 = (b - a).squaredNorm() + (c - a).squaredNorm() + (d - a).squaredNorm() +
                    (c - b).squaredNorm() + (d - b).squaredNorm() + (d - c).squaredNorm();
  if (!(l2 > 0)) return 0;
  const double q = 12 * std::cbrt(9 * v * v) / l2;
  return v < 0 ? -q : q;
}

namespace {

using Tet = std::array<int, 4>;
using Edge = std::pair<int, int>;
using Tri = std::array<int, 3>;

Edge edge(int a, int b) {
  return surface::edge_key(a, b);
}
Tri tri(int a, int b, int c) {
  Tri t{a, b, c};
  std::sort(t.begin(), t.end());
  return t;
}

struct Mesh {
  std::vector<Vec3>& x;
  std::vector<Tet>& tets;
  const std::function<double(const Vec3&)>& h;
  std::vector<std::vector<int>> around;  // node -> its alive tets (may hold dead ones: filtered)
  std::vector<char> dead_tet, dead_node;

  Mesh(std::vector<Vec3>& nodes, std::vector<Tet>& t,
       const std::function<double(const Vec3&)>& size)
      : x(nodes),
        tets(t),
        h(size),
        around(nodes.size()),
        dead_tet(t.size(), 0),
        dead_node(nodes.size(), 0) {
    for (std::size_t i = 0; i < tets.size(); ++i)
      for (int v : tets[i]) around[v].push_back(int(i));
  }
  std::vector<int> star(int v) const {
    std::vector<int> s;
    for (int t : around[v])
      if (!dead_tet[t]) s.push_back(t);
    std::sort(s.begin(), s.end());
    s.erase(std::unique(s.begin(), s.end()), s.end());
    return s;
  }
  double normalized(const Vec3& pa, const Vec3& pb) const {
    return (pb - pa).norm() / h(0.5 * (pa + pb));
  }
};

bool has(const Tet& t, int v) {
  return std::find(t.begin(), t.end(), v) != t.end();
}

// The link condition Lk(a) ∩ Lk(b) = Lk(ab) on the stars of a and b.
bool link_condition(const std::vector<Tet>& tets, int a, int b, const std::vector<int>& sa,
                    const std::vector<int>& sb) {
  std::set<int> va, vab;
  std::set<Edge> ea, eab;
  std::set<Tri> fa;
  for (int t : sa) {
    const Tet& v = tets[t];
    std::array<int, 3> o{};
    int k = 0;
    for (int w : v)
      if (w != a) o[k++] = w;
    const bool shared = has(v, b);
    for (int w : o)
      if (w != b) (shared ? vab : va).insert(w);
    for (int i = 0; i < 3; ++i)
      for (int j = i + 1; j < 3; ++j)
        if (o[i] != b && o[j] != b) (shared ? eab : ea).insert(edge(o[i], o[j]));
    if (!shared) fa.insert(tri(o[0], o[1], o[2]));
  }
  for (int t : sb) {
    const Tet& v = tets[t];
    if (has(v, a)) continue;
    std::array<int, 3> o{};
    int k = 0;
    for (int w : v)
      if (w != b) o[k++] = w;
    for (int w : o)
      if (va.count(w) && !vab.count(w)) return false;
    for (int i = 0; i < 3; ++i)
      for (int j = i + 1; j < 3; ++j) {
        const Edge e = edge(o[i], o[j]);
        if (ea.count(e) && !eab.count(e)) return false;
      }
    if (fa.count(tri(o[0], o[1], o[2]))) return false;
  }
  return true;
}

// Smallest normalised edge and worst mean ratio of tets (with node `moved` at `at`).
std::pair<double, double> star_quality(const Mesh& m, const std::vector<Tet>& tets, int moved,
                                       const Vec3& at) {
  double shortest = std::numeric_limits<double>::infinity(), worst = 1;
  const auto pos = [&](int v) -> const Vec3& { return v == moved ? at : m.x[v]; };
  for (const Tet& t : tets) {
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j)
        shortest = std::min(shortest, m.normalized(pos(t[i]), pos(t[j])));
    worst = std::min(worst, mean_ratio(pos(t[0]), pos(t[1]), pos(t[2]), pos(t[3])));
  }
  return {shortest, worst};
}

// A collapse of b into a, whatever a's new position, and the old stars' quality.
struct Plan {
  int a, b;
  EdgeCollapse c;
  double old_short, old_worst;
};

std::optional<Plan> plan(const Mesh& m, int a, int b) {
  std::optional<EdgeCollapse> c = plan_collapse(m.tets, a, b, m.star(a), m.star(b));
  if (!c) return std::nullopt;
  Plan p{a, b, std::move(*c), 0, 0};
  std::tie(p.old_short, p.old_worst) = star_quality(m, p.c.before, -1, Vec3::Zero());
  return p;
}

// Carries out the plan with a at `to`; false (nothing changed) unless every test holds.
bool try_collapse(Mesh& m, const Plan& p, const Vec3& to, const CollapseOptions& opt) {
  const int a = p.a, b = p.b;
  const auto pos = [&](int v) -> const Vec3& { return v == a ? to : m.x[v]; };
  for (const Tet& t : p.c.after)
    if (orientation(pos(t[0]), pos(t[1]), pos(t[2]), pos(t[3])) <= 0) return false;
  const auto [new_short, new_worst] = star_quality(m, p.c.after, a, to);
  if (!(new_short > p.old_short) || new_worst < std::min(p.old_worst, opt.min_quality))
    return false;
  m.x[a] = to;
  for (int t : p.c.gone) m.dead_tet[t] = 1;
  for (int t : p.c.changed) {
    std::replace(m.tets[t].begin(), m.tets[t].end(), b, a);
    m.around[a].push_back(t);
  }
  m.around[b].clear();
  m.dead_node[b] = 1;
  return true;
}

// The edge (a, b), a < b, b free: into the fixed end where a is fixed; else at the midpoint, at
// a, or at b, the first that passes.
bool collapse(Mesh& m, int a, int b, int first_free, const CollapseOptions& opt) {
  const std::optional<Plan> p = plan(m, a, b);
  if (!p) return false;
  if (a < first_free) return try_collapse(m, *p, m.x[a], opt);
  const Vec3 xa = m.x[a], xb = m.x[b];
  return try_collapse(m, *p, 0.5 * (xa + xb), opt) || try_collapse(m, *p, xa, opt) ||
         try_collapse(m, *p, xb, opt);
}

}  // namespace

std::optional<EdgeCollapse> plan_collapse(const std::vector<Tet>& tets, int a, int b,
                                          const std::vector<int>& star_a,
                                          const std::vector<int>& star_b) {
  bool joined = false;
  for (int t : star_a) joined = joined || has(tets[t], b);
  if (!joined || !link_condition(tets, a, b, star_a, star_b)) return std::nullopt;
  EdgeCollapse c;
  for (int t : star_a) c.before.push_back(tets[t]);
  for (int t : star_b)
    if (!has(tets[t], a)) c.before.push_back(tets[t]);
  for (int t : star_a) {
    if (has(tets[t], b))
      c.gone.push_back(t);
    else
      c.after.push_back(tets[t]);
  }
  for (int t : star_b)
    if (!has(tets[t], a)) {
      Tet v = tets[t];
      std::replace(v.begin(), v.end(), b, a);
      c.after.push_back(v);
      c.changed.push_back(t);
    }
  return c;
}

CollapseReport collapse_short_edges(std::vector<Vec3>& nodes, std::vector<Tet>& tets,
                                    int first_free, const std::function<double(const Vec3&)>& h,
                                    const CollapseOptions& options, double h_slope) {
  CollapseReport rep;
  if (!options.enabled || first_free >= static_cast<int>(nodes.size())) return rep;
  Mesh m(nodes, tets, h);
  std::vector<Edge> edges;
  std::vector<double> node_h;
  for (int round = 0; round < options.rounds; ++round) {
    edges.clear();
    for (std::size_t t = 0; t < tets.size(); ++t) {
      if (m.dead_tet[t]) continue;
      const Tet& v = tets[t];
      for (int i = 0; i < 4; ++i)
        for (int j = i + 1; j < 4; ++j) {
          const Edge e = edge(v[i], v[j]);
          if (e.second >= first_free) edges.push_back(e);
        }
    }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    // With a slope bound L, h(m) <= h(x_a) + L l / 2 (and the same from b): an edge with
    // l >= min_edge (min(h_a, h_b) + L l / 2) is not short, whatever h(m) is.
    node_h.assign(h_slope >= 0 ? nodes.size() : 0, -1.0);
    const auto size_at = [&](int v) {
      if (node_h[v] < 0) node_h[v] = h(nodes[v]);
      return node_h[v];
    };
    std::vector<std::tuple<double, int, int>> shorts;
    for (const auto& [a, b] : edges) {
      if (h_slope >= 0) {
        const double l = (nodes[b] - nodes[a]).norm();
        const double bound = std::min(size_at(a), size_at(b)) + 0.5 * h_slope * l;
        if (l >= options.min_edge * bound * (1 + 1e-9)) continue;
      }
      const double l = m.normalized(nodes[a], nodes[b]);
      if (l < options.min_edge) shorts.emplace_back(l, a, b);
    }
    std::sort(shorts.begin(), shorts.end());
    if (round == 0) rep.candidates = static_cast<int>(shorts.size());
    int made = 0;
    for (const auto& [l, a, b] : shorts) {
      if (m.dead_node[a] || m.dead_node[b]) continue;
      if (m.normalized(nodes[a], nodes[b]) >= options.min_edge) continue;  // a moved
      if (collapse(m, a, b, first_free, options)) ++made;
    }
    rep.collapsed += made;
    if (made == 0) break;
  }
  if (rep.collapsed == 0) return rep;
  // Close the gaps: free nodes keep their order.
  std::vector<int> id(nodes.size(), -1);
  std::vector<Vec3> kept;
  for (std::size_t v = 0; v < nodes.size(); ++v)
    if (!m.dead_node[v]) {
      id[v] = static_cast<int>(kept.size());
      kept.push_back(nodes[v]);
    }
  std::vector<Tet> out;
  for (std::size_t t = 0; t < tets.size(); ++t)
    if (!m.dead_tet[t])
      out.push_back({id[tets[t][0]], id[tets[t][1]], id[tets[t][2]], id[tets[t][3]]});
  nodes = std::move(kept);
  tets = std::move(out);
  return rep;
}

}  // namespace nefem::volume
