// mesh/volume/tetgen_adapter: TetGen's -Y keeps the PLC's facets, unless boundary recovery gives
// up on a segment and leaves a Steiner point on it.
#include <catch2/catch.hpp>

#include <algorithm>
#include <fstream>
#include <set>

#include "mesh/volume/tetgen_adapter.hpp"

using namespace nefem;

namespace {
/// A PLC as text: "n m", then n lines "x y z h", then m lines "a b c".
volume::Plc read_plc(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in);
  std::size_t n = 0, m = 0;
  in >> n >> m;
  volume::Plc p;
  p.nodes.resize(n);
  p.sizes.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    in >> p.nodes[i].x() >> p.nodes[i].y() >> p.nodes[i].z() >> p.sizes[i];
  p.triangles.resize(m);
  for (auto& t : p.triangles) in >> t[0] >> t[1] >> t[2];
  REQUIRE(in);
  return p;
}
}  // namespace

TEST_CASE(
    "tetgen_mesh: facets that TetGen leaves with a Steiner point on their edge are named, not "
    "left as a hole",
    "[volume][tetgen]") {
  // Regression: `nefem mesh plate_six_holes.stp --farfield box:5 --size 9.8 --heal` (the sweep's
  // plate_six_holes.flow.D24) failed with exit 4, "triangle (1450, 1796, 1818) bounds one tet but
  // is not a boundary face": on this PLC of its third pass TetGen split the edge shared by the
  // two outer faces of a gap tet, so neither was a face of the interior mesh.
  const volume::Plc plc =
      read_plc(std::string(NEFEM_SOURCE_DIR) +
               "/tests/data/volume/plate_six_holes_heal_box5_9.8_lost_facets.plc");
  std::vector<int> lost;
  try {
    volume::tetgen_mesh(plc);
    FAIL("TetGen kept every facet");
  } catch (const volume::TetgenBoundaryLost& e) {
    lost = e.facets();
    INFO(e.what());
    CHECK(std::string(e.what()).find("2 of 3712 PLC triangles") != std::string::npos);
  }
  REQUIRE(lost.size() == 2);
  // The two lost facets share an edge (the one TetGen split).
  std::set<int> a(plc.triangles[lost[0]].begin(), plc.triangles[lost[0]].end());
  int shared = 0;
  for (int v : plc.triangles[lost[1]]) shared += static_cast<int>(a.count(v));
  CHECK(shared == 2);
}
