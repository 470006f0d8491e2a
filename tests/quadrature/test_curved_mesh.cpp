// Tests of quadrature/curved_mesh and volume::split_interior_edge: a standard Gmsh mesh made
// valid for exact-geometry quadrature by splitting the interior edges of its invalid tets.
// References: straight volumes (the split must keep them), and the cone's closed form
// pi r^2 h / 3 and its area pi r (r + sqrt(r^2 + h^2)) (tests/data/cad/README.md).
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "core/error.hpp"
#include "mesh/cad/model.hpp"
#include "mesh/volume/volume_mesh.hpp"
#include "quadrature/curved_mesh.hpp"
#include "tests/support/errors.hpp"

using namespace nefem;
using namespace nefem::quad;

namespace {

const double kPi = std::acos(-1.0);

double straight_volume(const volume::VolumeMesh& m, int t) {
  const auto& x = m.boundary.nodes;
  const auto& v = m.tets[t];
  return (x[v[1]] - x[v[0]]).dot((x[v[2]] - x[v[0]]).cross(x[v[3]] - x[v[0]])) / 6;
}

}  // namespace

TEST_CASE("split_interior_edge halves every tet around the edge and keeps the boundary",
          "[quadrature][curved_mesh]") {
  // An octahedron: four tets around its axis (0,1); its eight faces are the boundary.
  volume::VolumeMesh m;
  m.boundary.nodes = {{0, 0, -1}, {0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
  m.boundary.classes.resize(6);
  for (int i = 0; i < 4; ++i) {
    const int a = 2 + i, b = 2 + (i + 1) % 4;
    m.tets.push_back({0, 1, a, b});
    if (straight_volume(m, i) < 0) std::swap(m.tets.back()[2], m.tets.back()[3]);
    m.boundary.faces.push_back({{0, b, a}, {}});
    m.boundary.faces.push_back({{1, a, b}, {}});
  }
  const auto faces = m.boundary.faces;
  double before = 0;
  for (int t = 0; t < 4; ++t) before += straight_volume(m, t);
  REQUIRE(before == Approx(4.0 / 3).epsilon(1e-15));

  CHECK_FALSE(volume::is_boundary_edge(m, 0, 1));
  CHECK(volume::is_boundary_edge(m, 0, 2));
  const int mid = volume::split_interior_edge(m, 0, 1);
  REQUIRE(mid == 6);
  CHECK(m.boundary.nodes[mid].isApprox(Vec3(0, 0, 0)));
  CHECK(m.boundary.classes[mid].on == surface::NodeOn::Volume);
  REQUIRE(m.tets.size() == 8);
  double after = 0;
  for (int t = 0; t < 8; ++t) {
    const double v = straight_volume(m, t);
    CHECK(v == Approx(1.0 / 6).epsilon(1e-14));  // each half of a 1/3 tet, positively oriented
    after += v;
    int ends = 0;
    for (int x : m.tets[t]) ends += x == 0 || x == 1;
    CHECK(ends == 1);  // no tet keeps the split edge
  }
  CHECK(after == Approx(before).epsilon(1e-15));
  CHECK(m.boundary.faces.size() == faces.size());
  for (std::size_t f = 0; f < faces.size(); ++f) CHECK(m.boundary.faces[f].nodes == faces[f].nodes);

  CHECK(volume::split_interior_edge(m, 0, 1) == -1);  // no tet holds it any more
  CHECK(test::kind_of_error([&] { volume::split_interior_edge(m, 0, 2); }) ==
        ErrorKind::BadInput);  // boundary edge
  CHECK(test::kind_of_error([&] { volume::split_interior_edge(m, 0, 99); }) == ErrorKind::BadInput);
}

TEST_CASE(
    "cone.brep: slivers near the apex are split, so every cell is positive and volume and area "
    "reach 1e-13",
    "[quadrature][curved_mesh][cad]") {
  // Near the apex (S_u = 0) the cone is self-similar: a ring of nodes at distance d from it has
  // about 2 pi d sin(alpha) / h of them, so at every spacing Gmsh leaves slivers with four nodes
  // on the curved face, star-shaped from no point. Before the interior edge splits, `nefem mesh`
  // refused the model at every size (exit 4 after three refinement passes).
  const cad::Model model = cad::load_model(std::string(NEFEM_CAD_DIR) + "/cone.brep");
  const double r = 100, height = 300;
  const double volume = kPi * r * r * height / 3, area = kPi * r * (r + std::hypot(r, height));
  REQUIRE(model.reference().volume == Approx(volume).epsilon(1e-12));

  surface::Spacing h(60);
  CurvedStandardMesh m = curved_standard_mesh(model, h, {}, 0, 0);  // Gmsh's mesh as it is
  REQUIRE(m.rules->validity().invalid_tets > 0);                    // what the splits are for
  const std::size_t tets = m.mesh->tets.size(), faces = m.mesh->boundary.faces.size();

  CHECK(split_invalid_tets(model, *m.mesh, m.rules, 4) > 0);
  const ElementValidity& v = m.rules->validity();
  REQUIRE(v.valid());
  CHECK(v.min_ratio > 0);
  CHECK(m.mesh->tets.size() > tets);
  CHECK(m.mesh->boundary.faces.size() == faces);
  CHECK(std::abs(total_volume(*m.rules, 16) - volume) <= 1e-13 * volume);
  CHECK(std::abs(total_area(*m.rules, 12) - area) <= 1e-13 * area);
  // Exponential convergence: order 4 is far from round-off, order 16 (volume) and 12 (area) at it.
  CHECK(std::abs(total_volume(*m.rules, 4) - volume) > 1e-10 * volume);
}
