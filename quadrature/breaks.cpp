#include "quadrature/breaks.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <utility>

namespace nefem::quad {
namespace {

constexpr int kSamples = 16;  // sign samples per curved edge when looking for crossings

Vec2 edge_point(const CurvedPolygon& p, std::size_t i, double s) {
  const CellSide& e = p.e[i];
  if (e.curved()) return e.curve_point(s);
  return (1 - s) * p.v[i] + s * p.v[(i + 1) % p.size()];
}

double cross2(const Vec2& a, const Vec2& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Parameters s in (0,1) where edge i of p crosses n.x = c (straight: exact; curved: sampled
// sign changes, then bisection to round-off).
std::vector<double> crossings(const CurvedPolygon& p, std::size_t i, const Vec2& n, double c,
                              double eps) {
  const double f0 = n.dot(p.v[i]) - c, f1 = n.dot(p.v[(i + 1) % p.size()]) - c;
  if (!p.e[i].curved()) {
    const auto sgn = [&](double d) { return d > eps ? 1 : (d < -eps ? -1 : 0); };
    std::vector<double> out;
    if (sgn(f0) * sgn(f1) < 0) out.push_back(f0 / (f0 - f1));
    return out;
  }
  return sampled_roots([&](double s) { return n.dot(edge_point(p, i, s)) - c; }, f0, f1, kSamples,
                       eps);
}

// Inserts a vertex at parameter s of edge i (0 < s < 1): the edge becomes its two pieces.
void insert_vertex(CurvedPolygon& p, std::size_t i, double s) {
  const Vec2 x = edge_point(p, i, s);
  const CellSide e = p.e[i];
  p.e[i] = e.restricted(0, s);
  p.v.insert(p.v.begin() + long(i) + 1, x);
  p.e.insert(p.e.begin() + long(i) + 1, e.restricted(s, 1));
}

// Drops vertices between two straight edges that are collinear (within eps of the chord): they
// are points on a straight segment and would only give degenerate fan triangles.
void drop_collinear(CurvedPolygon& p, double eps) {
  for (std::size_t i = 0; p.size() > 3 && i < p.size();) {
    const std::size_t m = p.size(), prev = (i + m - 1) % m, nxt = (i + 1) % m;
    const Vec2 d = p.v[nxt] - p.v[prev];
    const double len = d.norm();
    if (!p.e[prev].curved() && !p.e[i].curved() && len > 0 &&
        std::abs(cross2(d, p.v[i] - p.v[prev])) <= eps * len && (p.v[i] - p.v[prev]).dot(d) > 0 &&
        (p.v[nxt] - p.v[i]).dot(d) > 0) {
      p.v.erase(p.v.begin() + long(i));
      p.e.erase(p.e.begin() + long(i));
      continue;  // re-examine the vertex now at i
    }
    ++i;
  }
}

// Shape of the chord triangle (a, b, c) in [0, 1]-ish units: 4 sqrt(3) signed area / sum of
// squared edges (1 for equilateral), times `sign` (the face's orientation).
double chord_shape(const Vec2& a, const Vec2& b, const Vec2& c, double sign) {
  const double den = (b - a).squaredNorm() + (c - b).squaredNorm() + (a - c).squaredNorm();
  return den > 0 ? sign * 2 * std::sqrt(3.0) * cross2(b - a, c - a) / den : -1;
}

// The fan of p from vertex k: triangle j = (v_k, v_{k+j}, v_{k+j+1}), j = 1..n-2, with the
// polygon's own edges where it has them and straight diagonals elsewhere.
struct FanTriangle {
  std::array<Vec2, 3> corners;
  std::array<CellSide, 3> sides;
};

std::vector<FanTriangle> fan(const CurvedPolygon& p, std::size_t k) {
  const std::size_t n = p.size();
  std::vector<FanTriangle> out;
  for (std::size_t j = 1; j + 1 < n; ++j) {
    const std::size_t a = (k + j) % n, b = (k + j + 1) % n;
    FanTriangle t;
    t.corners = {p.v[k], p.v[a], p.v[b]};
    t.sides = {j == 1 ? p.e[k] : CellSide::straight(), p.e[a],
               j + 2 == n ? p.e[b] : CellSide::straight()};
    out.push_back(t);
  }
  return out;
}

// The cell of corners c and sides e with its chord shape, or nothing when it is not positively
// oriented: its chord triangle for a straight cell, the quadrature's sampled Jacobian test for a
// curved one (whose chord may then have any shape).
std::optional<std::pair<double, SurfaceCell>> valid_cell(const cad::FaceGeometry* face,
                                                         const std::array<Vec2, 3>& c,
                                                         const std::array<CellSide, 3>& e,
                                                         const CellRules& check, double cell_tol,
                                                         double sign) {
  SurfaceCell cell(face, c, e, cell_tol);
  const double shape = chord_shape(c[0], c[1], c[2], sign);
  if (cell.curved_sides() > 0 ? !orientation(cell, check).valid() : !(shape > 0))
    return std::nullopt;
  return std::make_pair(shape, std::move(cell));
}

// Ear clipping, where no fan is valid (a thin wedge between two curved sides, each with knots:
// every fan holds a triangle of three points on one of them). The best-shaped ear
// (v_{i-1}, v_i, v_{i+1}) whose cell is valid is cut off along a straight diagonal, one at a
// time; where no ear is valid, the longest curved edge is halved first (at most 16 times).
// Positively oriented cells whose sides chain into the polygon's boundary tile it exactly: the
// winding numbers of their images are >= 0 and sum to the polygon's (1 inside, 0 outside), so
// no overlap test is needed.
bool ear_clip(CurvedPolygon p, const cad::FaceGeometry* face, const CellRules& check,
              double cell_tol, std::vector<SurfaceCell>& out) {
  const double sign = face->reversed() ? -1.0 : 1.0;
  std::vector<SurfaceCell> cells;
  for (int halvings = 0;;) {
    const std::size_t n = p.size();
    std::size_t best = n;
    std::optional<std::pair<double, SurfaceCell>> ear;
    for (std::size_t i = 0; i < (n == 3 ? 1 : n); ++i) {
      const std::size_t prev = (i + n - 1) % n, next = (i + 1) % n;
      auto cell = valid_cell(face, {p.v[prev], p.v[i], p.v[next]},
                             {p.e[prev], p.e[i], n == 3 ? p.e[next] : CellSide::straight()}, check,
                             cell_tol, sign);
      if (cell && cell->first > (ear ? ear->first : -1.0)) ear = std::move(cell), best = i;
    }
    if (!ear) {  // no valid ear: halve the longest curved edge
      std::size_t longest = n;
      double len = 0;
      for (std::size_t i = 0; i < n; ++i)
        if (p.e[i].curved() && (p.v[(i + 1) % n] - p.v[i]).norm() >= len)
          len = (p.v[(i + 1) % n] - p.v[i]).norm(), longest = i;
      if (longest == n || ++halvings > 16) return false;
      insert_vertex(p, longest, 0.5);
      continue;
    }
    cells.push_back(std::move(ear->second));
    if (n == 3) break;
    p.e[(best + n - 1) % n] = CellSide::straight();  // the diagonal from v_{i-1} to v_{i+1}
    p.v.erase(p.v.begin() + long(best));
    p.e.erase(p.e.begin() + long(best));
  }
  out.insert(out.end(), std::make_move_iterator(cells.begin()),
             std::make_move_iterator(cells.end()));
  return true;
}

// Cells of a fan of p on `face`, the fan chosen as the best-shaped valid one; false if none is.
bool triangulate(CurvedPolygon p, const cad::FaceGeometry* face, const CellRules& check, double eps,
                 double cell_tol, std::vector<SurfaceCell>& out) {
  drop_collinear(p, eps);
  while (p.size() < 3) {  // a curved side cut off by a line: give it a middle vertex
    std::size_t i = 0;
    while (i < p.size() && !p.e[i].curved()) ++i;
    if (i == p.size()) return true;  // two straight edges: no area
    insert_vertex(p, i, 0.5);
  }
  const double sign = face->reversed() ? -1.0 : 1.0;
  std::vector<SurfaceCell> best;
  double best_q = 0;
  for (std::size_t k = 0; k < (p.size() == 3 ? 1 : p.size()); ++k) {
    std::vector<SurfaceCell> cells;
    double q = std::numeric_limits<double>::infinity();
    for (const FanTriangle& t : fan(p, k)) {
      auto cell = valid_cell(face, t.corners, t.sides, check, cell_tol, sign);
      q = std::min(q, cell ? cell->first : -1.0);
      if (!cell || !(q > best_q)) break;  // an invalid cell, or no better than the best fan
      cells.push_back(std::move(cell->second));
    }
    if (q > best_q) {
      best_q = q;
      best = std::move(cells);
    }
  }
  if (best.empty()) return ear_clip(std::move(p), face, check, cell_tol, out);
  out.insert(out.end(), std::make_move_iterator(best.begin()), std::make_move_iterator(best.end()));
  return true;
}

}  // namespace

std::vector<double> sampled_roots(const std::function<double(double)>& f, double f0, double f1,
                                  int samples, double eps) {
  const auto sgn = [&](double d) { return d > eps ? 1 : (d < -eps ? -1 : 0); };
  std::vector<double> out;
  // A root lies between two samples of opposite non-zero sign; samples within eps of 0 are
  // skipped, so a curve that meets the line exactly at a sample is still cut there (a linear
  // pcurve over [32, 48] sampled at the integer knot lines of its face).
  double s_prev = 0, f_prev = f0;
  for (int j = 1; j <= samples; ++j) {
    const double s = double(j) / samples, fs = j == samples ? f1 : f(s);
    if (sgn(fs) == 0) continue;
    if (sgn(f_prev) * sgn(fs) < 0) {
      double lo = s_prev, hi = s, flo = f_prev;
      for (int it = 0; it < 200 && hi - lo > 4 * std::numeric_limits<double>::epsilon(); ++it) {
        const double mid = 0.5 * (lo + hi), fm = f(mid);
        if ((fm < 0) == (flo < 0)) {
          lo = mid;
          flo = fm;
        } else {
          hi = mid;
        }
      }
      out.push_back(0.5 * (lo + hi));
    }
    s_prev = s;
    f_prev = fs;
  }
  return out;
}

CutResult cut(const CurvedPolygon& p, const Vec2& n, double c, double eps,
              std::vector<CurvedPolygon>& out) {
  // p with a vertex at every crossing, and the side of the line each vertex is on.
  CurvedPolygon q;
  std::vector<int> side;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double f = n.dot(p.v[i]) - c;
    q.v.push_back(p.v[i]);
    side.push_back(f > eps ? 1 : (f < -eps ? -1 : 0));
    double s_prev = 0;
    for (double s : crossings(p, i, n, c, eps)) {
      q.e.push_back(p.e[i].restricted(s_prev, s));
      q.v.push_back(edge_point(p, i, s));
      side.push_back(0);
      s_prev = s;
    }
    q.e.push_back(p.e[i].restricted(s_prev, 1));
  }
  // The side of each edge: that of its midpoint (a curved edge may cross and come back).
  const std::size_t m = q.size();
  std::vector<int> edge_side(m);
  bool plus = false, minus = false;
  for (std::size_t i = 0; i < m; ++i) {
    const double f = n.dot(edge_point(q, i, 0.5)) - c;
    edge_side[i] = f > eps ? 1 : (f < -eps ? -1 : 0);
    plus = plus || edge_side[i] == 1 || side[i] == 1;
    minus = minus || edge_side[i] == -1 || side[i] == -1;
  }
  if (!plus || !minus) return CutResult::Missed;
  std::vector<std::size_t> on;
  for (std::size_t i = 0; i < m; ++i)
    if (side[i] == 0) on.push_back(i);
  if (on.size() != 2) return CutResult::NotSimple;
  // The arc from one crossing to the other, closed by the line; its edges and inner vertices
  // must all lie on one side.
  const auto arc = [&](std::size_t from, std::size_t to) {
    CurvedPolygon r;
    const int s = edge_side[from];
    bool ok = s != 0;
    for (std::size_t i = from; i != to; i = (i + 1) % m) {
      ok = ok && edge_side[i] == s && (i == from || side[i] == s);
      r.v.push_back(q.v[i]);
      r.e.push_back(q.e[i]);
    }
    r.v.push_back(q.v[to]);
    r.e.push_back(CellSide::straight());  // along the line, back to `from`
    return std::pair<CurvedPolygon, bool>{r, ok};
  };
  auto [a, ok_a] = arc(on[0], on[1]);
  auto [b, ok_b] = arc(on[1], on[0]);
  if (!ok_a || !ok_b) return CutResult::NotSimple;
  out.push_back(std::move(a));
  out.push_back(std::move(b));
  return CutResult::Cut;
}

const std::array<std::vector<double>, 2>& CellSplitter::face_breaks(const cad::FaceGeometry& face) {
  auto it = faces_.find(&face);
  if (it == faces_.end())
    it = faces_.emplace(&face, std::array{face.u_breaks(), face.v_breaks()}).first;
  return it->second;
}

const std::vector<double>& CellSplitter::pcurve_breaks(const cad::PCurve& p) {
  auto it = pcurves_.find(&p);
  if (it == pcurves_.end()) it = pcurves_.emplace(&p, p.breaks()).first;
  return it->second;
}

void CellSplitter::split(const SurfaceCell& cell, std::vector<SurfaceCell>& out) {
  const auto& lines = face_breaks(cell.face());
  // The cell's (u,v) box: corners and side samples, widened by a tenth for bulges between them.
  Vec2 lo = cell.corner(0), hi = cell.corner(0);
  for (int k = 0; k < 3; ++k) {
    const int samples = cell.side(k).curved() ? 8 : 1;
    for (int j = 0; j < samples; ++j) {
      const Vec2 x = cell.side_point(k, double(j) / samples);
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
  }
  const Vec2 pad = 0.1 * (hi - lo);
  const double extent = (hi - lo).maxCoeff();
  const double eps = 1e-12 * (extent + lo.cwiseAbs().maxCoeff() + hi.cwiseAbs().maxCoeff());
  std::array<std::vector<double>, 2> cuts;
  for (int axis = 0; axis < 2; ++axis)
    for (double c : lines[axis])
      if (c > lo[axis] - pad[axis] && c < hi[axis] + pad[axis]) cuts[axis].push_back(c);
  // Knots of pcurve sides inside their range, as s values.
  std::array<std::vector<double>, 3> knots;
  for (int k = 0; k < 3; ++k) {
    const CellSide& s = cell.side(k);
    if (s.kind != SideKind::PCurve || s.t0 == s.t1) continue;
    for (double t : pcurve_breaks(*s.pcurve)) {
      const double u = (t - s.t0) / (s.t1 - s.t0);
      if (u > 1e-12 && u < 1 - 1e-12) knots[k].push_back(u);
    }
    std::sort(knots[k].begin(), knots[k].end());
  }
  if (cuts[0].empty() && cuts[1].empty() && knots[0].empty() && knots[1].empty() &&
      knots[2].empty()) {
    out.push_back(cell);  // the fast path
    return;
  }

  CurvedPolygon poly;
  for (int k = 0; k < 3; ++k) {
    poly.v.push_back(cell.corner(k));
    poly.e.push_back(cell.side(k));
    double prev = 0;
    for (double u : knots[k]) {  // the remaining piece runs over [prev, 1] of the side
      insert_vertex(poly, poly.size() - 1, (u - prev) / (1 - prev));
      prev = u;
    }
  }
  bool changed = poly.size() > 3, straddles = false;
  std::vector<CurvedPolygon> pieces{poly};
  for (int axis = 0; axis < 2; ++axis)
    for (double c : cuts[axis]) {
      std::vector<CurvedPolygon> next;
      for (const auto& p : pieces) {
        const CutResult r = cut(p, axis == 0 ? Vec2(1, 0) : Vec2(0, 1), c, eps, next);
        if (r != CutResult::Cut) next.push_back(p);
        changed = changed || r == CutResult::Cut;
        straddles = straddles || r == CutResult::NotSimple;
      }
      pieces = std::move(next);
    }
  if (!changed) {
    out.push_back(cell);
    stats_.unsplit += straddles ? 1 : 0;
    return;
  }
  std::vector<SurfaceCell> cells;
  for (const auto& p : pieces)
    if (!triangulate(p, cell.face_ptr(), *check_, eps, cell.tolerance(), cells)) {
      out.push_back(cell);
      ++stats_.unsplit;
      return;
    }
  ++stats_.split;
  stats_.pieces += static_cast<int>(cells.size());
  stats_.unsplit += straddles ? 1 : 0;
  out.insert(out.end(), std::make_move_iterator(cells.begin()),
             std::make_move_iterator(cells.end()));
}

std::vector<BlendedTriangle> split_at_breaks(const BlendedTriangle& tri,
                                             const std::array<std::vector<double>, 3>& breaks) {
  const std::array<Vec2, 3> corner = {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1)};
  CurvedPolygon t;
  t.v.assign(corner.begin(), corner.end());
  t.e.assign(3, CellSide::straight());
  std::vector<CurvedPolygon> pieces{t};
  constexpr double eps = 1e-13;
  for (int k = 0; k < 3; ++k) {
    if (!tri.side(k).curved()) continue;
    const Vec2& o = corner[(k + 2) % 3];
    for (double s : breaks[k]) {
      const Vec2 d =
          (1 - s) * corner[k] + s * corner[(k + 1) % 3] - o;  // the ray o -> side point s
      const Vec2 n(-d.y(), d.x());
      std::vector<CurvedPolygon> next;
      for (const auto& p : pieces)
        if (cut(p, n / n.norm(), n.dot(o) / n.norm(), eps, next) != CutResult::Cut)
          next.push_back(p);
      pieces = std::move(next);
    }
  }
  if (pieces.size() == 1) return {tri};
  std::vector<BlendedTriangle> out;
  for (auto& p : pieces) {
    drop_collinear(p, eps);
    // Convex pieces: the best-shaped fan.
    std::size_t best_k = 0;
    double best_q = -std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < p.size(); ++k) {
      double q = std::numeric_limits<double>::infinity();
      for (const FanTriangle& f : fan(p, k))
        q = std::min(q, chord_shape(f.corners[0], f.corners[1], f.corners[2], 1));
      if (q > best_q) {
        best_q = q;
        best_k = k;
      }
    }
    for (const FanTriangle& f : fan(p, best_k)) out.push_back(tri.piece(f.corners));
  }
  return out;
}

}  // namespace nefem::quad
