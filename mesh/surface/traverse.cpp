// Paths of mesh edges over the atlas, and their GS-points (traverse.hpp).
#include "mesh/surface/traverse.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "core/bezier.hpp"
#include "core/error.hpp"
#include "mesh/surface/uv_candidates.hpp"

namespace nefem::surface {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

Kernel::Point_3 P(const Vec3& x) {
  return {x.x(), x.y(), x.z()};
}

bool fail(std::string* why, const std::string& what) {
  if (why) *why = what;
  return false;
}

// The use of CAD edge e on face f whose pcurve at t is nearest uv.
int nearest_use(const cad::Model& m, int e, int f, double t, const Vec2& uv) {
  const cad::Edge& edge = m.edge(e);
  int best = -1;
  double d = std::numeric_limits<double>::infinity();
  for (int u = 0; u < (int)edge.uses.size(); ++u)
    if (edge.uses[u].face == f && edge.uses[u].pcurve) {
      const double du = (edge.uses[u].pcurve->eval(t) - uv).norm();
      if (du < d) d = du, best = u;
    }
  return best;
}

// The CAD edges a node classified `c` lies on: its edge, or every edge at its vertex.
std::vector<int> edges_at(const cad::Model& m, const NodeClass& c) {
  if (c.on == NodeOn::Edge) return {c.entity};
  if (c.on == NodeOn::Vertex) return m.vertex(c.entity).edges;
  return {};
}

// Adds to `len` the length of CAD edge e from t0 to t1 by 16 chords, the first from `prev`;
// `prev` ends at the last sample.
void add_sampled_length(const cad::Edge& e, double t0, double t1, Vec3& prev, double& len) {
  for (int k = 1; k <= 16; ++k) {
    const Vec3 p = e.geometry->eval(t0 + (t1 - t0) * k / 16.0).x;
    len += (p - prev).norm();
    prev = p;
  }
}

}  // namespace

Path Path::reversed() const {
  Path r;
  r.nodes.assign(nodes.rbegin(), nodes.rend());
  r.pieces.assign(pieces.rbegin(), pieces.rend());
  for (auto& p : r.pieces) {
    std::swap(p.uv0, p.uv1), std::swap(p.t0, p.t1);
    if (p.kind == SideKind::CubicUV) p.cubic = bezier_reversed(p.cubic);
  }
  return r;
}

Atlas::Atlas(const cad::Model& model, const RawSurface& raw)
    : m_(model), nodes_(raw.nodes), classes_(raw.classes) {
  const int n = num_nodes();
  fan_.resize(n);
  normals_.resize(n);
  pole_.assign(n, false);
  for (const auto& s : raw.segments) segment_edge_[edge_key(s.v[0], s.v[1])] = s.edge;
  for (const auto& rt : raw.triangles) {
    Tri t;
    t.v = rt.v;
    t.face = rt.face;
    std::array<std::vector<UvCandidate>, 3> cand;
    for (int k = 0; k < 3; ++k) {
      cand[k] = uv_candidates(m_, raw.classes[t.v[k]], t.face);
      if (cand[k].empty())
        throw Error(ErrorKind::MeshingFailure,
                    m_.name() + ": atlas: node " + std::to_string(t.v[k]) +
                        " has no (u,v) on CAD face " + std::to_string(t.face));
    }
    std::array<int, 3> side_edge{-1, -1, -1};
    for (int k = 0; k < 3; ++k)
      if (auto s = segment_edge_.find(edge_key(t.v[k], t.v[(k + 1) % 3])); s != segment_edge_.end())
        side_edge[k] = s->second;
    const auto pick = pick_for_triangle(cand, side_edge);
    for (int k = 0; k < 3; ++k) {
      t.uv[k] = cand[k][pick[k]].uv;
      if (cand[k][pick[k]].pole) t.pole = true, pole_[t.v[k]] = true;
    }
    // Counter-clockwise seen from outside: the straight normal agrees with the exact one.
    const Vec3 ns = (x(t.v[1]) - x(t.v[0])).cross(x(t.v[2]) - x(t.v[0]));
    int ref = 0;
    while (ref < 2 && cand[ref][pick[ref]].pole) ++ref;
    const Vec2 c = (t.uv[0] + t.uv[1] + t.uv[2]) / 3.0;
    if (ns.dot(normal(t.face, t.pole ? c : t.uv[ref])) < 0) {
      std::swap(t.v[1], t.v[2]);
      std::swap(t.uv[1], t.uv[2]);
    }
    tris_.push_back(t);
  }
  for (int i = 0; i < (int)tris_.size(); ++i)
    for (int k = 0; k < 3; ++k) fan_[tris_[i].v[k]].push_back(i);
  link_sides(0);
  for (int v = 0; v < n; ++v) node_normals(v);
}

// Neighbours and CAD edges of the sides of triangles first.. (matched among themselves and
// with the older triangles in the fans of their nodes).
void Atlas::link_sides(int first) {
  std::map<std::pair<int, int>, std::pair<int, int>> open;  // atlas edge -> (tri, side)
  for (int i = first; i < (int)tris_.size(); ++i) {
    Tri& t = tris_[i];
    for (int k = 0; k < 3; ++k) {
      const auto key = edge_key(t.v[k], t.v[(k + 1) % 3]);
      t.cad_edge[k] = -1;
      t.next[k] = -1;
      if (auto s = segment_edge_.find(key); s != segment_edge_.end()) t.cad_edge[k] = s->second;
      if (auto o = open.find(key); o != open.end()) {
        t.next[k] = o->second.first;
        tris_[o->second.first].next[o->second.second] = i;
        open.erase(o);
        continue;
      }
      // After an insertion the neighbour may be an older triangle in the side's first fan.
      for (int j : fan_[t.v[k]]) {
        if (j >= first) continue;
        Tri& o2 = tris_[j];
        for (int q = 0; q < 3; ++q)
          if (edge_key(o2.v[q], o2.v[(q + 1) % 3]) == key) t.next[k] = j, o2.next[q] = i;
      }
      if (t.next[k] < 0) open[key] = {i, k};
    }
  }
}

void Atlas::node_normals(int v) {
  normals_[v].clear();
  std::vector<int> faces;
  for (int ti : fan_[v]) {
    const Tri& t = tris_[ti];
    if (std::find(faces.begin(), faces.end(), t.face) != faces.end()) continue;
    faces.push_back(t.face);
    const int k = static_cast<int>(std::find(t.v.begin(), t.v.end(), v) - t.v.begin());
    // At the pole of this face (S_u x S_v = 0 there): the normal just off it, toward the
    // triangle's centre, which tends to the surface's normal at the pole.
    Vec2 uv = t.uv[k];
    if (pole_[v] && t.pole) uv += 1e-6 * ((t.uv[0] + t.uv[1] + t.uv[2]) / 3.0 - uv);
    const Vec3 n = normal(t.face, uv);
    if (std::isfinite(n.x()) && n.norm() > 0.5) normals_[v].push_back(n);
  }
}

int Atlas::add_node(const Vec3& x, const NodeClass& c) {
  nodes_.push_back(x);
  classes_.push_back(c);
  fan_.emplace_back();
  normals_.emplace_back();
  pole_.push_back(false);
  return num_nodes() - 1;
}

// Replaces each triangle in `old` by the fan from v over its sides, leaving out side `skip`.
void Atlas::split_triangles(const std::vector<int>& old, int v, std::pair<int, int> skip,
                            const std::function<Vec2(const Tri&)>& uv_of_v) {
  const int first = static_cast<int>(tris_.size());
  for (int o : old) {
    const Tri ot = tris_[o];
    for (int w : ot.v) std::erase(fan_[w], o);
    tris_[o].v = {-1, -1, -1};  // retired: no fan holds it, no side leads to or lies on anything
    tris_[o].face = -1;
    tris_[o].next = {-1, -1, -1};
    tris_[o].cad_edge = {-1, -1, -1};
    const Vec2 uv = uv_of_v(ot);
    for (int q = 0; q < 3; ++q) {
      if (edge_key(ot.v[q], ot.v[(q + 1) % 3]) == skip) continue;
      Tri nt;
      nt.face = ot.face;
      nt.v = {ot.v[q], ot.v[(q + 1) % 3], v};
      nt.uv = {ot.uv[q], ot.uv[(q + 1) % 3], uv};
      tris_.push_back(nt);
    }
  }
  for (int i = first; i < (int)tris_.size(); ++i)
    for (int w : tris_[i].v) fan_[w].push_back(i);
  link_sides(first);
  node_normals(v);
}

int Atlas::insert_on_edge(int e, double t) {
  for (int ti = 0; ti < (int)tris_.size(); ++ti) {
    const Tri& tr = tris_[ti];
    for (int k = 0; k < 3; ++k) {
      if (tr.cad_edge[k] != e || tr.pole || tr.next[k] < 0) continue;
      const int p = tr.v[k], q = tr.v[(k + 1) % 3];
      const double tp = edge_parameter(m_, cls(p), e, t), tq = edge_parameter(m_, cls(q), e, tp);
      if (!((tp < t && t < tq) || (tq < t && t < tp))) continue;
      const int v =
          add_node(m_.edge(e).geometry->eval(t).x, NodeClass{NodeOn::Edge, e, t, Vec2(0, 0)});
      const auto key = edge_key(p, q);
      segment_edge_.erase(key);
      segment_edge_[edge_key(p, v)] = e;
      segment_edge_[edge_key(v, q)] = e;
      split_triangles({ti, tr.next[k]}, v, key, [&](const Tri& o) {
        const int kp = static_cast<int>(std::find(o.v.begin(), o.v.end(), p) - o.v.begin());
        const int u = nearest_use(m_, e, o.face, tp, o.uv[kp]);
        return m_.edge(e).uses[u].pcurve->eval(t);
      });
      return v;
    }
  }
  return -1;
}

int Atlas::insert(int f, const Vec2& uv) {
  const double sigma = m_.face(f).geometry->reversed() ? -1 : 1;
  auto cross = [](const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); };
  for (int ti = 0; ti < (int)tris_.size(); ++ti) {
    const Tri t = tris_[ti];
    if (t.face != f || t.pole) continue;
    std::array<double, 3> l;
    const double area = sigma * cross(t.uv[1] - t.uv[0], t.uv[2] - t.uv[0]);
    if (area <= 0) continue;
    for (int k = 0; k < 3; ++k)
      l[k] = sigma * cross(t.uv[(k + 2) % 3] - t.uv[(k + 1) % 3], uv - t.uv[(k + 1) % 3]) / area;
    if (*std::min_element(l.begin(), l.end()) < -1e-12) continue;
    const int v = add_node(m_.face(f).geometry->eval(uv).x, NodeClass{NodeOn::Face, f, 0, uv});
    // On a side (barycentric ~0 opposite corner k): split both triangles across it.
    int side = -1;
    for (int k = 0; k < 3; ++k)
      if (l[k] < 1e-9) side = (k + 1) % 3;  // side (v[k+1], v[k+2]) is opposite corner k
    std::vector<int> old{ti};
    if (side >= 0 && t.next[side] >= 0 && tris_[t.next[side]].face == f && t.cad_edge[side] < 0)
      old.push_back(t.next[side]);
    else
      side = -1;
    const auto skip =
        side < 0 ? std::pair<int, int>{-1, -1} : edge_key(t.v[side], t.v[(side + 1) % 3]);
    split_triangles(old, v, skip, [&](const Tri&) { return uv; });
    return v;
  }
  return -1;
}

Vec3 Atlas::normal(int f, const Vec2& uv) const {
  return m_.face(f).geometry->normal(uv);
}

std::optional<Vec2> Atlas::uv_near(int n, int f, const Vec2& near) const {
  const auto c = uv_candidates(m_, cls(n), f);
  if (c.empty()) return std::nullopt;
  const auto best =
      std::min_element(c.begin(), c.end(), [&](const UvCandidate& a, const UvCandidate& b) {
        return (a.uv - near).squaredNorm() < (b.uv - near).squaredNorm();
      });
  return best->uv;
}

std::optional<Path> Atlas::along_edge(int a, int b) const {
  const NodeClass& ca = cls(a);
  const NodeClass& cb = cls(b);
  std::optional<Path> best;
  double best_len = std::numeric_limits<double>::infinity();
  const double chord = (x(a) - x(b)).norm();
  for (int e : edges_at(m_, ca)) {
    const cad::Edge& edge = m_.edge(e);
    if (edge.degenerate || !lies_on_edge(m_, cb, e)) continue;
    const cad::Interval r = edge.geometry->bounds();
    const bool closed = edge.v0 == edge.v1;
    // On a closed edge, a vertex end may be either end of the parameter range.
    std::vector<double> ta{edge_parameter(m_, ca, e, r.lo)}, tb{edge_parameter(m_, cb, e, r.lo)};
    if (closed && ca.on == NodeOn::Vertex) ta = {r.lo, r.hi};
    if (closed && cb.on == NodeOn::Vertex) tb = {r.lo, r.hi};
    for (double t0 : ta)
      for (double t1 : tb) {
        if (t0 == t1) continue;
        double len = 0;
        Vec3 prev = x(a);
        add_sampled_length(edge, t0, t1, prev, len);
        if (len < best_len && len <= 1.6 * chord) {
          best_len = len;
          Path path;
          path.nodes = {SubNode{SubNode::Kind::Node, a, -1, 0, x(a)},
                        SubNode{SubNode::Kind::Node, b, -1, 0, x(b)}};
          PathPiece piece;
          piece.kind = SideKind::CadEdge;
          piece.edge = e;
          piece.t0 = t0;
          piece.t1 = t1;
          path.pieces = {piece};
          best = std::move(path);
        }
      }
  }
  return best;
}

Vec2 Atlas::pole_uv(int n, int f, const Vec2& near, const Vec2& toward) const {
  const auto c = uv_candidates(m_, cls(n), f);
  const UvCandidate* best = nullptr;
  for (const UvCandidate& k : c)
    if (k.pole && (!best || (k.uv - near).squaredNorm() < (best->uv - near).squaredNorm()))
      best = &k;
  return best ? corner_uv(m_, *best, toward) : near;
}

std::optional<Path> Atlas::trace(int a, int b, std::string* why) const {
  if (a == b) return fail(why, "an edge from a node to itself"), std::nullopt;
  if (pole_[a] && pole_[b])
    return fail(why, "both ends are singular points of faces"), std::nullopt;
  // From a pole: traced toward it, so that its (u,v) is chosen by the sub-node before it.
  if (pole_[a]) {
    auto p = trace(b, a, why);
    if (p) *p = p->reversed();
    return p;
  }
  if (auto p = along_edge(a, b)) return p;
  Vec3 n = Vec3::Zero();
  for (int v : {a, b}) {
    Vec3 s = Vec3::Zero();
    for (const Vec3& k : normals_[v]) s += k;
    if (s.norm() > 0) n += s.normalized();
  }
  if (n.norm() < 0.2) return fail(why, "the normals at its ends are opposite"), std::nullopt;
  if (auto p = trace_on(a, b, n.normalized(), why)) return p;
  // Where the mean normal's plane section wanders off (across a junction of faces at a right
  // angle, say), the plane of one face's normal at either end may stay close to the edge.
  const std::string first = why ? *why : std::string();
  for (int v : {a, b})
    for (const Vec3& k : normals_[v])
      if (std::abs(k.dot((x(b) - x(a)).normalized())) < 0.9)
        if (auto p = trace_on(a, b, k, nullptr)) return p;
  if (auto p = through_vertex(a, b)) return p;
  if (why) *why = first;
  return std::nullopt;
}

std::optional<Path> Atlas::through_vertex(int a, int b) const {
  const double chord = (x(a) - x(b)).norm();
  std::optional<Path> best;
  double best_len = 1.05 * chord;  // all but straight: else the faces beside it are shorter
  for (int ea : edges_at(m_, cls(a)))
    for (int eb : edges_at(m_, cls(b))) {
      const cad::Edge &A = m_.edge(ea), &B = m_.edge(eb);
      if (ea == eb || A.degenerate || B.degenerate || A.v0 == A.v1 || B.v0 == B.v1) continue;
      for (int v : {A.v0, A.v1}) {
        if (v != B.v0 && v != B.v1) continue;
        if (cls(a).on == NodeOn::Vertex && cls(a).entity == v) continue;
        if (cls(b).on == NodeOn::Vertex && cls(b).entity == v) continue;
        const cad::Interval ra = A.geometry->bounds(), rb = B.geometry->bounds();
        const double tva = v == A.v0 ? ra.lo : ra.hi, tvb = v == B.v0 ? rb.lo : rb.hi;
        const double ta = edge_parameter(m_, cls(a), ea, tva),
                     tb = edge_parameter(m_, cls(b), eb, tvb);
        if (ta == tva || tb == tvb) continue;
        double len = 0;
        Vec3 prev = x(a);
        add_sampled_length(A, ta, tva, prev, len);
        add_sampled_length(B, tvb, tb, prev, len);
        if (!(len < best_len)) continue;
        best_len = len;
        Path path;
        path.nodes = {SubNode{SubNode::Kind::Node, a, -1, 0, x(a)},
                      SubNode{SubNode::Kind::Vertex, v, ea, tva, m_.vertex(v).x},
                      SubNode{SubNode::Kind::Node, b, -1, 0, x(b)}};
        PathPiece pa, pb;
        pa.kind = pb.kind = SideKind::CadEdge;
        pa.edge = ea;
        pa.t0 = ta;
        pa.t1 = tva;
        pb.edge = eb;
        pb.t0 = tvb;
        pb.t1 = tb;
        path.pieces = {pa, pb};
        best = std::move(path);
      }
    }
  return best;
}

std::optional<Path> Atlas::trace_on(int a, int b, const Vec3& n, std::string* why) const {
  const Vec3 xa = x(a), xb = x(b), ab = xb - xa;
  const Vec3 xc = xa + ab.norm() * n;
  const Vec3 m = ab.cross(xc - xa).normalized();
  auto sign = [&](int v) {
    return CGAL::orientation(P(xa), P(xb), P(xc), P(x(v))) == CGAL::NEGATIVE ? -1 : 1;
  };
  auto f = [&](const Vec3& p) { return (p - xa).dot(m); };
  const double L2 = ab.squaredNorm();
  auto far_off = [&](const Vec3& p) {
    const double g = (p - xa).dot(ab) / L2;
    return g < -0.3 || g > 1.3 ||
           (p - xa - std::clamp(g, 0.0, 1.0) * ab).norm() > 0.8 * std::sqrt(L2);
  };
  auto corner = [](const Tri& t, int v) {
    return static_cast<int>(std::find(t.v.begin(), t.v.end(), v) - t.v.begin());
  };

  // Walks from fan triangle `cur` at a, leaving it through side exit_side, to b.
  auto walk = [&](int cur, int exit_side, std::string* why) -> std::optional<Path> {
    Path path;
    path.nodes.push_back(SubNode{SubNode::Kind::Node, a, -1, 0, xa});
    Vec2 uv_cur = tris_[cur].uv[corner(tris_[cur], a)];
    std::vector<Vec2> section;  // the plane's crossings of atlas edges inside the current face
    for (int step = 0; step < 4000; ++step) {
      // A triangle at a pole is crossed like any other: the plane's exact signs never let the
      // section pass through the pole itself, and (u,v) is taken only at the GS-points.
      const Tri& t = tris_[cur];
      const int p = t.v[exit_side], q = t.v[(exit_side + 1) % 3];
      const int nxt = t.next[exit_side];
      if (nxt < 0) return fail(why, "it reaches an open boundary of the surface"), std::nullopt;
      const Tri& tn = tris_[nxt];
      {
        const double fp = f(x(p)), fq = f(x(q));
        const double lam = fp == fq ? 0.5 : std::clamp(fp / (fp - fq), 0.0, 1.0);
        if (far_off(x(p) + lam * (x(q) - x(p))))
          return fail(why, "its plane leaves the neighbourhood of the edge"), std::nullopt;
        if (t.cad_edge[exit_side] < 0 && !t.pole)
          section.push_back(t.uv[exit_side] + lam * (t.uv[(exit_side + 1) % 3] - t.uv[exit_side]));
      }
      if (const int e = t.cad_edge[exit_side]; e >= 0) {
        // A GS-point: the root of f(C(t)) in the atlas edge's bracket.
        const auto& curve = *m_.edge(e).geometry;
        double t0 =
            edge_parameter(m_, cls(p), e, cls(q).on == NodeOn::Edge ? cls(q).t : curve.bounds().lo);
        double t1 = edge_parameter(m_, cls(q), e, t0);
        double f0 = f(curve.eval(t0).x), f1 = f(curve.eval(t1).x);
        double tr = 0.5 * (t0 + t1);
        if (f0 == 0 || f1 == 0 || (f0 < 0) == (f1 < 0)) {
          tr = std::abs(f0) <= std::abs(f1) ? t0 : t1;  // the plane meets the edge at an end
        } else {
          for (int it = 0; it < 200 && std::abs(t1 - t0) > 1e-15 * (1 + std::abs(t0)); ++it) {
            // False position, with a bisection every fourth step as a guard.
            double tm = t1 - f1 * (t1 - t0) / (f1 - f0);
            if (!(std::min(t0, t1) < tm && tm < std::max(t0, t1)) || it % 4 == 3)
              tm = 0.5 * (t0 + t1);
            const double fm = f(curve.eval(tm).x);
            tr = tm;
            if (fm == 0) break;
            if ((fm < 0) == (f0 < 0))
              t0 = tm, f0 = fm;
            else
              t1 = tm, f1 = fm;
          }
        }
        const Vec3 xg = curve.eval(tr).x;
        if ((xg - path.nodes.back().x).norm() < 1e-9 * m_.tolerances().size)
          return fail(why, "a GS-point coincides with the previous sub-node"), std::nullopt;
        // A plane through a CAD vertex: the crossing is the vertex, not a point of the edge (the
        // face on the path's other side need not hold it); another plane or start is tried.
        if (const cad::Interval r = curve.bounds();
            std::min(tr - r.lo, r.hi - tr) <= 1e-9 * (1 + r.length()))
          return fail(why, "it passes through a CAD vertex"), std::nullopt;
        const int u_here =
            nearest_use(m_, e, t.face, edge_parameter(m_, cls(p), e, tr), t.uv[exit_side]);
        const int k_next = corner(tn, p);
        const int u_there =
            nearest_use(m_, e, tn.face, edge_parameter(m_, cls(p), e, tr), tn.uv[k_next]);
        if (u_here < 0 || u_there < 0)
          return fail(why, "a CAD edge without a pcurve on its face"), std::nullopt;
        PathPiece piece;
        piece.face = t.face;
        piece.uv0 = uv_cur;
        piece.uv1 = m_.edge(e).uses[u_here].pcurve->eval(tr);
        if (!fit_sub_edge(
                piece, section,
                path.nodes.back().kind == SubNode::Kind::Node && pole_[path.nodes.back().id], why))
          return std::nullopt;
        section.clear();
        path.pieces.push_back(piece);
        path.nodes.push_back(SubNode{SubNode::Kind::Gs, -1, e, tr, xg});
        uv_cur = m_.edge(e).uses[u_there].pcurve->eval(tr);
      }
      cur = nxt;
      const int kb = corner(tn, b);
      if (kb < 3) {
        PathPiece piece;
        piece.face = tn.face;
        piece.uv0 = uv_cur;
        piece.uv1 = pole_[b] ? pole_uv(b, tn.face, tn.uv[kb], uv_cur) : tn.uv[kb];
        if (!fit_sub_edge(piece, section, pole_[b], why)) return std::nullopt;
        path.pieces.push_back(piece);
        path.nodes.push_back(SubNode{SubNode::Kind::Node, b, -1, 0, xb});
        return path;
      }
      // Leave through the other side whose ends lie on both sides of the plane.
      int entry = -1;
      for (int k = 0; k < 3; ++k)
        if (edge_key(tn.v[k], tn.v[(k + 1) % 3]) == edge_key(p, q)) entry = k;
      if (entry < 0) return fail(why, "the atlas is not conforming"), std::nullopt;
      const int w = tn.v[(entry + 2) % 3];
      exit_side = sign(w) != sign(tn.v[(entry + 1) % 3]) ? (entry + 1) % 3 : (entry + 2) % 3;
    }
    return fail(why, "its path does not reach the second node"), std::nullopt;
  };

  // Start: a triangle at a that holds b, or one the plane leaves ahead of a through its side
  // opposite a. At a crease (a node on a CAD edge) the plane's section of the star can leave
  // ahead of a more than once, e.g. along the upper face and down a trailing-edge strip toward a
  // node on the lower face: each such start is walked, the straightest first.
  std::vector<std::pair<double, int>> starts;  // (-score, fan triangle)
  for (int ti : fan_[a]) {
    const Tri& t = tris_[ti];
    const int k = corner(t, a);
    if (t.v[(k + 1) % 3] == b || t.v[(k + 2) % 3] == b) {
      Path path;
      path.nodes.push_back(SubNode{SubNode::Kind::Node, a, -1, 0, xa});
      PathPiece piece;
      piece.face = t.face;
      piece.uv0 = t.uv[k];
      piece.uv1 = pole_[b] ? pole_uv(b, t.face, t.uv[corner(t, b)], t.uv[k]) : t.uv[corner(t, b)];
      path.pieces.push_back(piece);
      path.nodes.push_back(SubNode{SubNode::Kind::Node, b, -1, 0, xb});
      return path;
    }
    const int p = t.v[(k + 1) % 3], q = t.v[(k + 2) % 3];
    if (sign(p) == sign(q)) continue;
    const double fp = f(x(p)), fq = f(x(q));
    const double lam = fp == fq ? 0.5 : std::clamp(fp / (fp - fq), 0.0, 1.0);
    const Vec3 c = x(p) + lam * (x(q) - x(p));
    const double score = (c - xa).dot(ab) / std::max((c - xa).norm() * std::sqrt(L2), 1e-300);
    if (score > 0) starts.push_back({-score, ti});
  }
  if (starts.empty())
    return fail(why, "no triangle at its first node faces the second"), std::nullopt;
  std::sort(starts.begin(), starts.end());
  std::string first_why;
  for (std::size_t s = 0; s < starts.size(); ++s) {
    const int ti = starts[s].second;
    std::string w;
    if (auto path = walk(ti, (corner(tris_[ti], a) + 1) % 3, &w)) return path;
    if (s == 0) first_why = w;
  }
  return fail(why, first_why), std::nullopt;
}

namespace {

// Whether the curve at(r), r in (0,1), lies inside the face's trimming at its n - 1 inner samples
// r = k / n (validity check 2's test on a sampled curve).
template <class At>
bool inside_trimming(const cad::FaceGeometry& face, At&& at, int n) {
  for (int k = 1; k < n; ++k)
    if (!face.contains(at(k / double(n)))) return false;
  return true;
}

// The same for the straight (u,v) segment of a sub-edge.
bool straight_inside(const cad::FaceGeometry& face, const PathPiece& q) {
  return inside_trimming(
      face, [&](double r) { return q.uv0 + r * (q.uv1 - q.uv0); }, kTrimSamples);
}

}  // namespace

bool Atlas::fit_sub_edge(PathPiece& piece, const std::vector<Vec2>& section, bool at_pole,
                         std::string* why) const {
  if (!trim_cubics_) return true;
  const auto& face = *m_.face(piece.face).geometry;
  if (section.empty() || straight_inside(face, piece)) return true;
  const std::string where = "a sub-edge on CAD face " + std::to_string(piece.face);
  if (at_pole) return fail(why, where + " would cross a trimming curve at a singular point");
  // The plane section in (u,v): from uv0 through the crossings to uv1; the cubic passes through
  // its points at a third and two thirds of its length.
  std::vector<Vec2> poly{piece.uv0};
  poly.insert(poly.end(), section.begin(), section.end());
  poly.push_back(piece.uv1);
  std::vector<double> len{0};
  for (std::size_t i = 1; i < poly.size(); ++i)
    len.push_back(len.back() + (poly[i] - poly[i - 1]).norm());
  auto at_length = [&](double l) {
    std::size_t i = 1;
    while (i + 1 < poly.size() && len[i] < l) ++i;
    const double d = len[i] - len[i - 1];
    return d > 0 ? poly[i - 1] + ((l - len[i - 1]) / d) * (poly[i] - poly[i - 1]) : poly[i];
  };
  const Bezier2 c = bezier_through(piece.uv0, at_length(len.back() / 3),
                                   at_length(2 * len.back() / 3), piece.uv1);
  if (!inside_trimming(
          face, [&](double r) { return bezier(c, r); }, 2 * kTrimSamples))
    return fail(why, where +
                         " would cross a trimming curve, and so would the cubic through its "
                         "plane section");
  piece.kind = SideKind::CubicUV;
  piece.cubic = c;
  return true;
}

std::optional<Path> Atlas::slide(const Path& p, std::size_t i, double t, std::string* why) const {
  if (i == 0 || i + 1 >= p.nodes.size() || p.nodes[i].kind != SubNode::Kind::Gs)
    return fail(why, "only a GS-point slides"), std::nullopt;
  const int e = p.nodes[i].edge;
  const auto& curve = *m_.edge(e).geometry;
  if (const cad::Interval r = curve.bounds();
      std::min(t - r.lo, r.hi - t) <= 1e-9 * (1 + r.length()))
    return fail(why, "it would reach the end of its CAD edge"), std::nullopt;
  Path q = p;
  SubNode& g = q.nodes[i];
  g.t = t;
  g.x = curve.eval(t).x;
  for (std::size_t k : {i - 1, i + 1}) {
    const SubNode& n = q.nodes[k];
    if (n.kind == SubNode::Kind::Node && pole_[n.id])
      return fail(why, "a GS-point next to a pole does not slide"), std::nullopt;
    if ((n.x - g.x).norm() < 1e-9 * m_.tolerances().size)
      return fail(why, "it would meet the next sub-node"), std::nullopt;
  }
  PathPiece& before = q.pieces[i - 1];
  PathPiece& after = q.pieces[i];
  if (before.kind != SideKind::StraightUV || after.kind != SideKind::StraightUV)
    return fail(why, "only straight sub-edges are re-ended"), std::nullopt;
  const int u0 = nearest_use(m_, e, before.face, p.nodes[i].t, before.uv1);
  const int u1 = nearest_use(m_, e, after.face, p.nodes[i].t, after.uv0);
  if (u0 < 0 || u1 < 0) return fail(why, "a CAD edge without a pcurve on its face"), std::nullopt;
  before.uv1 = m_.edge(e).uses[u0].pcurve->eval(t);
  after.uv0 = m_.edge(e).uses[u1].pcurve->eval(t);
  for (const PathPiece* s : {&before, &after})
    if (!straight_inside(*m_.face(s->face).geometry, *s))
      return fail(why,
                  "a sub-edge would cross a trimming curve of CAD face " + std::to_string(s->face)),
             std::nullopt;
  return q;
}

bool normals_compatible(const std::vector<Vec3>& target, const std::vector<Vec3>& others,
                        double limit) {
  for (const Vec3& a : target)
    for (const Vec3& b : others)
      if (a.dot(b) < limit) return false;
  return true;
}

}  // namespace nefem::surface
