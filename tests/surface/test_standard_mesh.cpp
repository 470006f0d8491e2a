// mesh/surface: the Gmsh standard mesh, classified on the B-rep, and its boundary cells.
#include <catch2/catch.hpp>

#include <map>
#include <set>

#include "core/error.hpp"
#include "mesh/surface/standard_mesh.hpp"
#include "tests/support/cad_files.hpp"

using namespace nefem;

namespace {

struct Case {
  std::string model;
  double size;
};

cad::Model load(const std::string& spec) {
  return cad::load_model(spec.rfind("builtin:", 0) == 0 ? spec : test::cad_path(spec));
}

const std::vector<Case>& cases() {
  static const std::vector<Case> c = {{"builtin:sphere", 0.5},       {"builtin:torus", 0.4},
                                      {"builtin:cylinder", 0.5},     {"cone.brep", 100},
                                      {"sphere_bspline.brep", 4},    {"torus.brep", 100},
                                      {"builtin:plate-cylinders", 0.3}, {"plate_six_holes.stp", 25}};
  return c;
}

}  // namespace

TEST_CASE("standard mesh: nodes lie on their B-rep entities", "[surface][gmsh]") {
  const Case c = GENERATE(from_range(cases()));
  INFO(c.model << " size " << c.size);
  const cad::Model m = load(c.model);
  const auto sm = surface::gmsh_mesh(m, surface::Spacing(c.size));
  const double L = m.tolerances().size;
  int on_face = 0, on_edge = 0, on_vertex = 0;
  for (std::size_t n = 0; n < sm.boundary.nodes.size(); ++n) {
    const auto& cl = sm.boundary.classes[n];
    const Vec3& x = sm.boundary.nodes[n];
    switch (cl.on) {
      case surface::NodeOn::Face:
        CHECK((m.face(cl.entity).geometry->eval(cl.uv).x - x).norm() <= 1e-12 * L);
        CHECK(m.face(cl.entity).geometry->contains(cl.uv));
        ++on_face;
        break;
      case surface::NodeOn::Edge:
        CHECK((m.edge(cl.entity).geometry->eval(cl.t).x - x).norm() <= 1e-12 * L);
        ++on_edge;
        break;
      case surface::NodeOn::Vertex:
        CHECK((m.vertex(cl.entity).x - x).norm() == 0);
        ++on_vertex;
        break;
      case surface::NodeOn::Volume: break;
    }
  }
  CHECK(on_face > 0);
  CHECK(on_edge > 0);
  CHECK(on_vertex > 0);
  CHECK(!sm.tets.empty());
}

TEST_CASE("standard mesh: the boundary is closed, conforming and outward", "[surface][gmsh]") {
  const Case c = GENERATE(from_range(cases()));
  INFO(c.model << " size " << c.size);
  const cad::Model m = load(c.model);
  const auto sm = surface::gmsh_mesh(m, surface::Spacing(c.size));
  const auto& b = sm.boundary;
  // Every boundary mesh edge is shared by exactly two faces, traversed in opposite directions.
  std::map<std::pair<int, int>, int> directed;
  std::set<int> faces_hit;
  for (const auto& f : b.faces) {
    for (int k = 0; k < 3; ++k) ++directed[{f.nodes[k], f.nodes[(k + 1) % 3]}];
    for (const auto& cell : f.cells) faces_hit.insert(cell.face);
  }
  for (const auto& [e, n] : directed) {
    INFO("edge " << e.first << "-" << e.second);
    CHECK(n == 1);
    CHECK(directed.count({e.second, e.first}) == 1);
  }
  CHECK(b.edges.size() * 2 == directed.size());
  CHECK(static_cast<int>(faces_hit.size()) == m.num_faces());  // every CAD face is covered
  // Cells are positively oriented in sigma * (u,v); straight normals point outward.
  for (const auto& f : b.faces) {
    for (const auto& cell : f.cells) {
      const auto& g = *m.face(cell.face).geometry;
      const double sigma = g.reversed() ? -1 : 1;
      const Vec2 a = cell.uv[1] - cell.uv[0], d = cell.uv[2] - cell.uv[0];
      CHECK(sigma * (a.x() * d.y() - a.y() * d.x()) > 0);
    }
    const Vec3 x0 = b.nodes[f.nodes[0]], x1 = b.nodes[f.nodes[1]], x2 = b.nodes[f.nodes[2]];
    const Vec3 n = (x1 - x0).cross(x2 - x0).normalized();
    const auto& cell = f.cells.front();
    const Vec2 uvc = (cell.uv[0] + cell.uv[1] + cell.uv[2]) / 3.0;
    CHECK(n.dot(m.face(cell.face).geometry->normal(uvc)) > 0.5);
  }
}

TEST_CASE("standard mesh: cell corners are the (u,v) of their nodes", "[surface][gmsh]") {
  const Case c = GENERATE(from_range(cases()));
  INFO(c.model);
  const cad::Model m = load(c.model);
  const auto sm = surface::gmsh_mesh(m, surface::Spacing(c.size));
  const double L = m.tolerances().size;
  int poles = 0;
  for (const auto& f : sm.boundary.faces) {
    if (f.cells.size() > 1) ++poles;
    // The first cell's corners 1 and 2 are nodes 1 and 2 (corner 0 may be a pole's iso-line
    // point, which maps to the pole node all the same).
    const auto& cell = f.cells.front();
    const auto& g = *m.face(cell.face).geometry;
    // Corners on a CAD edge follow its pcurve, which misses C(t) by the CAD gap.
    const double tol = std::max(1e-9 * L, 1.01 * m.max_edge_gap());
    for (int k = 0; k < 3; ++k) CHECK((g.eval(cell.uv[k]).x - sm.boundary.nodes[f.nodes[k]]).norm() <= tol);
  }
  if (c.model == "builtin:sphere" || c.model == "cone.brep") CHECK(poles > 0);
}

TEST_CASE("standard mesh: the same input gives the same mesh", "[surface][gmsh][determinism]") {
  const cad::Model m = cad::load_model("builtin:plate-cylinders");
  const auto a = surface::gmsh_mesh(m, surface::Spacing(0.3));
  const auto b = surface::gmsh_mesh(m, surface::Spacing(0.3));
  REQUIRE(a.boundary.nodes.size() == b.boundary.nodes.size());
  for (std::size_t i = 0; i < a.boundary.nodes.size(); ++i) CHECK(a.boundary.nodes[i] == b.boundary.nodes[i]);
  CHECK(a.tets == b.tets);
  REQUIRE(a.boundary.faces.size() == b.boundary.faces.size());
  for (std::size_t i = 0; i < a.boundary.faces.size(); ++i) CHECK(a.boundary.faces[i].nodes == b.boundary.faces[i].nodes);
}

TEST_CASE("spacing: sources and growth", "[surface][spacing]") {
  surface::Spacing h(1.0);
  h.add(surface::PointSource{Vec3(0, 0, 0), 0.1, 0.5, 3.0});
  CHECK(h(Vec3(0.2, 0, 0)) == Approx(0.1));
  CHECK(h(Vec3(1.0, 0, 0)) == Approx(0.1 * (1 + 2.0 * 0.5 / 0.5)));  // one radius out: x ratio
  CHECK(h(Vec3(100, 0, 0)) == Approx(1.0));
  h.add(surface::LineSource{Vec3(0, 5, 0), Vec3(10, 5, 0), 0.2, 1.0, 2.0});
  CHECK(h(Vec3(7, 5.5, 0)) == Approx(0.2));
  CHECK(h.min_size() == Approx(0.1));
  CHECK_THROWS_AS(surface::Spacing(0.0), Error);
  CHECK_THROWS_AS(surface::Spacing(-1.0), Error);
}

TEST_CASE("Gmsh entity map: a narrow face whose coarse triangles all have centroids outside it",
          "[surface][gmsh]") {
  // crank_arm.brep at 21.8 (the sweep's D/8): a thin ring meshed by 8 triangles whose chords
  // cross its hole, so no centroid lies inside the face; the map failed ("entity (2, 38) matches
  // no face"). Each CAD face must now be matched once and every node classified on it.
  const cad::Model m = cad::load_model(test::cad_path("crank_arm.brep"));
  surface::GmshOptions opt;
  opt.dim = 2;
  const auto raw = surface::gmsh_mesh_raw(m, surface::Spacing(21.8), opt);
  std::set<int> faces;
  for (const auto& t : raw.triangles) faces.insert(t.face);
  CHECK(static_cast<int>(faces.size()) == m.num_faces());
  const double L = m.tolerances().size;
  for (std::size_t i = 0; i < raw.nodes.size(); ++i)
    if (raw.classes[i].on == surface::NodeOn::Face)
      CHECK((m.face(raw.classes[i].entity).geometry->eval(raw.classes[i].uv).x - raw.nodes[i])
                .norm() <= 1e-7 * L);
}
