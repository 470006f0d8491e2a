// Tests of quadrature/element_rules: edge curves, blended interior faces, tet kinds, element and
// boundary-face rules on small volume meshes built by hand on the built-in analytic models.
// References are independent of the code under test: solid angles of (u,v) polygons on the unit
// sphere (Green's theorem), sector cones on the cylinder's cap, a 1D integral for tets with one
// curved edge, and cones over the surface cells alone.
#include <catch2/catch.hpp>

#include "tests/support/errors.hpp"

#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <sstream>
#include <thread>
#include <variant>
#include <vector>

#include "core/bezier.hpp"
#include "core/error.hpp"
#include "mesh/cad/model.hpp"
#include "quadrature/element_rules.hpp"

using namespace nefem;
using namespace nefem::quad;
using volume::TetKind;

namespace {

const double kPi = std::acos(-1.0);

/// Hand-built volume meshes: nodes with their classes, boundary faces with one cell straight in
/// (u,v), edge curves, positively oriented tets.
struct MeshBuilder {
  const cad::Model& model;
  volume::VolumeMesh mesh;
  explicit MeshBuilder(const cad::Model& m) : model(m) {}

  int add(const Vec3& x, surface::NodeClass c) {
    mesh.boundary.nodes.push_back(x);
    mesh.boundary.classes.push_back(c);
    return int(mesh.boundary.nodes.size()) - 1;
  }
  int node(const Vec3& x) { return add(x, {}); }
  int on_face(int f, const Vec2& uv) {
    return add(model.face(f).geometry->eval(uv).x, {surface::NodeOn::Face, f, 0, uv});
  }
  int on_edge(int e, double t, const Vec2& uv) {
    return add(model.edge(e).geometry->eval(t).x, {surface::NodeOn::Edge, e, t, uv});
  }
  const Vec3& x(int a) const { return mesh.boundary.nodes[a]; }
  const Vec2& uv(int a) const { return mesh.boundary.classes[a].uv; }

  void uv_edge(int a, int b, int f) {
    const auto key = surface::edge_key(a, b);
    surface::EdgeCurveSpec s;
    s.kind = surface::SideKind::StraightUV;
    s.face = f;
    s.uv0 = uv(key.first);
    s.uv1 = uv(key.second);
    mesh.boundary.edges[key] = s;
  }
  void cad_edge(int a, int b, int e) {
    const auto key = surface::edge_key(a, b);
    surface::EdgeCurveSpec s;
    s.kind = surface::SideKind::CadEdge;
    s.edge = e;
    s.t0 = mesh.boundary.classes[key.first].t;
    s.t1 = mesh.boundary.classes[key.second].t;
    mesh.boundary.edges[key] = s;
  }
  /// Boundary face (a,b,c), outward, one cell straight in the (u,v) of face f, and its edges.
  void uv_face(int a, int b, int c, int f) {
    surface::BoundaryFace bf;
    bf.nodes = {a, b, c};
    surface::CellSpec cell;
    cell.face = f;
    cell.uv = {uv(a), uv(b), uv(c)};
    bf.cells.push_back(cell);
    mesh.boundary.faces.push_back(bf);
    uv_edge(a, b, f);
    uv_edge(b, c, f);
    uv_edge(c, a, f);
  }
  double det(const std::array<int, 4>& t) const {
    return (x(t[1]) - x(t[0])).dot((x(t[2]) - x(t[0])).cross(x(t[3]) - x(t[0])));
  }
  /// Adds the tet, swapping two vertices if needed to orient it positively.
  int tet(int a, int b, int c, int d) {
    std::array<int, 4> t{a, b, c, d};
    if (det(t) < 0) std::swap(t[2], t[3]);
    mesh.tets.push_back(t);
    return int(mesh.tets.size()) - 1;
  }
};

/// Unit sphere, builtin:sphere face 0: S(u,v) = (cos v cos u, cos v sin u, sin v), outward.
/// Solid angle of a counter-clockwise (u,v) polygon with straight sides: by Green's theorem,
/// Omega = int cos v du dv = sum over sides of -int sin v du.
double solid_angle(const std::vector<Vec2>& poly) {
  double omega = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vec2 a = poly[i], b = poly[(i + 1) % poly.size()];
    const double du = b.x() - a.x(), dv = b.y() - a.y();
    omega += std::abs(dv) < 1e-300 ? -du * std::sin(a.y())
                                   : du * (std::cos(b.y()) - std::cos(a.y())) / dv;
  }
  return omega;
}

double rel(double a, double b) {
  return std::abs(a - b) / std::abs(b);
}

double sum(const std::vector<double>& w) {
  double s = 0;
  for (double x : w) s += x;
  return s;
}

/// Volume of a tet (x0, x1, x2, x3) whose edge x0-x1 is the curve C(s) (C(0) = x0, C(1) = x1),
/// its two faces through it ruled from x2 and x3: cones from x3 leave only the face ruled from
/// x2, G(s,r) = x2 + r (C(s) - x2), so V = 1/6 int_0^1 [C'(s) x (C(s) - x2)].(x2 - x3) ds.
/// Positive for a positively oriented (x0, x1, x2, x3).
double one_curved_edge_volume(const std::function<cad::CurvePoint(double)>& c, const Vec3& x2,
                              const Vec3& x3) {
  const Rule1D g = gauss_legendre(60);
  double v = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    const cad::CurvePoint p = c(g.points[i]);
    v += g.weights[i] * p.dt.cross(p.x - x2).dot(x2 - x3);
  }
  return v / 6;
}

using test::kind_of_error;

bool bitwise_equal(const VolumeRule& a, const VolumeRule& b) {
  return a.size() == b.size() &&
         std::memcmp(a.points.data(), b.points.data(), a.size() * sizeof(Vec3)) == 0 &&
         std::memcmp(a.weights.data(), b.weights.data(), a.size() * sizeof(double)) == 0;
}

/// builtin:cylinder (r = 0.5, z in [-1, 1]): a tet at the top rim with two boundary faces that
/// share the rim arc a-b (CAD edge 0, t in [ta, tb]): (c, a, b) on the cap (face 1, z = 1) and
/// (a, d, b) on the lateral face (face 0, S(u,v) = (0.5 cos u, 0.5 sin u, v - 1); u = t on the
/// rim). a-c, b-c are straight on the cap; d-a, d-b straight in the lateral (u,v) (d-a a ruling
/// when ud = ta, else a helix like d-b); c-d interior.
/// Reference: coned from c, the cap and the faces through c (flat, or ruled from c over one curved
/// edge) give nothing, so V = 1/3 int over the lateral cell of (x - c).n dA, with
/// (x - c).n = 0.5 - c_x cos u - c_y sin u and dA = 0.5 du dv over the (u,v) triangle (a, d, b).
struct CylinderCorner {
  double ta = 0.3, tb = 1.2, ud = 0.3, vd = 1.4;
  Vec2 cap_c{0.05, 0.1};
  MeshBuilder build(const cad::Model& cyl) const {
    MeshBuilder b(cyl);
    const auto& cap_pc = *cyl.edge(0).uses[1].pcurve;  // the rim on face 1
    const int a = b.on_edge(0, ta, Vec2::Zero()), bb = b.on_edge(0, tb, Vec2::Zero());
    const int c = b.on_face(1, cap_c), d = b.on_face(0, Vec2(ud, vd));
    surface::BoundaryFace cap, lat;
    cap.nodes = {c, a, bb};
    surface::CellSpec cc;
    cc.face = 1;
    cc.uv = {cap_c, cap_pc.eval(ta), cap_pc.eval(tb)};
    cc.sides[1] = rim(1, ta, tb);
    cap.cells.push_back(cc);
    lat.nodes = {a, d, bb};
    surface::CellSpec lc;
    lc.face = 0;
    lc.uv = {Vec2(ta, 2), Vec2(ud, vd), Vec2(tb, 2)};
    lc.sides[2] = rim(0, tb, ta);
    lat.cells.push_back(lc);
    b.mesh.boundary.faces = {cap, lat};
    b.cad_edge(a, bb, 0);
    const auto straight = [&](int p, int q, int f, Vec2 up, Vec2 uq) {
      surface::EdgeCurveSpec s;
      s.face = f;
      s.uv0 = p < q ? up : uq;
      s.uv1 = p < q ? uq : up;
      b.mesh.boundary.edges[surface::edge_key(p, q)] = s;
    };
    straight(c, a, 1, cap_c, cap_pc.eval(ta));
    straight(c, bb, 1, cap_c, cap_pc.eval(tb));
    straight(d, a, 0, Vec2(ud, vd), Vec2(ta, 2));
    straight(d, bb, 0, Vec2(ud, vd), Vec2(tb, 2));
    b.tet(a, bb, c, d);
    return b;
  }
  static surface::CellSideSpec rim(int use, double t0, double t1) {
    surface::CellSideSpec s;
    s.kind = surface::SideKind::CadEdge;
    s.edge = 0;
    s.use = use;
    s.t0 = t0;
    s.t1 = t1;
    return s;
  }
  double volume(const cad::Model& cyl) const {
    const Vec3 c = cyl.face(1).geometry->eval(cap_c).x;
    const Vec2 p0(ta, 2), p1(ud, vd), p2(tb, 2);
    const double area2 = std::abs((p1 - p0).x() * (p2 - p0).y() - (p1 - p0).y() * (p2 - p0).x());
    const TriangleRule r = triangle_rule(40);
    double v = 0;
    for (std::size_t i = 0; i < r.size(); ++i) {
      const Vec2 uv = p0 + r.points[i][0] * (p1 - p0) + r.points[i][1] * (p2 - p0);
      v += r.weights[i] * area2 * (0.5 - c.x() * std::cos(uv.x()) - c.y() * std::sin(uv.x())) * 0.5;
    }
    return v / 3;
  }
};

/// builtin:torus (R = 1, r = 0.4; S(u,v) = ((R + r cos v) cos u, (R + r cos v) sin u, r sin v)):
/// a tet with one curved edge on the inner equator v = pi, u in [pi - d, pi + d], whose arc bows
/// into the tet past the vertex centroid; the opposite edge is at x = -0.6 - a, z = +-c.
MeshBuilder torus_bowed_edge(const cad::Model& torus, double d, double a, double c) {
  MeshBuilder b(torus);
  const int n0 = b.on_face(0, Vec2(kPi - d, kPi)), n1 = b.on_face(0, Vec2(kPi + d, kPi));
  const int n2 = b.node(Vec3(-0.6 - a, 0, c)), n3 = b.node(Vec3(-0.6 - a, 0, -c));
  b.uv_edge(n0, n1, 0);
  b.tet(n0, n1, n2, n3);
  return b;
}

cad::CurvePoint torus_equator(double d, double s) {
  const double u = kPi - d + 2 * d * s;
  return {0.6 * Vec3(std::cos(u), std::sin(u), 0),
          0.6 * 2 * d * Vec3(-std::sin(u), std::cos(u), 0)};
}

}  // namespace

// ---- (a) edge curves and blended faces ------------------------------------------------------

TEST_CASE("edge curves evaluate StraightUV, CubicUV and CadEdge specs with exact derivatives",
          "[quadrature][element]") {
  const cad::Model cyl = cad::load_model("builtin:cylinder");
  // Top rim: CAD edge 0, C(t) = (0.5 cos t, 0.5 sin t, 1), either direction.
  for (auto [t0, t1] : {std::pair{0.4, 1.7}, std::pair{1.7, 0.4}}) {
    surface::EdgeCurveSpec spec;
    spec.kind = surface::SideKind::CadEdge;
    spec.edge = 0;
    spec.t0 = t0;
    spec.t1 = t1;
    const EdgeCurve c(cyl, spec);
    CHECK_FALSE(c.straight());
    for (double s : {0.0, 0.2, 0.5, 0.9, 1.0}) {
      const double t = t0 + s * (t1 - t0);
      const cad::CurvePoint p = c.eval(s);
      CHECK((p.x - Vec3(0.5 * std::cos(t), 0.5 * std::sin(t), 1)).norm() < 1e-15);
      CHECK((p.dt - (t1 - t0) * Vec3(-0.5 * std::sin(t), 0.5 * std::cos(t), 0)).norm() < 1e-14);
    }
  }
  // Lateral face: a general (u,v) segment is a helix piece; its derivative against differences.
  surface::EdgeCurveSpec spec;
  spec.face = 0;
  spec.uv0 = Vec2(0.3, 0.2);
  spec.uv1 = Vec2(1.1, 1.5);
  const EdgeCurve helix(cyl, spec);
  CHECK_FALSE(helix.straight());
  const double h = 1e-6;
  for (double s : {0.1, 0.5, 0.8}) {
    const Vec3 fd = (helix.eval(s + h).x - helix.eval(s - h).x) / (2 * h);
    CHECK((helix.eval(s).dt - fd).norm() < 1e-8);
    const Vec2 uv = (1 - s) * spec.uv0 + s * spec.uv1;
    CHECK((helix.eval(s).x - Vec3(0.5 * std::cos(uv.x()), 0.5 * std::sin(uv.x()), uv.y() - 1))
              .norm() < 1e-15);
  }
  // A CubicUV edge (validity check 2): S(B(s)), B the Bezier cubic of its control points.
  surface::EdgeCurveSpec cubic = spec;
  cubic.kind = surface::SideKind::CubicUV;
  cubic.cubic = {spec.uv0, Vec2(0.8, 0.1), Vec2(0.9, 1.7), spec.uv1};
  const EdgeCurve bent(cyl, cubic);
  CHECK_FALSE(bent.straight());
  for (double s : {0.0, 0.1, 0.5, 0.8, 1.0}) {
    const Vec2 uv = bezier(cubic.cubic, s);
    CHECK(
        (bent.eval(s).x - Vec3(0.5 * std::cos(uv.x()), 0.5 * std::sin(uv.x()), uv.y() - 1)).norm() <
        1e-15);
    if (s > 0 && s < 1) {
      const Vec3 fd = (bent.eval(s + h).x - bent.eval(s - h).x) / (2 * h);
      CHECK((bent.eval(s).dt - fd).norm() < 1e-8);
    }
  }
  // Straight detection: a ruling of the cylinder, a segment on a cap, the seam line.
  spec.uv1 = Vec2(0.3, 1.5);
  CHECK(EdgeCurve(cyl, spec).straight());
  surface::EdgeCurveSpec cap;
  cap.face = 1;
  cap.uv0 = Vec2(-0.2, 0.1);
  cap.uv1 = Vec2(0.3, 0.2);
  CHECK(EdgeCurve(cyl, cap).straight());
  surface::EdgeCurveSpec seam;
  seam.kind = surface::SideKind::CadEdge;
  seam.edge = 1;
  seam.t0 = 0.2;
  seam.t1 = 1.3;
  CHECK(EdgeCurve(cyl, seam).straight());
  // Bad specs.
  surface::EdgeCurveSpec bad = seam;
  bad.edge = 7;
  CHECK(kind_of_error([&] { EdgeCurve(cyl, bad); }) == ErrorKind::BadInput);
  bad.kind = surface::SideKind::CubicUV;
  CHECK(kind_of_error([&] { EdgeCurve(cyl, bad); }) == ErrorKind::BadInput);
  const cad::Model sphere = cad::load_model("builtin:sphere");
  bad = seam;
  bad.edge = 0;  // the sphere's degenerate pole edge
  CHECK(kind_of_error([&] { EdgeCurve(sphere, bad); }) == ErrorKind::BadInput);
}

TEST_CASE(
    "blended face: corners and curved edges exact, ruled for one edge, Jacobian = differences",
    "[quadrature][element]") {
  const cad::Model sphere = cad::load_model("builtin:sphere");
  // Three nodes on the unit sphere; edges straight in (u,v), stored from the smaller id.
  const std::array<Vec2, 3> uv = {Vec2(0.5, 0.2), Vec2(1.2, 0.3), Vec2(0.8, 0.9)};
  std::array<Vec3, 3> x;
  std::map<std::pair<int, int>, std::shared_ptr<const EdgeCurve>> curve;
  for (int i = 0; i < 3; ++i) x[i] = sphere.face(0).geometry->eval(uv[i]).x;
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) {
      surface::EdgeCurveSpec s;
      s.face = 0;
      s.uv0 = uv[i];
      s.uv1 = uv[j];
      curve[{i, j}] = std::make_shared<const EdgeCurve>(sphere, s);
    }
  // Both orientations of the face, so that some sides run against their curves.
  for (const std::array<int, 3> f : {std::array<int, 3>{0, 1, 2}, std::array<int, 3>{2, 1, 0}}) {
    std::array<BlendSide, 3> sides;
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      sides[k] = BlendSide{curve.at(surface::edge_key(a, b)), a > b};
    }
    const BlendedTriangle tri({x[f[0]], x[f[1]], x[f[2]]}, sides);
    REQUIRE(tri.curved_sides() == 3);
    const ConeCell cone{tri, Vec3::Zero()};
    CHECK((cone.base_point(0, 0).x - x[f[0]]).norm() == 0);
    CHECK((cone.base_point(1, 0).x - x[f[1]]).norm() < 1e-15);
    CHECK((cone.base_point(0, 1).x - x[f[2]]).norm() < 1e-15);
    double max_side_err = 0, max_radius_err = 0;
    for (int j = 0; j <= 20; ++j) {
      const double s = j / 20.0;
      // side 0: (s, 0); side 1: (1-s, s); side 2: (0, 1-s).
      const Vec3 on_side[3] = {tri.map(s, 0).x, tri.map(1 - s, s).x, tri.map(0, 1 - s).x};
      for (int k = 0; k < 3; ++k) {
        const int a = f[k], b = f[(k + 1) % 3];
        const double sc = a < b ? s : 1 - s;  // the curve runs from the smaller id
        max_side_err = std::max(
            max_side_err, (on_side[k] - curve.at(surface::edge_key(a, b))->eval(sc).x).norm());
        max_radius_err =
            std::max(max_radius_err, std::abs(on_side[k].norm() - 1));  // on the sphere
      }
    }
    CHECK(max_side_err < 1e-15);
    CHECK(max_radius_err < 1e-15);
    // The interior leaves the sphere (it is a blend, not the surface).
    CHECK(std::abs(tri.map(0.3, 0.3).x.norm() - 1) > 1e-4);
    const double h = 1e-6;
    for (const auto& p :
         {Vec2(0.2, 0.3), Vec2(0.6, 0.1), Vec2(0.05, 0.9), Vec2(0.33, 0.33), Vec2(0.9, 0.05)}) {
      const ConeBasePoint b = tri.map(p.x(), p.y());
      const Vec3 fd_xi = (tri.map(p.x() + h, p.y()).x - tri.map(p.x() - h, p.y()).x) / (2 * h);
      const Vec3 fd_eta = (tri.map(p.x(), p.y() + h).x - tri.map(p.x(), p.y() - h).x) / (2 * h);
      CHECK((b.dxi - fd_xi).norm() < 1e-8 * (1 + fd_xi.norm()));
      CHECK((b.deta - fd_eta).norm() < 1e-8 * (1 + fd_eta.norm()));
    }
  }
  // One curved side (0 -> 1): the ruled surface from corner 2, X on the segment x2 -> C(s).
  const BlendedTriangle ruled(x, {BlendSide{curve.at({0, 1}), false}, BlendSide{}, BlendSide{}});
  for (const auto& p : {Vec2(0.2, 0.3), Vec2(0.6, 0.1), Vec2(0.1, 0.7)}) {
    const double l0 = 1 - p.x() - p.y(), s = p.x() / (l0 + p.x());
    const Vec3 expect = p.y() * x[2] + (1 - p.y()) * curve.at({0, 1})->eval(s).x;
    CHECK((ruled.map(p.x(), p.y()).x - expect).norm() < 1e-15);
  }
  // A curve that does not end at the corners is refused.
  CHECK(kind_of_error([&] {
          BlendedTriangle({x[0], x[2], x[1]},
                          {BlendSide{curve.at({0, 1}), false}, BlendSide{}, BlendSide{}});
        }) == ErrorKind::BadInput);
}

// ---- (b) FaceCone tets against solid angles --------------------------------------------------

TEST_CASE("FaceCone tets on the sphere: volume and area converge to the solid angle",
          "[quadrature][element]") {
  const cad::Model sphere = cad::load_model("builtin:sphere");
  // A single (u,v) triangle, and a (u,v) rectangle split in two (Omega = du (sin v1 - sin v0)).
  const std::vector<std::vector<Vec2>> polys = {
      {Vec2(0.4, -0.3), Vec2(1.5, 0.1), Vec2(0.7, 0.8)},
      {Vec2(2.0, 0.2), Vec2(3.1, 0.2), Vec2(3.1, 1.1), Vec2(2.0, 1.1)}};
  for (const auto& poly : polys) {
    MeshBuilder b(sphere);
    const int o = b.node(Vec3::Zero());
    std::vector<int> n;
    for (const auto& p : poly) n.push_back(b.on_face(0, p));
    for (std::size_t i = 1; i + 1 < n.size(); ++i) {
      b.uv_face(n[0], n[i], n[i + 1], 0);
      b.tet(o, n[0], n[i], n[i + 1]);
    }
    const ElementRules rules(sphere, b.mesh);
    const double omega = solid_angle(poly);
    if (poly.size() == 4)
      REQUIRE(omega == Approx((3.1 - 2.0) * (std::sin(1.1) - std::sin(0.2))).epsilon(1e-14));
    CHECK(rules.counts().face_cone == int(n.size()) - 2);
    CHECK(rules.counts().straight + rules.counts().split == 0);
    CHECK(rules.validity().valid());
    CHECK(rules.validity().min_ratio > 0.5);
    std::ostringstream table;
    std::vector<double> vol_err, area_err;
    for (int q = 2; q <= 24; q += 2) {
      vol_err.push_back(rel(total_volume(rules, q), omega / 3));
      area_err.push_back(rel(total_area(rules, q), omega));
      table << "q=" << q << " volume " << vol_err.back() << " area " << area_err.back() << "\n";
    }
    INFO(table.str());
    CHECK(vol_err.back() <= 1e-13);
    CHECK(area_err.back() <= 1e-13);
    for (std::size_t i = 0; i + 2 < vol_err.size(); ++i)
      if (vol_err[i] > 1e-11) CHECK(vol_err[i + 2] < 1e-2 * vol_err[i]);
    // The straight tets are far off: the test sees the curvature.
    double straight = 0;
    for (const auto& t : b.mesh.tets) straight += b.det(t) / 6;
    CHECK(rel(straight, omega / 3) > 1e-3);
    // Boundary-face normals are the exact outward ones: x itself on the unit sphere.
    for (int f = 0; f < rules.num_boundary_faces(); ++f) {
      const FaceRule fr = rules.boundary_face_rule(f, 10);
      for (std::size_t i = 0; i < fr.size(); ++i)
        CHECK((fr.normals[i] - fr.points[i]).norm() < 1e-14);
    }
  }
}

TEST_CASE("FaceCone tet on the cylinder's cap: a pcurve side along the rim, exact sector cone",
          "[quadrature][element]") {
  const cad::Model cyl = cad::load_model("builtin:cylinder");
  // Cap: face 1, z = 1, (u,v) = (x,y); rim: edge 0, its use 1 is the pcurve on face 1.
  REQUIRE(cyl.edge(0).uses[1].face == 1);
  const double t0 = 0.3, t1 = 1.4, apex_z = 0.3;
  MeshBuilder b(cyl);
  const auto& pc = *cyl.edge(0).uses[1].pcurve;
  const int c = b.on_face(1, Vec2(0, 0));
  const int p0 = b.on_edge(0, t0, pc.eval(t0)), p1 = b.on_edge(0, t1, pc.eval(t1));
  const int apex = b.node(Vec3(0.05, -0.02, apex_z));
  surface::BoundaryFace bf;
  bf.nodes = {c, p0, p1};  // counter-clockwise seen from +z: outward
  surface::CellSpec cell;
  cell.face = 1;
  cell.uv = {Vec2(0, 0), pc.eval(t0), pc.eval(t1)};
  cell.sides[1].kind = surface::SideKind::CadEdge;
  cell.sides[1].edge = 0;
  cell.sides[1].use = 1;
  cell.sides[1].t0 = t0;
  cell.sides[1].t1 = t1;
  bf.cells.push_back(cell);
  b.mesh.boundary.faces.push_back(bf);
  b.uv_edge(c, p0, 1);
  b.uv_edge(c, p1, 1);
  b.cad_edge(p0, p1, 0);
  b.tet(c, p0, p1, apex);
  const ElementRules rules(cyl, b.mesh);
  CHECK(rules.kind(0) == TetKind::FaceCone);
  CHECK(rules.curved_edge(p1, p0));
  CHECK_FALSE(rules.curved_edge(c, p0));  // a straight segment on the plane
  const double area = 0.25 * (t1 - t0) / 2, vol = area * (1 - apex_z) / 3;
  CHECK(rel(total_area(rules, 16), area) < 1e-13);
  CHECK(rel(total_volume(rules, 16), vol) < 1e-13);
  for (const auto& n : rules.boundary_face_rule(0, 6).normals)
    CHECK((n - Vec3(0, 0, 1)).norm() < 1e-15);

  // make_cell refuses a use that is not on the cell's face, and a missing use.
  surface::CellSpec wrong = cell;
  wrong.sides[1].use = 0;  // the use on the lateral face
  CHECK(kind_of_error([&] { make_cell(cyl, wrong); }) == ErrorKind::BadInput);
  wrong.sides[1].use = 5;
  CHECK(kind_of_error([&] { make_cell(cyl, wrong); }) == ErrorKind::BadInput);
  wrong = cell;
  wrong.face = 9;
  CHECK(kind_of_error([&] { make_cell(cyl, wrong); }) == ErrorKind::BadInput);
}

// ---- (c) Split tets --------------------------------------------------------------------------

TEST_CASE("Split tet with two boundary faces sharing a curved edge (the cylinder's rim)",
          "[quadrature][element]") {
  const cad::Model cyl = cad::load_model("builtin:cylinder");
  CylinderCorner corner;
  corner.ud = GENERATE(0.3, 0.55);  // d-a a ruling (straight), or a helix (curved)
  const bool detect = GENERATE(true, false);
  ElementRulesOptions options;
  options.detect_straight_edges = detect;
  options.vertex_cones = false;  // this case tests the Split machinery
  const MeshBuilder b = corner.build(cyl);
  const ElementRules rules(cyl, b.mesh, options);
  INFO("ud " << corner.ud << " detect straight edges " << detect);
  REQUIRE(rules.kind(0) == TetKind::Split);
  REQUIRE(rules.valid(0));
  CHECK(rules.validity().valid());
  CHECK(rules.validity().min_ratio > 0.05);
  CHECK(rules.cones(0).size() == 4);          // two boundary cells, two faces through c-d
  CHECK(rules.curved_edge(1, 0));             // the rim
  CHECK(rules.curved_edge(2, 0) == !detect);  // c-a on the cap
  int blended = 0;
  for (const auto& c : rules.cones(0)) blended += std::holds_alternative<BlendedTriangle>(c.base);
  CHECK(blended == (detect && corner.ud == corner.ta ? 1 : 2));
  const double exact = corner.volume(cyl);
  const double straight = b.det(b.mesh.tets[0]) / 6;
  REQUIRE(rel(straight, exact) > 1e-2);
  std::ostringstream table;
  std::vector<double> errs;
  for (int q = 2; q <= 24; q += 2) {
    errs.push_back(rel(total_volume(rules, q), exact));
    table << "q=" << q << " err " << errs.back() << "\n";
  }
  INFO(table.str());
  CHECK(errs.back() <= 1e-13);
  // Exponential convergence: every 8 orders gain a factor >= 1000 until round-off.
  for (std::size_t i = 0; i + 4 < errs.size(); ++i)
    if (errs[i] > 1e-11) CHECK(errs[i + 4] < 1e-3 * errs[i]);
  // Area: the cap sector piece plus the lateral triangle (0.5 x its (u,v) area).
  const Vec2 uc = corner.cap_c, p0 = 0.5 * Vec2(std::cos(corner.ta), std::sin(corner.ta)),
             p1 = 0.5 * Vec2(std::cos(corner.tb), std::sin(corner.tb));
  const double chord_tri =
      0.5 * std::abs((p0 - uc).x() * (p1 - uc).y() - (p0 - uc).y() * (p1 - uc).x());
  const double segment = 0.125 * ((corner.tb - corner.ta) - std::sin(corner.tb - corner.ta));
  const double lateral = 0.5 * 0.5 * (corner.tb - corner.ta) * (2 - corner.vd);
  CHECK(rel(total_area(rules, 20), chord_tri + segment + lateral) < 1e-13);
  for (double w : rules.element_rule(0, 8).weights) CHECK(w > 0);
}

TEST_CASE("Split tet with one curved edge (the cylinder's rim): volume against a 1D integral",
          "[quadrature][element]") {
  const cad::Model cyl = cad::load_model("builtin:cylinder");
  const bool swap_ids = GENERATE(false, true);  // the edge's curve then runs from t1 to t0
  const double ta = 0.2, tb = 1.3;
  MeshBuilder b(cyl);
  const int first = b.on_edge(0, swap_ids ? tb : ta, Vec2::Zero());
  const int second = b.on_edge(0, swap_ids ? ta : tb, Vec2::Zero());
  const int n0 = swap_ids ? second : first, n1 = swap_ids ? first : second;  // n0 at ta, n1 at tb
  const Vec3 x2(0.1, 0.05, 0.7), x3(0.12, 0.15, 0.45);
  const int n2 = b.node(x2), n3 = b.node(x3);
  b.cad_edge(n0, n1, 0);
  b.tet(n0, n1, n2, n3);
  ElementRulesOptions split_only;
  split_only.vertex_cones = false;
  const ElementRules rules(cyl, b.mesh, split_only);
  REQUIRE(rules.kind(0) == TetKind::Split);
  REQUIRE(rules.valid(0));
  const auto rim = [&](double s) {
    const double t = ta + s * (tb - ta);
    return cad::CurvePoint{Vec3(0.5 * std::cos(t), 0.5 * std::sin(t), 1),
                           (tb - ta) * Vec3(-0.5 * std::sin(t), 0.5 * std::cos(t), 0)};
  };
  // The formula needs (x0, x1, x2, x3) positive, with x0-x1 the curved edge.
  const bool positive = b.det({n0, n1, n2, n3}) > 0;
  const double exact = one_curved_edge_volume(rim, positive ? x2 : x3, positive ? x3 : x2);
  const double straight = b.det(b.mesh.tets[0]) / 6;
  REQUIRE(rel(straight, exact) > 1e-2);
  std::ostringstream table;
  double err = 1;
  for (int q = 2; q <= 20; q += 2) {
    err = rel(total_volume(rules, q), exact);
    table << "q=" << q << " err " << err << "\n";
  }
  INFO(table.str());
  CHECK(err <= 1e-13);
}

TEST_CASE("Split point search: a curved edge bowing past the centroid (torus inner equator)",
          "[quadrature][element]") {
  const cad::Model torus = cad::load_model("builtin:torus");
  const double d = 0.3, a = 0.05, c = 0.2;  // sagitta 0.6 (1 - cos d) = 0.027 < a
  const MeshBuilder b = torus_bowed_edge(torus, d, a, c);
  ElementRulesOptions centroid_only, split_only;
  centroid_only.accept_ratio = -1e300;
  centroid_only.vertex_cones = split_only.vertex_cones = false;
  const ElementRules at_centroid(torus, b.mesh, centroid_only), searched(torus, b.mesh, split_only);
  const Vec3 centroid = 0.25 * (b.x(0) + b.x(1) + b.x(2) + b.x(3));
  CHECK((*at_centroid.split_point(0) - centroid).norm() == 0);
  CHECK_FALSE(at_centroid.valid(0));  // the centroid lies outside the curved tet
  CHECK(at_centroid.validity().negative_cells > 0);
  REQUIRE(searched.valid(0));
  CHECK(searched.validity().valid());
  CHECK(searched.validity().min_ratio > 0.1);
  CHECK(searched.split_point(0)->x() < -0.6);  // beyond the arc's apex
  const auto& t = b.mesh.tets[0];
  // Vertices 0, 1 carry the curve (0 at u = pi - d); orient the formula's (x0, x1, x2, x3).
  const bool positive = b.det({0, 1, 2, 3}) > 0;
  const double exact =
      one_curved_edge_volume([&](double s) { return torus_equator(d, s); },
                             positive ? b.x(2) : b.x(3), positive ? b.x(3) : b.x(2));
  REQUIRE(exact < b.det(t) / 6);  // the bow is carved out of the straight tet
  std::ostringstream table;
  double err = 1;
  for (int q = 2; q <= 20; q += 2) {
    err = rel(total_volume(searched, q), exact);
    table << "q=" << q << " err " << err << "\n";
  }
  INFO(table.str());
  CHECK(err <= 1e-13);
  CHECK(kind_of_error([&] { at_centroid.element_rule(0, 4); }) == ErrorKind::MeshingFailure);
}

// ---- kinds, straight tets -------------------------------------------------------------------

TEST_CASE("tets touching only straight boundary edges are straight and cost a standard rule",
          "[quadrature][element]") {
  const cad::Model cyl = cad::load_model("builtin:cylinder");
  MeshBuilder b(cyl);
  // A ruling of the lateral face (u = 0.7, straight in 3D) and interior nodes.
  const int n0 = b.on_face(0, Vec2(0.7, 0.4)), n1 = b.on_face(0, Vec2(0.7, 1.3));
  const int n2 = b.node(Vec3(0.1, 0.1, -0.2)), n3 = b.node(Vec3(0.05, 0.3, 0.1));
  const int n4 = b.node(Vec3(-0.1, -0.1, 0.0));
  b.uv_edge(n0, n1, 0);
  b.tet(n0, n1, n2, n3);
  b.tet(n2, n3, n4, n0);  // fully interior
  ElementRulesOptions no_detect;
  no_detect.detect_straight_edges = false;
  no_detect.vertex_cones = false;
  const ElementRules detect(cyl, b.mesh), plain(cyl, b.mesh, no_detect);
  CHECK(detect.kind(0) == TetKind::Straight);
  CHECK(detect.kind(1) == TetKind::Straight);
  CHECK(detect.counts().straight == 2);
  CHECK(plain.kind(0) == TetKind::Split);
  CHECK(plain.kind(1) == TetKind::Straight);
  for (int q : {1, 4, 7}) {
    const double exact = b.det(b.mesh.tets[0]) / 6;
    CHECK(rel(sum(detect.element_rule(0, q).weights), exact) < 1e-14);
    CHECK(rel(sum(plain.element_rule(0, q).weights), exact) < 1e-13);
    for (int t = 0; t < 2; ++t) {
      const VolumeRule r = detect.element_rule(t, q);
      const auto& v = b.mesh.tets[t];
      CHECK(r.size() == tet_rule(q).size());
      CHECK(bitwise_equal(r, straight_tet_rule({b.x(v[0]), b.x(v[1]), b.x(v[2]), b.x(v[3])}, q)));
    }
  }
  CHECK(detect.validity().tets[1].min_ratio == 1);
  CHECK(detect.validity().cells == 2);
}

// ---- (d) validity ---------------------------------------------------------------------------

TEST_CASE("inverted configurations are reported and never given a rule", "[quadrature][element]") {
  SECTION("FaceCone whose apex sees the sphere from outside (no split point either)") {
    const cad::Model sphere = cad::load_model("builtin:sphere");
    MeshBuilder b(sphere);
    const int a = b.on_face(0, Vec2(0.4, -0.3)), bb = b.on_face(0, Vec2(1.0, -0.3)),
              c = b.on_face(0, Vec2(0.7, 0.3));
    // Outside the ball, just beyond corner a, but on the inner side of the flat triangle: the
    // tangent plane at a has p on its outer side.
    const Vec3 p = 1.02 * sphere.face(0).geometry->eval(Vec2(0.3, -0.35)).x;
    REQUIRE(p.dot(b.x(a)) > 1);
    const int n = b.node(p);
    b.uv_face(a, bb, c, 0);
    const Vec3 normal = (b.x(bb) - b.x(a)).cross(b.x(c) - b.x(a));
    REQUIRE(normal.dot(p - b.x(a)) < 0);
    REQUIRE(p.norm() > 1);
    b.tet(a, bb, c, n);
    const ElementRules rules(sphere, b.mesh);
    CHECK(rules.kind(0) == TetKind::FaceCone);
    CHECK_FALSE(rules.valid(0));
    const ElementValidity& v = rules.validity();
    CHECK_FALSE(v.valid());
    CHECK(v.invalid_tets == 1);
    CHECK(v.negative_cells == 1);
    CHECK(v.cells == 1);
    CHECK(v.min_ratio < 0);
    CHECK(v.tets[0].negative_points > 0);
    CHECK(v.tets[0].negative_points < v.tets[0].samples);
    CHECK(v.negative_surface_cells == 0);
    CHECK(kind_of_error([&] { rules.element_rule(0, 6); }) == ErrorKind::MeshingFailure);
    CHECK(kind_of_error([&] { total_volume(rules, 6); }) == ErrorKind::MeshingFailure);
  }
  SECTION("Split tet whose curved edge crosses the opposite edge") {
    const cad::Model torus = cad::load_model("builtin:torus");
    const MeshBuilder b = torus_bowed_edge(torus, 0.3, 0.02, 0.2);  // sagitta 0.027 > 0.02
    const ElementRules rules(torus, b.mesh);
    CHECK(rules.kind(0) == TetKind::Split);
    CHECK_FALSE(rules.valid(0));
    CHECK(rules.validity().negative_cells > 0);
    CHECK(rules.validity().min_ratio < 0);
    CHECK(kind_of_error([&] { rules.element_rule(0, 3); }) == ErrorKind::MeshingFailure);
  }
  SECTION("negatively oriented straight tet; boundary cell clockwise in (u,v)") {
    const cad::Model sphere = cad::load_model("builtin:sphere");
    MeshBuilder b(sphere);
    const int n0 = b.node(Vec3(0, 0, 0)), n1 = b.node(Vec3(0.3, 0, 0)),
              n2 = b.node(Vec3(0, 0.3, 0)), n3 = b.node(Vec3(0, 0, 0.3));
    b.mesh.tets.push_back({n0, n2, n1, n3});  // det < 0
    // A separate boundary face, clockwise in (u,v): inverted on the outward sphere.
    const int a = b.on_face(0, Vec2(0.4, -0.3)), bb = b.on_face(0, Vec2(1.0, -0.3)),
              c = b.on_face(0, Vec2(0.7, 0.3));
    b.uv_face(a, c, bb, 0);
    const ElementRules rules(sphere, b.mesh);
    CHECK(rules.kind(0) == TetKind::Straight);
    CHECK_FALSE(rules.valid(0));
    CHECK(rules.validity().tets[0].min_ratio == -1);
    CHECK(rules.validity().negative_surface_cells == 1);
    CHECK(rules.validity().min_surface_ratio < 0);
    CHECK(kind_of_error([&] { rules.element_rule(0, 2); }) == ErrorKind::MeshingFailure);
  }
  SECTION("tet on the wrong side of its boundary face") {
    const cad::Model sphere = cad::load_model("builtin:sphere");
    MeshBuilder b(sphere);
    const int a = b.on_face(0, Vec2(0.4, -0.3)), bb = b.on_face(0, Vec2(1.0, -0.3)),
              c = b.on_face(0, Vec2(0.7, 0.3));
    b.uv_face(a, bb, c, 0);
    const int p = b.node(1.5 * (b.x(a) + b.x(bb) + b.x(c)) / 3);  // outside the ball
    b.tet(a, bb, c, p);
    const ElementRules rules(sphere, b.mesh);
    CHECK(rules.kind(0) == TetKind::FaceCone);
    CHECK_FALSE(rules.valid(0));
    CHECK(rules.validity().tets[0].min_ratio <= -1);
    CHECK(rules.validity().invalid_tets == 1);
    CHECK(kind_of_error([&] { rules.element_rule(0, 2); }) == ErrorKind::MeshingFailure);
    // A Split tet whose boundary face's node order disagrees with the tet (its cells alone would
    // give valid cones).
    const cad::Model cyl = cad::load_model("builtin:cylinder");
    MeshBuilder corner = CylinderCorner().build(cyl);
    REQUIRE(ElementRules(cyl, corner.mesh).valid(0));
    std::swap(corner.mesh.boundary.faces[0].nodes[1], corner.mesh.boundary.faces[0].nodes[2]);
    const ElementRules flipped(cyl, corner.mesh);
    CHECK(flipped.kind(0) == TetKind::Split);
    CHECK_FALSE(flipped.valid(0));
    CHECK(flipped.validity().tets[0].min_ratio <= -1);
  }
  SECTION("edge curves that miss their nodes, or bad indices, are bad input") {
    const cad::Model cyl = cad::load_model("builtin:cylinder");
    const CylinderCorner corner;
    MeshBuilder b = corner.build(cyl);
    REQUIRE(ElementRules(cyl, b.mesh).valid(0));
    auto& e = b.mesh.boundary.edges.at({0, 1});  // the rim
    std::swap(e.t0, e.t1);                       // runs from the larger id
    CHECK(kind_of_error([&] { ElementRules(cyl, b.mesh); }) == ErrorKind::BadInput);
    std::swap(e.t0, e.t1);
    b.mesh.tets[0][3] = 17;
    CHECK(kind_of_error([&] { ElementRules(cyl, b.mesh); }) == ErrorKind::BadInput);
  }
}

// ---- (e) determinism ------------------------------------------------------------------------

TEST_CASE("element rules are deterministic: rebuilt, cached and concurrent rules agree bitwise",
          "[quadrature][element]") {
  const cad::Model sphere = cad::load_model("builtin:sphere");
  const cad::Model torus = cad::load_model("builtin:torus");
  const cad::Model cyl = cad::load_model("builtin:cylinder");
  MeshBuilder s(sphere);  // two FaceCone tets
  const int o = s.node(Vec3::Zero());
  const int n0 = s.on_face(0, Vec2(2.0, 0.2)), n1 = s.on_face(0, Vec2(3.1, 0.2)),
            n2 = s.on_face(0, Vec2(3.1, 1.1)), n3 = s.on_face(0, Vec2(2.0, 1.1));
  s.uv_face(n0, n1, n2, 0);
  s.uv_face(n0, n2, n3, 0);
  s.tet(o, n0, n1, n2);
  s.tet(o, n0, n2, n3);
  const MeshBuilder t = torus_bowed_edge(torus, 0.3, 0.05, 0.2), c = CylinderCorner().build(cyl);
  const std::vector<std::pair<const cad::Model*, const volume::VolumeMesh*>> cases = {
      {&sphere, &s.mesh}, {&torus, &t.mesh}, {&cyl, &c.mesh}};
  for (const auto& [model, mesh] : cases) {
    const ElementRules r1(*model, *mesh), r2(*model, *mesh);
    REQUIRE(r1.validity().valid());
    for (int q : {3, 8}) {
      // Concurrent first requests on a fresh object.
      std::vector<VolumeRule> concurrent(mesh->tets.size());
      std::vector<std::thread> threads;
      for (std::size_t i = 0; i < mesh->tets.size(); ++i)
        threads.emplace_back([&, i] { concurrent[i] = r2.element_rule(int(i), q); });
      for (auto& th : threads) th.join();
      for (int i = 0; i < r1.num_tets(); ++i) {
        const VolumeRule a = r1.element_rule(i, q), cached = r1.element_rule(i, q);
        CHECK(a.size() > 0);
        CHECK(bitwise_equal(a, cached));
        CHECK(bitwise_equal(a, r1.compute_element_rule(i, q)));
        CHECK(bitwise_equal(a, concurrent[i]));
        CHECK(r1.split_point(i).has_value() == (r1.kind(i) == TetKind::Split));
        if (r1.split_point(i))
          CHECK(std::memcmp(r1.split_point(i)->data(), r2.split_point(i)->data(), sizeof(Vec3)) ==
                0);
      }
      for (int f = 0; f < r1.num_boundary_faces(); ++f) {
        const FaceRule a = r1.boundary_face_rule(f, q), b = r2.boundary_face_rule(f, q);
        REQUIRE(a.size() == b.size());
        CHECK(std::memcmp(a.points.data(), b.points.data(), a.size() * sizeof(Vec3)) == 0);
        CHECK(std::memcmp(a.weights.data(), b.weights.data(), a.size() * sizeof(double)) == 0);
        CHECK(std::memcmp(a.normals.data(), b.normals.data(), a.size() * sizeof(Vec3)) == 0);
      }
    }
  }
}

TEST_CASE("vertex cones take the cylinder's rim tets and agree with the Split volume",
          "[quadrature][element][regression]") {
  // Caught: tets at a sharp CAD edge (a planar cap and a curved side) that no interior point
  // can see, so the Split failed on cone.brep's rim; the cone from the cap vertex is exact.
  const cad::Model cyl = cad::load_model("builtin:cylinder");
  CylinderCorner corner;
  corner.ud = GENERATE(0.3, 0.55);
  const MeshBuilder b = corner.build(cyl);
  ElementRulesOptions split_only;
  split_only.vertex_cones = false;
  const ElementRules vertex(cyl, b.mesh), split(cyl, b.mesh, split_only);
  INFO("ud " << corner.ud);
  REQUIRE(vertex.valid(0));
  CHECK(vertex.kind(0) == TetKind::FaceCone);
  CHECK(split.kind(0) == TetKind::Split);
  for (int q : {8, 12})
    CHECK(rel(sum(vertex.element_rule(0, q).weights), sum(split.element_rule(0, q).weights)) <
          1e-12);
}
