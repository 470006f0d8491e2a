// mesh/surface: a Gmsh triangle near a pole that is valid in 3D but inverted in the face's (u,v).
//
// Caught by `nefem mesh builtin:sphere --size 0.5 --method nefem`: the point source that
// quadrature::nefem_mesh adds at an invalid tet after its first pass gives Gmsh a triangle with a
// long side near the sphere's south pole, whose straight (u,v) image runs the other way round
// than the triangle itself. build_boundary oriented it by its (u,v) area, against its
// neighbours, and the remesher's output then ran one edge twice in the same direction (the PLC
// check of nefem_volume refused it). gmsh_mesh_raw now mends such triangles by a flip.
#include <catch2/catch.hpp>

#include <map>

#include "mesh/surface/remesh.hpp"
#include "mesh/surface/standard_mesh.hpp"
#include "mesh/surface/uv_candidates.hpp"
#include "quadrature/cells.hpp"
#include "quadrature/element_rules.hpp"
#include "verification/verify.hpp"

using namespace nefem;

namespace {

// The spacing of the sphere's second pass at 0.5: one point source (ratio 2) at an invalid tet.
surface::Spacing refined_sphere_spacing() {
  surface::Spacing h(0.5);
  h.add(surface::PointSource{Vec3(0.39339807746937788, -0.20165741794020486, 0.66565588394519659),
                             0.25, 0.63904006478417108, 2.0});
  return h;
}

// Every edge in exactly two triangles, of opposite orientation.
void check_oriented(const std::vector<std::array<int, 3>>& tris) {
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : tris)
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  for (const auto& [e, n] : directed) {
    INFO("edge " << e.first << " -> " << e.second);
    CHECK(n == 1);
    CHECK(directed.count({e.second, e.first}) == 1);
  }
}

}  // namespace

TEST_CASE(
    "Gmsh triangle inverted in (u,v) near a pole: mended, the sphere's NEFEM surface under a "
    "point source is consistently oriented",
    "[surface][remesh][orientation]") {
  const cad::Model model = cad::load_model("builtin:sphere");
  const surface::Spacing h = refined_sphere_spacing();
  const surface::RawSurface raw = surface::gmsh_mesh_raw(model, h, surface::GmshOptions{.dim = 2});

  // Gmsh's triangles, in Gmsh's orientation, all run the same way in (u,v).
  std::map<std::pair<int, int>, int> segment;
  for (const auto& s : raw.segments) segment[surface::edge_key(s.v[0], s.v[1])] = s.edge;
  int positive = 0, negative = 0;
  for (const auto& t : raw.triangles) {
    std::array<std::vector<surface::UvCandidate>, 3> cand;
    std::array<int, 3> side{-1, -1, -1};
    for (int k = 0; k < 3; ++k) {
      cand[k] = surface::uv_candidates(model, raw.classes[t.v[k]], t.face);
      if (auto s = segment.find(surface::edge_key(t.v[k], t.v[(k + 1) % 3])); s != segment.end())
        side[k] = s->second;
    }
    const auto p = surface::pick_for_triangle(cand, side);
    const double a =
        surface::oriented_uv_area(model, t.face, {cand[0][p[0]], cand[1][p[1]], cand[2][p[2]]});
    (a > 0 ? positive : negative) += 1;
  }
  INFO(positive << " triangles positive in (u,v), " << negative << " negative");
  CHECK((positive == 0 || negative == 0));

  // The standard boundary: consistently oriented, no inverted cell.
  const surface::BoundaryMesh standard = surface::build_boundary(model, raw);
  std::vector<std::array<int, 3>> tris;
  for (const auto& f : standard.faces) tris.push_back(f.nodes);
  check_oriented(tris);
  const auto vs = verification::verify_surface(model, standard);
  INFO(vs.problem);
  CHECK(vs.valid());

  // The remeshed surface, with the cell check nefem_mesh uses.
  surface::RemeshOptions ropt;
  ropt.cell_check = [&model](const surface::CellSpec& c) {
    return quad::orientation(quad::make_cell(model, c), 8).negative_points == 0;
  };
  const surface::BoundaryMesh nefem = surface::remesh(model, raw, h, ropt);
  tris.clear();
  for (const auto& f : nefem.faces) tris.push_back(f.nodes);
  check_oriented(tris);
  const auto vn = verification::verify_surface(model, nefem);
  INFO(vn.problem);
  CHECK(vn.valid());
}
