#include "quadrature/relax.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "core/parallel.hpp"
#include "mesh/volume/improve.hpp"
#include "mesh/volume/plc_check.hpp"

namespace nefem::quad {
namespace {

constexpr double kShortest = 1.0 / 64;  // steps 4x shorter after each undo, down to this

struct Star {
  std::vector<int> tets;
  std::vector<int> neighbours;
};

struct Move {
  int node;
  Vec3 to;
};

class Relaxer {
 public:
  Relaxer(const volume::VolumeMesh& mesh, const std::function<double(const Vec3&)>& h)
      : mesh_(mesh), h_(h), stars_(mesh.boundary.nodes.size()) {
    const auto& cls = mesh.boundary.classes;
    for (int t = 0; t < static_cast<int>(mesh.tets.size()); ++t)
      for (int v : mesh.tets[t])
        if (v < static_cast<int>(cls.size()) && cls[v].on == surface::NodeOn::Volume) {
          stars_[v].tets.push_back(t);
          for (int w : mesh.tets[t])
            if (w != v) stars_[v].neighbours.push_back(w);
        }
    for (auto& s : stars_) {
      std::sort(s.neighbours.begin(), s.neighbours.end());
      s.neighbours.erase(std::unique(s.neighbours.begin(), s.neighbours.end()), s.neighbours.end());
    }
  }

  const Star& star(int v) const { return stars_[v]; }
  bool free(int v) const { return !stars_[v].tets.empty(); }
  int size() const { return static_cast<int>(stars_.size()); }

  // min over v's edges of |p - x_w| / h(midpoint), v at p.
  double figure(int v, const Vec3& p) const {
    double f = std::numeric_limits<double>::infinity();
    for (int w : stars_[v].neighbours) {
      const Vec3& y = mesh_.boundary.nodes[w];
      f = std::min(f, (p - y).norm() / h_(0.5 * (p + y)));
    }
    return f;
  }

  // figure(v, p) if it is above `floor`, else some value <= floor: the edges are taken shortest
  // first, and the search stops at the first one at or below the floor (h varies slowly, so the
  // shortest edge is most often the one). A candidate that cannot beat the floor costs one or two
  // spacing queries instead of one per edge.
  double figure_above(int v, const Vec3& p, double floor) const {
    std::vector<std::pair<double, int>> edges;
    edges.reserve(stars_[v].neighbours.size());
    for (int w : stars_[v].neighbours) edges.emplace_back((p - mesh_.boundary.nodes[w]).norm(), w);
    std::sort(edges.begin(), edges.end());
    double f = std::numeric_limits<double>::infinity();
    for (const auto& [d, w] : edges) {
      f = std::min(f, d / h_(0.5 * (p + mesh_.boundary.nodes[w])));
      if (f <= floor) break;
    }
    return f;
  }

  // Whether every tet of v's star is positively oriented with v at p; its worst mean ratio.
  bool oriented(int v, const Vec3& p, double& worst) const {
    worst = std::numeric_limits<double>::infinity();
    for (int t : stars_[v].tets) {
      std::array<Vec3, 4> y;
      for (int i = 0; i < 4; ++i) {
        const int u = mesh_.tets[t][i];
        y[i] = u == v ? p : mesh_.boundary.nodes[u];
      }
      if (volume::orientation(y[0], y[1], y[2], y[3]) <= 0) return false;
      worst = std::min(worst, volume::mean_ratio(y[0], y[1], y[2], y[3]));
    }
    return true;
  }

  // Where v goes (see relax.hpp), if anywhere.
  std::optional<Vec3> target_of(int v, double f0, const RelaxOptions& o, double scale) const {
    const Vec3& x = mesh_.boundary.nodes[v];
    Vec3 g = Vec3::Zero();
    for (int w : stars_[v].neighbours) {
      const Vec3 d = x - mesh_.boundary.nodes[w];
      const double l = d.norm() / h_(0.5 * (x + mesh_.boundary.nodes[w]));
      if (l < o.target && d.norm() > 0) g += (o.target - l) * d / d.norm();
    }
    if (!(g.norm() > 0)) return std::nullopt;
    double worst0 = 0;
    if (!oriented(v, x, worst0)) return std::nullopt;  // not a valid star to begin with
    // The away direction, and four directions tilted off it: the best figure among the steps
    // that keep the star oriented and its quality.
    const Vec3 d0 = g.normalized();
    const Vec3 e1 = d0.unitOrthogonal(), e2 = d0.cross(e1);
    const double length = scale * (o.target - f0) * h_(x);
    std::optional<Vec3> best;
    double best_f = f0;
    for (const Vec3& d :
         {d0, Vec3((d0 + 0.7 * e1).normalized()), Vec3((d0 - 0.7 * e1).normalized()),
          Vec3((d0 + 0.7 * e2).normalized()), Vec3((d0 - 0.7 * e2).normalized())})
      for (double alpha : {1.0, 0.5, 0.25, 0.125}) {
        const Vec3 p = x + alpha * length * d;
        double worst = 0;
        if (!oriented(v, p, worst) || worst < std::min(worst0, o.min_quality)) continue;
        if (const double f = figure_above(v, p, best_f); f > best_f) {
          best_f = f;
          best = p;
        }
      }
    return best;
  }

 private:
  const volume::VolumeMesh& mesh_;
  const std::function<double(const Vec3&)>& h_;
  std::vector<Star> stars_;
};

}  // namespace

RelaxReport relax_short_edges(const cad::Model& model, volume::VolumeMesh& mesh,
                              std::unique_ptr<ElementRules>& rules,
                              const std::function<double(const Vec3&)>& h, const RelaxOptions& o) {
  RelaxReport rep;
  const Relaxer relax(mesh, h);
  auto& x = mesh.boundary.nodes;
  // figure(v, x_v) per free node, taken again only where v or a neighbour has moved.
  std::vector<double> figure(x.size(), std::numeric_limits<double>::quiet_NaN());
  const auto smallest = [&] {
    double f = 1;
    for (int v = 0; v < relax.size(); ++v)
      if (relax.free(v)) {
        if (std::isnan(figure[v])) figure[v] = relax.figure(v, x[v]);
        f = std::min(f, figure[v]);
      }
    return f;
  };
  rep.before = rep.after = smallest();
  if (!o.enabled || rep.before >= o.target) return rep;
  const int invalid = rules->validity().invalid_tets;
  std::vector<double> scale(x.size(), 1.0);  // of the steps; a move undone is tried 4x shorter
  for (int round = 0; round < o.rounds; ++round) {
    std::vector<std::pair<double, int>> short_nodes;
    for (int v = 0; v < relax.size(); ++v)
      if (relax.free(v) && scale[v] >= kShortest) {
        if (std::isnan(figure[v])) figure[v] = relax.figure(v, x[v]);
        if (const double f = figure[v]; f < o.target) short_nodes.emplace_back(f, v);
      }
    std::sort(short_nodes.begin(), short_nodes.end());
    // No two moved nodes in one tet: each move is judged with its neighbours where they are.
    std::vector<char> taken(mesh.tets.size(), 0);
    std::vector<Move> moves;
    for (const auto& [f0, v] : short_nodes) {
      const auto& tets = relax.star(v).tets;
      if (std::any_of(tets.begin(), tets.end(), [&](int t) { return taken[t] != 0; })) continue;
      const std::optional<Vec3> p = relax.target_of(v, f0, o, scale[v]);
      if (!p) continue;
      for (int t : tets) taken[t] = 1;
      moves.push_back({v, *p});
    }
    if (moves.empty()) break;
    std::vector<Vec3> from;
    for (const Move& m : moves) from.push_back(x[m.node]);
    rebuild_rules(model, mesh, rules, [&] {
      for (const Move& m : moves) x[m.node] = m.to;
    });
    // The moved stars' tets: valid, and (curved) with positive weights at weight_order.
    std::vector<char> bad(moves.size(), 0);
    parallel_for(moves.size(), rules->options().threads, [&](std::size_t i) {
      for (int t : relax.star(moves[i].node).tets) {
        if (!rules->valid(t)) {
          bad[i] = 1;
          return;
        }
        if (!rules->positive_weights(t, o.weight_order)) {
          bad[i] = 1;
          return;
        }
      }
    });
    const int undone = static_cast<int>(std::count(bad.begin(), bad.end(), 1));
    if (undone > 0) {
      rebuild_rules(model, mesh, rules, [&] {
        for (std::size_t i = 0; i < moves.size(); ++i)
          if (bad[i]) {
            x[moves[i].node] = from[i];
            scale[moves[i].node] *= 0.25;
          }
      });
      if (rules->validity().invalid_tets > invalid)  // the undone stars are as they were
        throw Error(ErrorKind::Internal, "relax_short_edges: undoing the moves left " +
                                             std::to_string(rules->validity().invalid_tets) +
                                             " invalid tets");
    }
    for (const Move& m : moves) {  // moved, or tried and put back: taken again either way
      figure[m.node] = std::numeric_limits<double>::quiet_NaN();
      for (int w : relax.star(m.node).neighbours)
        figure[w] = std::numeric_limits<double>::quiet_NaN();
    }
    rep.undone += undone;
    rep.moved += static_cast<int>(moves.size()) - undone;
  }
  rep.after = smallest();
  return rep;
}

}  // namespace nefem::quad
