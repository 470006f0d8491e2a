#include "quadrature/refine.hpp"

#include "mesh/volume/plc_check.hpp"
#include "quadrature/nefem_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <utility>

namespace nefem::quad {

namespace {

// Centred at the vertex centroid c, size factor * h(c), radius the longest edge, ratio 2.
template <std::size_t N>
surface::PointSource source_over(const std::vector<Vec3>& x, const std::array<int, N>& v,
                                 const surface::Spacing& h, double factor = 0.5) {
  Vec3 c = Vec3::Zero();
  double lmax = 0;
  for (std::size_t i = 0; i < N; ++i) {
    c += x[v[i]] / double(N);
    for (std::size_t k = i + 1; k < N; ++k) lmax = std::max(lmax, (x[v[i]] - x[v[k]]).norm());
  }
  return surface::PointSource{c, factor * h(c), lmax, 2.0};
}

}  // namespace

std::vector<surface::PointSource> sources_at_invalid_tets(const volume::VolumeMesh& mesh,
                                                          const ElementRules& rules,
                                                          const surface::Spacing& h,
                                                          double factor) {
  const auto& x = mesh.boundary.nodes;
  std::vector<surface::PointSource> sources;
  for (int t = 0; t < rules.num_tets(); ++t)
    if (!rules.valid(t)) sources.push_back(source_over(x, mesh.tets[t], h, factor));
  return sources;
}

std::vector<surface::PointSource> sources_at_tets(const std::vector<Vec3>& nodes,
                                                  const std::vector<std::array<int, 4>>& tets,
                                                  const surface::Spacing& h, double factor) {
  std::vector<surface::PointSource> sources;
  for (const auto& t : tets) sources.push_back(source_over(nodes, t, h, factor));
  return sources;
}

std::vector<surface::LineSource> sources_along_cad_edges(
    const cad::Model& model, const surface::BoundaryMesh& b,
    const std::vector<std::array<int, 4>>& tets, const surface::Spacing& h, double factor,
    int max_segments) {
  std::map<int, std::pair<double, double>> along;  // CAD edge -> (size, radius)
  for (const auto& v : tets) {
    const surface::PointSource s = source_over(b.nodes, v, h, factor);
    std::set<int> cad;
    for (int i = 0; i < 4; ++i)
      for (int k = i + 1; k < 4; ++k) {
        const auto key = surface::edge_key(v[i], v[k]);
        if (const auto e = b.edges.find(key); e != b.edges.end()) {
          if (e->second.kind == surface::SideKind::CadEdge) cad.insert(e->second.edge);
        } else if (const auto c = b.chains.find(key); c != b.chains.end()) {
          for (const auto& piece : c->second.pieces)
            if (piece.kind == surface::SideKind::CadEdge) cad.insert(piece.edge);
        }
      }
    for (int e : cad) {
      if (e < 0 || e >= model.num_edges() || !model.edge(e).geometry) continue;
      const auto [it, fresh] = along.emplace(e, std::pair{s.h, s.radius});
      if (!fresh)
        it->second = {std::min(it->second.first, s.h), std::max(it->second.second, s.radius)};
    }
  }
  std::vector<surface::LineSource> sources;
  for (const auto& [e, size] : along) {
    const cad::Edge& edge = model.edge(e);
    const cad::Interval range = edge.geometry->bounds();
    const int n = std::clamp(static_cast<int>(std::ceil(edge.length / size.first)), 1,
                             std::max(1, max_segments));
    Vec3 prev = edge.geometry->eval(range.lo).x;
    for (int i = 1; i <= n; ++i) {
      const Vec3 next = edge.geometry->eval(range.lo + range.length() * i / n).x;
      sources.push_back({prev, next, size.first, size.second, 2.0});
      prev = next;
    }
  }
  return sources;
}

std::vector<surface::PointSource> sources_at_crossing_triangles(const surface::BoundaryMesh& b,
                                                                const surface::Spacing& h,
                                                                std::size_t limit) {
  std::vector<std::array<int, 3>> tris;
  tris.reserve(b.faces.size());
  for (const auto& f : b.faces) tris.push_back(f.nodes);
  const volume::PlcReport r = volume::check_plc(b.nodes, tris, limit);
  std::set<int> crossing;  // sorted and unique: a triangle in several pairs gets one source
  for (const auto& [i, j] : r.intersections) crossing.insert({i, j});
  std::vector<surface::PointSource> sources;
  for (int t : crossing) sources.push_back(source_over(b.nodes, tris[t], h));
  return sources;
}

int split_invalid_tets(const cad::Model& model, volume::VolumeMesh& mesh,
                       std::unique_ptr<ElementRules>& rules, int rounds) {
  int split = 0;
  for (int round = 0; round < rounds && rules->validity().invalid_tets > 0; ++round) {
    const auto& x = mesh.boundary.nodes;
    std::set<std::pair<int, int>> edges;  // sorted: the splits do not depend on the tet order
    for (int t = 0; t < rules->num_tets(); ++t) {
      if (rules->valid(t)) continue;
      const auto& v = mesh.tets[t];
      std::pair<int, int> best{-1, -1};
      double longest = 0;
      for (int i = 0; i < 4; ++i)
        for (int k = i + 1; k < 4; ++k) {
          const double l = (x[v[i]] - x[v[k]]).norm();
          if (l > longest && !volume::is_boundary_edge(mesh, v[i], v[k]))
            longest = l, best = surface::edge_key(v[i], v[k]);
        }
      if (best.first >= 0) edges.insert(best);
    }
    if (edges.empty()) break;
    const int invalid = rules->validity().invalid_tets;
    const volume::VolumeMesh before = mesh;
    // The tets away from the splits keep their results.
    int made = 0;
    rebuild_rules(model, mesh, rules, [&] {
      for (const auto& [a, b] : edges) made += volume::split_interior_edge(mesh, a, b) >= 0 ? 1 : 0;
    });
    if (rules->validity().invalid_tets < invalid) {
      split += made;
      continue;
    }
    // Splitting does not help these tets (a tet whose only boundary contact is a curved edge
    // keeps it in both halves, each thinner): the round is undone.
    rebuild_rules(model, mesh, rules, [&] { mesh = before; });
    break;
  }
  return split;
}

namespace {

// A star or an edge removal: new tets (node -(k + 1) is points[k]) in place of the tets `shell`.
struct LocalChange {
  std::vector<int> shell;
  std::vector<std::array<int, 4>> tets;
  std::vector<Vec3> points;
};

// Node v of a LocalChange: a mesh node (x) or, for v = -(k + 1), the new node points[k].
const Vec3& node_at(const std::vector<Vec3>& x, const std::vector<Vec3>& points, int v) {
  return v < 0 ? points[-v - 1] : x[v];
}

bool all_positive(const std::vector<Vec3>& x, const std::vector<std::array<int, 4>>& tets,
                  const std::vector<Vec3>& points) {
  return std::all_of(tets.begin(), tets.end(), [&](const auto& tet) {
    std::array<Vec3, 4> y;
    for (int i = 0; i < 4; ++i) y[i] = node_at(x, points, tet[i]);
    return volume::orientation(y[0], y[1], y[2], y[3]) > 0;
  });
}

double orient(const std::array<Vec3, 4>& y) {
  return (y[1] - y[0]).dot((y[2] - y[0]).cross(y[3] - y[0]));
}

// The half-spaces that keep every tet holding the new node `which` (< 0) positive, the node at
// least `gap` from each face plane across from it (the tets' other nodes known: x or points).
std::vector<HalfSpace> orientation_halfspaces(const std::vector<Vec3>& x,
                                              const std::vector<std::array<int, 4>>& tets,
                                              const std::vector<Vec3>& points, int which,
                                              double gap) {
  std::vector<HalfSpace> out;
  for (const auto& tet : tets) {
    const auto at = std::find(tet.begin(), tet.end(), which);
    if (at == tet.end()) continue;
    std::array<Vec3, 4> y;
    Vec3 c = Vec3::Zero();
    for (int i = 0; i < 4; ++i)
      if (tet[i] != which) {
        y[i] = node_at(x, points, tet[i]);
        c += y[i] / 3.0;
      }
    const int i = static_cast<int>(at - tet.begin());
    const double scale = std::max(
        {(y[(i + 1) % 4] - c).norm(), (y[(i + 2) % 4] - c).norm(), (y[(i + 3) % 4] - c).norm()});
    if (!(scale > 0)) continue;
    y[i] = c;
    const double d0 = orient(y);
    Vec3 grad;
    for (int k = 0; k < 3; ++k) {
      y[i] = c + scale * Vec3::Unit(k);
      grad[k] = (orient(y) - d0) / scale;
    }
    // d0 + grad . (q - c) >= gap |grad|
    out.push_back({-grad, d0 - grad.dot(c) - gap * grad.norm()});
  }
  return out;
}

// `tet` with vertex i replaced by `v`, turned inside out: the tet on the other side of the face
// opposite i.
std::array<int, 4> reflected(std::array<int, 4> tet, int i, int v) {
  tet[i] = v;
  std::swap(tet[(i + 1) % 4], tet[(i + 2) % 4]);
  return tet;
}

// The shortest edge of the tets (node -(k + 1) is points[k]).
double shortest_edge(const std::vector<Vec3>& x, const std::vector<std::array<int, 4>>& tets,
                     const std::vector<Vec3>& points) {
  double out = std::numeric_limits<double>::infinity();
  for (const auto& tet : tets)
    for (int i = 0; i < 4; ++i)
      for (int k = i + 1; k < 4; ++k) {
        out = std::min(out, (node_at(x, points, tet[i]) - node_at(x, points, tet[k])).norm());
      }
  return out;
}

// Whether a change keeps the cavity's shortest edge: a mended tet must not cost the mesh a
// shorter edge than the ones it had there.
bool keeps_shortest_edge(const volume::VolumeMesh& mesh, const LocalChange& c) {
  std::vector<std::array<int, 4>> old;
  for (int t : c.shell) old.push_back(mesh.tets[t]);
  const auto& x = mesh.boundary.nodes;
  return shortest_edge(x, c.tets, c.points) >= shortest_edge(x, old, {});
}

// The star's tets and new nodes (MendOptions), or nothing.
std::optional<LocalChange> place_star(const volume::VolumeMesh& mesh, const volume::EdgeStar& star,
                                      int a, int b, const std::vector<const CellSamples*>& faces,
                                      double margin) {
  const auto& x = mesh.boundary.nodes;
  const double length = (x[a] - x[b]).norm();
  const Vec3 mid = 0.5 * (x[a] + x[b]);
  std::vector<Vec3> inwards;  // per face: the straight normal into the domain
  Vec3 inward = Vec3::Zero();
  for (int f : star.faces) {
    const auto& v = mesh.boundary.faces[f].nodes;
    const Vec3 n = (x[v[1]] - x[v[0]]).cross(x[v[2]] - x[v[0]]);
    inwards.push_back(n.norm() > 0 ? Vec3(-n.normalized()) : Vec3(Vec3::Zero()));
    inward += inwards.back();
  }
  if (inward.norm() > 0) inward.normalize();
  std::set<int> link;
  for (int t : star.shell)
    for (int v : mesh.tets[t])
      if (v != a && v != b) link.insert(v);
  Vec3 centroid = Vec3::Zero();
  for (int v : link) centroid += x[v] / double(link.size());
  std::vector<Vec3> preferred{centroid};
  for (double s : {0.3, 0.6, 1.0}) preferred.push_back(mid + s * length * inward);

  // One apex for everything: it sees every boundary face.
  LocalChange one{star.shell, star.tets, {}};
  const double gap = margin * length;
  const auto around_one = orientation_halfspaces(x, one.tets, {}, -1, gap);
  for (const Vec3& start : preferred) {
    const std::optional<Vec3> p = visible_apex(faces, start, gap, 100, around_one);
    if (p && all_positive(x, one.tets, {*p})) {
      one.points = {*p};
      if (keeps_shortest_edge(mesh, one)) return one;
    }
  }
  // Two faces no point sees at once: a top for each (seeing its face), the gap tet (a, b, p1, p2)
  // between them, and the rest of the cavity as the star from a third node q.
  if (star.faces.size() != 2) return std::nullopt;
  std::array<std::optional<Vec3>, 2> tops;
  for (int k = 0; k < 2; ++k) {
    const auto& v = mesh.boundary.faces[star.faces[k]].nodes;
    const Vec3 c = (x[v[0]] + x[v[1]] + x[v[2]]) / 3.0;
    const auto tent = orientation_halfspaces(x, {star.tets[star.face_tets[k]]}, {}, -1, gap);
    for (double s : {0.3, 0.6})
      if ((tops[k] = visible_apex({faces[k]}, c + s * length * inwards[k], gap, 100, tent))) break;
    if (!tops[k]) return std::nullopt;
  }
  LocalChange two{star.shell, {}, {Vec3::Zero(), *tops[0], *tops[1]}};
  std::array<std::array<int, 4>, 2> tents;
  for (int k = 0; k < 2; ++k) {
    tents[k] = star.tets[star.face_tets[k]];
    for (int& v : tents[k])
      if (v == volume::EdgeStar::kApex) v = -2 - k;
    two.tets.push_back(tents[k]);
  }
  std::array<int, 4> gap_tet{a, b, -2, -3};
  if (!all_positive(x, {gap_tet}, two.points)) std::swap(gap_tet[0], gap_tet[1]);
  two.tets.push_back(gap_tet);
  for (std::size_t k = 0; k < star.tets.size(); ++k)
    if (k != star.face_tets[0] && k != star.face_tets[1]) {
      auto tet = star.tets[k];
      for (int& v : tet)
        if (v == volume::EdgeStar::kApex) v = -1;
      two.tets.push_back(tet);
    }
  for (const auto& tet : {tents[0], tents[1], gap_tet})
    for (int i = 0; i < 4; ++i)
      if (tet[i] == a || tet[i] == b) two.tets.push_back(reflected(tet, i, -1));
  if (!all_positive(x, {tents[0], tents[1], gap_tet}, two.points)) return std::nullopt;
  const auto around_q = orientation_halfspaces(x, two.tets, two.points, -1, gap);
  for (const Vec3& start : preferred) {
    const std::optional<Vec3> q = point_in(around_q, start);
    if (!q) continue;
    two.points[0] = *q;
    if (all_positive(x, two.tets, two.points) && keeps_shortest_edge(mesh, two)) return two;
  }
  return std::nullopt;
}

}  // namespace

int mend_invalid_tets(const cad::Model& model, volume::VolumeMesh& mesh,
                      std::unique_ptr<ElementRules>& rules, const MendOptions& options,
                      std::vector<int>* weak) {
  const CellRules check(options.check_order);
  std::map<int, CellSamples> samples;            // per boundary face: the faces do not change
  std::set<std::pair<int, int>> tried, removed;  // edges whose star, whose removal was tried
  std::set<std::array<int, 3>> flipped;          // faces whose flip was tried
  std::set<int> weak_left;
  if (weak) weak_left.insert(weak->begin(), weak->end());
  int kept = 0;
  for (int round = 0;
       round < options.rounds && (rules->validity().invalid_tets > 0 || !weak_left.empty());
       ++round) {
    std::vector<LocalChange> changes;
    std::set<int> used;  // shell tets of this round's changes
    const auto overlaps = [&](const std::vector<int>& shell) {
      return std::any_of(shell.begin(), shell.end(), [&](int s) { return used.count(s) > 0; });
    };
    // A change of no new node, taken unless it shortens the shell's shortest edge.
    const auto take = [&](LocalChange change) {
      if (!keeps_shortest_edge(mesh, change)) return;
      used.insert(change.shell.begin(), change.shell.end());
      changes.push_back(std::move(change));
    };
    for (int t = 0; t < rules->num_tets(); ++t) {
      if (rules->valid(t) && !weak_left.count(t)) continue;
      const auto v = mesh.tets[t];
      for (int i = 0; i < 4; ++i)
        for (int k = i + 1; k < 4; ++k) {
          const auto edge = surface::edge_key(v[i], v[k]);
          if (used.count(t) || tried.count(edge) || !rules->curved_edge(edge.first, edge.second))
            continue;
          std::optional<volume::EdgeStar> star = volume::edge_star(mesh, edge.first, edge.second);
          if (!star || star->faces.empty()) {
            tried.insert(edge);
            continue;
          }
          if (overlaps(star->shell)) continue;  // next round
          tried.insert(edge);
          std::vector<const CellSamples*> faces;
          for (int f : star->faces) {
            auto it = samples.find(f);
            if (it == samples.end())
              it = samples.emplace(f, sample_cells(rules->face_cells(f), check)).first;
            faces.push_back(&it->second);
          }
          std::optional<LocalChange> placed =
              place_star(mesh, *star, edge.first, edge.second, faces, options.margin);
          if (!placed) continue;
          used.insert(star->shell.begin(), star->shell.end());
          changes.push_back(std::move(*placed));
        }
      // No star for the tet: remove one of its interior edges (a sliver goes with the edge).
      for (int i = 0; i < 4; ++i)
        for (int k = i + 1; k < 4; ++k) {
          const auto edge = surface::edge_key(v[i], v[k]);
          if (used.count(t) || removed.count(edge)) continue;
          std::optional<volume::EdgeRemoval> r =
              volume::edge_removal(mesh, edge.first, edge.second);
          if (!r) {
            removed.insert(edge);
            continue;
          }
          if (overlaps(r->shell)) continue;  // next round
          removed.insert(edge);
          take(LocalChange{std::move(r->shell), std::move(r->tets), {}});
        }
      // Nor an edge removal: a 2-3 flip of one of its interior faces (a tet with three boundary
      // faces has no interior edge; the flip gives each of them a tet of its own).
      for (int i = 0; i < 4 && !used.count(t); ++i) {
        std::array<int, 3> face{};
        for (int k = 0, m = 0; k < 4; ++k)
          if (k != i) face[m++] = v[k];
        std::sort(face.begin(), face.end());
        if (flipped.count(face)) continue;
        std::optional<volume::FaceFlip> r = volume::face_flip(mesh, t, i);
        if (!r) {
          flipped.insert(face);
          continue;
        }
        if (overlaps(r->shell)) continue;  // next round
        flipped.insert(face);
        take(LocalChange{std::move(r->shell), std::move(r->tets), {}});
      }
    }
    if (changes.empty()) break;
    const volume::VolumeMesh before = mesh;
    std::vector<int> renumbered;  // the last apply's map of the tet ids (remove_dead_tets)
    const auto apply = [&](const std::vector<const LocalChange*>& which) {
      std::vector<std::vector<int>> made;  // each change's tets in the result
      for (const LocalChange* s : which)
        made.push_back(volume::replace_tets(mesh, s->shell, s->tets, s->points));
      renumbered = volume::remove_dead_tets(mesh);
      for (auto& ids : made)
        for (int& t : ids) t = renumbered[t];
      return made;
    };
    std::vector<const LocalChange*> all;
    for (const auto& c : changes) all.push_back(&c);
    std::vector<std::vector<int>> made;
    rebuild_rules(model, mesh, rules, [&] { made = apply(all); });
    std::vector<const LocalChange*> good;
    for (std::size_t k = 0; k < all.size(); ++k)
      if (std::all_of(made[k].begin(), made[k].end(), [&](int t) {
            return rules->valid(t) && rules->positive_weights(t, options.weight_order);
          }))
        good.push_back(all[k]);
    if (good.size() < all.size())
      rebuild_rules(model, mesh, rules, [&] {
        mesh = before;
        apply(good);
      });
    kept += static_cast<int>(good.size());
    for (const LocalChange* g : good)  // their ids now hold good tets, or none
      for (int t : g->shell) weak_left.erase(t);
    std::set<int> renamed;  // the others' ids after the removed tets
    for (int t : weak_left) renamed.insert(renumbered[t]);
    weak_left = std::move(renamed);
  }
  if (weak) weak->assign(weak_left.begin(), weak_left.end());
  return kept;
}

}  // namespace nefem::quad
