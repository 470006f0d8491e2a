#include "mesh/surface/uv_candidates.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace nefem::surface {

std::vector<UvCandidate> uv_candidates(const cad::Model& m, const NodeClass& c, int f) {
  std::vector<UvCandidate> out;
  auto add_uses = [&](int e, double t, bool pole) {
    const cad::Edge& edge = m.edge(e);
    for (int u = 0; u < static_cast<int>(edge.uses.size()); ++u)
      if (edge.uses[u].face == f && edge.uses[u].pcurve)
        out.push_back({edge.uses[u].pcurve->eval(t), e, u, t, pole});
  };
  switch (c.on) {
    case NodeOn::Face:
      if (c.entity == f) out.push_back({c.uv});
      break;
    case NodeOn::Edge:
      add_uses(c.entity, c.t, false);
      break;
    case NodeOn::Vertex:
      for (int e : m.vertex(c.entity).edges) {
        const cad::Edge& edge = m.edge(e);
        for (const auto& use : edge.uses) {
          if (use.face != f) continue;
          if (edge.v0 == c.entity) add_uses(e, use.range.lo, edge.degenerate);
          if (edge.v1 == c.entity) add_uses(e, use.range.hi, edge.degenerate);
          break;  // add_uses covers every use of the edge on f
        }
      }
      break;
    case NodeOn::Volume:
      break;
  }
  return out;
}

std::array<int, 3> pick_compact(const std::array<std::vector<UvCandidate>, 3>& c) {
  std::array<int, 3> pick{0, 0, 0}, best{0, 0, 0};
  double best_cost = std::numeric_limits<double>::infinity();
  for (pick[0] = 0; pick[0] < (int)c[0].size(); ++pick[0])
    for (pick[1] = 0; pick[1] < (int)c[1].size(); ++pick[1])
      for (pick[2] = 0; pick[2] < (int)c[2].size(); ++pick[2]) {
        double cost = 0;
        for (int a = 0; a < 3; ++a)
          for (int b = a + 1; b < 3; ++b)
            if (!c[a][pick[a]].pole && !c[b][pick[b]].pole)
              cost += (c[a][pick[a]].uv - c[b][pick[b]].uv).squaredNorm();
        if (cost < best_cost) best_cost = cost, best = pick;
      }
  return best;
}

std::array<int, 3> pick_for_triangle(const std::array<std::vector<UvCandidate>, 3>& c,
                                     const std::array<int, 3>& side_edge) {
  std::array<int, 3> pick = pick_compact(c);
  // The pcurve ends at a vertex are one point up to the file's gaps, far below the triangle's
  // own size in (u,v); a seam's other side is a period away.
  double size = 0;
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b)
      if (!c[a][pick[a]].pole && !c[b][pick[b]].pole)
        size = std::max(size, (c[a][pick[a]].uv - c[b][pick[b]].uv).norm());
  for (int k = 0; k < 3; ++k) {
    if (c[k][pick[k]].pole) continue;
    for (int e : {side_edge[k], side_edge[(k + 2) % 3]}) {
      if (e < 0) continue;
      int best = -1;
      double d = std::numeric_limits<double>::infinity();
      for (int j = 0; j < (int)c[k].size(); ++j)
        if (c[k][j].edge == e && !c[k][j].pole && (c[k][j].uv - c[k][pick[k]].uv).squaredNorm() < d)
          d = (c[k][j].uv - c[k][pick[k]].uv).squaredNorm(), best = j;
      if (best >= 0 && std::sqrt(d) <= 1e-2 * size) {
        pick[k] = best;
        break;
      }
    }
  }
  return pick;
}

Vec2 corner_uv(const cad::Model& m, const UvCandidate& c, const Vec2& toward) {
  if (!c.pole) return c.uv;
  const cad::EdgeUse& use = m.edge(c.edge).uses[c.use];
  const Vec2 p0 = use.pcurve->eval(use.range.lo), p1 = use.pcurve->eval(use.range.hi);
  const Vec2 d = p1 - p0;
  const double s = std::clamp((toward - p0).dot(d) / std::max(d.squaredNorm(), 1e-300), 0.0, 1.0);
  return Vec2(p0 + s * d);
}

double oriented_uv_area(const cad::Model& m, int f, std::array<UvCandidate, 3> c) {
  auto cross2 = [](const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); };
  const bool pole = c[0].pole || c[1].pole || c[2].pole;
  while (pole && !c[0].pole) std::rotate(c.begin(), c.begin() + 1, c.end());
  const Vec2 a = corner_uv(m, c[0], c[1].uv), b = c[1].uv, cc = c[2].uv,
             d = corner_uv(m, c[0], c[2].uv);
  double area2 = cross2(b - a, cc - a);
  if (pole) area2 += cross2(cc - a, d - a);
  return m.face(f).geometry->reversed() ? -area2 : area2;
}

double edge_parameter(const cad::Model& m, const NodeClass& c, int e, double near) {
  if (c.on == NodeOn::Edge && c.entity == e) return c.t;
  const cad::Edge& edge = m.edge(e);
  const cad::Interval r = edge.geometry->bounds();
  if (edge.v0 == c.entity && edge.v1 == c.entity)
    return std::abs(near - r.lo) <= std::abs(near - r.hi) ? r.lo : r.hi;
  return edge.v0 == c.entity ? r.lo : r.hi;
}

bool lies_on_edge(const cad::Model& m, const NodeClass& c, int e) {
  if (c.on == NodeOn::Edge) return c.entity == e;
  if (c.on == NodeOn::Vertex) return m.edge(e).v0 == c.entity || m.edge(e).v1 == c.entity;
  return false;
}

}  // namespace nefem::surface
