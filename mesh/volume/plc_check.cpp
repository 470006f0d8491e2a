#include "mesh/volume/plc_check.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <iterator>

namespace nefem::volume {

int orientation(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  const auto p = [](const Vec3& x) { return Kernel::Point_3(x.x(), x.y(), x.z()); };
  // CGAL's orientation is the sign of det(b-a, c-a, d-a).
  const auto o = CGAL::orientation(p(a), p(b), p(c), p(d));
  return o == CGAL::POSITIVE ? 1 : (o == CGAL::NEGATIVE ? -1 : 0);
}

PlcReport check_plc(const std::vector<Vec3>& nodes,
                    const std::vector<std::array<int, 3>>& triangles, std::size_t limit) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;
  PlcReport r;
  // Every edge in exactly two triangles, once in each direction. The directed edges sorted, each
  // with its place 3 f + k (a flat array: this runs in every repair round of the layer); the
  // first problem in triangle order is reported, as one pass over the triangles would find it.
  std::vector<std::pair<std::pair<int, int>, std::size_t>> directed;
  directed.reserve(3 * triangles.size());
  for (std::size_t f = 0; f < triangles.size(); ++f)
    for (int k = 0; k < 3; ++k)
      directed.push_back({{triangles[f][k], triangles[f][(k + 1) % 3]}, 3 * f + k});
  std::sort(directed.begin(), directed.end());
  std::size_t twice = directed.size();  // the earliest second use of a directed edge
  for (std::size_t i = 1; i < directed.size(); ++i)
    if (directed[i].first == directed[i - 1].first &&
        (i < 2 || directed[i - 2].first != directed[i].first))
      twice = std::min(twice, directed[i].second);
  if (twice < directed.size()) {
    const std::size_t f = twice / 3;
    const int k = static_cast<int>(twice % 3);
    r.problem = "triangle " + std::to_string(f) + ": its edge (" + std::to_string(triangles[f][k]) +
                ", " + std::to_string(triangles[f][(k + 1) % 3]) +
                ") is used twice in the same direction";
    r.bad_triangle = int(f);
  }
  for (std::size_t i = 0; i < directed.size() && r.problem.empty(); ++i) {
    if (i > 0 && directed[i].first == directed[i - 1].first) continue;
    const std::pair<int, int> reverse{directed[i].first.second, directed[i].first.first};
    const auto it =
        std::lower_bound(directed.begin(), directed.end(), std::pair{reverse, std::size_t{0}});
    if (it == directed.end() || it->first != reverse) {
      r.problem = "edge (" + std::to_string(directed[i].first.first) + ", " +
                  std::to_string(directed[i].first.second) + ") bounds one triangle only";
      r.bad_triangle = int(directed[i].second / 3);
    }
  }
  Mesh mesh;
  std::vector<Mesh::Vertex_index> v;
  v.reserve(nodes.size());
  for (const auto& x : nodes) v.push_back(mesh.add_vertex(Kernel::Point_3(x.x(), x.y(), x.z())));
  for (std::size_t f = 0; f < triangles.size() && r.problem.empty(); ++f)
    if (mesh.add_face(v[triangles[f][0]], v[triangles[f][1]], v[triangles[f][2]]) ==
        Mesh::null_face())
      r.problem = "triangle " + std::to_string(f) + " makes the surface non-manifold at a vertex",
      r.bad_triangle = int(f);
  if (!r.problem.empty()) {
    r.manifold = false;
    return r;
  }
  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> pairs;
  CGAL::Polygon_mesh_processing::self_intersections(mesh, std::back_inserter(pairs));
  for (const auto& [a, b] : pairs) {
    if (r.intersections.size() >= limit) break;
    r.intersections.emplace_back(static_cast<int>(a.idx()), static_cast<int>(b.idx()));
  }
  return r;
}

}  // namespace nefem::volume
