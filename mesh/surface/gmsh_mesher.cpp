// Gmsh adapter: the standard mesh on the model's own OpenCASCADE shape (DESIGN.md §9).
#include <gmsh.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <mutex>
#include <optional>
#include <unordered_map>

#include "core/error.hpp"
#include "mesh/surface/child_process.hpp"
#include "mesh/surface/standard_mesh.hpp"
#include "mesh/surface/uv_candidates.hpp"

namespace nefem::surface {
namespace {

// Gmsh is one process-wide library: initialise it once, and mesh one model at a time.
std::mutex& gmsh_mutex() {
  static std::mutex m;
  return m;
}

void ensure_initialized() {
  static std::once_flag once;
  std::call_once(once, [] {
    gmsh::initialize(0, nullptr, false);
    gmsh::option::setNumber("General.Terminal", 0);  // never on stdout
    gmsh::option::setNumber("General.Verbosity", 1);
    // One thread (libgmsh is built with OpenMP): the mesh, and so the .nefem.h5 bytes, must not
    // depend on OMP_NUM_THREADS or the machine (tests/apps: determinism).
    gmsh::option::setNumber("General.NumThreads", 1);
    for (const char* o : {"Mesh.MaxNumThreads1D", "Mesh.MaxNumThreads2D", "Mesh.MaxNumThreads3D"})
      gmsh::option::setNumber(o, 1);
  });
}

[[noreturn]] void fail(const cad::Model& m, const std::string& what) {
  throw Error(ErrorKind::MeshingFailure, m.name() + ": Gmsh: " + what);
}

Vec3 at(const std::vector<double>& c, std::size_t i) {
  return {c[3 * i], c[3 * i + 1], c[3 * i + 2]};
}

// The Gmsh-to-model entity maps, built by geometry and checked to be one-to-one.
struct EntityMap {
  std::unordered_map<int, int> face, edge, vertex;  // gmsh tag -> model id
};

// Votes of sample triangles of Gmsh surface `tag`: the model faces that hold each one's
// centroid. Its (u,v) is the mean of its nodes' (u,v), unless S maps that mean far from the
// triangle: Gmsh can give a boundary node a (u,v) one period off (a node on a cone's seam gets
// u = 2 pi on a face that starts at u = 0: "failed to compute parameters"), which S maps to the
// very same point. Such a triangle's centroid goes onto Gmsh's surface in 3D instead, and onto
// each model face by a Newton projection seeded at its nodes' (u,v).
int match_face(const cad::Model& m, int tag, double tol) {
  std::vector<std::size_t> etags, enodes;
  gmsh::model::mesh::getElementsByType(2, etags, enodes, tag);
  if (etags.empty()) return -1;
  std::vector<std::size_t> ntags;
  std::vector<double> coord, param;
  gmsh::model::mesh::getNodes(ntags, coord, param, 2, tag, true, true);
  if (param.size() != 2 * ntags.size()) return -1;
  std::unordered_map<std::size_t, std::pair<Vec3, Vec2>> node;
  for (std::size_t i = 0; i < ntags.size(); ++i)
    node[ntags[i]] = {at(coord, i), Vec2(param[2 * i], param[2 * i + 1])};
  std::unordered_map<int, int> votes;
  const std::size_t tries = std::min<std::size_t>(etags.size(), 25);
  for (std::size_t k = 0; k < tries; ++k) {
    const std::size_t e = k * (etags.size() / tries);
    std::array<std::pair<Vec3, Vec2>, 3> corner;
    Vec3 c(0, 0, 0);
    Vec2 uv(0, 0);
    for (int j = 0; j < 3; ++j) {
      const auto it = node.find(enodes[3 * e + j]);
      if (it == node.end()) return -1;
      corner[j] = it->second;
      c += corner[j].first / 3.0;
      uv += corner[j].second / 3.0;
    }
    double diameter = 0;
    for (int j = 0; j < 3; ++j)
      diameter = std::max(diameter, (corner[j].first - corner[(j + 1) % 3].first).norm());
    std::vector<double> x, unused;
    gmsh::model::getValue(2, tag, {uv.x(), uv.y()}, x);
    Vec3 xc(x[0], x[1], x[2]);
    const bool mean_fits = (xc - c).norm() <= diameter;
    if (!mean_fits) {
      gmsh::model::getClosestPoint(2, tag, {c.x(), c.y(), c.z()}, x, unused);
      if (x.size() != 3) continue;
      xc = Vec3(x[0], x[1], x[2]);
    }
    if (mean_fits) {
      // The faces on this very surface (S(uv) is Gmsh's point) that hold the centroid. On a
      // coarse mesh of a narrow face every centroid can lie outside it (a thin ring meshed by
      // chords across its hole: crank_arm.brep at 21.8); the face that holds all three corners
      // (on its boundary counts) then gets the vote.
      std::vector<int> same;
      for (int f = 0; f < m.num_faces(); ++f)
        if ((m.face(f).geometry->eval(uv).x - xc).norm() <= tol) same.push_back(f);
      bool voted = false;
      for (int f : same)
        if (m.face(f).geometry->contains(uv)) ++votes[f], voted = true;
      if (!voted)
        for (int f : same)
          if (std::all_of(corner.begin(), corner.end(),
                          [&](const auto& cj) { return m.face(f).geometry->contains(cj.second); }))
            ++votes[f];
      continue;
    }
    for (int f = 0; f < m.num_faces(); ++f) {
      const auto& g = *m.face(f).geometry;
      for (const auto& [xj, uvj] : corner) {
        if ((g.eval(uvj).x - xc).norm() > 2 * diameter + tol) continue;
        const cad::SurfaceProjection p = g.project(xc, uvj);
        if ((p.x - xc).norm() <= tol && g.contains(p.uv)) {
          ++votes[f];
          break;
        }
      }
    }
  }
  int best = -1, count = 0;
  for (auto [f, n] : votes)
    if (n > count || (n == count && f < best)) best = f, count = n;
  return count * 2 > static_cast<int>(tries) ? best : -1;
}

// The face of the model under a few points of a Gmsh surface's own parametrisation (for a
// surface with no mesh to match by); -1 when none is found.
int face_at_points(const cad::Model& m, int tag, double tol) {
  std::vector<double> lo, hi;
  gmsh::model::getParametrizationBounds(2, tag, lo, hi);
  if (lo.size() < 2) return -1;
  for (double fu : {0.5, 0.3183, 0.5772, 0.1, 0.9})
    for (double fv : {0.5, 0.3183, 0.5772, 0.1, 0.9}) {
      std::vector<double> x;
      gmsh::model::getValue(2, tag, {lo[0] + fu * (hi[0] - lo[0]), lo[1] + fv * (hi[1] - lo[1])},
                            x);
      if (x.size() != 3) continue;
      const Vec3 p(x[0], x[1], x[2]);
      for (int f = 0; f < m.num_faces(); ++f) {
        const cad::SurfaceProjection q = m.face(f).geometry->project(p);
        if (q.distance <= tol && m.face(f).geometry->contains(q.uv)) return f;
      }
    }
  return -1;
}

/// How far healing moved each edge from the file's curve, which Gmsh meshes (by edge id).
std::vector<double> healed_moves(const cad::Model& m) {
  std::vector<double> moved(m.num_edges(), 0.0);
  for (const cad::HealedEdge& h : m.healed_edges())
    moved[h.edge] += h.shift;  // an edge may be healed twice
  return moved;
}

int match_edge(const cad::Model& m, int tag, double tol, const std::vector<double>& moved) {
  std::vector<double> lo, hi;
  gmsh::model::getParametrizationBounds(1, tag, lo, hi);
  if (lo.empty()) return -1;
  int found = -1;
  for (double frac : {0.3183, 0.5772}) {
    const double t = lo[0] + frac * (hi[0] - lo[0]);
    std::vector<double> x;
    gmsh::model::getValue(1, tag, {t}, x);
    const Vec3 xt(x[0], x[1], x[2]);
    int here = -1;
    for (int e = 0; e < m.num_edges(); ++e) {
      const cad::Edge& edge = m.edge(e);
      if (edge.degenerate) continue;
      if (!edge.geometry->bounds().contains(t, 1e-9 * edge.geometry->bounds().length())) continue;
      // A healed curve is checked at samples: allow half as much again between them.
      if ((edge.geometry->eval(t).x - xt).norm() <= tol + 1.5 * moved[e]) here = e;
    }
    if (here < 0 || (found >= 0 && here != found)) return -1;
    found = here;
  }
  return found;
}

int match_vertex(const cad::Model& m, int tag, double tol) {
  std::vector<double> x;
  gmsh::model::getValue(0, tag, {}, x);
  const Vec3 p(x[0], x[1], x[2]);
  int best = -1;
  double d = tol;
  for (int v = 0; v < m.num_vertices(); ++v) {
    const double dv = (m.vertex(v).x - p).norm() - m.vertex(v).moved;
    if (dv <= d) best = v, d = std::max(dv, 0.0);
  }
  return best;
}

EntityMap map_entities(const cad::Model& m) {
  const double tol = 1e-7 * m.tolerances().size;
  EntityMap map;
  gmsh::vectorpair ents;
  gmsh::model::getEntities(ents);
  std::vector<int> face_hits(m.num_faces()), edge_hits(m.num_edges());
  const std::vector<double> moves = healed_moves(m);
  for (auto [dim, tag] : ents) {
    const std::string ent = "entity (" + std::to_string(dim) + ", " + std::to_string(tag) + ")";
    if (dim == 2) {
      std::vector<std::size_t> etags, enodes;
      gmsh::model::mesh::getElementsByType(2, etags, enodes, tag);
      if (etags.empty()) {  // Gmsh logs a face it fails to mesh and goes on: name it here
        const int f = face_at_points(m, tag, tol);
        std::string last;
        gmsh::logger::getLastError(last);
        fail(m, "Gmsh made no triangles on " +
                    (f >= 0 ? "CAD face " + std::to_string(f) + " (Gmsh surface " +
                                  std::to_string(tag) + ")"
                            : "Gmsh surface " + std::to_string(tag)) +
                    (last.empty() ? "" : " (" + last + ")") +
                    "; try another --size, or check that face for gaps");
      }
      const int f = match_face(m, tag, tol);
      if (f < 0) {
        const int g = face_at_points(m, tag, tol);
        fail(m, g >= 0 ? "Gmsh surface " + std::to_string(tag) + " lies on CAD face " +
                             std::to_string(g) +
                             " but its triangles could not be matched to that face (the spacing "
                             "is coarse for it); try a smaller --size"
                       : ent + " matches no face of the model; the shape changed on import");
      }
      map.face[tag] = f;
      ++face_hits[f];
    } else if (dim == 1) {
      std::vector<std::size_t> etags, enodes;
      gmsh::model::mesh::getElementsByType(1, etags, enodes, tag);
      if (etags.empty()) continue;  // a degenerate curve (a pole): no mesh
      const int e = match_edge(m, tag, tol, moves);
      if (e < 0) fail(m, ent + " matches no edge of the model; the shape changed on import");
      map.edge[tag] = e;
      ++edge_hits[e];
    } else if (dim == 0) {
      const int v = match_vertex(m, tag, tol);
      if (v < 0) fail(m, ent + " matches no vertex of the model");
      map.vertex[tag] = v;
    }
  }
  for (int f = 0; f < m.num_faces(); ++f)
    if (face_hits[f] != 1)
      fail(m, "face " + std::to_string(f) + " is matched by " + std::to_string(face_hits[f]) +
                  " Gmsh surfaces (expected 1); the entity map is broken");
  for (int e = 0; e < m.num_edges(); ++e)
    if (!m.edge(e).degenerate && edge_hits[e] != 1)
      fail(m, "edge " + std::to_string(e) + " is matched by " + std::to_string(edge_hits[e]) +
                  " Gmsh curves (expected 1); the entity map is broken");
  return map;
}

// Gmsh's triangles are valid in 3D, but one with a long side near a pole can be inverted in the
// face's (u,v): the straight side in (u,v) bends to the other side of its third corner than the
// 3D chord does. Its cell (straight in (u,v)) would be inverted, and build_boundary, orienting it
// by its (u,v) area, would turn it against its neighbours: the surface would not be consistently
// oriented. Gmsh orients the triangles of a face alike, so such a triangle has the sign opposite
// to most of its face's; it is mended by flipping one of its sides that lies on no CAD edge, into
// two triangles positive in (u,v) whose straight normals keep the old pair's side. What no flip
// mends is a MeshingFailure. For a surface mesh only (tets would lose their faces).
void mend_uv_inversions(const cad::Model& m, RawSurface& raw) {
  std::map<std::pair<int, int>, int> segment;
  for (const auto& s : raw.segments) segment[edge_key(s.v[0], s.v[1])] = s.edge;
  const auto area = [&](const std::array<int, 3>& v, int f) -> std::optional<double> {
    std::array<std::vector<UvCandidate>, 3> cand;
    std::array<int, 3> side{-1, -1, -1};
    for (int k = 0; k < 3; ++k) {
      cand[k] = uv_candidates(m, raw.classes[v[k]], f);
      if (cand[k].empty()) return std::nullopt;
      if (auto s = segment.find(edge_key(v[k], v[(k + 1) % 3])); s != segment.end())
        side[k] = s->second;
    }
    const auto pick = pick_for_triangle(cand, side);
    const std::array<UvCandidate, 3> c{cand[0][pick[0]], cand[1][pick[1]], cand[2][pick[2]]};
    if (c[0].pole + c[1].pole + c[2].pole > 1) return std::nullopt;  // build_boundary refuses it
    return oriented_uv_area(m, f, c);
  };
  const auto normal = [&](const std::array<int, 3>& v) {
    return Vec3((raw.nodes[v[1]] - raw.nodes[v[0]]).cross(raw.nodes[v[2]] - raw.nodes[v[0]]));
  };
  const auto quality = [&](const std::array<int, 3>& v) {
    const Vec3 &a = raw.nodes[v[0]], &b = raw.nodes[v[1]], &c = raw.nodes[v[2]];
    const double l = (b - a).squaredNorm() + (c - b).squaredNorm() + (a - c).squaredNorm();
    return l > 0 ? (b - a).cross(c - a).norm() / l : 0.0;
  };
  auto& tris = raw.triangles;
  std::vector<double> a(tris.size(), 0.0);   // 0: not measured
  std::map<int, double> vote;                // per face: the sum of the signs
  std::map<std::pair<int, int>, int> owner;  // directed side -> triangle
  for (std::size_t i = 0; i < tris.size(); ++i) {
    if (const auto ai = area(tris[i].v, tris[i].face)) a[i] = *ai;
    vote[tris[i].face] += (a[i] > 0) - (a[i] < 0);
    for (int k = 0; k < 3; ++k) owner[{tris[i].v[k], tris[i].v[(k + 1) % 3]}] = int(i);
  }
  const auto inverted = [&](std::size_t i) { return a[i] * vote[tris[i].face] < 0; };
  for (bool changed = true; changed;) {
    changed = false;
    for (std::size_t i = 0; i < tris.size(); ++i) {
      if (!inverted(i)) continue;
      const int f = tris[i].face;
      const double s = vote[f] > 0 ? 1.0 : -1.0;
      struct Flip {
        int j;
        std::array<int, 3> t1, t2;
        double a1, a2, q;
      };
      std::optional<Flip> best;
      for (int k = 0; k < 3; ++k) {
        const int p = tris[i].v[k], q = tris[i].v[(k + 1) % 3], c = tris[i].v[(k + 2) % 3];
        if (segment.count(edge_key(p, q))) continue;
        const auto it = owner.find({q, p});
        if (it == owner.end() || tris[it->second].face != f) continue;
        const int j = it->second;
        int d = -1;
        for (int w : tris[j].v)
          if (w != p && w != q) d = w;
        if (d < 0 || d == c || owner.count({c, d}) || owner.count({d, c})) continue;
        const std::array<int, 3> t1{p, d, c}, t2{q, c, d};  // (p, q, c), (q, p, d) flipped
        const auto a1 = area(t1, f), a2 = area(t2, f);
        if (!a1 || !a2 || !(s * *a1 > 0) || !(s * *a2 > 0)) continue;
        const Vec3 n = normal(tris[i].v) + normal(tris[j].v);
        if (!(normal(t1).dot(n) > 0) || !(normal(t2).dot(n) > 0)) continue;
        const double score = std::min(quality(t1), quality(t2));
        if (!best || score > best->q) best = Flip{j, t1, t2, *a1, *a2, score};
      }
      if (!best) continue;
      for (int t : {int(i), best->j})
        for (int k = 0; k < 3; ++k) owner.erase({tris[t].v[k], tris[t].v[(k + 1) % 3]});
      tris[i].v = best->t1;
      tris[best->j].v = best->t2;
      a[i] = best->a1;
      a[best->j] = best->a2;
      for (int t : {int(i), best->j})
        for (int k = 0; k < 3; ++k) owner[{tris[t].v[k], tris[t].v[(k + 1) % 3]}] = t;
      changed = true;
    }
  }
  for (std::size_t i = 0; i < tris.size(); ++i)
    if (inverted(i))
      fail(m, "triangle (" + std::to_string(tris[i].v[0]) + ", " + std::to_string(tris[i].v[1]) +
                  ", " + std::to_string(tris[i].v[2]) + ") on face " +
                  std::to_string(tris[i].face) +
                  " is inverted in the face's (u,v) and no flip of its sides mends it; try "
                  "another --size");
}

// The child's RawSurface through the pipe (child_process.hpp): counts, then plain values.
class Bytes {
 public:
  template <class T>
  void put(const T& v) {
    s_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  std::string take() { return std::move(s_); }

 private:
  std::string s_;
};

class Reader {
 public:
  explicit Reader(const std::string& s) : s_(s) {}
  template <class T>
  T get() {
    T v;
    if (pos_ + sizeof v > s_.size())
      throw Error(ErrorKind::Internal, "Gmsh's child process sent a truncated mesh");
    std::memcpy(&v, s_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return v;
  }
  std::size_t count(std::size_t item) {
    const auto n = get<std::uint64_t>();
    if (item * n > s_.size() - pos_)
      throw Error(ErrorKind::Internal, "Gmsh's child process sent a truncated mesh");
    return static_cast<std::size_t>(n);
  }

 private:
  const std::string& s_;
  std::size_t pos_ = 0;
};

std::string serialize(const RawSurface& raw) {
  Bytes b;
  b.put<std::uint64_t>(raw.nodes.size());
  for (std::size_t i = 0; i < raw.nodes.size(); ++i) {
    const NodeClass& c = raw.classes[i];
    b.put(raw.nodes[i].x()), b.put(raw.nodes[i].y()), b.put(raw.nodes[i].z());
    b.put(static_cast<int>(c.on)), b.put(c.entity), b.put(c.t), b.put(c.uv.x()), b.put(c.uv.y());
  }
  b.put<std::uint64_t>(raw.triangles.size());
  for (const auto& t : raw.triangles) b.put(t.v), b.put(t.face);
  b.put<std::uint64_t>(raw.segments.size());
  for (const auto& s : raw.segments) b.put(s.v), b.put(s.edge);
  b.put<std::uint64_t>(raw.tets.size());
  for (const auto& t : raw.tets) b.put(t);
  return b.take();
}

RawSurface deserialize(const std::string& s) {
  Reader r(s);
  RawSurface raw;
  const std::size_t n = r.count(6 * sizeof(double) + 2 * sizeof(int));
  raw.nodes.resize(n);
  raw.classes.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = r.get<double>(), y = r.get<double>(), z = r.get<double>();
    raw.nodes[i] = Vec3(x, y, z);
    NodeClass& c = raw.classes[i];
    c.on = static_cast<NodeOn>(r.get<int>());
    c.entity = r.get<int>();
    c.t = r.get<double>();
    const double u = r.get<double>(), v = r.get<double>();
    c.uv = Vec2(u, v);
  }
  raw.triangles.resize(r.count(4 * sizeof(int)));
  for (auto& t : raw.triangles) t.v = r.get<std::array<int, 3>>(), t.face = r.get<int>();
  raw.segments.resize(r.count(3 * sizeof(int)));
  for (auto& sg : raw.segments) sg.v = r.get<std::array<int, 2>>(), sg.edge = r.get<int>();
  raw.tets.resize(r.count(4 * sizeof(int)));
  for (auto& t : raw.tets) t = r.get<std::array<int, 4>>();
  return raw;
}

// Gmsh's part of gmsh_mesh_raw, in the process that calls it (a child: see gmsh_mesh_raw).
RawSurface gmsh_mesh_here(const cad::Model& m, const Spacing& h, const GmshOptions& opt) {
  ensure_initialized();
  gmsh::model::add("nefem");  // a fresh Gmsh in each child process: one model
  struct Cleanup {
    ~Cleanup() {
      try {
        gmsh::model::mesh::removeSizeCallback();
        gmsh::model::remove();
      } catch (...) {
      }
    }
  } cleanup;
  RawSurface raw;
  try {
    gmsh::vectorpair out;
    gmsh::model::occ::importShapesNativePointer(m.native_shape(), out, true);
    gmsh::model::occ::synchronize();
    gmsh::option::setNumber("Mesh.MeshSizeFromPoints", 0);
    gmsh::option::setNumber("Mesh.MeshSizeFromCurvature", 0);
    gmsh::option::setNumber("Mesh.MeshSizeExtendFromBoundary", 0);
    gmsh::option::setNumber("Mesh.MeshSizeMin", 0);
    gmsh::option::setNumber("Mesh.MeshSizeMax", 1e22);
    gmsh::option::setNumber("Mesh.Algorithm", opt.algorithm2d);
    gmsh::option::setNumber("Mesh.Algorithm3D", opt.algorithm3d);
    gmsh::option::setNumber("Mesh.Optimize", opt.optimize);
    gmsh::option::setNumber("Mesh.RandomSeed", 1);
    gmsh::model::mesh::setSizeCallback(
        [&h](int, int, double x, double y, double z) { return h(Vec3(x, y, z)); });
    gmsh::model::mesh::generate(opt.dim);
    opt.cancel.check("the standard mesh (Gmsh)");

    const EntityMap map = map_entities(m);

    std::vector<std::size_t> tags;
    std::vector<double> coord, param;
    gmsh::model::mesh::getNodes(tags, coord, param, -1, -1, false, false);
    std::unordered_map<std::size_t, int> index;
    raw.nodes.resize(tags.size());
    raw.classes.resize(tags.size());
    for (std::size_t i = 0; i < tags.size(); ++i) {
      index[tags[i]] = static_cast<int>(i);
      raw.nodes[i] = at(coord, i);
    }
    // Classify and snap: a face node to S(u,v), an edge node to C(t), a vertex to its point.
    for (auto [tag, f] : map.face) {
      tags.clear(), coord.clear(), param.clear();
      gmsh::model::mesh::getNodes(tags, coord, param, 2, tag, false, true);
      for (std::size_t i = 0; i < tags.size(); ++i) {
        const int n = index.at(tags[i]);
        const auto& g = *m.face(f).geometry;
        const auto p = g.project(raw.nodes[n], Vec2(param[2 * i], param[2 * i + 1]));
        raw.classes[n] = {NodeOn::Face, f, 0, p.uv};
        raw.nodes[n] = p.x;
      }
    }
    for (auto [tag, e] : map.edge) {
      tags.clear(), coord.clear(), param.clear();
      gmsh::model::mesh::getNodes(tags, coord, param, 1, tag, false, true);
      for (std::size_t i = 0; i < tags.size(); ++i) {
        const int n = index.at(tags[i]);
        const auto& c = *m.edge(e).geometry;
        const double t = c.invert(raw.nodes[n], param[i]);
        raw.classes[n] = {NodeOn::Edge, e, t, {0, 0}};
        raw.nodes[n] = c.eval(t).x;
      }
    }
    for (auto [tag, v] : map.vertex) {
      tags.clear(), coord.clear(), param.clear();
      gmsh::model::mesh::getNodes(tags, coord, param, 0, tag, false, false);
      for (std::size_t i = 0; i < tags.size(); ++i) {
        const int n = index.at(tags[i]);
        raw.classes[n] = {NodeOn::Vertex, v, 0, {0, 0}};
        raw.nodes[n] = m.vertex(v).x;
      }
    }
    std::vector<std::size_t> etags, enodes;
    for (auto [tag, f] : map.face) {
      etags.clear();
      enodes.clear();
      gmsh::model::mesh::getElementsByType(2, etags, enodes, tag);
      for (std::size_t k = 0; k < etags.size(); ++k)
        raw.triangles.push_back(
            {{index.at(enodes[3 * k]), index.at(enodes[3 * k + 1]), index.at(enodes[3 * k + 2])},
             f});
    }
    for (auto [tag, e] : map.edge) {
      etags.clear();
      enodes.clear();
      gmsh::model::mesh::getElementsByType(1, etags, enodes, tag);
      for (std::size_t k = 0; k < etags.size(); ++k)
        raw.segments.push_back({{index.at(enodes[2 * k]), index.at(enodes[2 * k + 1])}, e});
    }
    if (opt.dim == 3) {
      etags.clear();
      enodes.clear();
      gmsh::model::mesh::getElementsByType(4, etags, enodes, -1);
      for (std::size_t k = 0; k < etags.size(); ++k) {
        std::array<int, 4> t{index.at(enodes[4 * k]), index.at(enodes[4 * k + 1]),
                             index.at(enodes[4 * k + 2]), index.at(enodes[4 * k + 3])};
        const Vec3 a = raw.nodes[t[1]] - raw.nodes[t[0]], b = raw.nodes[t[2]] - raw.nodes[t[0]],
                   c = raw.nodes[t[3]] - raw.nodes[t[0]];
        if (a.dot(b.cross(c)) < 0) std::swap(t[2], t[3]);
        raw.tets.push_back(t);
      }
      if (raw.tets.empty()) fail(m, "produced no tetrahedra; is the model a closed volume?");
    }
  } catch (const Error&) {
    throw;
  } catch (...) {
    std::string last;
    try {
      gmsh::logger::getLastError(last);
    } catch (...) {
    }
    fail(m, "meshing failed" + (last.empty() ? std::string() : " (" + last + ")") +
                "; try another --size, or check the CAD for gaps");
  }
  return raw;
}

}  // namespace

RawSurface gmsh_mesh_raw(const cad::Model& m, const Spacing& h, const GmshOptions& opt) {
  // Gmsh runs in a child process: on some inputs it throws out of an OpenMP region, which ends
  // in std::terminate whatever the thread count; in a child that is a MeshingFailure naming the
  // model and the stage, not the end of nefem (child_process.hpp).
  opt.cancel.check("the standard mesh (Gmsh)");
  std::lock_guard<std::mutex> lock(gmsh_mutex());
  RawSurface raw;
  try {
    raw = deserialize(run_in_child([&] { return serialize(gmsh_mesh_here(m, h, opt)); },
                                   m.name() + ": Gmsh " + (opt.dim == 2 ? "surface" : "volume") +
                                       " meshing (dim " + std::to_string(opt.dim) + ")"));
  } catch (const Error&) {
    opt.cancel.check("the standard mesh (Gmsh)");  // an interrupt reaches the child too
    throw;
  }
  // Deterministic order: Gmsh's entity maps are hash maps above, so sort the elements.
  std::sort(raw.triangles.begin(), raw.triangles.end(), [](const auto& a, const auto& b) {
    return std::tie(a.face, a.v) < std::tie(b.face, b.v);
  });
  std::sort(raw.segments.begin(), raw.segments.end(), [](const auto& a, const auto& b) {
    return std::tie(a.edge, a.v) < std::tie(b.edge, b.v);
  });
  if (opt.dim == 2) mend_uv_inversions(m, raw);
  return raw;
}

StandardMesh gmsh_mesh(const cad::Model& m, const Spacing& h, const GmshOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  RawSurface raw = gmsh_mesh_raw(m, h, opt);
  StandardMesh out;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.boundary = build_boundary(m, raw);
  out.tets = std::move(raw.tets);
  return out;
}

}  // namespace nefem::surface
