#include "mesh/volume/volume_mesh.hpp"

#include <algorithm>
#include <string>

#include "core/error.hpp"

namespace nefem::volume {

const char* to_string(TetKind k) {
  switch (k) {
    case TetKind::Straight:
      return "straight";
    case TetKind::FaceCone:
      return "face-cone";
    case TetKind::Split:
      return "split";
  }
  return "straight";
}

bool is_boundary_edge(const VolumeMesh& mesh, int a, int b) {
  const auto key = surface::edge_key(a, b);
  if (mesh.boundary.edges.count(key) || mesh.boundary.chains.count(key)) return true;
  for (const auto& f : mesh.boundary.faces) {
    const auto has = [&](int v) {
      return std::find(f.nodes.begin(), f.nodes.end(), v) != f.nodes.end();
    };
    if (has(a) && has(b)) return true;
  }
  return false;
}

int split_interior_edge(VolumeMesh& mesh, int a, int b) {
  auto& nodes = mesh.boundary.nodes;
  const int n = static_cast<int>(nodes.size());
  if (a < 0 || b < 0 || a >= n || b >= n || a == b)
    throw_bad_input("split_interior_edge: (" + std::to_string(a) + ", " + std::to_string(b) +
                    ") is not an edge of " + std::to_string(n) + " nodes");
  if (is_boundary_edge(mesh, a, b))
    throw_bad_input("split_interior_edge: (" + std::to_string(a) + ", " + std::to_string(b) +
                    ") is a boundary edge; splitting it would change the boundary");
  const std::size_t count = mesh.tets.size();
  int m = -1;
  for (std::size_t t = 0; t < count; ++t) {
    auto& tet = mesh.tets[t];
    const auto ia = std::find(tet.begin(), tet.end(), a), ib = std::find(tet.begin(), tet.end(), b);
    if (ia == tet.end() || ib == tet.end()) continue;
    if (m < 0) {
      m = n;
      nodes.push_back(0.5 * (nodes[a] + nodes[b]));
      mesh.boundary.classes.push_back({});
    }
    std::array<int, 4> other = tet;
    other[ib - tet.begin()] = m;
    *ia = m;
    mesh.tets.push_back(other);
  }
  return m;
}

}  // namespace nefem::volume
