// The NEFEM surface remesher: collapses across CAD curves, flips (remesh.hpp).
#include "mesh/surface/remesh.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <tuple>

#include "core/bezier.hpp"
#include "core/error.hpp"
#include "mesh/surface/traverse.hpp"

namespace nefem::surface {
namespace {

using Tri = std::array<int, 3>;

// A move may make a triangle see its cells worse only down to this (n_straight . n_exact, about
// 35 degrees): smoothing must not make the layer's tetrahedra harder to place.
constexpr double kMoveSight = 0.8;
// The retries move an end of a short edge away from the other only below this: from 0.5 to
// 0.6 h it moved the blunt wing's nodes in its box to where the layer left two triangles to
// TetGen (the volume's min normalised edge 0.598 -> 0.227).
constexpr double kApartBelow = 0.5;
// The most nodes a cluster of short edges may have for collapse_cluster to take it whole.
constexpr std::size_t kClusterMax = 4;
// GS-points whose worst cell is flatter than this slide along their CAD edge (slide_pass).
constexpr double kSlideBelow = 0.3;
// How far (times the edge's length) a GS-point may slide off its path's plane.
constexpr double kSlideSide = 0.01;

// What the remesher's check asks of an operation's new triangles besides their cells,
// Algorithm 1, their edges' lengths and the covered areas.
struct Tests {
  bool shape = true;  // no new triangle flatter than `floor`
  bool sight = true;  // the visibility test
  double floor = -1;  // < 0: min(min_quality, the flattest triangle the operation replaces)
};

double quality(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double l = (b - a).squaredNorm() + (c - b).squaredNorm() + (a - c).squaredNorm();
  return l > 0 ? 2 * std::sqrt(3.0) * (b - a).cross(c - a).norm() / l : 0;
}

std::string describe(const NodeClass& c) {
  switch (c.on) {
    case NodeOn::Face:
      return "face " + std::to_string(c.entity);
    case NodeOn::Edge:
      return "CAD edge " + std::to_string(c.entity);
    case NodeOn::Vertex:
      return "CAD vertex " + std::to_string(c.entity);
    case NodeOn::Volume:
      break;
  }
  return "the volume";
}

// The single curve of an edge whose path has one piece.
EdgeCurveSpec curve_of(const SubEdgeSpec& q) {
  EdgeCurveSpec s;
  s.kind = q.kind;
  s.face = q.face;
  s.uv0 = q.uv0;
  s.uv1 = q.uv1;
  s.edge = q.edge;
  s.t0 = q.t0;
  s.t1 = q.t1;
  s.cubic = q.cubic;
  return s;
}

class Remesher {
 public:
  Remesher(const cad::Model& m, const RawSurface& raw, const Spacing& h, const RemeshOptions& o)
      : m_(m), atlas_(m, raw), h_(h), o_(o), base_(build_boundary(m, raw)) {
    atlas_.set_trim_cubics(o.trim_cubics);
    node_tris_.resize(atlas_.num_nodes());
    for (const auto& f : base_.faces) {
      const int i = static_cast<int>(tris_.size());
      tris_.push_back(f.nodes);
      alive_.push_back(true);
      SubMesh s;
      s.cells = f.cells;
      for (const auto& c : f.cells)
        for (const Vec2& uv : c.uv) {
          const Vec3 n = atlas_.normal(c.face, uv);
          if (std::isfinite(n.x())) s.corner_normals.push_back(n);
        }
      sub_.push_back(std::move(s));
      for (int v : f.nodes) node_tris_[v].push_back(i);
    }
    // Every operation keeps the orientation: it must hold in the standard mesh already.
    std::map<std::pair<int, int>, int> directed;  // directed edge -> its triangle
    for (std::size_t i = 0; i < tris_.size(); ++i) {
      const Tri& t = tris_[i];
      for (int k = 0; k < 3; ++k) {
        const auto [it, fresh] = directed.emplace(std::pair{t[k], t[(k + 1) % 3]}, int(i));
        if (!fresh)
          throw Error(
              ErrorKind::MeshingFailure,
              m.name() + ": remesh: the standard surface is not consistently oriented " +
                  "(its edge (" + std::to_string(t[k]) + ", " + std::to_string(t[(k + 1) % 3]) +
                  ") is used twice in the same direction, by triangles on CAD faces " +
                  std::to_string(base_.faces[it->second].cells.front().face) + " and " +
                  std::to_string(base_.faces[i].cells.front().face) + "); try another --size");
      }
    }
  }

  BoundaryMesh run(RemeshReport& rep) {
    for (int pass = 0; pass < o_.passes; ++pass) {
      o_.cancel.check("the NEFEM remesher");
      const int before = rep.collapses + rep.flips + rep.moves + rep.splits;
      if (o_.split) split_pass(rep);
      collapse_pass(rep);
      flip_pass(rep);
      if (o_.smooth) smooth_pass(rep);
      if (rep.collapses + rep.flips + rep.moves + rep.splits == before) break;
    }
    // The edges left below collapse_below are tried again with the further collapses (only now:
    // during the passes they would take edges that the passes' own operations take better).
    const bool retry =
        o_.retry && !edges_where([&](double l) { return l < o_.collapse_below; }).empty();
    sight_retry_ = retry;  // the visibility test's second way, for the retries only
    if (retry) collapse_pass(rep, true);
    // Moves and collapses can leave short edges that no collapse has tried yet: try them, so
    // that every edge left short has its reason.
    for (int round = 0; round < 4 && untried_short(); ++round) collapse_pass(rep, o_.retry);
    if (o_.slide) slide_pass(rep);
    return output(rep);
  }

 private:
  double length(int a, int b) const {
    const Vec3 &xa = atlas_.x(a), &xb = atlas_.x(b);
    return (xa - xb).norm() / h_(0.5 * (xa + xb));
  }

  double tri_quality(const Tri& t) const {
    return quality(atlas_.x(t[0]), atlas_.x(t[1]), atlas_.x(t[2]));
  }

  std::set<int> link(int v) const {
    std::set<int> s;
    for (int t : node_tris_[v])
      for (int w : tris_[t])
        if (w != v) s.insert(w);
    return s;
  }

  // The path from a to b (cached by the ordered key).
  const std::optional<Path>& path(int a, int b, std::string* why) {
    const auto key = edge_key(a, b);
    auto it = paths_.find(key);
    if (it == paths_.end()) {
      std::string reason;
      it = paths_.emplace(key, atlas_.trace(key.first, key.second, &reason)).first;
      reasons_[key] = reason;
    }
    if (why && !it->second) *why = "no path for edge: " + reasons_[key];
    return it->second;
  }

  // The sub-mesh of triangle t, with the caller's cell test applied (both cached per triangle:
  // the test is costly and the same triangle is tried by many operations).
  // A triangle's key in the sub-mesh cache: its nodes from the smallest, the order kept.
  static Tri cache_key(Tri t) {
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    return t;
  }

  std::optional<SubMesh> submesh(Tri t, std::string* why) {
    t = cache_key(t);
    auto it = subs_.find(t);
    if (it == subs_.end()) {
      std::string reason;
      it = subs_.emplace(t, std::pair{build(t, &reason), std::string()}).first;
      auto& [s, r] = it->second;
      if (s && o_.cell_check)
        for (const CellSpec& cell : s->cells)
          if (!accepts(o_.cell_check, cell, &reason)) {
            s.reset();
            break;
          }
      r = reason;
    }
    if (why && !it->second.first) *why = it->second.second;
    return it->second.first;
  }

  std::optional<SubMesh> build(const Tri& t, std::string* why) {
    std::array<Path, 3> p;
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      const auto& q = path(a, b, why);
      if (!q) return std::nullopt;
      p[k] = a < b ? *q : q->reversed();
    }
    return build_submesh(atlas_, p, why);
  }

  struct Change {
    std::vector<int> removed;   // triangles that go
    std::vector<int> changed;   // triangles that get new nodes (same index)
    std::vector<Tri> new_tris;  // for `changed`, in order, then the added ones
    std::vector<SubMesh> new_subs;
    double score = 0;
  };

  // Checks the new triangles of an operation; `targets` are the nodes whose normals Algorithm 1
  // compares against every cell corner.
  bool check(Change& c, const std::vector<int>& targets, std::string* why, Tests tests = {}) {
    std::vector<double> before, after;
    for (int t : c.removed) add_uv_areas(m_, sub_[t].cells, before);
    for (int t : c.changed) add_uv_areas(m_, sub_[t].cells, before);
    // A new triangle may be as flat as the flattest one it replaces (the slivers of a narrow
    // face go one collapse at a time), never flatter than that and min_quality both.
    double floor = tests.floor >= 0 ? tests.floor : o_.min_quality;
    if (tests.floor < 0)
      for (const std::vector<int>* old : {&c.removed, &c.changed})
        for (int t : *old) floor = std::min(floor, tri_quality(tris_[t]));
    c.score = 1;
    for (const Tri& t : c.new_tris) {
      const Vec3 &x0 = atlas_.x(t[0]), &x1 = atlas_.x(t[1]), &x2 = atlas_.x(t[2]);
      const double q = quality(x0, x1, x2);
      if (tests.shape && !(q > 0 && q >= floor))
        return *why = "a new triangle would be too flat", false;
      c.score = std::min(c.score, q);
      for (int k = 0; k < 3; ++k)
        if (length(t[k], t[(k + 1) % 3]) > o_.max_length)
          return *why = "a new edge would be too long", false;
      auto s = submesh(t, why);
      if (!s) return false;
      const Vec3 ns = (x1 - x0).cross(x2 - x0).normalized();
      bool seen = !tests.sight;
      if (tests.sight) {
        seen = true;
        for (const Vec3& n : s->corner_normals) seen = seen && ns.dot(n) >= o_.visibility;
      }
      if (!seen && sight_retry_ && o_.sight_margin > 0) {
        std::vector<Vec3> all = s->corner_normals;
        all.push_back(ns);
        seen = sight_margin(all, o_.sight_margin) >= o_.sight_margin;
      }
      if (!seen) return *why = "a new triangle would not see its cells (visibility)", false;
      for (int v : targets)
        if (!normals_compatible(atlas_.normals(v), s->corner_normals, o_.normal_limit))
          return *why = "Algorithm 1: normals at the target and at the sub-nodes differ too much",
                 false;
      add_uv_areas(m_, s->cells, after);
      c.new_subs.push_back(std::move(*s));
    }
    after.resize(m_.num_faces(), 0.0);
    before.resize(m_.num_faces(), 0.0);
    for (int f = 0; f < m_.num_faces(); ++f) {
      const auto b = m_.face(f).geometry->bounds();
      const double scale = std::abs(before[f]) + 1e-9 * b.u.length() * b.v.length();
      if (std::abs(after[f] - before[f]) > 1e-6 * scale)
        return *why =
                   "the new triangles would not cover the same part of face " + std::to_string(f),
               false;
    }
    return true;
  }

  void apply(const Change& c) {
    if (trials_ > 0) journal(c);
    for (int t : c.removed) {
      for (int v : tris_[t]) std::erase(node_tris_[v], t);
      alive_[t] = false;
      sub_[t] = {};
    }
    for (std::size_t i = 0; i < c.changed.size(); ++i) {
      const int t = c.changed[i];
      for (int v : tris_[t]) std::erase(node_tris_[v], t);
      tris_[t] = c.new_tris[i];
      for (int v : tris_[t]) node_tris_[v].push_back(t);
      sub_[t] = c.new_subs[i];
    }
    for (std::size_t i = c.changed.size(); i < c.new_tris.size(); ++i) {
      const int t = static_cast<int>(tris_.size());
      tris_.push_back(c.new_tris[i]);
      alive_.push_back(true);
      sub_.push_back(c.new_subs[i]);
      for (int v : tris_[t]) node_tris_[v].push_back(t);
    }
  }

  // Splits edge (a, b) at the middle of its longest sub-edge: the (u,v) midpoint inside a CAD
  // face, or the parameter midpoint on a CAD edge; four triangles for two. Returns v.
  std::optional<int> split(int a, int b, std::string* why, bool shape) {
    const auto& p = path(a, b, why);
    if (!p) return std::nullopt;
    int best = -1;
    double longest = 0;
    for (int i = 0; i < (int)p->pieces.size(); ++i) {
      const double l = (p->nodes[i + 1].x - p->nodes[i].x).norm();
      if (l > longest) longest = l, best = i;
    }
    if (best < 0) return *why = "the edge has no sub-edge to split", std::nullopt;
    const PathPiece& q = p->pieces[best];
    const std::vector<int> shared = shared_triangles(a, b);
    if (shared.size() != 2) return *why = "not a manifold edge", std::nullopt;
    // A refused split leaves its node in the atlas: a later try at the same point reuses it.
    const bool on_edge = q.kind == SideKind::CadEdge;
    const Vec2 mid = on_edge                       ? Vec2(0.5 * (q.t0 + q.t1), 0)
                     : q.kind == SideKind::CubicUV ? bezier(q.cubic, 0.5)
                                                   : Vec2(0.5 * (q.uv0 + q.uv1));
    const int v = node_at({on_edge, on_edge ? q.edge : q.face, mid.x(), mid.y()});
    if (v < 0) return *why = "its midpoint is in no atlas triangle", std::nullopt;
    if (!node_tris_[v].empty())
      return *why = "its midpoint is already a node of the mesh", std::nullopt;
    Change c;
    for (int t : shared) {
      Tri x = tris_[t];
      while (!(x[0] == a && x[1] == b) && !(x[0] == b && x[1] == a))
        std::rotate(x.begin(), x.begin() + 1, x.end());
      c.changed.push_back(t);
      c.new_tris.push_back(Tri{x[0], v, x[2]});
    }
    for (int t : shared) {
      Tri x = tris_[t];
      while (!(x[0] == a && x[1] == b) && !(x[0] == b && x[1] == a))
        std::rotate(x.begin(), x.begin() + 1, x.end());
      c.new_tris.push_back(Tri{v, x[1], x[2]});
    }
    if (!check(c, {v}, why, {.shape = shape})) return std::nullopt;
    apply(c);
    return v;
  }

  // A whole copy of the mesh, for a result kept across trials (collapse_cluster's best).
  struct State {
    std::vector<Tri> tris;
    std::vector<bool> alive;
    std::vector<SubMesh> sub;
    std::vector<std::vector<int>> node_tris;
  };
  State save() const { return {tris_, alive_, sub_, node_tris_}; }
  void restore(State s) {
    if (trials_ > 0) throw std::logic_error("remesh: a whole state restored inside a trial");
    tris_ = std::move(s.tris);
    alive_ = std::move(s.alive);
    sub_ = std::move(s.sub);
    s.node_tris.resize(atlas_.num_nodes());
    node_tris_ = std::move(s.node_tris);
  }

  // A trial: the operations applied while it is open are undone when it closes, unless kept.
  // apply() logs what it overwrites while a trial is open, so undoing costs as much as the
  // trial's changes (a copy of the whole mesh per trial made the collapse pass quadratic in the
  // triangles). Trials nest; the log is emptied when the last one closes.
  class Trial {
   public:
    explicit Trial(Remesher& r)
        : r_(r), tris_(r.tris_.size()), slots_(r.slot_log_.size()), lists_(r.list_log_.size()) {
      ++r_.trials_;
    }
    Trial(const Trial&) = delete;
    Trial& operator=(const Trial&) = delete;
    ~Trial() {
      if (!kept_) undo();
      if (--r_.trials_ == 0) r_.slot_log_.clear(), r_.list_log_.clear();
    }
    void keep() { kept_ = true; }
    /// Back to the state at the trial's start; the trial stays open.
    void undo() {
      for (; r_.list_log_.size() > lists_; r_.list_log_.pop_back())
        r_.node_tris_[r_.list_log_.back().first] = std::move(r_.list_log_.back().second);
      for (; r_.slot_log_.size() > slots_; r_.slot_log_.pop_back()) {
        SlotWas& w = r_.slot_log_.back();
        r_.tris_[w.t] = w.tri;
        r_.alive_[w.t] = w.alive;
        r_.sub_[w.t] = std::move(w.sub);
      }
      r_.tris_.resize(tris_);
      r_.alive_.resize(tris_);
      r_.sub_.resize(tris_);
    }

   private:
    Remesher& r_;
    std::size_t tris_, slots_, lists_;
    bool kept_ = false;
  };
  struct SlotWas {
    int t;
    Tri tri;
    bool alive;
    SubMesh sub;
  };
  // What apply(c) will overwrite: the slots it removes or changes, and every node list it edits.
  void journal(const Change& c) {
    std::vector<int> nodes;
    for (const auto* ts : {&c.removed, &c.changed})
      for (int t : *ts) {
        slot_log_.push_back({t, tris_[t], alive_[t], sub_[t]});
        nodes.insert(nodes.end(), tris_[t].begin(), tris_[t].end());
      }
    for (const Tri& x : c.new_tris) nodes.insert(nodes.end(), x.begin(), x.end());
    std::sort(nodes.begin(), nodes.end());
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    for (int v : nodes) list_log_.emplace_back(v, node_tris_[v]);
  }

  // A short edge whose ends cannot go onto each other (two sides of a narrow face, say): both go
  // onto a new node at its middle.
  bool collapse_to_middle(int a, int b, std::string* why) {
    Trial trial(*this);
    const auto v = split(a, b, why, false);
    if (v) {
      auto c1 = collapse(a, *v, why);
      if (c1) {
        apply(*c1);
        if (auto c2 = collapse(b, *v, why)) {
          apply(*c2);
          trial.keep();
          return true;
        }
      }
    }
    return false;
  }

  // Collapse b onto t.
  std::optional<Change> collapse(int b, int t, std::string* why, Tests tests = {}) {
    Change c;
    std::vector<int> opposite;
    for (int tri : node_tris_[b]) {
      const Tri& x = tris_[tri];
      if (std::find(x.begin(), x.end(), t) != x.end()) {
        c.removed.push_back(tri);
        for (int w : x)
          if (w != b && w != t) opposite.push_back(w);
      } else {
        Tri y = x;
        std::replace(y.begin(), y.end(), b, t);
        c.changed.push_back(tri);
        c.new_tris.push_back(y);
      }
    }
    const auto lb = link(b), lt = link(t);
    std::vector<int> common;
    std::set_intersection(lb.begin(), lb.end(), lt.begin(), lt.end(), std::back_inserter(common));
    std::sort(opposite.begin(), opposite.end());
    if (c.removed.size() != 2 || common != opposite)
      return *why = "the link condition fails", std::nullopt;
    if (!check(c, {t}, why, tests)) return std::nullopt;
    return c;
  }

  // A short edge (a, b) that no single collapse takes, in a cluster of nodes joined by edges
  // below collapse_below (the tip of a blunt trailing edge, where three CAD vertices lie within
  // 0.5 mm): every node of the cluster goes onto one of them, t. The collapses between are not
  // held to the shape and visibility tests (one of them can leave a sliver that the next takes
  // away); the triangles around t at the end are, with the floor of the triangles the cluster's
  // stars had before. Of the targets that pass, the best-shaped result is kept.
  bool collapse_cluster(int a, int b, std::string* why) {
    std::vector<int> cluster{a, b};
    for (std::size_t i = 0; i < cluster.size() && cluster.size() <= kClusterMax; ++i)
      for (int w : link(cluster[i]))
        if (std::find(cluster.begin(), cluster.end(), w) == cluster.end() &&
            length(cluster[i], w) < o_.collapse_below)
          cluster.push_back(w);
    if (cluster.size() < 3 || cluster.size() > kClusterMax)
      return *why = "its cluster of short edges has " + std::to_string(cluster.size()) +
                    " nodes (3 to " + std::to_string(kClusterMax) + " go together)",
             false;
    double floor = o_.min_quality;
    for (int v : cluster)
      for (int t : node_tris_[v]) floor = std::min(floor, tri_quality(tris_[t]));
    std::optional<State> best;
    double best_score = -1;
    *why = "no node of its cluster takes the others";
    for (int t : cluster) {
      std::vector<int> rest;
      for (int v : cluster)
        if (v != t) rest.push_back(v);
      std::sort(rest.begin(), rest.end());
      do {  // every order of the others: the first collapse decides which cells the next sees
        Trial trial(*this);
        bool ok = true;
        for (int r : rest) {
          std::string reason;
          auto c = collapse(r, t, &reason, {.shape = false, .sight = false});
          if (!(ok = c.has_value())) {
            *why = "its cluster onto " + describe(atlas_.cls(t)) + ", collapsing " +
                   describe(atlas_.cls(r)) + ": " + reason;
            break;
          }
          apply(*c);
        }
        if (ok) {
          Change c;
          c.changed = node_tris_[t];
          for (int x : c.changed) c.new_tris.push_back(tris_[x]);
          std::string reason;
          if (check(c, {t}, &reason, {.floor = floor})) {
            if (c.score > best_score) {
              best_score = c.score;
              best = save();
            }
          } else {
            *why = "its cluster onto " + describe(atlas_.cls(t)) + ": " + reason;
          }
        }
      } while (std::next_permutation(rest.begin(), rest.end()));
    }
    if (!best) return false;
    restore(std::move(*best));
    return true;
  }

  // The better-shaped of two collapses, at least one of which exists (the first on a tie).
  static const Change& better(const std::optional<Change>& c1, const std::optional<Change>& c2) {
    return c1 && (!c2 || c1->score >= c2->score) ? *c1 : *c2;
  }

  // A short edge (a, b) that no collapse takes: one of its ends goes onto another of its
  // neighbours instead (the end removed, and the short edge with it): of the collapses that pass
  // every check and whose new edges are all longer than (a, b), the one with the longest
  // shortest new edge.
  bool collapse_end_elsewhere(int a, int b, std::string* why) {
    std::optional<Change> best;
    double best_shortest = length(a, b);
    for (int v : {a, b}) {
      const std::set<int> around = link(v);
      for (int w : around) {
        if (w == a || w == b) continue;
        double shortest = 1e300;
        for (int x : around)
          if (x != w) shortest = std::min(shortest, length(w, x));
        if (!(shortest > best_shortest)) continue;
        std::string ignored;
        if (auto c = collapse(v, w, &ignored)) {
          best = std::move(c);
          best_shortest = shortest;
        }
      }
    }
    if (!best) return *why = "neither end goes onto another neighbour", false;
    apply(*best);
    return true;
  }

  // A short edge (a, b) that no collapse takes: an edge of the triangles around it is flipped
  // (any flip that passes every check, a gain or not) and the collapses are tried again; the flip
  // is undone where they still fail. The first flip that lets one through is kept.
  bool collapse_after_flip(int a, int b, std::string* why) {
    std::set<std::pair<int, int>> around;
    for (int v : {a, b})
      for (int t : node_tris_[v])
        for (int k = 0; k < 3; ++k)
          if (auto e = edge_key(tris_[t][k], tris_[t][(k + 1) % 3]); e != edge_key(a, b))
            around.insert(e);
    for (const auto& [x, y] : around) {
      std::string ignored;
      auto f = flip(x, y, &ignored, false);
      if (!f) continue;
      Trial trial(*this);
      apply(*f);
      auto c1 = collapse(a, b, &ignored);
      auto c2 = collapse(b, a, &ignored);
      if (c1 || c2) {
        apply(better(c1, c2));
        trial.keep();
        return true;
      }
      if (collapse_to_middle(a, b, &ignored)) {
        trial.keep();
        return true;
      }
    }
    *why = "no flip around it lets a collapse through";
    return false;
  }

  std::optional<Change> flip(int a, int b, std::string* why, bool gain = true) {
    const std::vector<int> shared = shared_triangles(a, b);
    if (shared.size() != 2) return *why = "not a manifold edge", std::nullopt;
    // T1 = (a, b, c), T2 = (b, a, d), both counter-clockwise; they become (a, d, c), (b, c, d).
    auto rotate_to = [&](Tri t, int first) {
      while (t[0] != first) std::rotate(t.begin(), t.begin() + 1, t.end());
      return t;
    };
    int i1 = -1, i2 = -1;
    for (int t : shared) (rotate_to(tris_[t], a)[1] == b ? i1 : i2) = t;
    if (i1 < 0 || i2 < 0 || rotate_to(tris_[i2], b)[1] != a)
      return *why = "inconsistent orientation", std::nullopt;
    const int cc = rotate_to(tris_[i1], a)[2], d = rotate_to(tris_[i2], b)[2];
    if (cc == d || link(cc).count(d)) return *why = "the flipped edge exists", std::nullopt;
    if (length(cc, d) < std::min(length(a, b), o_.collapse_below))
      return *why = "the flipped edge would be short", std::nullopt;
    const double old_q = std::min(quality(atlas_.x(a), atlas_.x(b), atlas_.x(cc)),
                                  quality(atlas_.x(b), atlas_.x(a), atlas_.x(d)));
    Change c;
    c.changed = {i1, i2};
    c.new_tris = {Tri{a, d, cc}, Tri{b, cc, d}};
    if (!check(c, {cc, d}, why)) return std::nullopt;
    if (gain && c.score < 1.1 * old_q) return *why = "no gain", std::nullopt;
    return c;
  }

  // The point of v's CAD face or edge nearest y, as a (kind, entity, parameter) key and its
  // position; nothing for a CAD vertex, a pole or a point outside the face's trimming loops.
  struct Place {
    std::tuple<bool, int, double, double> key;
    Vec3 x;
  };
  std::optional<Place> place_near(int v, const Vec3& y) const {
    const NodeClass& c = atlas_.cls(v);
    if (c.on == NodeOn::Face) {
      const auto& g = *m_.face(c.entity).geometry;
      const Vec2 uv = g.project(y, c.uv).uv;
      if (!std::isfinite(uv.x()) || !g.contains(uv)) return std::nullopt;
      return Place{{false, c.entity, uv.x(), uv.y()}, g.eval(uv).x};
    }
    if (c.on == NodeOn::Edge) {
      const auto& g = *m_.edge(c.entity).geometry;
      const double t = g.invert(y, c.t);
      if (!std::isfinite(t)) return std::nullopt;
      return Place{{true, c.entity, t, 0.0}, g.eval(t).x};
    }
    return std::nullopt;
  }

  // The atlas node at a place key (inserted once; a refused move or split leaves it for a
  // later try), or -1 when no atlas triangle holds it.
  int node_at(const std::tuple<bool, int, double, double>& key) {
    if (auto it = inserted_.find(key); it != inserted_.end()) return it->second;
    const auto [on_edge, entity, s, t] = key;
    const int v = on_edge ? atlas_.insert_on_edge(entity, s) : atlas_.insert(entity, Vec2(s, t));
    node_tris_.resize(atlas_.num_nodes());
    return inserted_[key] = v;
  }

  // How node v's star fits the spacing with v at x: the worst of l and 1/l over its edges (l
  // normalised), its shortest edge, and its worst straight triangle quality.
  struct Fit {
    double fit = 1, shortest = 1e300, quality = 1;
  };
  Fit star_fit(int v, const Vec3& x) const {
    Fit f;
    for (int t : node_tris_[v]) {
      std::array<Vec3, 3> p;
      for (int k = 0; k < 3; ++k) {
        const int w = tris_[t][k];
        p[k] = w == v ? x : atlas_.x(w);
        if (w != v) {
          const double l = (x - p[k]).norm() / h_(0.5 * (x + p[k]));
          f.fit = std::min({f.fit, l, 1 / l});
          f.shortest = std::min(f.shortest, l);
        }
      }
      f.quality = std::min(f.quality, quality(p[0], p[1], p[2]));
    }
    return f;
  }

  // The worst n_straight . n_exact over the cell corners of triangle t; with `margin`, the
  // larger of that and sight_margin of the straight and corner normals (the second way of the
  // visibility test).
  double sight(const Tri& t, const SubMesh& s, bool margin = false) const {
    const Vec3 &x0 = atlas_.x(t[0]), &x1 = atlas_.x(t[1]), &x2 = atlas_.x(t[2]);
    const Vec3 ns = (x1 - x0).cross(x2 - x0).normalized();
    double worst = 1;
    for (const Vec3& n : s.corner_normals) worst = std::min(worst, ns.dot(n));
    if (margin && worst < kMoveSight) {
      std::vector<Vec3> all = s.corner_normals;
      all.push_back(ns);
      worst = std::max(worst, sight_margin(all, kMoveSight));
    }
    return worst;
  }

  // Smoothing: node v moves to a better place on its CAD face (in (u,v)) or along its CAD edge,
  // a new atlas node that takes v's place in every triangle of its star. Tried toward the mean
  // of its neighbours and toward the point where each neighbour would see it at distance h, at
  // full, half and quarter steps; the best fitting candidates go through every check.
  // With `apart_from` (the retries), also toward the point at distance h from that neighbour,
  // away from it: the one move that lengthens a short edge between two nodes sliding on
  // parallel CAD edges (the two sides of a blunt trailing edge).
  bool relocate(int v, std::string* why, int apart_from = -1) {
    if (atlas_.pole(v) || atlas_.cls(v).on == NodeOn::Vertex || atlas_.cls(v).on == NodeOn::Volume)
      return *why = "a CAD vertex or a singular point does not move", false;
    const Vec3 xv = atlas_.x(v);
    const auto nb = link(v);
    Vec3 mean(0, 0, 0), spring(0, 0, 0);
    for (int w : nb) {
      const Vec3& xw = atlas_.x(w);
      mean += xw;
      spring += xw + (xv - xw).normalized() * h_(0.5 * (xv + xw));
    }
    mean /= double(nb.size());
    spring /= double(nb.size());
    const Fit old = star_fit(v, xv);
    const double flat = apart_from >= 0 ? 0.5 : 1.0;
    std::vector<Vec3> goals{spring, mean};
    if (apart_from >= 0) {
      const Vec3& xw = atlas_.x(apart_from);
      goals.push_back(xw + (xv - xw).normalized() * h_(0.5 * (xv + xw)));
    }
    std::vector<std::pair<double, Place>> cand;
    for (const Vec3& goal : goals)
      for (double step : {1.0, 0.5, 0.25})
        if (auto p = place_near(v, xv + step * (goal - xv))) {
          // Better fitting, no shorter edge, and no triangle flatter than min(old, 0.3) (or
          // than half that, moving apart: a sliver across a narrow face gets longer).
          const Fit f = star_fit(v, p->x);
          if (f.fit > 1.02 * old.fit && f.shortest >= old.shortest &&
              f.quality >= flat * std::min(old.quality, 0.3))
            cand.push_back({f.fit, *p});
        }
    std::stable_sort(cand.begin(), cand.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    *why = "no place of its face or edge fits its star better";
    // The three best (every one, moving apart: the best can make a neighbour's edge too long).
    const std::size_t tries = apart_from >= 0 ? cand.size() : 3;
    for (std::size_t i = 0; i < cand.size() && i < tries; ++i) {
      const int w = node_at(cand[i].second.key);
      if (w < 0 || w == v || !node_tris_[w].empty()) continue;
      Change c;
      for (int t : node_tris_[v]) {
        Tri y = tris_[t];
        std::replace(y.begin(), y.end(), v, w);
        c.changed.push_back(t);
        c.new_tris.push_back(y);
      }
      if (!check(c, {w}, why, {.floor = flat * std::min(o_.min_quality, old.quality)})) continue;
      // A move must not make its triangles harder to grow a tetrahedron on (§4.3).
      double seen_before = 1, seen_after = 1;
      const bool margin = apart_from >= 0 && sight_retry_;
      for (std::size_t k = 0; k < c.changed.size(); ++k) {
        seen_before = std::min(seen_before, sight(tris_[c.changed[k]], sub_[c.changed[k]], margin));
        seen_after = std::min(seen_after, sight(c.new_tris[k], c.new_subs[k], margin));
      }
      if (seen_after < std::min(seen_before, kMoveSight)) {
        *why = "its triangles would see their cells less well";
        continue;
      }
      apply(c);
      return true;
    }
    return false;
  }

  // Moves the ends of edges still shorter than collapse_below (the shortest first).
  void smooth_pass(RemeshReport& rep) {
    for (const auto& e : edges_where([&](double l) { return l < o_.collapse_below; })) {
      const auto [a, b] = e;
      if (!has_edge(a, b) || length(a, b) >= o_.collapse_below) continue;
      std::string why_a, why_b;
      if (relocate(a, &why_a) || relocate(b, &why_b)) {
        ++rep.moves;
        blocked_.erase(e);
      } else if (auto it = blocked_.find(e); it != blocked_.end()) {
        it->second += "; moving its ends: " + why_a + (why_b.empty() ? "" : "; " + why_b);
      }
    }
  }

  // Splits edges longer than max_length (the standard mesh's, the longest first).
  void split_pass(RemeshReport& rep) {
    auto queue = edges_where([&](double l) { return l > o_.max_length; });
    std::reverse(queue.begin(), queue.end());
    for (const auto& e : queue) {
      std::string why;
      if (has_edge(e.first, e.second) && split(e.first, e.second, &why, true)) ++rep.splits;
    }
  }

  std::vector<std::pair<int, int>> edges() const {
    std::set<std::pair<int, int>> e;
    for (std::size_t t = 0; t < tris_.size(); ++t)
      if (alive_[t])
        for (int k = 0; k < 3; ++k) e.insert(edge_key(tris_[t][k], tris_[t][(k + 1) % 3]));
    return {e.begin(), e.end()};
  }

  bool untried_short() const {
    for (const auto& e : edges_where([](double l) { return l < 0.5; }))
      if (!blocked_.count(e)) return true;
    return false;
  }

  // The edges whose normalised length passes `keep`, the shortest first (ties by their nodes).
  template <class Keep>
  std::vector<std::pair<int, int>> edges_where(Keep keep) const {
    std::vector<std::pair<double, std::pair<int, int>>> queue;
    for (const auto& e : edges())
      if (const double l = length(e.first, e.second); keep(l)) queue.push_back({l, e});
    std::sort(queue.begin(), queue.end());
    std::vector<std::pair<int, int>> out;
    for (const auto& q : queue) out.push_back(q.second);
    return out;
  }

  // The triangles that hold edge (a, b).
  std::vector<int> shared_triangles(int a, int b) const {
    std::vector<int> shared;
    for (int t : node_tris_[a])
      if (std::find(tris_[t].begin(), tris_[t].end(), b) != tris_[t].end()) shared.push_back(t);
    return shared;
  }

  bool has_edge(int a, int b) const {
    for (int t : node_tris_[a])
      if (std::find(tris_[t].begin(), tris_[t].end(), b) != tris_[t].end()) return true;
    return false;
  }

  // With `retry`, an edge that no collapse takes is tried again with collapse_end_elsewhere and
  // collapse_after_flip (each flip tried copies the remesher's state).
  void collapse_pass(RemeshReport& rep, bool retry = false) {
    for (const auto& e : edges_where([&](double l) { return l < o_.collapse_below; })) {
      const auto [a, b] = e;
      if (!has_edge(a, b)) continue;
      std::string why_ab, why_ba;
      auto c1 = collapse(a, b, &why_ab);
      auto c2 = collapse(b, a, &why_ba);
      if (!c1 && !c2) {
        std::string why_mid;
        if (collapse_to_middle(a, b, &why_mid)) {
          rep.collapses += 2;
          blocked_.erase(e);
          continue;
        }
        std::string why_end, why_flip, why_cluster, why_apart;
        if (retry &&
            (collapse_end_elsewhere(a, b, &why_end) || collapse_after_flip(a, b, &why_flip) ||
             collapse_cluster(a, b, &why_cluster))) {
          ++rep.collapses;
          blocked_.erase(e);
          continue;
        }
        if (retry && length(a, b) < kApartBelow &&
            (relocate(a, &why_apart, b) || relocate(b, &why_apart, a))) {
          ++rep.moves;
          blocked_.erase(e);
          continue;
        }
        blocked_[e] =
            (why_ab == why_ba ? why_ab : why_ab + "; the other way: " + why_ba) +
            "; onto its middle: " + why_mid +
            (why_end.empty()
                 ? ""
                 : "; " + why_end + "; " + why_flip + "; " + why_cluster +
                       (why_apart.empty() ? ""
                                          : "; moving an end away from the other: " + why_apart));
        continue;
      }
      apply(better(c1, c2));
      blocked_.erase(e);
      ++rep.collapses;
    }
  }

  // Shape quality of a cell: that of the straight triangle through its corners' images x;
  // nothing for a cell with two corners at one point (a pole's), whose shape the pole fixes.
  std::optional<double> cell_quality(const CellSpec& c,
                                     std::array<Vec3, 3>* corners = nullptr) const {
    const auto& g = *m_.face(c.face).geometry;
    std::array<Vec3, 3> x;
    for (int k = 0; k < 3; ++k) x[k] = g.eval(c.uv[k]).x;
    if (corners) *corners = x;
    const double tol = 1e-9 * m_.tolerances().size;
    for (int k = 0; k < 3; ++k)
      if ((x[(k + 1) % 3] - x[k]).norm() <= tol) return std::nullopt;
    return quality(x[0], x[1], x[2]);
  }

  // The worst cell with a corner at p over `subs`, and the worst cell of all.
  std::pair<double, double> cell_qualities(const std::array<const SubMesh*, 2>& subs,
                                           const Vec3& p) const {
    double near = 1, all = 1;
    const double tol = 1e-9 * m_.tolerances().size;
    for (const SubMesh* s : subs)
      for (const CellSpec& c : s->cells) {
        std::array<Vec3, 3> x;
        const auto q = cell_quality(c, &x);
        if (!q) continue;
        all = std::min(all, *q);
        for (const Vec3& y : x)
          if ((y - p).norm() <= tol) near = std::min(near, *q);
      }
    return {near, all};
  }

  // GS-point sliding (after every other operation): each GS-point whose cells are flatter than
  // kSlideBelow moves along its CAD edge, within half the distance to its neighbouring sub-nodes
  // and kSlideSide of its path's plane, to where the worst cell at it is best (8 trial places,
  // then 2 around the best), if that gains 5 % and the worst cell of the edge's two triangles
  // gets no worse. The moved path must give both triangles sub-meshes that pass check()
  // (positive cells, the caller's cell test, the same (u,v) areas) and see their cells no less
  // well (the visibility test).
  void slide_pass(RemeshReport& rep) {
    for (const auto& key : edges()) {
      auto it = paths_.find(key);
      if (it == paths_.end() || !it->second || it->second->crossings() == 0) continue;
      const std::vector<int> tris = shared_triangles(key.first, key.second);
      if (tris.size() != 2) continue;
      for (std::size_t i = 1; i + 1 < it->second->nodes.size(); ++i)
        if (it->second->nodes[i].kind == SubNode::Kind::Gs && slide(key, {tris[0], tris[1]}, i))
          ++rep.slides;
    }
  }

  bool slide(const std::pair<int, int>& key, const std::array<int, 2>& tris, std::size_t i) {
    const Path base = *paths_.at(key);
    const SubNode& g = base.nodes[i];
    // (Not a structured binding: the lambda below captures it, which clang 14 refuses.)
    const std::pair<double, double> q0 = cell_qualities({&sub_[tris[0]], &sub_[tris[1]]}, g.x);
    const double near0 = q0.first, all0 = q0.second;
    if (near0 >= kSlideBelow) return false;
    double seen0 = 1;
    for (int t : tris) seen0 = std::min(seen0, sight(tris_[t], sub_[t]));
    const auto& edge = *m_.edge(g.edge).geometry;
    const double speed = edge.eval(g.t).dt.norm();
    const double reach =
        0.5 * std::min((base.nodes[i - 1].x - g.x).norm(), (base.nodes[i + 1].x - g.x).norm());
    if (!(speed > 0)) return false;
    const double dt = reach / speed;
    // The plane the path was traced on (through its ends and its GS-points): a GS-point slid off
    // it bends the edge sideways, which the tets on the edge inside the volume must follow.
    const Vec3 xa = base.nodes.front().x, xb = base.nodes.back().x;
    const Vec3 m = (xb - xa).cross(g.x - xa).normalized();
    const double side = kSlideSide * (xb - xa).norm();
    // The worst cell at the GS-point moved to t, from the two sub-meshes built without the
    // caller's cell test (cheap); nothing where they fail or see their cells less well.
    auto score = [&](double t) -> std::optional<double> {
      const Vec3 x = edge.eval(t).x;  // the plane test first: it is the cheap one
      if (m.allFinite() && std::abs((x - xa).dot(m)) > side) return std::nullopt;
      auto moved = atlas_.slide(base, i, t, nullptr);
      if (!moved) return std::nullopt;
      paths_[key] = std::move(moved);
      std::array<std::optional<SubMesh>, 2> s{build(tris_[tris[0]], nullptr),
                                              build(tris_[tris[1]], nullptr)};
      paths_[key] = base;
      if (!s[0] || !s[1]) return std::nullopt;
      for (int k = 0; k < 2; ++k)
        if (sight(tris_[tris[k]], *s[k]) < std::min(seen0, kMoveSight)) return std::nullopt;
      const auto [near, all] = cell_qualities({&*s[0], &*s[1]}, x);
      if (all < all0) return std::nullopt;
      return near;
    };
    std::vector<std::pair<double, double>> cand;  // (-score, t)
    double best_t = g.t, best_q = near0, step = 0;
    for (double s : {-1.0, -0.5, -0.25, -0.125, 0.125, 0.25, 0.5, 1.0})
      if (auto q = score(g.t + s * dt)) {
        cand.push_back({-*q, g.t + s * dt});
        if (*q > best_q) best_t = g.t + s * dt, best_q = *q, step = std::abs(s) * dt;
      }
    for (double s : {-0.5, 0.5})
      if (step > 0)
        if (auto q = score(best_t + s * step)) cand.push_back({-*q, best_t + s * step});
    std::stable_sort(cand.begin(), cand.end());
    // The best places that gain enough go through every check of an operation.
    for (const auto& [q, t] : cand) {
      if (!(-q > 1.05 * near0)) break;
      paths_[key] = atlas_.slide(base, i, t, nullptr);
      for (int k : tris) subs_.erase(cache_key(tris_[k]));
      Change c;
      c.changed = {tris[0], tris[1]};
      c.new_tris = {tris_[tris[0]], tris_[tris[1]]};
      std::string why;
      if (check(c, {}, &why, {.shape = false, .sight = true})) {
        apply(c);  // the new sub-meshes stay in the cache, under the moved path
        return true;
      }
      paths_[key] = base;
      for (int k : tris) subs_.erase(cache_key(tris_[k]));
    }
    return false;
  }

  void flip_pass(RemeshReport& rep) {
    for (const auto& [a, b] : edges()) {
      if (!has_edge(a, b)) continue;
      std::string why;
      if (auto c = flip(a, b, &why)) {
        apply(*c);
        ++rep.flips;
      }
    }
  }

  BoundaryMesh output(RemeshReport& rep) {
    BoundaryMesh out;
    std::vector<int> id(atlas_.num_nodes(), -1);
    for (std::size_t t = 0; t < tris_.size(); ++t)
      if (alive_[t])
        for (int v : tris_[t]) id[v] = 0;
    for (int v = 0; v < atlas_.num_nodes(); ++v)
      if (id[v] == 0) {
        id[v] = static_cast<int>(out.nodes.size());
        out.nodes.push_back(atlas_.x(v));
        out.classes.push_back(atlas_.cls(v));
      }
    rep.min_normalized_edge = 1e300;
    rep.max_normalized_edge = 0;
    for (const auto& [a, b] : edges()) {
      const double l = length(a, b);
      rep.min_normalized_edge = std::min(rep.min_normalized_edge, l);
      rep.max_normalized_edge = std::max(rep.max_normalized_edge, l);
      const auto key = edge_key(id[a], id[b]);  // renumbering keeps the order
      auto p = paths_.find({a, b});
      const bool traced = p != paths_.end() && p->second;
      if (auto base = base_.edges.find({a, b});
          base != base_.edges.end() && (!traced || p->second->crossings() == 0)) {
        out.edges[key] = base->second;  // an edge of the standard mesh keeps its curve
        continue;
      }
      const Path& path = *p->second;
      for (const PathPiece& q : path.pieces) rep.cubic_sub_edges += q.kind == SideKind::CubicUV;
      if (path.crossings() == 0) {
        out.edges[key] = curve_of(path.pieces[0]);
        continue;
      }
      EdgeChain chain;
      double total = 0;
      std::vector<double> cum{0};
      for (std::size_t i = 1; i < path.nodes.size(); ++i)
        cum.push_back(total += (path.nodes[i].x - path.nodes[i - 1].x).norm());
      for (std::size_t i = 1; i + 1 < path.nodes.size(); ++i) {
        chain.gs.push_back(static_cast<int>(out.gs_points.size()));
        out.gs_points.push_back({path.nodes[i].edge, path.nodes[i].t, path.nodes[i].x});
        chain.s.push_back(cum[i] / total);
      }
      chain.pieces = path.pieces;
      out.chains[key] = std::move(chain);
    }
    for (std::size_t t = 0; t < tris_.size(); ++t) {
      if (!alive_[t]) continue;
      BoundaryFace f;
      for (int k = 0; k < 3; ++k) f.nodes[k] = id[tris_[t][k]];
      f.cells = sub_[t].cells;
      std::set<int> faces;
      for (const auto& c : f.cells) faces.insert(c.face);
      rep.traversing += faces.size() > 1;
      if (faces.size() > 1)
        for (const auto& c : f.cells)
          if (const auto q = cell_quality(c))
            rep.min_cell_quality = std::min(rep.min_cell_quality, *q);
      out.faces.push_back(std::move(f));
    }
    rep.triangles = static_cast<int>(out.faces.size());
    rep.gs_points = static_cast<int>(out.gs_points.size());
    for (const auto& e : edges_where([](double l) { return l < 0.5; })) {
      const auto it = blocked_.find(e);
      const Vec3 mid = 0.5 * (atlas_.x(e.first) + atlas_.x(e.second));
      char at[96];
      std::snprintf(at, sizeof at, " at (%.6g, %.6g, %.6g)", mid.x(), mid.y(), mid.z());
      rep.blocked.push_back("edge between " + describe(atlas_.cls(e.first)) + " and " +
                            describe(atlas_.cls(e.second)) + " (normalised length " +
                            std::to_string(length(e.first, e.second)) + at + "): " +
                            (it != blocked_.end() ? it->second : "made by the last operations"));
    }
    return out;
  }

  const cad::Model& m_;
  Atlas atlas_;
  const Spacing& h_;
  RemeshOptions o_;
  BoundaryMesh base_;
  std::vector<Tri> tris_;
  std::vector<bool> alive_;
  std::vector<SubMesh> sub_;
  std::vector<std::vector<int>> node_tris_;
  int trials_ = 0;                                          // Trials open
  std::vector<SlotWas> slot_log_;                           // their undo log: triangle slots,
  std::vector<std::pair<int, std::vector<int>>> list_log_;  // and node lists
  std::map<std::pair<int, int>, std::optional<Path>> paths_;
  std::map<std::pair<int, int>, std::string> reasons_;
  std::map<Tri, std::pair<std::optional<SubMesh>, std::string>> subs_;
  std::map<std::tuple<bool, int, double, double>, int> inserted_;  // nodes added to the atlas
  std::map<std::pair<int, int>, std::string> blocked_;
  bool sight_retry_ = false;  // the retries are on: sight_margin may pass a new triangle
};

}  // namespace

double sight_margin(const std::vector<Vec3>& normals, double enough) {
  if (normals.empty()) return 1;
  const auto nearest_to = [&](const Vec3& p) {  // the normal that minimises p . n
    std::size_t best = 0;
    for (std::size_t i = 1; i < normals.size(); ++i)
      if (normals[i].dot(p) < normals[best].dot(p)) best = i;
    return best;
  };
  Vec3 p = normals.front();
  double lower = -1;
  for (int it = 0; it < 200; ++it) {
    const double norm = p.norm();
    if (!(norm > 1e-12)) break;  // the origin is (nearly) in the hull
    const Vec3& n = normals[nearest_to(p)];
    lower = std::max(lower, n.dot(p) / norm);
    if (lower >= enough || (enough <= 1 && norm < enough)) break;  // certified, or ruled out
    const Vec3 step = n - p;
    const double s2 = step.squaredNorm();
    const double gap = -p.dot(step);  // Frank-Wolfe gap: 0 at the hull's nearest point
    if (!(s2 > 0) || gap <= 1e-16) break;
    p += std::min(1.0, gap / s2) * step;
  }
  return lower;
}

BoundaryMesh remesh(const cad::Model& model, const RawSurface& raw, const Spacing& h,
                    const RemeshOptions& options, RemeshReport* report) {
  const auto start = std::chrono::steady_clock::now();
  RemeshReport local;
  RemeshReport& rep = report ? *report : local;
  rep = {};
  BoundaryMesh out = Remesher(model, raw, h, options).run(rep);
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace nefem::surface
