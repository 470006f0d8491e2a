// Regression: a gap tet made inside two overlapping tents. What screw.step in its farfield box at
// H = 2.12 caught (sweep case screw.flow.D24): the gap tet over a boundary edge between two grown
// tets was decided once, from the tops as first placed; a repair then shrank one top, the two
// tents came to overlap over the edge, and the gap tet (a, b, p1, p2) lay inside them. The PLC's
// faces did not cross, but they folded, TetGen meshed the fold, and two triangles came out shared
// by four tets ("the mesh is not valid ... shared by 4 tets"). The gap test is now made again in
// every repair round with the tops where they are.
#include <catch2/catch.hpp>

#include "mesh/volume/conformity.hpp"
#include "quadrature/nefem_mesh.hpp"
#include "tests/support/cad_files.hpp"
#include "tests/support/flow_domain.hpp"

using namespace nefem;

TEST_CASE("regression: a shrunk top does not leave a gap tet inside two overlapping tents",
          "[quadrature][nefem_mesh][layer][regression]") {
  // nefem mesh's flow-domain spacing, as the sweep ran it
  const test::FlowDomain d = test::flow_domain(test::cad_path("screw.step"), 5, 2.12);
  quad::NefemMeshOptions o;
  o.max_passes = 0;  // the first pass: the defect was there, before any respacing
  o.split_rounds = 0;
  o.layer.grow_curved = true;
  const quad::NefemMesh nm = quad::nefem_mesh(d.model, *d.h, o);
  const volume::ConformityReport c = volume::check_conformity(*nm.mesh);
  INFO(c.first_problem);
  CHECK(nm.local_rounds > 0);  // the regrowth rounds, whose repairs moved the top
  CHECK(nm.volume.gap_tets > 0);
  CHECK(c.overused_faces == 0);
  CHECK(c.unmatched_open_faces == 0);
  CHECK(c.orphan_boundary_faces == 0);
  CHECK(c.interior_faces > 0);
}
