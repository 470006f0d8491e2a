#include "quadrature/collapse.hpp"

#include <algorithm>
#include <array>
#include <limits>
#include <set>
#include <tuple>
#include <utility>
#include <vector>

#include "mesh/surface/boundary_mesh.hpp"
#include "mesh/volume/improve.hpp"
#include "mesh/volume/plc_check.hpp"

namespace nefem::quad {
namespace {

using Tet = std::array<int, 4>;

// Whether the short edges `now` are better than `was` (both ascending): at the first place
// where they differ, `now` is longer or has run out.
bool shorter_fewer(const std::vector<double>& now, const std::vector<double>& was) {
  for (std::size_t i = 0; i < was.size(); ++i) {
    if (i == now.size()) return true;
    if (now[i] != was[i]) return now[i] > was[i];
  }
  return false;
}

// A star's figures: its edges' normalised lengths below min_edge (ascending), its worst mean
// ratio.
struct Score {
  std::vector<double> shorts;
  double worst = 0;
};

// One planned collapse: r goes into s, s goes to `to`.
struct Change {
  int s, r;
  Vec3 to;
  volume::EdgeCollapse c;
  std::vector<int> kept;  // s's tets without r: they stay, with s at `to`
};

class Collapser {
 public:
  Collapser(const volume::VolumeMesh& mesh, const std::function<double(const Vec3&)>& h)
      : mesh_(mesh), h_(h), around_(mesh.boundary.nodes.size()) {
    for (int t = 0; t < static_cast<int>(mesh.tets.size()); ++t)
      for (int v : mesh.tets[t]) around_[v].push_back(t);
    for (int v = 0; v < size(); ++v)
      if (!free(v)) first_removable_ = v + 1;
  }

  int size() const { return static_cast<int>(mesh_.boundary.nodes.size()); }
  bool free(int v) const {
    const auto& cls = mesh_.boundary.classes;
    return v >= static_cast<int>(cls.size()) || cls[v].on == surface::NodeOn::Volume;
  }
  // Free nodes above every other node: removing them leaves the boundary's ids as they are.
  bool removable(int v) const { return v >= first_removable_ && free(v); }
  const std::vector<int>& star(int v) const { return around_[v]; }

  double normalized(const Vec3& a, const Vec3& b) const {
    return (b - a).norm() / h_(0.5 * (a + b));
  }

  // The short edges with a free end, shortest first (ties by ids).
  std::vector<std::tuple<double, int, int>> short_edges(double below) const {
    std::set<std::pair<int, int>> edges;
    for (const Tet& t : mesh_.tets)
      for (int i = 0; i < 4; ++i)
        for (int k = i + 1; k < 4; ++k)
          if (free(t[i]) || free(t[k])) edges.insert(surface::edge_key(t[i], t[k]));
    std::vector<std::tuple<double, int, int>> out;
    const auto& x = mesh_.boundary.nodes;
    for (const auto& [a, b] : edges)
      if (const double l = normalized(x[a], x[b]); l < below) out.emplace_back(l, a, b);
    std::sort(out.begin(), out.end());
    return out;
  }

  // The normalised lengths below `below` of the edges of `tets` (each edge once), ascending, and
  // the tets' worst mean ratio; node `moved` at `at`.
  Score quality(const std::vector<Tet>& tets, int moved, const Vec3& at, double below) const {
    const auto pos = [&](int v) -> const Vec3& {
      return v == moved ? at : mesh_.boundary.nodes[v];
    };
    std::set<std::pair<int, int>> edges;
    double worst = 1;
    for (const Tet& t : tets) {
      for (int i = 0; i < 4; ++i)
        for (int k = i + 1; k < 4; ++k) edges.insert(surface::edge_key(t[i], t[k]));
      worst = std::min(worst, volume::mean_ratio(pos(t[0]), pos(t[1]), pos(t[2]), pos(t[3])));
    }
    std::vector<double> shorts;
    for (const auto& [a, b] : edges)
      if (const double l = normalized(pos(a), pos(b)); l < below) shorts.push_back(l);
    std::sort(shorts.begin(), shorts.end());
    return {std::move(shorts), worst};
  }

  // The best collapse that removes a free end r of the edge (a, b) into the other end or into
  // any other neighbour s of r (collapse.hpp), (s, r) not in `refused`: among those that pass,
  // the one whose new star has the better short edges (shorter_fewer), then the better worst
  // mean ratio.
  std::optional<Change> plan(int a, int b, const FreeCollapseOptions& o,
                             const std::set<std::pair<int, int>>& refused) const {
    std::optional<Change> best;
    Score best_score;
    for (int r : {b, a}) {
      if (!removable(r)) continue;
      std::set<int> into;
      for (int t : star(r))
        for (int v : mesh_.tets[t])
          if (v != r) into.insert(v);
      for (int s : into) {
        if (refused.count(surface::edge_key(s, r))) continue;
        std::optional<volume::EdgeCollapse> c =
            volume::plan_collapse(mesh_.tets, s, r, star(s), star(r));
        if (!c) continue;
        const Score old = quality(c->before, -1, Vec3::Zero(), o.min_edge);
        const auto& x = mesh_.boundary.nodes;
        std::vector<Vec3> places{x[s]};
        if (free(s)) places = {0.5 * (x[s] + x[r]), x[s], x[r]};
        for (const Vec3& p : places) {
          const auto pos = [&](int v) -> const Vec3& { return v == s ? p : x[v]; };
          if (!std::all_of(c->after.begin(), c->after.end(), [&](const Tet& t) {
                return volume::orientation(pos(t[0]), pos(t[1]), pos(t[2]), pos(t[3])) > 0;
              }))
            continue;
          const Score now = quality(c->after, s, p, o.min_edge);
          if (!shorter_fewer(now.shorts, old.shorts) ||
              now.worst < std::min(old.worst, o.min_quality))
            continue;
          if (best && !(shorter_fewer(now.shorts, best_score.shorts) ||
                        (now.shorts == best_score.shorts && now.worst > best_score.worst)))
            continue;
          best = Change{s, r, p, *c, {}};
          best_score = now;
          break;  // the first place that passes, for this s
        }
      }
    }
    if (best)
      for (int t : star(best->s))
        if (std::find(best->c.gone.begin(), best->c.gone.end(), t) == best->c.gone.end())
          best->kept.push_back(t);
    return best;
  }

 private:
  const volume::VolumeMesh& mesh_;
  const std::function<double(const Vec3&)>& h_;
  std::vector<std::vector<int>> around_;
  int first_removable_ = 0;
};

// Carries out `which` on the mesh; returns each change's new star (s's tets) by their new ids.
std::vector<std::vector<int>> apply_changes(volume::VolumeMesh& mesh,
                                            const std::vector<const Change*>& which) {
  for (const Change* ch : which) {
    mesh.boundary.nodes[ch->s] = ch->to;
    for (int t : ch->c.gone) mesh.tets[t] = volume::kDeadTet;
    for (int t : ch->c.changed)
      std::replace(mesh.tets[t].begin(), mesh.tets[t].end(), ch->r, ch->s);
  }
  const std::vector<int> renumbered = volume::remove_dead_tets(mesh);
  std::vector<std::vector<int>> made;
  for (const Change* ch : which) {
    std::vector<int> ids;
    for (int t : ch->kept) ids.push_back(renumbered[t]);
    for (int t : ch->c.changed) ids.push_back(renumbered[t]);
    made.push_back(std::move(ids));
  }
  return made;
}

// Removes the nodes marked in `gone` (free, above every other node), closing up the ids.
void close_up(volume::VolumeMesh& mesh, const std::vector<char>& gone) {
  std::vector<int> id(mesh.boundary.nodes.size(), -1);
  std::vector<Vec3> nodes;
  std::vector<surface::NodeClass> classes;
  const auto& cls = mesh.boundary.classes;
  for (std::size_t v = 0; v < mesh.boundary.nodes.size(); ++v) {
    if (gone[v]) continue;
    id[v] = static_cast<int>(nodes.size());
    nodes.push_back(mesh.boundary.nodes[v]);
    if (v < cls.size()) classes.push_back(cls[v]);
  }
  mesh.boundary.nodes = std::move(nodes);
  mesh.boundary.classes = std::move(classes);
  for (Tet& t : mesh.tets)
    for (int& v : t) v = id[v];
}

}  // namespace

FreeCollapseReport collapse_free_edges(const cad::Model& model, volume::VolumeMesh& mesh,
                                       std::unique_ptr<ElementRules>& rules,
                                       const std::function<double(const Vec3&)>& h,
                                       const FreeCollapseOptions& o) {
  FreeCollapseReport rep;
  const auto smallest = [&] {
    const auto e = Collapser(mesh, h).short_edges(1);
    return e.empty() ? 1.0 : std::get<0>(e.front());
  };
  rep.before = rep.after = smallest();
  if (!o.enabled || rep.before >= o.min_edge) return rep;
  // Collapses undone, by their nodes (s, r): not planned again (ids hold until close_up).
  std::set<std::pair<int, int>> refused;
  std::vector<char> gone(mesh.boundary.nodes.size(), 0);
  for (int round = 0; round < o.rounds; ++round) {
    const Collapser col(mesh, h);
    std::vector<Change> changes;
    std::vector<char> taken(mesh.tets.size(), 0);
    const auto free_of = [&](const std::vector<int>& tets) {
      return std::none_of(tets.begin(), tets.end(), [&](int t) { return taken[t] != 0; });
    };
    for (const auto& [l, a, b] : col.short_edges(o.min_edge)) {
      if (gone[a] || gone[b] || !free_of(col.star(a)) || !free_of(col.star(b))) continue;
      std::optional<Change> ch = col.plan(a, b, o, refused);
      // s may be a third node: its star must be free too (else next round).
      if (!ch || !free_of(col.star(ch->s))) continue;
      for (int v : {ch->s, ch->r})
        for (int t : col.star(v)) taken[t] = 1;
      changes.push_back(std::move(*ch));
    }
    if (changes.empty()) break;
    const volume::VolumeMesh before = mesh;
    std::vector<const Change*> all;
    for (const auto& c : changes) all.push_back(&c);
    std::vector<std::vector<int>> made;
    rebuild_rules(model, mesh, rules, [&] { made = apply_changes(mesh, all); });
    std::vector<const Change*> good;
    for (std::size_t k = 0; k < all.size(); ++k) {
      if (std::all_of(made[k].begin(), made[k].end(), [&](int t) {
            return rules->valid(t) && rules->positive_weights(t, o.weight_order);
          }))
        good.push_back(all[k]);
      else
        refused.insert(surface::edge_key(all[k]->s, all[k]->r));
    }
    if (good.size() < all.size())
      rebuild_rules(model, mesh, rules, [&] {
        mesh = before;
        apply_changes(mesh, good);
      });
    for (const Change* g : good) gone[g->r] = 1;
    rep.collapsed += static_cast<int>(good.size());
    rep.undone += static_cast<int>(all.size() - good.size());
  }
  if (rep.collapsed > 0) rebuild_rules(model, mesh, rules, [&] { close_up(mesh, gone); });
  rep.after = smallest();
  return rep;
}

}  // namespace nefem::quad
