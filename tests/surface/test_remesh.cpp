// mesh/surface: the NEFEM remesher. Traversing triangles, GS-points, exact tiling, Algorithm 1.
#include <catch2/catch.hpp>

#include <map>
#include <set>

#include "mesh/io/nefem_file.hpp"
#include "mesh/surface/remesh.hpp"
#include "mesh/surface/traverse.hpp"
#include "tests/support/cad_files.hpp"
#include "tests/support/temp_dir.hpp"
#include "verification/verify.hpp"

using namespace nefem;

namespace {

struct Remeshed {
  cad::Model model;
  surface::RawSurface raw;
  surface::BoundaryMesh standard, nefem;
  surface::RemeshReport report;
};

Remeshed run(const std::string& spec, double size) {
  Remeshed r{cad::load_model(spec.rfind("builtin:", 0) == 0 ? spec : test::cad_path(spec)),
             {},
             {},
             {},
             {}};
  const surface::Spacing h(size);
  surface::GmshOptions o;
  o.dim = 2;
  r.raw = surface::gmsh_mesh_raw(r.model, h, o);
  r.standard = surface::build_boundary(r.model, r.raw);
  r.nefem = surface::remesh(r.model, r.raw, h, {}, &r.report);
  return r;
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
  const auto nefem = verification::verify_surface(r.model, r.nefem);
  const auto& ours = nefem.face_area;
  const auto theirs = verification::verify_surface(r.model, r.standard).face_area;
  const int inverted = nefem.inverted_cells;
  double total = 0;
  for (int f = 0; f < r.model.num_faces(); ++f) {
    INFO("face " << f);
    CHECK(std::abs(ours[f] - theirs[f]) <= 1e-12 * r.model.reference().area);
    total += ours[f];
  }
  CHECK(std::abs(total - r.model.reference().area) <= 1e-12 * r.model.reference().area);
  CHECK(inverted == 0);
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
  io::NefemFile f;
  f.mesh.boundary = r.nefem;
  f.brep_text = cad::brep_text(r.model);
  f.brep_counts = io::counts_of(r.model);
  f.ref_area = r.model.reference().area;
  f.ref_volume = r.model.reference().volume;
  f.size_h = 0.4;
  io::write(f, tmp / "s.nefem.h5");
  const io::NefemFile g = io::read(tmp / "s.nefem.h5");
  CHECK(g.mesh.boundary.gs_points.size() == r.nefem.gs_points.size());
  CHECK(g.mesh.boundary.chains.size() == r.nefem.chains.size());
  const auto before = verification::verify_surface(r.model, r.nefem);
  const auto after = verification::verify_surface(r.model, g.mesh.boundary);
  INFO(after.problem);
  CHECK(after.valid());
  CHECK(after.traversing == before.traversing);
  CHECK(after.traversing > 0);
  CHECK(after.area_rel_error <= 1e-12);
  CHECK(after.area_nefem == before.area_nefem);
}
