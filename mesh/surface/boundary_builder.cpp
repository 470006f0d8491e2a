// Classified triangles -> boundary faces with integration cells and canonical edge curves.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "core/error.hpp"
#include "mesh/surface/standard_mesh.hpp"
#include "mesh/surface/uv_candidates.hpp"

namespace nefem::surface {
namespace {

using Candidate = UvCandidate;

class Builder {
 public:
  Builder(const cad::Model& m, const RawSurface& raw) : m_(m), raw_(raw) {
    for (const auto& s : raw.segments) segments_[edge_key(s.v[0], s.v[1])] = &s;
  }

  BoundaryMesh run() {
    out_.nodes = raw_.nodes;
    out_.classes = raw_.classes;
    for (const auto& tri : raw_.triangles) add_triangle(tri);
    return std::move(out_);
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(ErrorKind::MeshingFailure, m_.name() + ": boundary mesh: " + what);
  }

  std::vector<Candidate> candidates(int n, int f) const {
    return uv_candidates(m_, raw_.classes[n], f);
  }
  double edge_t(int n, int e, double near) const {
    return edge_parameter(m_, raw_.classes[n], e, near);
  }

  void add_triangle(const RawSurface::Triangle& tri) {
    const int f = tri.face;
    std::array<std::vector<Candidate>, 3> cand;
    for (int k = 0; k < 3; ++k) {
      cand[k] = candidates(tri.v[k], f);
      if (cand[k].empty())
        fail("node " + std::to_string(tri.v[k]) + " of a triangle on CAD face " +
             std::to_string(f) + " has no (u,v) on that face; its classification is broken");
    }
    // Pick the most compact combination in (u,v): seams then resolve to the triangle's side; a
    // corner next to a side on a CAD edge takes that edge's pcurve end.
    std::array<int, 3> side_edge{-1, -1, -1};
    for (int k = 0; k < 3; ++k)
      if (auto s = segments_.find(edge_key(tri.v[k], tri.v[(k + 1) % 3])); s != segments_.end())
        side_edge[k] = s->second->edge;
    const std::array<int, 3> best = pick_for_triangle(cand, side_edge);
    std::array<int, 3> v = tri.v;
    std::array<Candidate, 3> c{cand[0][best[0]], cand[1][best[1]], cand[2][best[2]]};
    const int poles = c[0].pole + c[1].pole + c[2].pole;
    if (poles > 1)
      fail("a triangle on CAD face " + std::to_string(f) +
           " touches two singular points; refine --size");
    // Rotate a pole to corner 0, and place it on the line of its degenerate pcurve.
    if (poles == 1) {
      while (!c[0].pole) {
        std::rotate(v.begin(), v.begin() + 1, v.end());
        std::rotate(c.begin(), c.begin() + 1, c.end());
      }
    }
    auto uv_of = [&](int k, const Vec2& toward) { return corner_uv(m_, c[k], toward); };
    // Orientation: the cell (or the pole quad) must be positive in sigma * (u,v). This agrees with
    // Gmsh's own orientation only where no triangle is inverted in (u,v) (gmsh_mesh_raw mends
    // those in a surface mesh).
    if (oriented_uv_area(m_, f, c) < 0) {
      std::swap(v[1], v[2]);
      std::swap(c[1], c[2]);
    }
    BoundaryFace face;
    face.nodes = v;
    auto side = [&](int i, int j, const Vec2& uvi, const Vec2& uvj) {
      CellSideSpec s;
      auto it = segments_.find(edge_key(v[i], v[j]));
      if (it != segments_.end()) {
        const int e = it->second->edge;
        const double ti = edge_t(v[i], e, raw_.classes[v[j]].t);
        const double tj = edge_t(v[j], e, ti);
        int use = -1;
        double d = std::numeric_limits<double>::infinity();
        const cad::Edge& edge = m_.edge(e);
        for (int u = 0; u < (int)edge.uses.size(); ++u)
          if (edge.uses[u].face == f) {
            const double du = (edge.uses[u].pcurve->eval(ti) - uvi).norm() +
                              (edge.uses[u].pcurve->eval(tj) - uvj).norm();
            if (du < d) d = du, use = u;
          }
        s.kind = SideKind::CadEdge;
        s.edge = e;
        s.use = use;
        s.t0 = ti;
        s.t1 = tj;
        EdgeCurveSpec spec;
        spec.kind = SideKind::CadEdge;
        spec.edge = e;
        spec.t0 = ti;
        spec.t1 = tj;
        record(v[i], v[j], spec);
      } else {
        EdgeCurveSpec spec;
        spec.face = f;
        spec.uv0 = uvi;
        spec.uv1 = uvj;
        record(v[i], v[j], spec);
      }
      return s;
    };
    if (poles == 0) {
      CellSpec cell;
      cell.face = f;
      cell.uv = {c[0].uv, c[1].uv, c[2].uv};
      for (int k = 0; k < 3; ++k)
        cell.sides[k] = side(k, (k + 1) % 3, cell.uv[k], cell.uv[(k + 1) % 3]);
      face.cells.push_back(cell);
    } else {
      const Vec2 pa = uv_of(0, c[1].uv), pb = uv_of(0, c[2].uv);
      CellSpec first;
      first.face = f;
      first.uv = {pa, c[1].uv, c[2].uv};
      first.sides = {side(0, 1, pa, c[1].uv), side(1, 2, c[1].uv, c[2].uv), CellSideSpec{}};
      face.cells.push_back(first);
      if ((pa - pb).norm() > 1e-14 * (1 + pa.norm())) {
        CellSpec second;  // (P_a, b, P_b): its side along the pole maps to one point
        second.face = f;
        second.uv = {pa, c[2].uv, pb};
        second.sides = {CellSideSpec{}, side(2, 0, c[2].uv, pb), CellSideSpec{}};
        face.cells.push_back(second);
      } else {
        side(2, 0, c[2].uv, pb);
      }
    }
    out_.faces.push_back(std::move(face));
  }

  static std::string describe(const EdgeCurveSpec& s) {
    if (s.kind == SideKind::CadEdge)
      return "CAD edge " + std::to_string(s.edge) + " t " + std::to_string(s.t0) + ".." +
             std::to_string(s.t1);
    return "CAD face " + std::to_string(s.face) + " uv (" + std::to_string(s.uv0.x()) + "," +
           std::to_string(s.uv0.y()) + ")..(" + std::to_string(s.uv1.x()) + "," +
           std::to_string(s.uv1.y()) + ")";
  }

  // How far apart the B-rep lets the images of one node be: the measured gaps (and stated
  // tolerances) of the CAD edges through it, at least the model's length tolerance.
  double node_gap(int n) const {
    const NodeClass& c = raw_.classes[n];
    double g = m_.tolerances().length();
    auto add = [&](int e) { g = std::max({g, m_.edge(e).gap, m_.edge(e).tolerance}); };
    if (c.on == NodeOn::Edge) add(c.entity);
    if (c.on == NodeOn::Vertex)
      for (int e : m_.vertex(c.entity).edges) add(e);
    return g;
  }

  // Whether (u,v) p and q on face f are one point of node n: S maps them within its gap, and
  // they are not a period apart (a seam's two sides).
  bool same_point(int f, int n, const Vec2& p, const Vec2& q) const {
    if ((p - q).norm() <= 1e-12 * (1 + p.norm() + q.norm())) return true;
    const auto& g = *m_.face(f).geometry;
    const cad::ParamBox box = g.bounds();
    return (p - q).norm() <= 1e-3 * std::hypot(box.u.length(), box.v.length()) &&
           (g.eval(p).x - g.eval(q).x).norm() <= node_gap(n);
  }

  // The canonical curve of mesh edge (a, b), stored from the smaller node id; two triangles
  // that share the edge must agree on it (up to the gaps of the file at its ends).
  void record(int a, int b, EdgeCurveSpec spec) {
    if (a > b) {
      std::swap(a, b);
      std::swap(spec.uv0, spec.uv1);
      std::swap(spec.t0, spec.t1);
    }
    auto [it, fresh] = out_.edges.try_emplace({a, b}, spec);
    if (fresh) return;
    const EdgeCurveSpec& o = it->second;
    const double tol = 1e-12 * (1 + std::abs(spec.t0) + std::abs(spec.t1));
    bool same = o.kind == spec.kind && o.face == spec.face && o.edge == spec.edge &&
                std::abs(o.t0 - spec.t0) <= tol && std::abs(o.t1 - spec.t1) <= tol;
    if (same && spec.kind != SideKind::CadEdge)
      same = same_point(spec.face, a, o.uv0, spec.uv0) && same_point(spec.face, b, o.uv1, spec.uv1);
    if (!same)
      fail("mesh edge (" + std::to_string(a) + ", " + std::to_string(b) +
           ") gets two different curves from its triangles (" + describe(o) + " and " +
           describe(spec) + "); the mesh is not conforming; try another --size");
  }

  const cad::Model& m_;
  const RawSurface& raw_;
  std::map<std::pair<int, int>, const RawSurface::Segment*> segments_;
  BoundaryMesh out_;
};

}  // namespace

BoundaryMesh build_boundary(const cad::Model& model, const RawSurface& raw) {
  return Builder(model, raw).run();
}

}  // namespace nefem::surface
