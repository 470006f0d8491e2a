// Sub-meshes of traversing triangles: regions per CAD face, cut into cells (traverse.hpp).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "core/bezier.hpp"
#include "mesh/surface/traverse.hpp"

namespace nefem::surface {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

bool fail(std::string* why, const std::string& what) {
  if (why) *why = what;
  return false;
}

int orient(const Vec2& a, const Vec2& b, const Vec2& c) {
  return static_cast<int>(CGAL::orientation(
      Kernel::Point_2(a.x(), a.y()), Kernel::Point_2(b.x(), b.y()), Kernel::Point_2(c.x(), c.y())));
}

/// One piece of the triangle's boundary cycle, on one face.
struct BPiece {
  int face = -1;
  Vec2 uv0, uv1;
  CellSideSpec side;
  SubNode start, end;
};

struct Region {
  int face = -1;
  std::vector<Vec2> uv;             // corners
  std::vector<CellSideSpec> sides;  // sides[k]: corner k -> k+1
};

Vec2 side_point(const cad::Model& m, const CellSideSpec& s, const Vec2& a, const Vec2& b,
                double r) {
  if (s.kind == SideKind::CadEdge)
    return m.edge(s.edge).uses[s.use].pcurve->eval(s.t0 + r * (s.t1 - s.t0));
  if (s.kind == SideKind::CubicUV) return bezier(s.cubic, r);
  return a + r * (b - a);
}

// How far apart (relative) the ends of two CAD-edge sides at one cell corner may be: well below
// the quadrature's bound on a corner missing its side's end (1e-7).
constexpr double kCornerUv = 1e-8;

class SubMeshBuilder {
 public:
  SubMeshBuilder(const Atlas& atlas, std::string* why,
                 const std::function<bool(const CellSpec&)>& check)
      : a_(atlas), m_(atlas.model()), why_(why), check_(check) {}

  std::optional<SubMesh> run(const std::array<Path, 3>& paths) {
    for (const Path& p : paths)
      for (std::size_t i = 0; i < p.pieces.size(); ++i)
        if (!add_piece(p.pieces[i], p.nodes[i], p.nodes[i + 1])) return std::nullopt;
    const int n = static_cast<int>(pieces_.size());
    std::vector<bool> used(n, false);
    std::vector<Region> regions;
    for (int i0 = 0; i0 < n; ++i0) {
      if (used[i0]) continue;
      Region r;
      r.face = pieces_[i0].face;
      int pos = i0;
      int guard = 0;
      do {
        if (used[pos] || ++guard > 64)
          return fail(why_, "the boundary of its regions does not close"), std::nullopt;
        used[pos] = true;
        const BPiece& bp = pieces_[pos];
        if (bp.face != r.face)
          return fail(why_, "a region changes face without a CAD edge"), std::nullopt;
        r.uv.push_back(bp.uv0);
        r.sides.push_back(bp.side);
        const int nxt = (pos + 1) % n;
        const BPiece& np = pieces_[nxt];
        const bool turn =
            np.face != bp.face || (np.uv0 - bp.uv1).norm() > 1e-9 * (1 + bp.uv1.norm());
        if (!turn) {
          pos = nxt;
          continue;
        }
        if (np.face == bp.face && pole_on(bp.end, bp.face)) {
          // At a pole corner the two paths end at two points of its segment: the side between
          // them is straight in (u,v) and maps to the pole itself.
          r.uv.push_back(bp.uv1);
          r.sides.push_back(CellSideSpec{});
          pos = nxt;
          continue;
        }
        const auto resume = follow(bp, r);
        if (!resume) return std::nullopt;
        pos = *resume;
      } while (pos != i0);
      regions.push_back(std::move(r));
    }
    // A CAD corner inside the triangle: every face at it must have been reached, or lie whole
    // inside the triangle (faces smaller than it), each of those then a region of its own.
    whole_faces(regions);
    for (int v : swallowed_)
      for (int e : m_.vertex(v).edges) {
        if (m_.edge(e).degenerate) {
          // A swallowed pole: its segment must be a side of the region (follow()).
          for (int u = 0; u < (int)m_.edge(e).uses.size(); ++u)
            if (!followed_.count({e, u}))
              return fail(why_, "it swallows a singular point"), std::nullopt;
          continue;
        }
        for (int u = 0; u < (int)m_.edge(e).uses.size(); ++u)
          if (!traversed_.count({e, u}))
            return fail(why_, "it swallows a whole face at CAD vertex " + std::to_string(v)),
                   std::nullopt;
      }
    SubMesh out;
    out.swallowed_vertices.assign(swallowed_.begin(), swallowed_.end());
    std::set<int> faces;
    for (Region& r : regions) {
      if (!cells_of(r, out)) return std::nullopt;
      faces.insert(r.face);
    }
    out.traversing = faces.size() > 1;
    return out;
  }

 private:
  bool add_piece(const PathPiece& p, const SubNode& s, const SubNode& e) {
    BPiece b;
    b.start = s;
    b.end = e;
    if (p.kind == SideKind::CadEdge) {
      // The triangle lies on the left of the edge as it is walked: the face whose loop runs
      // the same way.
      const cad::Edge& edge = m_.edge(p.edge);
      const bool up = p.t1 > p.t0;
      int use = -1;
      for (int u = 0; u < (int)edge.uses.size(); ++u)
        if (edge.uses[u].pcurve && edge.uses[u].forward == up) use = u;
      if (use < 0)
        return fail(why_, "CAD edge " + std::to_string(p.edge) + " has no face on that side");
      b.face = edge.uses[use].face;
      b.uv0 = edge.uses[use].pcurve->eval(p.t0);
      b.uv1 = edge.uses[use].pcurve->eval(p.t1);
      b.side.kind = SideKind::CadEdge;
      b.side.edge = p.edge;
      b.side.use = use;
      b.side.t0 = p.t0;
      b.side.t1 = p.t1;
      traversed_.insert({p.edge, use});
    } else {
      b.face = p.face;
      b.uv0 = p.uv0;
      b.uv1 = p.uv1;
      if (p.kind == SideKind::CubicUV) {
        b.side.kind = SideKind::CubicUV;
        b.side.cubic = p.cubic;
      }
    }
    pieces_.push_back(b);
    return true;
  }

  // The faces at the swallowed corners that no region reached, and the faces next to them
  // across edges that no region ran along, as regions of their own when they lie whole inside
  // the triangle: each has one loop, none of its edges is on the triangle's boundary or run
  // along on its side, and across each of its edges lies another of them or a region that ran
  // along the edge inside the triangle (follow()), so the triangle's regions enclose them all.
  void whole_faces(std::vector<Region>& regions) {
    std::set<int> faces;
    std::vector<int> todo;
    const auto reach = [&](int f) {
      if (faces.insert(f).second) todo.push_back(f);
    };
    for (int v : swallowed_)
      for (int e : m_.vertex(v).edges)
        for (int u = 0; u < (int)m_.edge(e).uses.size() && !m_.edge(e).degenerate; ++u)
          if (!traversed_.count({e, u})) reach(m_.edge(e).uses[u].face);
    for (std::size_t k = 0; k < todo.size(); ++k) {
      const cad::Face& face = m_.face(todo[k]);
      if (face.loops.size() != 1) return;
      const cad::Loop& loop = face.loops.front();
      for (std::size_t i = 0; i < loop.edges.size(); ++i) {
        const int e = loop.edges[i], u = loop.uses[i];
        const cad::Edge& edge = m_.edge(e);
        if (edge.degenerate || !edge.uses[u].pcurve || traversed_.count({e, u})) return;
        for (int q = 0; q < (int)edge.uses.size(); ++q)
          if (q != u && !followed_.count({e, q})) {
            if (traversed_.count({e, q})) return;  // the triangle's boundary: f is outside
            reach(edge.uses[q].face);
          }
      }
    }
    for (int f : faces) {
      const cad::Loop& loop = m_.face(f).loops.front();
      Region r;
      r.face = f;
      for (std::size_t i = 0; i < loop.edges.size(); ++i) {
        const int e = loop.edges[i], u = loop.uses[i];
        const cad::EdgeUse& use = m_.edge(e).uses[u];
        const cad::Interval range = m_.edge(e).geometry->bounds();
        CellSideSpec s;
        s.kind = SideKind::CadEdge;
        s.edge = e;
        s.use = u;
        s.t0 = use.forward ? range.lo : range.hi;
        s.t1 = use.forward ? range.hi : range.lo;
        r.uv.push_back(use.pcurve->eval(s.t0));
        r.sides.push_back(s);
        traversed_.insert({e, u});
      }
      regions.push_back(std::move(r));
    }
  }

  // The class of a sub-node that is a mesh node or a CAD vertex (null for a GS-point).
  const NodeClass* class_of(const SubNode& s, NodeClass& vertex) const {
    if (s.kind == SubNode::Kind::Node) return &a_.cls(s.id);
    if (s.kind != SubNode::Kind::Vertex) return nullptr;
    vertex = NodeClass{NodeOn::Vertex, s.id, 0, Vec2(0, 0)};
    return &vertex;
  }

  // Whether sub-node s is a singular point of face f: a CAD vertex with a degenerate edge on f.
  bool pole_on(const SubNode& s, int f) const {
    NodeClass vertex;
    const NodeClass* c = class_of(s, vertex);
    if (!c || c->on != NodeOn::Vertex) return false;
    for (int e : m_.vertex(c->entity).edges)
      if (m_.edge(e).degenerate)
        for (const auto& use : m_.edge(e).uses)
          if (use.face == f) return true;
    return false;
  }

  // Parameters on CAD edge e of the start of boundary piece j (none if it is not on e).
  std::vector<double> events(int j, int e) const {
    const SubNode& s = pieces_[j].start;
    const cad::Edge& edge = m_.edge(e);
    if (s.kind == SubNode::Kind::Gs)
      return s.edge == e ? std::vector<double>{s.t} : std::vector<double>{};
    NodeClass vertex;
    const NodeClass& c = *class_of(s, vertex);
    if (c.on == NodeOn::Edge)
      return c.entity == e ? std::vector<double>{c.t} : std::vector<double>{};
    std::vector<double> out;
    if (c.on == NodeOn::Vertex) {
      if (edge.v0 == c.entity) out.push_back(edge.geometry->bounds().lo);
      if (edge.v1 == c.entity) out.push_back(edge.geometry->bounds().hi);
    }
    return out;
  }

  // From the end of `bp`, where the face changes, along the CAD edges that keep the region's
  // face on the left, to the boundary piece where the region resumes.
  std::optional<int> follow(const BPiece& bp, Region& r) {
    const int f = r.face;
    int e = -1, u = -1;
    double t = 0;
    const SubNode& b = bp.end;
    NodeClass vertex;
    const NodeClass* c = class_of(b, vertex);
    if (b.kind == SubNode::Kind::Gs || (c && c->on == NodeOn::Edge)) {
      e = b.kind == SubNode::Kind::Gs ? b.edge : c->entity;
      t = b.kind == SubNode::Kind::Gs ? b.t : c->t;
      double d = std::numeric_limits<double>::infinity();
      for (int k = 0; k < (int)m_.edge(e).uses.size(); ++k) {
        const auto& use = m_.edge(e).uses[k];
        if (use.face != f || !use.pcurve) continue;
        const double dk = (use.pcurve->eval(t) - bp.uv1).norm();
        if (dk < d) d = dk, u = k;
      }
    } else if (c && c->on == NodeOn::Vertex) {
      // The edge of the face's loop that leaves the vertex.
      double d = std::numeric_limits<double>::infinity();
      for (int k : m_.vertex(c->entity).edges) {
        const cad::Edge& edge = m_.edge(k);
        if (edge.degenerate) continue;
        for (int q = 0; q < (int)edge.uses.size(); ++q) {
          const auto& use = edge.uses[q];
          if (use.face != f || !use.pcurve) continue;
          if ((use.forward ? edge.v0 : edge.v1) != c->entity) continue;
          const double tq = use.forward ? edge.geometry->bounds().lo : edge.geometry->bounds().hi;
          const double dk = (use.pcurve->eval(tq) - bp.uv1).norm();
          if (dk < d) d = dk, e = k, u = q, t = tq;
        }
      }
    }
    if (e < 0 || u < 0)
      return fail(why_, "the face changes at a sub-node that is not on a CAD edge"), std::nullopt;
    Vec2 uv = bp.uv1;
    if (pole_on(b, f)) {
      // A pole corner: the path ends at a point of its segment, the loop's edge leaves from the
      // segment's end; the side between them maps to the pole.
      const Vec2 start = m_.edge(e).uses[u].pcurve->eval(t);
      if ((start - uv).norm() > 1e-9 * (1 + uv.norm())) {
        r.uv.push_back(uv);
        r.sides.push_back(CellSideSpec{});
        uv = start;
      }
    }
    const int n = static_cast<int>(pieces_.size());
    for (int guard = 0; guard < 32; ++guard) {
      const cad::Edge& edge = m_.edge(e);
      const cad::EdgeUse& use = edge.uses[u];
      const double dir = use.forward ? 1.0 : -1.0;
      const cad::Interval range = edge.geometry->bounds();
      const double t_end = dir > 0 ? range.hi : range.lo;
      const double eps = 1e-12 * (1 + range.length());
      int best = -1;
      double best_d = (t_end - t) * dir + eps, best_t = 0;
      for (int j = 0; j < n; ++j)
        for (double tj : events(j, e)) {
          const double d = (tj - t) * dir;
          if (d > eps && d <= best_d) best_d = d, best = j, best_t = tj;
        }
      CellSideSpec s;
      s.kind = SideKind::CadEdge;
      s.edge = e;
      s.use = u;
      s.t0 = t;
      traversed_.insert({e, u});
      followed_.insert({e, u});
      const int v = dir > 0 ? edge.v1 : edge.v0;
      // A corner of the triangle at the end vertex of e whose path leaves on another face: the
      // whole wedge of f at the vertex is inside the triangle, so f's region goes on along the
      // next edge of f's loop there, as at a swallowed corner (but the vertex is a corner).
      NodeClass at_best;
      const NodeClass* cb = best >= 0 ? class_of(pieces_[best].start, at_best) : nullptr;
      const bool corner_at_end = best >= 0 && pieces_[best].face != f && cb &&
                                 cb->on == NodeOn::Vertex && cb->entity == v &&
                                 std::abs(best_t - t_end) <= eps;
      if (best >= 0 && !corner_at_end) {
        s.t1 = best_t;
        r.uv.push_back(uv);
        r.sides.push_back(s);
        const BPiece& np = pieces_[best];
        const Vec2 arrive = use.pcurve->eval(best_t);
        const bool off = (np.uv0 - arrive).norm() > 1e-7 * (1 + np.uv0.norm());
        if (np.face == f && off && pole_on(np.start, f)) {
          // At a pole: the edge ends at one point of its segment, the path leaves from another.
          r.uv.push_back(arrive);
          r.sides.push_back(CellSideSpec{});
          return best;
        }
        if (np.face != f || off)
          return fail(why_, "CAD edge " + std::to_string(e) +
                                " leads inside the triangle to a sub-node of another face"),
                 std::nullopt;
        return best;
      }
      // The edge ends inside the triangle (its vertex is a CAD corner the triangle swallows) or
      // at a corner of the triangle whose path leaves f.
      s.t1 = t_end;
      r.uv.push_back(uv);
      r.sides.push_back(s);
      if (!corner_at_end) swallowed_.insert(v);
      uv = use.pcurve->eval(t_end);
      const cad::Loop& loop = m_.face(f).loops[use.loop];
      int i = 0;
      while (i < (int)loop.edges.size() && !(loop.edges[i] == e && loop.uses[i] == u)) ++i;
      if (i == (int)loop.edges.size())
        return fail(why_, "CAD edge missing from its face's loop"), std::nullopt;
      i = (i + 1) % static_cast<int>(loop.edges.size());
      e = loop.edges[i];
      u = loop.uses[i];
      if (m_.edge(e).degenerate) {
        // A swallowed pole: the loop's degenerate edge is a side straight in (u,v) along its
        // segment, which maps to the pole; the loop goes on after it.
        const cad::EdgeUse& deg = m_.edge(e).uses[u];
        if (!deg.pcurve) return fail(why_, "it swallows a singular point"), std::nullopt;
        const Vec2 far = deg.pcurve->eval(deg.forward ? deg.range.hi : deg.range.lo);
        r.uv.push_back(uv);
        r.sides.push_back(CellSideSpec{});
        traversed_.insert({e, u});
        followed_.insert({e, u});
        uv = far;
        i = (i + 1) % static_cast<int>(loop.edges.size());
        e = loop.edges[i];
        u = loop.uses[i];
        if (m_.edge(e).degenerate) return fail(why_, "it swallows a singular point"), std::nullopt;
      }
      t = m_.edge(e).uses[u].forward ? m_.edge(e).geometry->bounds().lo
                                     : m_.edge(e).geometry->bounds().hi;
    }
    return fail(why_, "too many CAD edges inside one triangle"), std::nullopt;
  }

  static bool curved(const CellSideSpec& s) {
    return s.kind == SideKind::CadEdge || s.kind == SideKind::CubicUV;
  }

  // Splits curved side k of a region at its parameter midpoint (a new corner on the pcurve, or
  // on the cubic: its two halves by de Casteljau).
  void split_side(Region& r, int k) const {
    CellSideSpec a = r.sides[k], b = r.sides[k];
    if (a.kind == SideKind::CubicUV) {
      a.cubic = bezier_head(r.sides[k].cubic, 0.5);
      b.cubic = bezier_tail(r.sides[k].cubic, 0.5);
      r.sides[k] = a;
      r.sides.insert(r.sides.begin() + k + 1, b);
      r.uv.insert(r.uv.begin() + k + 1, a.cubic[3]);
      return;
    }
    const double tm = 0.5 * (a.t0 + a.t1);
    a.t1 = tm;
    b.t0 = tm;
    r.sides[k] = a;
    r.sides.insert(r.sides.begin() + k + 1, b);
    r.uv.insert(r.uv.begin() + k + 1, m_.edge(a.edge).uses[a.use].pcurve->eval(tm));
  }

  // Cuts a region into cells. Where a cell would be inverted because a CAD-edge side bends
  // too much for one cell, every CAD-edge side is halved (new corners on the pcurves, so the
  // tiling stays exact) and the region is cut again, up to three times.
  bool cells_of(Region& r, SubMesh& out) {
    // Fewer than three corners (a lens between a path and a CAD edge): split a curved side.
    while (r.uv.size() < 3) {
      int k = -1;
      for (int i = 0; i < (int)r.sides.size(); ++i)
        if (curved(r.sides[i])) k = i;
      if (k < 0) return fail(why_, "a region has fewer than three corners");
      split_side(r, k);
    }
    if (!snap_corners(r)) return false;
    for (int level = 0;; ++level) {
      SubMesh cut;
      bool inverted = false;
      if (clip(r, cut, inverted)) {
        out.cells.insert(out.cells.end(), cut.cells.begin(), cut.cells.end());
        out.corner_normals.insert(out.corner_normals.end(), cut.corner_normals.begin(),
                                  cut.corner_normals.end());
        return true;
      }
      bool bent = false;
      for (int k = static_cast<int>(r.sides.size()) - 1; k >= 0; --k)
        if (curved(r.sides[k])) split_side(r, k), bent = true;
      if (!inverted || !bent || level == 3) return false;
    }
  }

  // Cuts a region into cells by straight diagonals (ear clipping in (u,v)); `inverted` tells
  // whether it failed on an inverted cell.
  bool clip(const Region& r, SubMesh& out, bool& inverted) {
    const auto& g = *m_.face(r.face).geometry;
    const int sigma = g.reversed() ? -1 : 1;
    struct C {
      Vec2 uv;
      Vec3 x;
      CellSideSpec next;  // side to the following corner
    };
    std::vector<C> poly;
    for (std::size_t i = 0; i < r.uv.size(); ++i)
      poly.push_back({r.uv[i], g.eval(r.uv[i]).x, r.sides[i]});
    while (poly.size() >= 3) {
      const int m = static_cast<int>(poly.size());
      int best = -1;
      double best_q = -1;
      for (int i = 0; i < m && m > 3; ++i) {
        const C &p = poly[(i + m - 1) % m], &c = poly[i], &q = poly[(i + 1) % m];
        if (sigma * orient(p.uv, c.uv, q.uv) <= 0) continue;
        bool empty = true;
        for (int j = 0; j < m && empty; ++j) {
          if (j == i || j == (i + 1) % m || j == (i + m - 1) % m) continue;
          const Vec2& z = poly[j].uv;
          empty = !(sigma * orient(p.uv, c.uv, z) >= 0 && sigma * orient(c.uv, q.uv, z) >= 0 &&
                    sigma * orient(q.uv, p.uv, z) >= 0);
        }
        if (!empty) continue;
        const double area = (c.x - p.x).cross(q.x - p.x).norm();
        const double quality = area / ((c.x - p.x).squaredNorm() + (q.x - c.x).squaredNorm() +
                                       (p.x - q.x).squaredNorm());
        if (quality > best_q) best_q = quality, best = i;
      }
      if (m == 3) best = 1;
      if (best < 0)
        return fail(why_,
                    "a region on face " + std::to_string(r.face) + " cannot be cut into cells");
      const int ip = (best + m - 1) % m, in = (best + 1) % m;
      CellSpec cell;
      cell.face = r.face;
      cell.uv = {poly[ip].uv, poly[best].uv, poly[in].uv};
      CellSideSpec diag;  // straight in (u,v)
      cell.sides = {poly[ip].next, poly[best].next, m == 3 ? poly[in].next : diag};
      if (!valid(cell, sigma))
        return inverted = true, fail(why_, "an inverted cell on face " + std::to_string(r.face));
      if (check_ && !accepts(check_, cell, why_)) return false;
      out.cells.push_back(cell);
      for (const Vec2& uv : cell.uv) {
        const Vec3 nrm = a_.normal(r.face, uv);
        if (std::isfinite(nrm.x())) out.corner_normals.push_back(nrm);
      }
      if (m == 3) break;
      poly[ip].next = diag;
      poly.erase(poly.begin() + best);
    }
    return true;
  }

  // A corner of a region at the end of a CAD-edge side is that pcurve's end: in real files the
  // pcurves of the edges at a CAD vertex, and the (u,v) a path starts from, miss each other by
  // the edges' gaps. Two CAD-edge sides whose ends miss each other at one corner cannot make a
  // cell (its corner would miss one of its sides).
  bool snap_corners(Region& r) const {
    const int n = static_cast<int>(r.uv.size());
    auto end_of = [&](const CellSideSpec& s, bool start) {
      return m_.edge(s.edge).uses[s.use].pcurve->eval(start ? s.t0 : s.t1);
    };
    for (int k = 0; k < n; ++k) {
      const CellSideSpec& out = r.sides[k];
      const CellSideSpec& in = r.sides[(k + n - 1) % n];
      const bool o = out.kind == SideKind::CadEdge, i = in.kind == SideKind::CadEdge;
      if (o && i) {
        const Vec2 a = end_of(in, false), b = end_of(out, true);
        if ((a - b).cwiseAbs().maxCoeff() > kCornerUv * (1 + a.norm()))
          return fail(why_, "the pcurves of CAD edges " + std::to_string(in.edge) + " and " +
                                std::to_string(out.edge) + " miss each other on face " +
                                std::to_string(r.face) + " at a corner inside the triangle");
      }
      if (o)
        r.uv[k] = end_of(out, true);
      else if (i)
        r.uv[k] = end_of(in, false);
    }
    return true;
  }

  // A cell is accepted when its boundary, sampled in (u,v), is star-shaped about its centre
  // with positive orientation: the edge-blend map is then one to one.
  bool valid(const CellSpec& c, int sigma) const {
    std::vector<Vec2> s;
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < 8; ++i)
        s.push_back(side_point(m_, c.sides[k], c.uv[k], c.uv[(k + 1) % 3], i / 8.0));
    Vec2 z = Vec2::Zero();
    for (const Vec2& p : s) z += p;
    z /= static_cast<double>(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Vec2 a = s[i] - z, b = s[(i + 1) % s.size()] - z;
      if (sigma * (a.x() * b.y() - a.y() * b.x()) <= 0) return false;
    }
    return true;
  }

  const Atlas& a_;
  const cad::Model& m_;
  std::string* why_;
  const std::function<bool(const CellSpec&)>& check_;
  std::vector<BPiece> pieces_;
  std::set<int> swallowed_;
  std::set<std::pair<int, int>> traversed_;
  std::set<std::pair<int, int>> followed_;  // run along inside the triangle (follow())
};

}  // namespace

bool accepts(const std::function<bool(const CellSpec&)>& check, const CellSpec& cell,
             std::string* why) {
  try {
    if (check(cell)) return true;
    return fail(why, "a cell on face " + std::to_string(cell.face) + " fails the cell check");
  } catch (const std::exception& e) {
    return fail(why, "a cell on face " + std::to_string(cell.face) +
                         " is refused by the cell check: " + e.what());
  }
}

std::optional<SubMesh> build_submesh(const Atlas& atlas, const std::array<Path, 3>& p,
                                     std::string* why,
                                     const std::function<bool(const CellSpec&)>& cell_check) {
  return SubMeshBuilder(atlas, why, cell_check).run(p);
}

void add_uv_areas(const cad::Model& m, const std::vector<CellSpec>& cells,
                  std::vector<double>& per_face) {
  // 5-point Gauss-Legendre on [0,1].
  static constexpr double x[5] = {0.04691007703066800, 0.23076534494715845, 0.5,
                                  0.76923465505284155, 0.95308992296933200};
  static constexpr double w[5] = {0.11846344252809454, 0.23931433524968324, 0.28444444444444444,
                                  0.23931433524968324, 0.11846344252809454};
  per_face.resize(m.num_faces(), 0.0);
  for (const CellSpec& c : cells) {
    const double sigma = m.face(c.face).geometry->reversed() ? -1 : 1;
    double a = 0;
    for (int k = 0; k < 3; ++k) {
      const CellSideSpec& s = c.sides[k];
      const Vec2 p0 = c.uv[k], p1 = c.uv[(k + 1) % 3];
      if (s.kind == SideKind::StraightUV) {
        a += 0.5 * (p0.x() * p1.y() - p0.y() * p1.x());
        continue;
      }
      if (s.kind == SideKind::CubicUV) {  // x y' - y x' is of degree 5: the rule is exact
        for (int i = 0; i < 5; ++i) {
          const Vec2 p = bezier(s.cubic, x[i]), d = bezier_deriv(s.cubic, x[i]);
          a += 0.5 * w[i] * (p.x() * d.y() - p.y() * d.x());
        }
        continue;
      }
      // Piece by piece between the pcurve's knots: on a B-spline pcurve one rule over the
      // whole side errs by 1e-5 of a cap's area (the blunt wing's sections), and the remesher's
      // area test then refused collapses that keep the area.
      const auto& pc = *m.edge(s.edge).uses[s.use].pcurve;
      const double lo = std::min(s.t0, s.t1), hi = std::max(s.t0, s.t1);
      std::vector<double> ts{lo, hi};
      for (double b : pc.breaks())
        if (b > lo && b < hi) ts.push_back(b);
      std::sort(ts.begin(), ts.end());
      if (s.t1 < s.t0) std::reverse(ts.begin(), ts.end());  // from t0 to t1
      for (std::size_t j = 0; j + 1 < ts.size(); ++j)
        for (int i = 0; i < 5; ++i) {
          const double t = ts[j] + x[i] * (ts[j + 1] - ts[j]);
          const Vec2 p = pc.eval(t), d = pc.deriv(t) * (ts[j + 1] - ts[j]);
          a += 0.5 * w[i] * (p.x() * d.y() - p.y() * d.x());
        }
    }
    per_face[c.face] += sigma * a;
  }
}

}  // namespace nefem::surface
