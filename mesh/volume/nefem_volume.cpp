#include "mesh/volume/nefem_volume.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <tuple>
#include <utility>

#include "core/error.hpp"
#include "mesh/volume/plc_check.hpp"

namespace nefem::volume {
namespace {

Vec3 unit_normal(const Vec3& a, const Vec3& b, const Vec3& c) {
  return (b - a).cross(c - a).normalized();
}

// Area-weighted mean of the exact outward normals at the cells' centroids.
Vec3 mean_cell_normal(const cad::Model& model, const surface::BoundaryFace& f) {
  Vec3 m = Vec3::Zero();
  for (const auto& c : f.cells) {
    const auto& g = *model.face(c.face).geometry;
    const Vec3 x0 = g.eval(c.uv[0]).x, x1 = g.eval(c.uv[1]).x, x2 = g.eval(c.uv[2]).x;
    const double area = 0.5 * (x1 - x0).cross(x2 - x0).norm();
    m += area * g.normal((c.uv[0] + c.uv[1] + c.uv[2]) / 3.0);
  }
  return m.norm() > 0 ? m.normalized() : m;
}

std::string cad_faces(const surface::BoundaryFace& f) {
  std::set<int> faces;
  for (const auto& c : f.cells) faces.insert(c.face);
  std::string s;
  for (int x : faces) s += (s.empty() ? "" : ",") + std::to_string(x);
  return "CAD face" + std::string(faces.size() > 1 ? "s " : " ") + s;
}

// A piece of the PLC and where it comes from.
struct PlcTriangle {
  std::array<int, 3> v;
  int face = -1;    // a boundary face kept as it is
  int grown = -1;   // a side of grown tet `grown`
  int closed = -1;  // an exterior face of closing tet `closed`
  int gap = -1;     // a face of gap tet `gap`
};

struct Grown {
  int face;
  int top;  // node id
  Vec3 base, dir;
  double d;
  Vec3 placed;        // the top as placed, before any merge
  double least = -1;  // a top by linear programme: the quality a shared top must keep (> 0)
  bool alive = true;
};

// The tet {a, b, p1, p2} between the grown tets on T1 = (a, b, .) and T2 = (b, a, .), tops p1 !=
// p2.
struct Gap {
  int g1, g2;  // grown tets
  int a, b;
  bool alive = true;
  bool open = true;  // the tents leave a gap over (a, b) with the tops where they are now
};

struct Closing {
  int f1, f2;
  std::array<int, 4> v;  // a, b, c, d
  bool alive = true;
};

// Tops of grown tets on neighbouring triangles closer than merge_below h become one shared top
// (the mean of the group), when it still sees every face of the group: the two tets then share
// their side face over the edge and leave no sliver gap. Over a curved edge (curved_edge) the
// tops merge up to merge_curved_below h apart, and where the mean does not see every face, the
// shared top is placed (place_apex over all the group's faces): the paper's one top per edge,
// linked to both triangles, so no gap tet has to follow the edge's arc. Closest pairs first;
// deterministic.
void merge_tops(const surface::BoundaryMesh& surface, const surface::Spacing& h,
                const LayerOptions& opt, const std::function<double(int, const Vec3&)>& quality,
                std::vector<Grown>& grown, std::vector<Vec3>& nodes, NefemVolumeReport& rep) {
  std::map<std::pair<int, int>, std::vector<int>> grown_at_edge;
  for (std::size_t i = 0; i < grown.size(); ++i) {
    const auto& t = surface.faces[grown[i].face].nodes;
    for (int k = 0; k < 3; ++k)
      grown_at_edge[surface::edge_key(t[k], t[(k + 1) % 3])].push_back(int(i));
  }
  std::vector<std::tuple<double, int, int, bool>> pairs;  // (length, g1, g2, over a curved edge)
  for (const auto& [e, g] : grown_at_edge) {
    if (g.size() != 2) continue;
    const Vec3 &p = nodes[grown[g[0]].top], &q = nodes[grown[g[1]].top];
    const double l = (p - q).norm() / h(0.5 * (p + q));
    const bool curved = opt.curved_edge && opt.curved_edge(e.first, e.second);
    const int f0 = grown[g[0]].face, f1 = grown[g[1]].face;
    if (opt.merge_first.count({std::min(f0, f1), std::max(f0, f1)}))
      pairs.emplace_back(-1.0, g[0], g[1], true);  // before every other pair
    else if (l < (curved ? opt.merge_curved_below : opt.merge_below))
      pairs.emplace_back(l, g[0], g[1], curved);
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<std::vector<int>> group(grown.size());
  std::vector<int> leader(grown.size());
  for (std::size_t i = 0; i < grown.size(); ++i) {
    group[i] = {int(i)};
    leader[i] = int(i);
  }
  for (const auto& [l, i0, j0, curved] : pairs) {
    const int a = leader[i0], b = leader[j0];
    if (a == b) continue;
    std::vector<int> members = group[a];
    members.insert(members.end(), group[b].begin(), group[b].end());
    Vec3 mean = Vec3::Zero();
    double d = 0;
    for (int m : members) {
      mean += nodes[grown[m].top];
      d += grown[m].d;
    }
    mean /= double(members.size());
    d /= double(members.size());
    const double reach = curved ? opt.merge_curved_below : opt.merge_below;
    const auto sees_all = [&](const Vec3& p) {
      bool ok = true;
      for (int m : members)  // the group stays small: every member's own top is near the shared one
        ok = ok && (grown[m].placed - p).norm() < reach * h(p);
      for (int m : members) {
        const auto& t = surface.faces[grown[m].face].nodes;
        ok = ok && orientation(nodes[t[0]], nodes[t[1]], nodes[t[2]], p) < 0 &&
             quality(grown[m].face, p) >=
                 (grown[m].least > 0 ? grown[m].least : opt.min_apex_quality);
      }
      return ok;
    };
    std::optional<Vec3> p;
    if (sees_all(mean)) p = mean;
    if (!p && curved && opt.place_apex) {
      std::vector<int> faces;
      for (int m : members) faces.push_back(grown[m].face);
      p = opt.place_apex(faces, mean, opt.margin * d);
      if (p && !sees_all(*p)) p.reset();
    }
    if (!p) continue;
    // A shared top near a corner of one of its triangles makes a short edge: move it further in
    // along the group's mean direction while it still sees every face.
    Vec3 n = Vec3::Zero();
    for (int m : members) n += grown[m].dir;
    const auto nearest = [&](const Vec3& y) {
      double best = std::numeric_limits<double>::infinity();
      for (int m : members)
        for (int v : surface.faces[grown[m].face].nodes)
          best = std::min(best, (nodes[v] - y).norm());
      return best / h(y);
    };
    if (n.norm() > 0)
      for (int k = 0; k < 8 && nearest(*p) < opt.min_shared_top_edge; ++k) {
        const Vec3 further = *p - 0.25 * d * n.normalized();
        if (!sees_all(further) || nearest(further) <= nearest(*p)) break;
        p = further;
      }
    for (int m : group[b]) leader[m] = a;
    group[a] = members;
    group[b].clear();
    for (int m : members) nodes[grown[m].top] = *p;
  }
  for (std::size_t i = 0; i < grown.size(); ++i) {
    const int a = leader[i];
    if (a == int(i)) continue;
    grown[i].top = grown[a].top;  // shares the leader's node (the others become unused)
    ++rep.merged_tops;
  }
}

}  // namespace

bool traversing(const surface::BoundaryMesh& s, int f) {
  const auto& face = s.faces.at(f);
  for (const auto& c : face.cells)
    if (c.face != face.cells.front().face) return true;
  for (int k = 0; k < 3; ++k)
    if (s.chains.count(surface::edge_key(face.nodes[k], face.nodes[(k + 1) % 3]))) return true;
  return false;
}

VolumeMesh nefem_volume(const cad::Model& model, const surface::BoundaryMesh& surface,
                        const surface::Spacing& h, const LayerOptions& opt,
                        const TetgenOptions& tetgen, NefemVolumeReport* report) {
  const auto start = std::chrono::steady_clock::now();
  NefemVolumeReport rep;
  const int nf = static_cast<int>(surface.faces.size());
  std::vector<Vec3> nodes = surface.nodes;
  const auto& x = surface.nodes;
  std::vector<char> trav(nf, 0), used(nf, 0);
  std::vector<char> grow(nf, 0);  // triangles that get a layer tet (or a closing)
  for (int f = 0; f < nf; ++f) {
    trav[f] = traversing(surface, f) ? 1 : 0;
    rep.traversing += trav[f];
    bool curved = false;
    for (const auto& c : surface.faces[f].cells)
      curved = curved || !model.face(c.face).geometry->is_planar();
    const auto& t = surface.faces[f].nodes;
    for (int k = 0; k < 3 && opt.curved_edge; ++k)
      curved = curved || opt.curved_edge(t[k], t[(k + 1) % 3]);
    grow[f] = trav[f] || (opt.grow_curved && curved);
  }
  for (int f : opt.also_grow)
    if (f >= 0 && f < nf) grow[f] = 1;

  std::set<std::array<int, 3>> surface_triangles;
  for (const auto& f : surface.faces) {
    auto k = f.nodes;
    std::sort(k.begin(), k.end());
    surface_triangles.insert(k);
  }
  const auto quality = [&](int f, const Vec3& p) {
    return opt.apex_quality ? opt.apex_quality(f, p) : 1.0;
  };

  std::vector<Closing> closing;
  std::vector<Grown> grown;
  if (opt.grow) {
    // Edge loop: close two triangles at a sharp edge with one tet.
    std::map<std::pair<int, int>, std::vector<int>> faces_of_edge;
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k)
        faces_of_edge[surface::edge_key(surface.faces[f].nodes[k],
                                        surface.faces[f].nodes[(k + 1) % 3])]
            .push_back(f);
    std::vector<std::tuple<double, int, int>> candidates;  // (theta, f1, f2)
    for (const auto& [e, fs] : faces_of_edge) {
      if (fs.size() != 2 || !(grow[fs[0]] || grow[fs[1]])) continue;
      const auto& t1 = surface.faces[fs[0]].nodes;
      const auto& t2 = surface.faces[fs[1]].nodes;
      int d = -1;
      for (int v : t2)
        if (v != e.first && v != e.second) d = v;
      const double cosine = std::clamp(
          unit_normal(x[t1[0]], x[t1[1]], x[t1[2]]).dot(unit_normal(x[t2[0]], x[t2[1]], x[t2[2]])),
          -1.0, 1.0);
      const int side = orientation(x[t1[0]], x[t1[1]], x[t1[2]], x[d]);
      const double theta =
          side < 0 ? std::numbers::pi - std::acos(cosine) : std::numbers::pi + std::acos(cosine);
      if (theta < opt.close_angle) candidates.emplace_back(theta, fs[0], fs[1]);
    }
    std::sort(candidates.begin(), candidates.end());
    for (const auto& [theta, f1, f2] : candidates) {
      if (used[f1] || used[f2]) continue;
      // T1 = (a, b, c) with (a, b) the shared edge as T1 runs it; T2 = (b, a, d).
      const auto& t1 = surface.faces[f1].nodes;
      const auto& t2 = surface.faces[f2].nodes;
      int k = 0;  // t1[k+2] is the vertex of T1 off T2, so (t1[k], t1[k+1]) is the shared edge
      while (k < 3 && std::find(t2.begin(), t2.end(), t1[(k + 2) % 3]) != t2.end()) ++k;
      if (k == 3) continue;
      const int a = t1[k], b = t1[(k + 1) % 3], c = t1[(k + 2) % 3];
      int d = -1;
      for (int v : t2)
        if (v != a && v != b) d = v;
      std::array<int, 3> s1{c, a, d}, s2{b, c, d};
      std::sort(s1.begin(), s1.end());
      std::sort(s2.begin(), s2.end());
      if (surface_triangles.count(s1) || surface_triangles.count(s2)) continue;
      if (orientation(x[a], x[b], x[c], x[d]) >= 0) continue;  // d must lie inside T1
      if (quality(f1, x[d]) < opt.min_apex_quality || quality(f2, x[c]) < opt.min_apex_quality)
        continue;
      closing.push_back(Closing{f1, f2, {a, b, c, d}});
      used[f1] = used[f2] = 1;
    }
    // Grown tets on the other traversing triangles.
    for (int f = 0; f < nf; ++f) {
      if (!grow[f] || used[f]) continue;
      const auto& t = surface.faces[f].nodes;
      const Vec3 c = (x[t[0]] + x[t[1]] + x[t[2]]) / 3.0;
      const double d0 = opt.height * h(c);
      // Tries the tops along the two normals under quality q; true when one is taken.
      const auto try_place = [&](const auto& quality) {
        bool placed = false;
        // The best valid top below min_apex_quality, taken when no top reaches it: a tet that is
        // valid with a small margin is better than leaving the curved face to the interior mesher.
        std::optional<Grown> weak;
        double weak_quality = 0.2 * opt.min_apex_quality;
        for (const Vec3& n :
             {mean_cell_normal(model, surface.faces[f]), unit_normal(x[t[0]], x[t[1]], x[t[2]])}) {
          if (!(n.norm() > 0.5)) continue;
          double d = d0;
          for (int s = 0; s <= opt.shrink_steps && !placed; ++s, d *= 0.5) {
            Vec3 p = c - d * n;
            if (opt.place_apex) {
              const std::optional<Vec3> q = opt.place_apex({f}, p, opt.margin * d);
              if (!q) continue;
              p = *q;
            }
            // A projected top can land next to a corner of its triangle (a box corner's octant):
            // move it further in along n while it still sees the face.
            const auto nearest = [&](const Vec3& y) {
              return std::min({(y - x[t[0]]).norm(), (y - x[t[1]]).norm(), (y - x[t[2]]).norm()});
            };
            for (int k = 0; k < 8 && nearest(p) < opt.min_top_distance * d0; ++k) {
              const Vec3 further = p - 0.25 * d0 * n;
              if (quality(f, further) < opt.min_apex_quality) break;
              p = further;
            }
            if (orientation(x[t[0]], x[t[1]], x[t[2]], p) >= 0) continue;
            if (const double q = quality(f, p); q < opt.min_apex_quality) {
              if (q > weak_quality) {
                weak_quality = q;
                weak = Grown{f, static_cast<int>(nodes.size()), c, n, d, p};
              }
              continue;
            }
            grown.push_back(Grown{f, static_cast<int>(nodes.size()), c, n, d, p});
            nodes.push_back(p);
            placed = true;
          }
          if (placed) break;
        }
        if (!placed && weak) {
          grown.push_back(*weak);
          nodes.push_back(weak->placed);
          placed = true;
        }
        return placed;
      };
      bool placed = try_place(quality);
      // A triangle over a pole (|S_u x S_v| -> 0, so every cone's Jacobian ratio is near 0 from
      // any apex): its cells judged by their heights there instead (apex_quality_at_poles).
      // Only traversing triangles: on a single face (a cone's apex) TetGen's tet is mended in
      // place, and a top placed there crowds the apex (cone.brep at 29.5: min edge 0.45 -> 0.12).
      if (!placed && opt.apex_quality_at_poles && trav[f])
        placed = try_place([&](int g, const Vec3& y) { return opt.apex_quality_at_poles(g, y); });
      // Still no top (cells that turn through most of a half-turn over a rounded edge, or whose
      // |S_u x S_v| vanishes at a pole, so that every cone's ratio is tiny): the point of the box
      // about c that sees the cells best, if its cones are valid at all. A valid tet of small
      // margin over a curved face is better than what the interior mesher leaves there (a tet
      // crossed by the face, or one on the curved edge alone).
      // Traversing triangles only, as for the poles above.
      if (!placed && opt.deepest_apex && trav[f]) {
        const Vec3 n = unit_normal(x[t[0]], x[t[1]], x[t[2]]);
        const std::optional<Vec3> p = opt.deepest_apex(f, c, d0, -n, 0.25 * d0);
        const double q = p ? quality(f, *p) : -1;
        if (p && orientation(x[t[0]], x[t[1]], x[t[2]], *p) < 0 && q > 0) {
          grown.push_back(Grown{f, static_cast<int>(nodes.size()), c, n, d0, *p,
                                std::min(opt.min_apex_quality, 0.5 * q)});
          nodes.push_back(*p);
          placed = true;
        }
      }
      if (placed)
        used[f] = 1;
      else
        ++rep.unplaced;
    }
    merge_tops(surface, h, opt, quality, grown, nodes, rep);
  }

  // Second loop (the paper's Figure 8c): close the gap over each edge between two grown tets.
  // The gap lies outside both tents: p2 across the plane (a, b, p1) from T1's third vertex c, and
  // p1 across (a, b, p2) from T2's third vertex d. Otherwise the tents overlap there, and a tet
  // (a, b, p1, p2) would lie inside them. Tested again whenever the repairs move a top.
  const auto opens = [&](int i, int j, int a, int b) {
    const auto third = [&](int g) {
      for (int v : surface.faces[grown[g].face].nodes)
        if (v != a && v != b) return nodes[v];
      return Vec3(Vec3::Zero());
    };
    const Vec3 &xa = nodes[a], &xb = nodes[b], &p1 = nodes[grown[i].top], &p2 = nodes[grown[j].top];
    const int s1 = orientation(xa, xb, p1, p2), c1 = orientation(xa, xb, p1, third(i));
    const int s2 = orientation(xa, xb, p2, p1), c2 = orientation(xa, xb, p2, third(j));
    return s1 != 0 && s2 != 0 && s1 != c1 && s2 != c2;
  };
  std::vector<Gap> gaps;
  {
    std::map<std::pair<int, int>, int> grown_on;  // directed edge of a grown triangle -> grown tet
    for (std::size_t i = 0; i < grown.size(); ++i) {
      const auto& t = surface.faces[grown[i].face].nodes;
      for (int k = 0; k < 3; ++k) grown_on[{t[k], t[(k + 1) % 3]}] = int(i);
    }
    for (const auto& [e, i] : grown_on) {
      const auto it = grown_on.find({e.second, e.first});
      if (it == grown_on.end() || e.first > e.second) continue;
      const int j = it->second;
      if (grown[i].top == grown[j].top) continue;
      gaps.push_back(Gap{i, j, e.first, e.second});
    }
  }

  // The PLC, repaired until it is a valid closed surface.
  std::vector<PlcTriangle> plc;
  // Layer triangles that TetGen did not keep as faces (sorted nodes): repaired as if they crossed.
  std::set<std::array<int, 3>> lost;
  constexpr int kRecoveries = 3;  // TetGen runs after the first
  const auto sorted = [](std::array<int, 3> v) {
    std::sort(v.begin(), v.end());
    return v;
  };
  const auto describe = [&](int i) {
    const PlcTriangle& p = plc[i];
    const int f = p.face >= 0    ? p.face
                  : p.grown >= 0 ? grown[p.grown].face
                  : p.gap >= 0   ? grown[gaps[p.gap].g1].face
                                 : closing[p.closed].f1;
    return std::string(p.face >= 0     ? "boundary triangle "
                       : p.closed >= 0 ? "closing tet on boundary triangle "
                                       : "layer tet on boundary triangle ") +
           std::to_string(f) + " (" + cad_faces(surface.faces[f]) + ")";
  };
  // Interior by TetGen, on the surface nodes and the live top nodes (renumbered after them), of
  // the PLC the rounds below have made valid. False when TetGen lost some of its facets: they go
  // to `lost`, and the rounds repair their layer tets.
  const int ns = static_cast<int>(surface.nodes.size());
  std::vector<int> id;
  Plc p, q;
  std::vector<int> from_q;
  TetgenResult tg;
  const auto mesh_interior = [&]() -> bool {
    rep.layer_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    id.assign(nodes.size(), -1);
    for (int i = 0; i < ns; ++i) id[i] = i;
    p = Plc{};
    p.nodes = surface.nodes;
    for (const auto& g : grown)
      if (g.alive && id[g.top] < 0) {
        id[g.top] = static_cast<int>(p.nodes.size());
        p.nodes.push_back(nodes[g.top]);
      }
    for (const auto& t : plc) p.triangles.push_back({id[t.v[0]], id[t.v[1]], id[t.v[2]]});
    for (const auto& y : p.nodes) p.sizes.push_back(h(y));
    // TetGen gets the nodes the PLC uses (a surface node whose whole star is under tets with one
    // shared top is not on the PLC), renumbered; its result is mapped back.
    q = Plc{};
    from_q.clear();
    std::vector<int> to_q(p.nodes.size(), -1);
    for (const auto& t : p.triangles)
      for (int v : t)
        if (to_q[v] < 0) to_q[v] = 0;
    for (std::size_t i = 0; i < p.nodes.size(); ++i)
      if (to_q[i] == 0) {
        to_q[i] = static_cast<int>(from_q.size());
        from_q.push_back(static_cast<int>(i));
        q.nodes.push_back(p.nodes[i]);
        q.sizes.push_back(p.sizes[i]);
      }
    for (const auto& t : p.triangles) q.triangles.push_back({to_q[t[0]], to_q[t[1]], to_q[t[2]]});
    TetgenOptions checked = tetgen;
    checked.check_input = false;  // the repair loop above has just checked this PLC
    // TetGen's failures name the NEFEM surface's pieces it involves and their CAD faces.
    const auto tetgen_failure = [&](const TetgenFailure& e) {
      std::string where;
      for (int fq : e.facets()) {
        const auto& t = q.triangles.at(fq);
        for (std::size_t i = 0; i < plc.size(); ++i)
          if (id[plc[i].v[0]] == from_q[t[0]] && id[plc[i].v[1]] == from_q[t[1]] &&
              id[plc[i].v[2]] == from_q[t[2]])
            where += (where.empty() ? "" : " and ") + describe(static_cast<int>(i));
      }
      for (int vq : e.nodes()) {
        const int v = from_q.at(vq);
        if (v < ns && surface.classes[v].on != surface::NodeOn::Volume)
          where += (where.empty() ? "" : "; ") + std::string("node ") + std::to_string(v) +
                   (surface.classes[v].on == surface::NodeOn::Face   ? " on CAD face "
                    : surface.classes[v].on == surface::NodeOn::Edge ? " on CAD edge "
                                                                     : " at CAD vertex ") +
                   std::to_string(surface.classes[v].entity);
        else
          where += (where.empty() ? "" : "; ") + std::string("a layer top node");
      }
      std::set<int> all;
      for (const auto& f : surface.faces)
        for (const auto& c : f.cells) all.insert(c.face);
      std::string faces;
      for (int f : all) faces += (faces.empty() ? "" : ",") + std::to_string(f);
      return Error(
          ErrorKind::MeshingFailure,
          model.name() + ": the interior mesh failed (" + e.what() + ")" +
              (where.empty() ? " on the NEFEM surface of CAD faces " + faces : " at " + where) +
              "; try another --size, or a source of smaller spacing there");
    };
    try {
      tg = tetgen_mesh(q, checked);
    } catch (const TetgenBoundaryLost& e) {
      if (rep.recoveries >= kRecoveries) throw tetgen_failure(e);
      for (int f : e.facets()) lost.insert(sorted(plc.at(f).v));
      ++rep.recoveries;
      return false;
    } catch (const TetgenFailure& e) {
      throw tetgen_failure(e);
    }
    return true;
  };
  for (int round = 0;; ++round) {
    plc.clear();
    std::vector<char> covered(nf, 0);
    for (std::size_t i = 0; i < grown.size(); ++i) {
      const Grown& g = grown[i];
      if (!g.alive) continue;
      covered[g.face] = 1;
      const auto& t = surface.faces[g.face].nodes;
      for (int k = 0; k < 3; ++k)
        plc.push_back(PlcTriangle{{t[k], t[(k + 1) % 3], g.top}, -1, int(i), -1});
    }
    for (std::size_t i = 0; i < closing.size(); ++i) {
      const Closing& c = closing[i];
      if (!c.alive) continue;
      covered[c.f1] = covered[c.f2] = 1;
      const auto [a, b, cc, d] = c.v;
      plc.push_back(PlcTriangle{{cc, a, d}, -1, -1, int(i)});
      plc.push_back(PlcTriangle{{b, cc, d}, -1, -1, int(i)});
    }
    for (std::size_t i = 0; i < gaps.size(); ++i) {
      Gap& g = gaps[i];
      g.alive = g.alive && grown[g.g1].alive && grown[g.g2].alive;
      // A shrunk top can turn a gap into an overlap of the two tents: their side faces over
      // (a, b) then stay in the PLC, whose check sees them cross.
      g.open = g.alive && opens(g.g1, g.g2, g.a, g.b);
      if (!g.open) continue;
      const int p1 = grown[g.g1].top, p2 = grown[g.g2].top;
      // It takes the two side faces over (a, b) inside, and adds (a, p2, p1) and (b, p1, p2).
      const int gi = static_cast<int>(i);
      plc.push_back(
          PlcTriangle{{g.a, g.b, p2}, -1, -1, -1, gi});  // cancels the side face (b, a, p2)
      plc.push_back(PlcTriangle{{g.b, g.a, p1}, -1, -1, -1, gi});  // and (a, b, p1)
      plc.push_back(PlcTriangle{{g.a, p2, p1}, -1, -1, -1, gi});
      plc.push_back(PlcTriangle{{g.b, p1, p2}, -1, -1, -1, gi});
    }
    for (int f = 0; f < nf; ++f)
      if (!covered[f]) plc.push_back(PlcTriangle{surface.faces[f].nodes, f, -1, -1});
    // Two layer tets with a shared top have one side face in common: it is inside, not in the PLC.
    {
      // Triangles with the same nodes are adjacent once sorted (a flat array: this runs every
      // repair round over the whole PLC; a map of it held half of nefem_volume's own time in a
      // profile of crank_arm in box:5 at 12.5).
      std::vector<std::pair<std::array<int, 3>, std::size_t>> same(plc.size());
      for (std::size_t i = 0; i < plc.size(); ++i) {
        same[i] = {plc[i].v, i};
        std::sort(same[i].first.begin(), same[i].first.end());
      }
      std::sort(same.begin(), same.end());
      std::vector<char> drop(plc.size(), 0);
      for (std::size_t b = 0, e = 0; b < same.size(); b = e) {
        while (e < same.size() && same[e].first == same[b].first) ++e;
        if (e - b != 2) continue;
        const std::size_t i = same[b].second, j = same[b + 1].second;
        if (plc[i].face < 0 && plc[j].face < 0) drop[i] = drop[j] = 1;
      }
      std::size_t w = 0;
      for (std::size_t i = 0; i < plc.size(); ++i)
        if (!drop[i]) plc[w++] = plc[i];
      plc.resize(w);
    }
    std::vector<std::array<int, 3>> tris;
    for (const auto& p : plc) tris.push_back(p.v);
    const PlcReport check = check_plc(nodes, tris, 64);
    std::vector<int> unkept;
    if (!lost.empty())
      for (std::size_t i = 0; i < plc.size(); ++i)
        if (lost.count(sorted(plc[i].v))) unkept.push_back(static_cast<int>(i));
    if (check.valid() && unkept.empty()) {
      if (mesh_interior()) break;
      round = -1;  // the repairs of the facets TetGen lost start their rounds afresh
      continue;
    }
    bool repaired = false;
    // Halves a grown tet's height, unless its top is shared (it stays put) or the rounds for
    // shrinking are over: false then.
    const auto shrink = [&](Grown& g) {
      const bool shared = std::count_if(grown.begin(), grown.end(),
                                        [&](const Grown& o) { return o.top == g.top; }) > 1;
      if (shared || round >= opt.shrink_rounds) return false;
      g.d *= 0.5;
      nodes[g.top] = g.base - g.d * g.dir;
      return true;
    };
    const auto repair = [&](int i) {
      const PlcTriangle& p = plc[i];
      if (p.grown >= 0) {
        Grown& g = grown[p.grown];
        if (!g.alive) return;
        if (!shrink(g)) g.alive = false;
        repaired = true;
        ++rep.repairs;
      } else if (p.gap >= 0 && gaps[p.gap].alive) {
        // A gap tet follows its two grown tets: shrink both, and remove it only when they cannot
        // shrink (its edge then goes to the interior mesher).
        Gap& gap = gaps[p.gap];
        const bool shrunk = shrink(grown[gap.g1]);
        if (!(shrink(grown[gap.g2]) || shrunk)) gap.alive = false;
        repaired = true;
        ++rep.repairs;
      } else if (p.closed >= 0 && closing[p.closed].alive) {
        closing[p.closed].alive = false;
        repaired = true;
        ++rep.repairs;
      }
    };
    if (!check.manifold) {
      // Only the layer's faces can break manifoldness (the surface itself is closed): remove the
      // gap, closing or grown tet that owns the offending triangle.
      const int i = check.bad_triangle;
      const PlcTriangle* t = i >= 0 ? &plc[i] : nullptr;
      bool removed = false;
      const auto remove = [&](const PlcTriangle& x) {
        if (x.gap >= 0) return std::exchange(gaps[x.gap].alive, false);
        if (x.closed >= 0) return std::exchange(closing[x.closed].alive, false);
        if (x.grown >= 0) return std::exchange(grown[x.grown].alive, false);
        return false;
      };
      if (t) removed = remove(*t);
      if (t &&
          !removed)  // a boundary triangle pinched by the layer: remove the layer at its corners
        for (const auto& x : plc)
          for (int v : t->v)
            if (std::find(x.v.begin(), x.v.end(), v) != x.v.end()) removed = remove(x) || removed;
      if (!removed) {
        throw Error(ErrorKind::MeshingFailure,
                    model.name() + ": the NEFEM surface is not a closed manifold (" +
                        check.problem + "); nothing written");
      }
      ++rep.repairs;
      --round;  // a topological repair does not count against max_repairs
      continue;
    }
    for (const auto& [i, j] : check.intersections) {
      repair(i);
      repair(j);
    }
    for (int i : unkept) repair(i);
    lost.clear();
    if ((!repaired || round >= opt.max_repairs) && check.intersections.empty())
      throw Error(ErrorKind::MeshingFailure,
                  model.name() + ": the interior mesher could not keep " +
                      describe(unkept.front()) +
                      " as a face (a Steiner point on its edge); refine the spacing there (a "
                      "smaller --size or a source)");
    if (!repaired || round >= opt.max_repairs) {
      const auto [i, j] = check.intersections.front();
      throw Error(ErrorKind::MeshingFailure,
                  model.name() + ": the straight surface intersects itself: " + describe(i) +
                      " and " + describe(j) +
                      "; refine the spacing there (a smaller --size or a source)");
    }
  }
  for (auto& g : grown)
    if (g.alive) g.top = id[g.top];
  const auto collapse_start = std::chrono::steady_clock::now();
  rep.collapsed = collapse_short_edges(
                      tg.nodes, tg.tets, static_cast<int>(q.nodes.size()),
                      [&](const Vec3& x) { return h(x); }, opt.collapse, h.max_slope())
                      .collapsed;
  const double collapse_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - collapse_start).count();
  const int nq = static_cast<int>(q.nodes.size()), np = static_cast<int>(p.nodes.size());
  const auto back = [&](int v) { return v < nq ? from_q[v] : np + (v - nq); };
  rep.interior_seconds = tg.seconds + collapse_seconds;
  rep.interior_tets = static_cast<int>(tg.tets.size());
  rep.interior_nodes = static_cast<int>(tg.nodes.size()) - nq;
  rep.regions = tg.regions;
  rep.kept_regions = tg.kept_regions;

  VolumeMesh vm;
  vm.boundary = surface;
  vm.boundary.nodes = p.nodes;
  vm.boundary.nodes.insert(vm.boundary.nodes.end(), tg.nodes.begin() + nq, tg.nodes.end());
  vm.boundary.classes.resize(vm.boundary.nodes.size());  // tops and interior nodes: NodeOn::Volume
  for (const auto& t : tg.tets) vm.tets.push_back({back(t[0]), back(t[1]), back(t[2]), back(t[3])});
  const auto add_tet = [&](std::array<int, 4> t) {
    if (orientation(vm.boundary.nodes[t[0]], vm.boundary.nodes[t[1]], vm.boundary.nodes[t[2]],
                    vm.boundary.nodes[t[3]]) < 0)
      std::swap(t[2], t[3]);
    rep.layer.push_back(static_cast<int>(vm.tets.size()));
    vm.tets.push_back(t);
  };
  for (const auto& g : grown)
    if (g.alive) {
      const auto& t = surface.faces[g.face].nodes;
      add_tet({t[0], t[1], t[2], g.top});
    }
  for (const auto& g : gaps)
    if (g.open) {
      add_tet({g.a, g.b, grown[g.g1].top, grown[g.g2].top});
      ++rep.gap_tets;
    }
  for (const auto& c : closing)
    if (c.alive) {
      add_tet(c.v);
      ++rep.closing_tets;
    }
  rep.layer_tets = static_cast<int>(rep.layer.size());
  if (report) *report = rep;
  return vm;
}

}  // namespace nefem::volume
