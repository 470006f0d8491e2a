#include "mesh/volume/conformity.hpp"

#include <algorithm>
#include <map>

namespace nefem::volume {

ConformityReport check_conformity(const VolumeMesh& mesh) {
  auto key = [](int a, int b, int c) {
    std::array<int, 3> k{a, b, c};
    std::sort(k.begin(), k.end());
    return k;
  };
  auto name = [](const std::array<int, 3>& k) {
    return "triangle (" + std::to_string(k[0]) + ", " + std::to_string(k[1]) + ", " + std::to_string(k[2]) + ")";
  };
  static constexpr int kFaces[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  std::map<std::array<int, 3>, int> uses;
  for (const auto& t : mesh.tets)
    for (const auto& f : kFaces) ++uses[key(t[f[0]], t[f[1]], t[f[2]])];
  std::map<std::array<int, 3>, int> boundary;
  for (const auto& bf : mesh.boundary.faces) ++boundary[key(bf.nodes[0], bf.nodes[1], bf.nodes[2])];
  ConformityReport r;
  auto note = [&](const std::string& s) {
    if (r.first_problem.empty()) r.first_problem = s;
  };
  for (const auto& [k, n] : uses) {
    if (n == 2) {
      ++r.interior_faces;
    } else if (n == 1) {
      if (boundary.count(k)) {
        ++r.boundary_faces;
      } else {
        ++r.unmatched_open_faces;
        note(name(k) + " bounds one tet but is not a boundary face");
      }
    } else {
      ++r.overused_faces;
      note(name(k) + " is shared by " + std::to_string(n) + " tets");
    }
  }
  for (const auto& [k, n] : boundary) {
    auto it = uses.find(k);
    if (it == uses.end() || it->second != 1 || n != 1) {
      ++r.orphan_boundary_faces;
      note("boundary face " + name(k) + " is not the face of exactly one tet");
    }
  }
  return r;
}

}  // namespace nefem::volume
