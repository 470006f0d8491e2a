// mesh/surface: the NEFEM remesher. Traversing triangles, GS-points, exact tiling, Algorithm 1.
#include <catch2/catch.hpp>

#include <map>
#include <set>

#include "mesh/io/nefem_file.hpp"
#include "mesh/surface/remesh.hpp"
#include "mesh/surface/traverse.hpp"
#include "tests/support/cad_files.hpp"
#include "tests/support/remeshed.hpp"
#include "tests/support/surface_file.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/tiling.hpp"
#include "verification/verify.hpp"

using namespace nefem;

namespace {

using test::Remeshed;

Remeshed run(const std::string& spec, double size) {
  return test::remeshed(
      cad::load_model(spec.rfind("builtin:", 0) == 0 ? spec : test::cad_path(spec)), size);
}

const Remeshed& plate() {
  static const Remeshed r = run("builtin:plate-cylinders", 0.4);
  return r;
}

}  // namespace

TEST_CASE(
    "remesh plate-cylinders at 0.4: edges within [0.5, 1.6] h, traversing the 0.019 plate edges",
    "[surface][remesh]") {
  const Remeshed& r = plate();
  INFO("min " << r.report.min_normalized_edge << " max " << r.report.max_normalized_edge);
  for (const auto& b : r.report.blocked) INFO(b);
  CHECK(r.report.min_normalized_edge >= 0.5);
  CHECK(r.report.max_normalized_edge <= 1.6);
  CHECK(r.report.blocked.empty());
  CHECK(r.report.traversing > 0);
  CHECK(r.report.gs_points > 0);
  CHECK(r.nefem.faces.size() < r.standard.faces.size());
}

TEST_CASE("remesh: the cells tile every CAD face exactly, none inverted", "[surface][remesh]") {
  const Remeshed& r = plate();
  const auto nefem = test::check_face_tiling(r.model, r.nefem, r.standard);
  CHECK(nefem.area_rel_error <= 1e-12);  // the face areas' sum against the reference area
  CHECK(nefem.inverted_cells == 0);
}

TEST_CASE("remesh: a closed 2-manifold, every edge in two triangles with opposite orientation",
          "[surface][remesh]") {
  const auto& b = plate().nefem;
  std::map<std::pair<int, int>, int> directed;
  for (const auto& f : b.faces)
    for (int k = 0; k < 3; ++k) ++directed[{f.nodes[k], f.nodes[(k + 1) % 3]}];
  for (const auto& [e, n] : directed) {
    INFO("edge " << e.first << "-" << e.second);
    CHECK(n == 1);
    CHECK(directed.count({e.second, e.first}) == 1);
  }
  // Every mesh edge has exactly one curve: a single-piece one or a chain.
  for (const auto& [e, n] : directed) {
    const auto key = surface::edge_key(e.first, e.second);
    CHECK(b.edges.count(key) + b.chains.count(key) == 1);
  }
}

TEST_CASE("remesh: GS-points lie on their CAD edges, in order, shared by the edge's sub-edges",
          "[surface][remesh]") {
  const Remeshed& r = plate();
  const auto& b = r.nefem;
  REQUIRE(!b.chains.empty());
  const double L = r.model.tolerances().size;
  for (const auto& [key, chain] : b.chains) {
    REQUIRE(chain.pieces.size() == chain.gs.size() + 1);
    for (std::size_t i = 0; i < chain.gs.size(); ++i) {
      const surface::GsPoint& g = b.gs_points.at(chain.gs[i]);
      const cad::Edge& edge = r.model.edge(g.edge);
      CHECK((edge.geometry->eval(g.t).x - g.x).norm() <= 1e-12 * L);
      CHECK(chain.s[i] > (i == 0 ? 0.0 : chain.s[i - 1]));
      CHECK(chain.s[i] < 1.0);
      // The sub-edges on each side end at the GS-point's pcurve image on their own face.
      for (const auto* piece : {&chain.pieces[i], &chain.pieces[i + 1]}) {
        const Vec2 uv = piece == &chain.pieces[i] ? piece->uv1 : piece->uv0;
        const Vec3 x = r.model.face(piece->face).geometry->eval(uv).x;
        CHECK((x - g.x).norm() <= 1e-9 * L);
      }
    }
  }
}

TEST_CASE("remesh: the same input gives the same mesh", "[surface][remesh][determinism]") {
  const Remeshed again = run("builtin:plate-cylinders", 0.4);
  const auto& a = plate().nefem;
  const auto& b = again.nefem;
  REQUIRE(a.faces.size() == b.faces.size());
  REQUIRE(a.nodes.size() == b.nodes.size());
  for (std::size_t i = 0; i < a.nodes.size(); ++i) CHECK(a.nodes[i] == b.nodes[i]);
  for (std::size_t i = 0; i < a.faces.size(); ++i) {
    CHECK(a.faces[i].nodes == b.faces[i].nodes);
    REQUIRE(a.faces[i].cells.size() == b.faces[i].cells.size());
    for (std::size_t c = 0; c < a.faces[i].cells.size(); ++c)
      for (int k = 0; k < 3; ++k) CHECK(a.faces[i].cells[c].uv[k] == b.faces[i].cells[c].uv[k]);
  }
  CHECK(a.gs_points.size() == b.gs_points.size());
}

TEST_CASE("remesh: smooth models without small features keep every face whole",
          "[surface][remesh]") {
  const Remeshed r = run("builtin:torus", 0.4);
  const auto report = verification::verify_surface(r.model, r.nefem);
  const auto& a = report.face_area;
  const int inverted = report.inverted_cells;
  double total = 0;
  for (double x : a) total += x;
  CHECK(std::abs(total - r.model.reference().area) <= 1e-12 * r.model.reference().area);
  CHECK(inverted == 0);
  CHECK(r.report.min_normalized_edge >= 0.5);
}

TEST_CASE("regression: a path from a trailing-edge line runs down the strip to the far face",
          "[surface][traverse]") {
  // The blunt wing's trailing-edge strip (7.27 to 12.9 wide) against a spacing of 120 there:
  // collapsing a strip edge makes edges from a node on one of the strip's lines to nodes of the
  // face beyond the other line. The plane of such an edge leaves the node ahead along the near
  // face as well as down the strip; only the first was walked, and it wandered off along the
  // near face ("its plane leaves the neighbourhood of the edge").
  const cad::Model model = cad::load_model("builtin:blunt-wing");
  surface::Spacing h(120);
  h.add(surface::LineSource{Vec3(0, 0, 0), Vec3(690.69, 1196.3, 0), 20, 20, 5});
  surface::GmshOptions o;
  o.dim = 2;
  const surface::RawSurface raw = surface::gmsh_mesh_raw(model, h, o);
  const surface::Atlas atlas(model, raw);
  using surface::NodeOn;
  int traced = 0;
  std::set<std::pair<int, int>> seen;
  for (const auto& t : atlas.triangles())
    for (int k = 0; k < 3; ++k) {
      const int a = t.v[k], b = t.v[(k + 1) % 3];
      const auto &ca = atlas.cls(a), &cb = atlas.cls(b);
      if (ca.on != NodeOn::Edge || cb.on != NodeOn::Edge || ca.entity == cb.entity) continue;
      if ((atlas.x(a) - atlas.x(b)).norm() > 0.15 * h(atlas.x(a))) continue;  // strip edges
      if (!seen.insert(surface::edge_key(a, b)).second) continue;
      // b stays, a goes: b's new edges to a's neighbours inside a face.
      for (int ti : atlas.fan(a))
        for (int c : atlas.triangles()[ti].v) {
          if (atlas.cls(c).on != NodeOn::Face) continue;
          std::string why;
          const bool ok = atlas.trace(b, c, &why).has_value();
          INFO("edge (" << b << ", " << c << "): " << why);
          CHECK(ok);
          ++traced;
        }
    }
  CHECK(traced >= 10);
}

TEST_CASE("Algorithm 1: normals that turn by more than 120 degrees fail", "[surface][remesh]") {
  const Vec3 up(0, 0, 1), side(1, 0, 0), down(0, 0, -1);
  auto at = [](double deg) {
    return Vec3(std::sin(deg * M_PI / 180), 0, std::cos(deg * M_PI / 180));
  };
  CHECK(surface::normals_compatible({up}, {up, side}));    // a plate's top and its rim strip
  CHECK(surface::normals_compatible({side}, {up, down}));  // a node on the strip sees both sides
  CHECK_FALSE(surface::normals_compatible({up}, {side, down}));  // top onto bottom: wrapped
  CHECK(surface::normals_compatible({up}, {at(119)}));
  CHECK_FALSE(surface::normals_compatible({up}, {at(121)}));
  CHECK_FALSE(surface::normals_compatible({up, side}, {at(-100)}));  // any target normal counts
}

TEST_CASE("remesh: the NEFEM surface survives the .nefem.h5 file, GS-points and chains included",
          "[surface][remesh][io]") {
  const Remeshed& r = plate();
  const test::TempDir tmp;
  const io::NefemFile g = test::surface_round_trip(r.model, r.nefem, tmp / "s.nefem.h5", 0.4);
  CHECK(g.mesh.boundary.gs_points.size() == r.nefem.gs_points.size());
  // Every curve as written, cubic control points included (format version 3).
  CHECK(g.mesh.boundary.edges == r.nefem.edges);
  CHECK(g.mesh.boundary.chains == r.nefem.chains);
  const auto before = verification::verify_surface(r.model, r.nefem);
  const auto after = verification::verify_surface(r.model, g.mesh.boundary);
  INFO(after.problem);
  CHECK(after.valid());
  CHECK(after.traversing == before.traversing);
  CHECK(after.traversing > 0);
  CHECK(after.area_rel_error <= 1e-12);
  CHECK(after.area_nefem == before.area_nefem);
}
