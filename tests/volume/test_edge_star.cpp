// mesh/volume: the star of an edge's shell (edge_star, replace_tets) on the Kuhn cube, whose six
// tets share the diagonal (0, 7): what the star repair of quadrature/refine builds on.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>

#include "mesh/volume/conformity.hpp"
#include "mesh/volume/plc_check.hpp"
#include "mesh/volume/volume_mesh.hpp"
#include "tests/support/errors.hpp"

using namespace nefem;

namespace {

double signed_volume(const std::vector<Vec3>& x, const std::array<int, 4>& t) {
  return (x[t[1]] - x[t[0]]).dot((x[t[2]] - x[t[0]]).cross(x[t[3]] - x[t[0]])) / 6;
}

// The unit cube as its six Kuhn tets (0, e_i, e_i + e_j, 7), node k at (k & 1, k & 2, k & 4)
// scaled to 0/1, positively oriented; the boundary faces are the triangles used once, outward.
volume::VolumeMesh kuhn_cube() {
  volume::VolumeMesh m;
  for (int k = 0; k < 8; ++k) m.boundary.nodes.emplace_back(k & 1, (k >> 1) & 1, (k >> 2) & 1);
  m.boundary.classes.resize(8);
  std::array<int, 3> axes{0, 1, 2};
  do {
    std::array<int, 4> t{0, 1 << axes[0], (1 << axes[0]) + (1 << axes[1]), 7};
    if (signed_volume(m.boundary.nodes, t) < 0) std::swap(t[2], t[3]);
    m.tets.push_back(t);
  } while (std::next_permutation(axes.begin(), axes.end()));
  std::map<std::array<int, 3>, std::pair<int, std::array<int, 3>>> used;
  for (const auto& t : m.tets)
    for (const auto& f : {std::array<int, 3>{t[1], t[2], t[3]},
                          {t[0], t[3], t[2]},
                          {t[0], t[1], t[3]},
                          {t[0], t[2], t[1]}}) {
      auto key = f;
      std::sort(key.begin(), key.end());
      auto& [count, oriented] = used[key];
      ++count;
      oriented = f;
    }
  for (const auto& [key, use] : used)
    if (use.first == 1) m.boundary.faces.push_back({use.second, {}});
  return m;
}

double total_volume(const volume::VolumeMesh& m) {
  double v = 0;
  for (const auto& t : m.tets) v += signed_volume(m.boundary.nodes, t);
  return v;
}

bool all_positive(const volume::VolumeMesh& m) {
  const auto& x = m.boundary.nodes;
  return std::all_of(m.tets.begin(), m.tets.end(), [&](const auto& t) {
    return volume::orientation(x[t[0]], x[t[1]], x[t[2]], x[t[3]]) > 0;
  });
}

}  // namespace

TEST_CASE("edge star: the interior diagonal's shell is every tet, its star tiles the cube",
          "[volume][star]") {
  volume::VolumeMesh m = kuhn_cube();
  REQUIRE(m.tets.size() == 6);
  REQUIRE(m.boundary.faces.size() == 12);
  REQUIRE(volume::check_conformity(m).conforming());
  const auto star = volume::edge_star(m, 7, 0);
  REQUIRE(star);
  CHECK(star->shell == std::vector<int>{0, 1, 2, 3, 4, 5});
  CHECK(star->faces.empty());
  REQUIRE(star->tets.size() == 12);  // two per shell tet: the faces away from the edge
  const std::vector<int> ids =
      volume::replace_tets(m, star->shell, star->tets, {Vec3(0.5, 0.5, 0.5)});
  CHECK(ids.size() == 12);
  CHECK(ids.front() == 0);
  CHECK(ids.back() == 11);
  REQUIRE(m.boundary.nodes.size() == 9);
  CHECK(m.boundary.classes.size() == 9);
  CHECK(all_positive(m));
  CHECK(std::abs(total_volume(m) - 1) < 1e-15);
  const auto c = volume::check_conformity(m);
  INFO(c.first_problem);
  CHECK(c.conforming());
  for (const auto& t : m.tets)  // the diagonal is gone: no tet holds both ends
    CHECK(!(std::count(t.begin(), t.end(), 0) && std::count(t.begin(), t.end(), 7)));
}

TEST_CASE("edge star: a boundary edge keeps its two boundary faces, each in one star tet",
          "[volume][star]") {
  volume::VolumeMesh m = kuhn_cube();
  const auto star = volume::edge_star(m, 0, 1);
  REQUIRE(star);
  REQUIRE(star->shell.size() == 2);  // (0, 1, 3, 7) and (0, 1, 5, 7)
  REQUIRE(star->faces.size() == 2);  // on z = 0 and on y = 0
  REQUIRE(star->face_tets.size() == 2);
  CHECK(star->tets.size() == 6);
  for (int f : star->faces) {
    const auto& v = m.boundary.faces[f].nodes;
    CHECK(std::count(v.begin(), v.end(), 0) == 1);
    CHECK(std::count(v.begin(), v.end(), 1) == 1);
  }
  // A point inside the shell (between the two tets' centroids) sees every face of the cavity.
  Vec3 p = Vec3::Zero();
  for (int t : star->shell)
    for (int v : m.tets[t]) p += m.boundary.nodes[v] / 8.0;
  volume::replace_tets(m, star->shell, star->tets, {p});
  CHECK(all_positive(m));
  CHECK(std::abs(total_volume(m) - 1) < 1e-15);
  CHECK(volume::check_conformity(m).conforming());
  int holding = 0;  // the edge is held by the tets over its two boundary faces only
  for (const auto& t : m.tets)
    holding += std::count(t.begin(), t.end(), 0) && std::count(t.begin(), t.end(), 1);
  CHECK(holding == 2);
}

TEST_CASE("edge star: a shell that is not closed around its edge has no star", "[volume][star]") {
  volume::VolumeMesh m = kuhn_cube();
  // Without (0, 1, 5, 7), the face (0, 1, 7) is in one tet of the shell and is no boundary face.
  m.tets.erase(std::find_if(m.tets.begin(), m.tets.end(), [](const auto& t) {
    return std::count(t.begin(), t.end(), 1) && std::count(t.begin(), t.end(), 5);
  }));
  CHECK(!volume::edge_star(m, 0, 1));
  CHECK(!volume::edge_star(m, 1, 6));  // no tet holds (1, 6)
  CHECK_THROWS_AS(volume::edge_star(m, 0, 8), Error);
  // A placeholder beyond the new points is bad input.
  const auto star = volume::edge_star(kuhn_cube(), 7, 0);
  REQUIRE(star);
  volume::VolumeMesh n = kuhn_cube();
  std::vector<std::array<int, 4>> tets = star->tets;
  tets[0][0] = -2;
  CHECK_THROWS_AS(volume::replace_tets(n, star->shell, tets, {Vec3(0.5, 0.5, 0.5)}), Error);
  CHECK(n.tets == kuhn_cube().tets);  // nothing changed
  CHECK(n.boundary.nodes.size() == 8);
}

// The bipyramid over a regular k-gon in z = 0, cut into k tets round its axis (k, k + 1).
volume::VolumeMesh bipyramid(int k) {
  volume::VolumeMesh m;
  for (int i = 0; i < k; ++i) {
    const double a = 2 * 3.14159265358979 * i / k;
    m.boundary.nodes.emplace_back(std::cos(a), std::sin(a), 0);
  }
  m.boundary.nodes.emplace_back(0, 0, 1);
  m.boundary.nodes.emplace_back(0, 0, -1);
  m.boundary.classes.resize(m.boundary.nodes.size());
  for (int i = 0; i < k; ++i) {
    std::array<int, 4> t{i, (i + 1) % k, k, k + 1};
    if (signed_volume(m.boundary.nodes, t) < 0) std::swap(t[0], t[1]);
    m.tets.push_back(t);
  }
  return m;
}

TEST_CASE("edge removal: a hexagonal bipyramid's axis goes, its link triangulated (6 -> 8 tets)",
          "[volume][star]") {
  volume::VolumeMesh m = bipyramid(6);
  const double before = total_volume(m);
  const auto r = volume::edge_removal(m, 6, 7);
  REQUIRE(r);
  CHECK(r->shell.size() == 6);
  REQUIRE(r->tets.size() == 8);  // 2 (k - 2), k = 6
  CHECK(r->quality > 0);
  volume::replace_tets(m, r->shell, r->tets, {});
  CHECK(volume::remove_dead_tets(m) == std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7});
  CHECK(all_positive(m));
  CHECK(std::abs(total_volume(m) - before) < 1e-14);
  for (const auto& t : m.tets)
    CHECK(!(std::count(t.begin(), t.end(), 6) && std::count(t.begin(), t.end(), 7)));
  // Longer links than asked are left alone.
  CHECK(!volume::edge_removal(bipyramid(6), 6, 7, 5));
  // The Kuhn cube's diagonal has a skew hexagon for its link, and every triangulation of it has an
  // ear on a cube face through 0 or 7: no removal. A boundary edge, or an edge no tet holds,
  // has none either.
  CHECK(!volume::edge_removal(kuhn_cube(), 0, 7));
  CHECK(!volume::edge_removal(kuhn_cube(), 0, 1));
  CHECK(!volume::edge_removal(kuhn_cube(), 1, 6));
}

TEST_CASE("edge removal: three tets round an edge become two (the 3-2 flip), ids compacted",
          "[volume][star]") {
  // The bipyramid over a triangle, cut into three tets round its axis (c, d) = (3, 4), and a
  // fourth tet elsewhere that keeps its place.
  volume::VolumeMesh m;
  m.boundary.nodes = {Vec3(1, 0, 0), Vec3(-0.5, 0.8, 0), Vec3(-0.5, -0.8, 0),
                      Vec3(0, 0, 1), Vec3(0, 0, -1),     Vec3(5, 0, 0),
                      Vec3(6, 0, 0), Vec3(5, 1, 0),      Vec3(5, 0, 1)};
  m.boundary.classes.resize(m.boundary.nodes.size());
  m.tets = {{5, 6, 7, 8}};
  for (int i = 0; i < 3; ++i) {
    std::array<int, 4> t{i, (i + 1) % 3, 3, 4};
    if (signed_volume(m.boundary.nodes, t) < 0) std::swap(t[0], t[1]);
    m.tets.push_back(t);
  }
  const double before = total_volume(m);
  const auto r = volume::edge_removal(m, 3, 4);
  REQUIRE(r);
  CHECK(r->shell == std::vector<int>{1, 2, 3});
  REQUIRE(r->tets.size() == 2);
  const auto ids = volume::replace_tets(m, r->shell, r->tets, {});
  CHECK(ids == std::vector<int>{1, 2});
  CHECK(m.tets[3] == volume::kDeadTet);
  CHECK(volume::remove_dead_tets(m) == std::vector<int>{0, 1, 2, -1});
  REQUIRE(m.tets.size() == 3);
  CHECK(m.tets[0] == std::array<int, 4>{5, 6, 7, 8});
  CHECK(all_positive(m));
  CHECK(std::abs(total_volume(m) - before) < 1e-15);
  // Flattened below the triangle's plane, the axis's ends are on one side: no removal.
  m = volume::VolumeMesh{};
  m.boundary.nodes = {Vec3(1, 0, 0), Vec3(-0.5, 0.8, 0), Vec3(-0.5, -0.8, 0), Vec3(0, 0, 1),
                      Vec3(0.9, 0, 0.5)};
  m.boundary.classes.resize(5);
  for (int i = 0; i < 3; ++i) {
    std::array<int, 4> t{i, (i + 1) % 3, 3, 4};
    if (signed_volume(m.boundary.nodes, t) < 0) std::swap(t[0], t[1]);
    m.tets.push_back(t);
  }
  CHECK(!volume::edge_removal(m, 3, 4));
}

TEST_CASE("face flip: two tets on a triangle become three round the segment through it (2-3)",
          "[volume][star]") {
  // The bipyramid over the triangle (0, 1, 2) with apexes 3 above and 4 below: the two tets on the
  // triangle, then a fourth node's tet elsewhere that keeps its place.
  volume::VolumeMesh m;
  m.boundary.nodes = {Vec3(1, 0, 0),   Vec3(-0.5, 0.8, 0),  Vec3(-0.5, -0.8, 0),
                      Vec3(0.1, 0, 1), Vec3(-0.1, 0.1, -1), Vec3(5, 0, 0),
                      Vec3(6, 0, 0),   Vec3(5, 1, 0),       Vec3(5, 0, 1)};
  m.boundary.classes.resize(m.boundary.nodes.size());
  m.tets = {{5, 6, 7, 8}};
  for (int apex : {3, 4}) {
    std::array<int, 4> t{0, 1, 2, apex};
    if (signed_volume(m.boundary.nodes, t) < 0) std::swap(t[0], t[1]);
    m.tets.push_back(t);
  }
  const double before = total_volume(m);
  // Tet 1's vertex opposite the shared face is the apex 3.
  const int opposite = int(std::find(m.tets[1].begin(), m.tets[1].end(), 3) - m.tets[1].begin());
  const auto r = volume::face_flip(m, 1, opposite);
  REQUIRE(r);
  CHECK(r->shell == std::vector<int>{1, 2});
  REQUIRE(r->tets.size() == 3);
  for (const auto& t : r->tets) {  // each holds the new edge (3, 4) and one side of the triangle
    CHECK(std::count(t.begin(), t.end(), 3) == 1);
    CHECK(std::count(t.begin(), t.end(), 4) == 1);
  }
  volume::replace_tets(m, r->shell, r->tets, {});
  REQUIRE(m.tets.size() == 4);
  CHECK(all_positive(m));
  CHECK(std::abs(total_volume(m) - before) < 1e-15);
  // The face of a tet with no neighbour there (a boundary face) has no flip.
  const int far = int(std::find(m.tets[0].begin(), m.tets[0].end(), 8) - m.tets[0].begin());
  CHECK(!volume::face_flip(m, 0, far));
  CHECK_THROWS(volume::face_flip(m, 0, 4));
  // Apexes whose segment misses the triangle: no flip.
  m = volume::VolumeMesh{};
  m.boundary.nodes = {Vec3(1, 0, 0), Vec3(-0.5, 0.8, 0), Vec3(-0.5, -0.8, 0), Vec3(3, 0, 1),
                      Vec3(3, 0.1, -1)};
  m.boundary.classes.resize(5);
  for (int apex : {3, 4}) {
    std::array<int, 4> t{0, 1, 2, apex};
    if (signed_volume(m.boundary.nodes, t) < 0) std::swap(t[0], t[1]);
    m.tets.push_back(t);
  }
  const int o = int(std::find(m.tets[0].begin(), m.tets[0].end(), 3) - m.tets[0].begin());
  CHECK(!volume::face_flip(m, 0, o));
}
