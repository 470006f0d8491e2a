#include "solver_bridge/export_mesh.hpp"

#include <algorithm>
#include <array>
#include <limits>
#include <map>
#include <memory>
#include <string>

#include "core/error.hpp"

namespace nefem::bridge {
namespace {

Point point(const Vec3& x) {
  return {x.x(), x.y(), x.z()};
}
Vec3 vec(const Point& p) {
  return {p[0], p[1], p[2]};
}

// What the projector needs of a boundary face's cells: the CAD face, the (u,v) points that seed
// Newton (the centroid, then the corners), the exact outward normal at the centroid and the
// cell's size in 3D (its longest side).
struct CellSeed {
  int face;
  std::array<Vec2, 4> guesses;
  Vec3 normal;
  double size;
};

// The outward unit normal of the face at uv, oriented as the seed cell's. At a pole of the
// parametrisation S_u x S_v vanishes: take it a little towards the cell's centroid. Past a pole
// (a Newton iterate that crosses it lands on the other sheet of the parametrisation) S_u x S_v
// points inwards: the cell's own normal tells.
Vec3 oriented_normal(const cad::FaceGeometry& g, const Vec2& uv, const CellSeed& s) {
  Vec3 n = g.normal(uv);
  if (!(n.norm() > 0.5)) n = g.normal(0.999 * uv + 0.001 * s.guesses[0]);
  return n.dot(s.normal) < 0 ? Vec3(-n) : n;
}

// Whether pr is a closest point of the surface to x, not just where Newton stopped: x - S(uv)
// lies along the normal (a stationary point of the distance). Newton stuck at a pole, where
// S_u = 0 makes the step singular, fails this.
bool stationary(const Vec3& x, const cad::SurfaceProjection& pr, const Vec3& normal, double size) {
  const Vec3 r = x - pr.x;
  return (r - r.dot(normal) * normal).norm() <= 1e-8 * size;
}

// The closest point on a boundary face's CAD surfaces to x and the outward normal there: Newton
// from every cell's guesses, then OCC's global search on each CAD face; the nearest stationary
// result. If none is stationary (not met on the test models), the nearest result.
BoundaryPoint closest_point(const cad::Model& model, const std::vector<CellSeed>& seeds,
                            const Vec3& x) {
  BoundaryPoint best, fallback;
  double best_d = std::numeric_limits<double>::infinity(), fallback_d = best_d;
  auto consider = [&](const cad::FaceGeometry& g, const CellSeed& s,
                      const cad::SurfaceProjection& pr) {
    const Vec3 n = oriented_normal(g, pr.uv, s);
    const bool ok = stationary(x, pr, n, s.size);
    double& d = ok ? best_d : fallback_d;
    BoundaryPoint& b = ok ? best : fallback;
    if (pr.distance < d) {
      d = pr.distance;
      b.x = point(pr.x);
      b.normal = point(n);
    }
  };
  for (const CellSeed& s : seeds)
    for (const Vec2& uv : s.guesses) {
      const cad::FaceGeometry& g = *model.face(s.face).geometry;
      consider(g, s, g.project(x, uv));
    }
  if (best_d < std::numeric_limits<double>::infinity()) return best;
  for (const CellSeed& s : seeds) {
    const cad::FaceGeometry& g = *model.face(s.face).geometry;
    consider(g, s, g.project(x));
  }
  return best_d < std::numeric_limits<double>::infinity() ? best : fallback;
}

}  // namespace

Mesh export_mesh(const cad::Model& model, const volume::VolumeMesh& mesh,
                 const quad::ElementRules& rules, int order) {
  if (order < 1)
    throw_bad_usage("bridge: quadrature order must be >= 1, got " + std::to_string(order));
  if (rules.num_tets() != static_cast<int>(mesh.tets.size()))
    throw_bad_input("bridge: the element rules do not belong to this mesh (" +
                    std::to_string(rules.num_tets()) + " tets vs " +
                    std::to_string(mesh.tets.size()) + ")");
  Mesh out;
  out.order = order;
  out.nodes.reserve(mesh.boundary.nodes.size());
  for (const auto& x : mesh.boundary.nodes) out.nodes.push_back(point(x));
  out.tets = mesh.tets;
  out.curved.assign(mesh.tets.size(), 0);
  out.cell_rules.resize(mesh.tets.size());
  for (int t = 0; t < rules.num_tets(); ++t) {
    if (rules.kind(t) == volume::TetKind::Straight) continue;
    out.curved[t] = 1;
    const quad::VolumeRule q = rules.compute_element_rule(t, order);
    CellRule& r = out.cell_rules[t];
    r.points.reserve(q.size());
    for (const auto& x : q.points) r.points.push_back(point(x));
    r.weights = q.weights;
  }

  const quad::CellRules& ref = rules.rules(order);
  std::vector<char> seen(mesh.boundary.faces.size(), 0);
  for (int t = 0; t < rules.num_tets(); ++t) {
    for (int i = 0; i < 4; ++i) {
      const int f = rules.boundary_face(t, i);
      if (f < 0) continue;
      seen[f] = 1;
      const surface::BoundaryFace& bf = mesh.boundary.faces[f];
      BoundaryFace face;
      face.tet = t;
      face.local_face = i;
      face.nodes = bf.nodes;
      face.cad_face = bf.cells.empty() ? -1 : bf.cells.front().face;
      const auto& cells = rules.face_cells(f);
      for (std::size_t c = 0; c < cells.size(); ++c) {
        const quad::FaceRule q = quad::surface_rule(cells[c], ref);
        for (std::size_t k = 0; k < q.size(); ++k) {
          face.points.push_back(point(q.points[k]));
          face.weights.push_back(q.weights[k]);
          face.normals.push_back(point(q.normals[k]));
          face.point_cad_face.push_back(bf.cells[c].face);
        }
      }
      out.faces.push_back(std::move(face));
    }
  }
  for (std::size_t f = 0; f < seen.size(); ++f)
    if (!seen[f])
      throw_bad_input("bridge: boundary face " + std::to_string(f) + " bounds no tet of the mesh");

  // Interior faces with a curved edge: the edge blend of their curved edges (as ElementRules
  // builds them), with the rule ElementRules would use on that base.
  constexpr int kFaces[4][3] = {
      {1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};         // outward, as in element_rules.cpp
  std::map<std::array<int, 3>, std::pair<int, int>> open;  // sorted nodes -> (tet, local face)
  for (int t = 0; t < rules.num_tets(); ++t) {
    for (int i = 0; i < 4; ++i) {
      if (rules.boundary_face(t, i) >= 0) continue;
      const auto& v = mesh.tets[t];
      const std::array<int, 3> f = {v[kFaces[i][0]], v[kFaces[i][1]], v[kFaces[i][2]]};
      std::array<int, 3> key = f;
      std::sort(key.begin(), key.end());
      const auto it = open.find(key);
      if (it == open.end()) {
        open.emplace(key, std::pair{t, i});
        continue;
      }
      // The second tet: build the face from the first one's side.
      const auto [t0, i0] = it->second;
      open.erase(it);
      const auto& v0 = mesh.tets[t0];
      const std::array<int, 3> g = {v0[kFaces[i0][0]], v0[kFaces[i0][1]], v0[kFaces[i0][2]]};
      std::array<std::shared_ptr<const quad::EdgeCurve>, 3> curves;
      for (int k = 0; k < 3; ++k)
        curves[k] = rules.edge_curve(g[k], g[(k + 1) % 3]);  // null: a straight side
      const std::array<Vec3, 3> corners = {mesh.boundary.nodes[g[0]], mesh.boundary.nodes[g[1]],
                                           mesh.boundary.nodes[g[2]]};
      // Cut at its sides' breaks (a traversing edge's kinks, a CAD curve's knots), as
      // ElementRules cones over it: the same surface, integrated piece by piece.
      const std::vector<quad::BlendedTriangle> pieces =
          quad::interior_face_pieces(g, corners, curves, rules.endpoint_tolerance());
      if (pieces.empty()) continue;
      InteriorFace out_face;
      out_face.tets = {t0, t};
      out_face.nodes = g;
      for (const quad::BlendedTriangle& piece : pieces) {
        const quad::TriangleRule& tr = ref.for_corners(piece.singular_corners());
        for (std::size_t q = 0; q < tr.size(); ++q) {
          const quad::ConeBasePoint p = piece.map(tr.points[q][0], tr.points[q][1]);
          // The map's own normal X_xi x X_eta, not the straight triangle's: where the face
          // folds over (a curved edge seen edge-on from the opposite corner) it points back,
          // and w n is still the oriented area element, so the flux terms stay exact.
          const Vec3 n = p.dxi.cross(p.deta);
          const double len = n.norm();
          if (!(len > 0)) continue;  // no area there: the point adds nothing
          out_face.points.push_back(point(p.x));
          out_face.weights.push_back(tr.weights[q] * len);
          out_face.normals.push_back(point(n / len));
        }
      }
      out.interior_faces.push_back(std::move(out_face));
    }
  }

  // Every boundary mesh edge with its P2 node on the B-rep: the closest point of the edge's CAD
  // face to the chord's midpoint (seeded at the (u,v) midpoint), or, along a CAD edge, the
  // curve's middle. The (u,v) midpoint itself is no good near a pole of the parametrisation,
  // where a line straight in (u,v) bulges far from the chord.
  out.boundary_edges.reserve(mesh.boundary.edges.size() + mesh.boundary.chains.size());
  for (const auto& [key, spec] : mesh.boundary.edges) {
    const auto curved = rules.edge_curve(key.first, key.second);  // the rules' own curve
    Vec3 mid = curved ? curved->eval(0.5).x : quad::EdgeCurve(model, spec).eval(0.5).x;
    if (spec.kind == surface::SideKind::StraightUV) {
      const Vec3 chord = 0.5 * (mesh.boundary.nodes[key.first] + mesh.boundary.nodes[key.second]);
      const cad::SurfaceProjection pr =
          model.face(spec.face).geometry->project(chord, 0.5 * (spec.uv0 + spec.uv1));
      if (pr.distance <= (mid - chord).norm()) mid = pr.x;
    }
    out.boundary_edges.push_back(BoundaryEdge{{key.first, key.second}, point(mid)});
  }
  // A traversing edge's P2 node: the middle of its piecewise curve (on the B-rep).
  for (const auto& [key, chain] : mesh.boundary.chains) {
    const auto curved = rules.edge_curve(key.first, key.second);
    const Vec3 mid = curved ? curved->eval(0.5).x : quad::EdgeCurve(model, chain).eval(0.5).x;
    out.boundary_edges.push_back(BoundaryEdge{{key.first, key.second}, point(mid)});
  }

  out.exact_volume = model.reference().volume;
  out.exact_area = model.reference().area;

  // The projector: per bridge face, the seeds of its cells.
  auto seeds = std::make_shared<std::vector<std::vector<CellSeed>>>();
  seeds->reserve(out.faces.size());
  for (const auto& face : out.faces) {
    const int f = rules.boundary_face(face.tet, face.local_face);
    std::vector<CellSeed> s;
    for (const auto& c : mesh.boundary.faces[f].cells) {
      const cad::FaceGeometry& g = *model.face(c.face).geometry;
      const Vec2 centroid = (c.uv[0] + c.uv[1] + c.uv[2]) / 3.0;
      std::array<Vec3, 3> x;
      for (int k = 0; k < 3; ++k) x[k] = g.eval(c.uv[k]).x;
      const double size = std::max({(x[1] - x[0]).norm(), (x[2] - x[1]).norm(),
                                    (x[0] - x[2]).norm(), std::numeric_limits<double>::min()});
      CellSeed seed{c.face, {centroid, c.uv[0], c.uv[1], c.uv[2]}, g.normal(centroid), size};
      // A centroid at a pole has no normal: take one a little towards a corner.
      if (!(seed.normal.norm() > 0.5)) seed.normal = g.normal(0.999 * centroid + 0.001 * c.uv[0]);
      s.push_back(seed);
    }
    seeds->push_back(std::move(s));
  }
  const cad::Model* m = &model;
  out.to_boundary = [m, seeds](int face, const Point& p) {
    if (face < 0 || face >= static_cast<int>(seeds->size()))
      throw_bad_input("bridge: boundary face " + std::to_string(face) + " out of range");
    return closest_point(*m, (*seeds)[face], vec(p));
  };
  return out;
}

// Defined here (libnefem), not in the deal.II half: verification uses them without deal.II.
const char* to_string(Geometry g) {
  switch (g) {
    case Geometry::Nefem:
      return "nefem";
    case Geometry::Straight:
      return "straight";
    case Geometry::P2:
      return "p2";
  }
  return "?";
}
const char* to_string(Preconditioner p) {
  return p == Preconditioner::AMG ? "amg" : "ssor";
}

}  // namespace nefem::bridge
