// mesh/surface: mesh edges that end at a singular point of a face (a pole).
//
// Caught by onera_m6_blunt_te.igs: its wing-tip and root patches have six degenerate edges, and
// Gmsh's triangles there have edges of 0.0009 h to 0.002 h. The remesher froze every node at a
// pole ("no path for edge: an end is a singular point of its face"), so none of them could go.
// A path to a pole now ends on the pole's (u,v) segment at the point nearest the sub-node before
// it (the iso-line through it, as the standard mesh's pole cells have it), a triangle at a pole
// gets the side along the segment between its two paths, and a swallowed pole makes the side
// along its degenerate edge. A mesh edge between nodes on two CAD edges that meet straight at a
// vertex (the ONERA trailing edge's tip line, CAD edges 8 and 14 through vertex 4) runs along
// both, through the vertex: no plane section avoids it.
#include <catch2/catch.hpp>

#include <cmath>
#include <map>
#include <set>

#include "mesh/surface/traverse.hpp"
#include "tests/support/cad_files.hpp"
#include "tests/support/remeshed.hpp"
#include "tests/support/tiling.hpp"

using namespace nefem;

TEST_CASE("pole paths: an edge from a pole is traced, its pole end on the segment, iso-line",
          "[surface][traverse][pole]") {
  const cad::Model model = cad::load_model("builtin:sphere");
  surface::GmshOptions o;
  o.dim = 2;
  const surface::Spacing h(0.3);
  const surface::RawSurface raw = surface::gmsh_mesh_raw(model, h, o);
  const surface::Atlas atlas(model, raw);
  const double tol = 1e-9 * model.tolerances().size;
  int poles = 0, traced = 0;
  for (int p = 0; p < atlas.num_nodes(); ++p) {
    if (!atlas.pole(p)) continue;
    ++poles;
    CHECK(!atlas.normals(p).empty());  // the limit normal, taken just off the pole
    // The nodes two rings out: their edges to the pole cross the first ring's triangles.
    std::set<int> ring1, ring2;
    for (int ti : atlas.fan(p))
      for (int v : atlas.triangles()[ti].v)
        if (v != p) ring1.insert(v);
    for (int v : ring1)
      for (int ti : atlas.fan(v))
        for (int w : atlas.triangles()[ti].v)
          if (w != p && !ring1.count(w)) ring2.insert(w);
    for (int c : ring2) {
      std::string why;
      const auto path = atlas.trace(p, c, &why);
      INFO("pole " << p << " to node " << c << ": " << why);
      REQUIRE(path);
      ++traced;
      CHECK(path->nodes.front().id == p);
      CHECK(path->nodes.back().id == c);
      const surface::PathPiece& first = path->pieces.front();
      if (first.kind == surface::SideKind::CadEdge) continue;  // along the seam
      const auto& g = *model.face(first.face).geometry;
      // The pole end maps to the pole, and the sub-edge leaves it square to the segment: the
      // iso-line through the sub-node after it.
      CHECK((g.eval(first.uv0).x - atlas.x(p)).norm() <= tol);
      const Vec2 d = first.uv1 - first.uv0;
      const Vec2 off = first.uv0 + 1e-3 * (first.uv1 - first.uv0);
      // The sphere's poles are at v = -+pi/2, their segments run along u: the sub-edge from
      // the pole is the meridian u = const through the sub-node after it.
      CHECK(std::abs(std::abs(first.uv0.y()) - M_PI / 2) <= 1e-12);
      CHECK(std::abs(d.x()) <= 1e-12 * d.norm());
      CHECK(std::isfinite(g.normal(off).x()));
      // The same path both ways.
      const auto back = atlas.trace(c, p, &why);
      REQUIRE(back);
      CHECK(back->nodes.size() == path->nodes.size());
      CHECK((back->pieces.back().uv1 - first.uv0).norm() <= 1e-14);
    }
  }
  CHECK(poles == 2);
  CHECK(traced >= 10);
}

TEST_CASE("pole paths: collapses at the sphere's poles keep the tiling exact",
          "[surface][remesh][pole]") {
  // Collapsing everything below 1.2 h makes the remesher take the edges at the poles too: the
  // triangles around each pole are rebuilt from paths that end on its segment.
  surface::RemeshOptions o;
  o.collapse_below = 1.2;
  o.max_length = 2.5;
  const test::Remeshed r =
      test::remeshed(cad::load_model("builtin:sphere"), surface::Spacing(0.25), o);
  int poles = 0;
  for (const auto& f : r.standard.faces)
    for (int v : f.nodes)
      poles += f.cells.size() > 1 && r.standard.classes[v].on == surface::NodeOn::Vertex;
  REQUIRE(poles > 0);
  CHECK(r.report.collapses > 0);
  CHECK(r.nefem.faces.size() < r.standard.faces.size());
  // Fewer triangles around a pole than in the standard mesh: the pole took part.
  const auto star = [](const surface::BoundaryMesh& b) {
    std::map<int, int> n;
    for (const auto& f : b.faces)
      for (int v : f.nodes)
        if (b.classes[v].on == surface::NodeOn::Vertex) ++n[v];
    return n;
  };
  const auto before = star(r.standard), after = star(r.nefem);
  bool changed = false;
  for (const auto& [v, n] : after) changed = changed || n != before.at(v);
  CHECK(changed);
  const auto nefem = test::check_face_tiling(r.model, r.nefem, r.standard);
  CHECK(nefem.area_rel_error <= 1e-12);  // the face areas' sum against the reference area
  CHECK(nefem.inverted_cells == 0);
}

TEST_CASE("regression: the ONERA tip's pole nodes collapse, the same surface every time",
          "[surface][remesh][pole]") {
  const test::Remeshed r =
      test::remeshed(cad::load_model(test::cad_path("onera_m6_blunt_te.igs")), 60);
  INFO("min normalised edge " << r.report.min_normalized_edge);
  for (const auto& b : r.report.blocked) {
    INFO(b);
    CHECK(b.find("an end is a singular point") == std::string::npos);
  }
  // Gmsh's shortest edges (0.0018 h, at the tip's poles) are gone, and so is the trailing
  // edge's tip: CAD vertices 4, 5, 7 and 8 lie within 0.45 mm of each other. Vertex 4 goes
  // first (a mesh edge through it, along CAD edges 8 and 14); 5, 7 and 8 go together onto one
  // of them (collapse_cluster: each single collapse left a sliver or broke the link condition,
  // 0.0076 h left), and the cross-strip edge left beside them is lengthened by moving an end
  // along its CAD edge (0.156 h left before).
  CHECK(r.report.min_normalized_edge >= 0.5);
  int tip_vertices = 0;
  for (const auto& c : r.nefem.classes)
    tip_vertices += c.on == surface::NodeOn::Vertex &&
                    (c.entity == 4 || c.entity == 5 || c.entity == 7 || c.entity == 8);
  CHECK(tip_vertices == 1);
  // Determinism: the same input gives the same surface, cells and chains included.
  const test::Remeshed again =
      test::remeshed(cad::load_model(test::cad_path("onera_m6_blunt_te.igs")), 60);
  REQUIRE(again.nefem.faces.size() == r.nefem.faces.size());
  CHECK(again.nefem.nodes == r.nefem.nodes);
  for (std::size_t i = 0; i < r.nefem.faces.size(); ++i) {
    CHECK(again.nefem.faces[i].nodes == r.nefem.faces[i].nodes);
    CHECK(again.nefem.faces[i].cells == r.nefem.faces[i].cells);
  }
  CHECK(again.nefem.chains == r.nefem.chains);
  CHECK(verification::verify_surface(r.model, r.nefem).inverted_cells == 0);
  // Every face tiles exactly, against the standard mesh face by face and against the reference
  // area (once 3e-5 off: cells straddling knot lines, and BRepGProp's stalled reference).
  const auto tiling = test::check_face_tiling(r.model, r.nefem, r.standard);
  CHECK(tiling.area_rel_error <= 1e-12);
  // And each face against its own reference area (at the verifier's order 16; order 12 leaves
  // 1.4e-11 on the tip's pole face 7).
  const auto faces = verification::verify_surface(r.model, r.nefem, 16);
  INFO("worst face " << faces.worst_face);
  CHECK(faces.worst_face >= 0);
  CHECK(faces.max_face_rel_error <= 1e-12);
}
