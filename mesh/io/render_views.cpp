#include "mesh/io/render_views.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "mesh/cad/model.hpp"

namespace nefem::io {
namespace {

const Rgb kStraight{0.80, 0.80, 0.80}, kFaceCone{0.94, 0.62, 0.27}, kSplit{0.80, 0.26, 0.26};
const Rgb kTraversing{0.96, 0.56, 0.18}, kOrdinary{0.76, 0.82, 0.92}, kLayer{0.38, 0.72, 0.36},
    kSurface{0.84, 0.86, 0.90};

Box3 empty_box() {
  return {Vec3::Constant(1e300), Vec3::Constant(-1e300)};
}
void grow(Box3& b, const Vec3& x) {
  b.lo = b.lo.cwiseMin(x), b.hi = b.hi.cwiseMax(x);
}
bool inside(const Box3& b, const Vec3& x) {
  return (x - b.lo).minCoeff() >= 0 && (b.hi - x).minCoeff() >= 0;
}

bool records_farfield(const std::string& spacing_json) {
  if (spacing_json.empty()) return false;
  const auto j = nlohmann::json::parse(spacing_json, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("farfield") || !j["farfield"].is_string())
    return false;
  return !j["farfield"].get<std::string>().empty();
}

std::string count(std::size_t n, const char* what) {
  return std::to_string(n) + " " + what;
}
std::string number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", x);
  return buf;
}

}  // namespace

MeshViews::MeshViews(const NefemFile& file, const cad::Model& model)
    : file_(file), model_(model), farfield_(records_farfield(file.spacing_json)) {
  const auto& b = file.mesh.boundary;
  body_face_.assign(static_cast<std::size_t>(model.num_faces()), true);
  outer_node_.assign(b.nodes.size(), false);
  if (farfield_) {
    Box3 all = empty_box();
    for (const Vec3& x : b.nodes) grow(all, x);
    const double tol = 1e-9 * all.diagonal();
    auto on_box = [&](const Vec3& x) {
      for (int d = 0; d < 3; ++d)
        if (std::abs(x[d] - all.lo[d]) <= tol || std::abs(x[d] - all.hi[d]) <= tol) return true;
      return false;
    };
    for (const auto& bf : b.faces)
      for (int v : bf.nodes)
        if (on_box(b.nodes[static_cast<std::size_t>(v)]))
          for (const auto& c : bf.cells) body_face_[static_cast<std::size_t>(c.face)] = false;
    for (const auto& bf : b.faces)
      if (!body_face_[static_cast<std::size_t>(bf.cells.front().face)])
        for (int v : bf.nodes) outer_node_[static_cast<std::size_t>(v)] = true;
  }
  body_box_ = empty_box();
  const double tol = 1e-7 * model.tolerances().size;
  std::map<std::array<long long, 3>, Vec3> gs;  // deduplicated on a grid of `tol`
  for (std::size_t i = 0; i < b.faces.size(); ++i) {
    const auto& bf = b.faces[i];
    if (!body_face_[static_cast<std::size_t>(bf.cells.front().face)]) continue;
    body_tris_.push_back(i);
    for (int v : bf.nodes) grow(body_box_, b.nodes[static_cast<std::size_t>(v)]);
    std::set<int> faces;
    for (const auto& c : bf.cells) {
      faces.insert(c.face);
      for (const Vec2& uv : c.uv) {
        const Vec3 x = model.face(c.face).geometry->eval(uv).x;
        bool node = false;
        for (int v : bf.nodes)
          node = node || (x - b.nodes[static_cast<std::size_t>(v)]).norm() <= 1e3 * tol;
        if (!node)
          gs.emplace(std::array<long long, 3>{std::llround(x.x() / tol), std::llround(x.y() / tol),
                                              std::llround(x.z() / tol)},
                     x);
      }
    }
    if (faces.size() > 1) ++traversing_;
  }
  for (const auto& [key, x] : gs) gs_points_.push_back(x);
  region_ = body_box_;
  if (farfield_) {
    const Vec3 g = 0.5 * body_box_.extent();
    region_.lo -= g, region_.hi += g;
  }
}

std::vector<int> MeshViews::body_faces() const {
  std::vector<int> out;
  for (std::size_t f = 0; f < body_face_.size(); ++f)
    if (body_face_[f]) out.push_back(static_cast<int>(f));
  return out;
}

std::vector<std::vector<Vec3>> MeshViews::cad_curves() const {
  std::vector<std::vector<Vec3>> out;
  for (int e = 0; e < model_.num_edges(); ++e) {
    const cad::Edge& edge = model_.edge(e);
    if (edge.degenerate || !edge.geometry) continue;
    bool body = false;
    for (int f : model_.edge_faces(e)) body = body || body_face_[static_cast<std::size_t>(f)];
    if (!body) continue;
    const cad::Interval t = edge.geometry->bounds();
    const int n = edge.geometry->is_straight() ? 2 : 129;
    std::vector<Vec3> c;
    for (int k = 0; k < n; ++k) c.push_back(edge.geometry->eval(t.lo + t.length() * k / (n - 1)).x);
    out.push_back(std::move(c));
  }
  return out;
}

bool MeshViews::in_region(const std::array<int, 4>& tet) const {
  const auto& nodes = file_.mesh.boundary.nodes;
  Vec3 c = Vec3::Zero();
  for (int v : tet) {
    if (outer_node_[static_cast<std::size_t>(v)]) return false;
    c += nodes[static_cast<std::size_t>(v)] / 4.0;
  }
  return inside(region_, c);
}

Panel MeshViews::surface() const {
  const auto& b = file_.mesh.boundary;
  Panel p;
  p.points = b.nodes;
  for (std::size_t i : body_tris_) {
    const auto& bf = b.faces[i];
    p.triangles.push_back(bf.nodes);
    std::set<int> faces;
    for (const auto& c : bf.cells) faces.insert(c.face);
    p.triangle_colours.push_back(traversing_ > 0 ? (faces.size() > 1 ? kTraversing : kOrdinary)
                                                 : palette(bf.cells.front().face));
  }
  p.curves = cad_curves();
  p.markers = gs_points_;
  p.title = "nefem: " + count(body_tris_.size(), "triangles") + ", " +
            count(traversing_, "traversing") + ", " + count(gs_points_.size(), "GS-points");
  if (traversing_ > 0) {
    p.legend = {{"traversing (" + std::to_string(traversing_) + ")", kTraversing},
                {"ordinary (" + std::to_string(body_tris_.size() - traversing_) + ")", kOrdinary},
                {"GS-points and swallowed CAD vertices", p.marker_colour}};
  }
  return p;
}

Panel MeshViews::standard_surface(const std::vector<Vec3>& nodes,
                                  const std::vector<std::array<int, 3>>& triangles,
                                  const std::vector<int>& faces) const {
  Panel p;
  p.points = nodes;
  p.triangles = triangles;
  for (int f : faces) p.triangle_colours.push_back(palette(f));
  p.curves = cad_curves();
  return p;
}

Panel MeshViews::clip() const {
  const auto& nodes = file_.mesh.boundary.nodes;
  Panel p;
  p.points = nodes;
  std::size_t n[3] = {0, 0, 0};
  for (std::size_t t = 0; t < file_.mesh.tets.size(); ++t) {
    if (!in_region(file_.mesh.tets[t])) continue;
    const int kind = t < file_.tet_kinds.size() ? std::clamp<int>(file_.tet_kinds[t], 0, 2) : 0;
    p.tets.push_back(file_.mesh.tets[t]);
    p.tet_colours.push_back(kind == 0 ? kStraight : kind == 1 ? kFaceCone : kSplit);
    ++n[kind];
  }
  const Vec3 c = body_box_.centre();
  p.clip = ClipPlane{c, Vec3(0, 1, 0)};
  p.title = "volume mesh clipped at y = " + number(c.y()) + (farfield_ ? " (near the body)" : "");
  p.legend = {{"straight tets (" + std::to_string(n[0]) + ")", kStraight},
              {"curved: cones from a face (" + std::to_string(n[1]) + ")", kFaceCone},
              {"curved: split tets (" + std::to_string(n[2]) + ")", kSplit}};
  return p;
}

Panel MeshViews::layer() const {
  const auto& b = file_.mesh.boundary;
  Panel p;
  p.points = b.nodes;
  const Vec3 c = body_box_.centre();
  std::size_t layer = 0;
  for (std::size_t t = 0; t < file_.mesh.tets.size(); ++t) {
    if (t >= file_.tet_kinds.size() || file_.tet_kinds[t] == 0 || !in_region(file_.mesh.tets[t]))
      continue;
    p.tets.push_back(file_.mesh.tets[t]);
    p.tet_colours.push_back(kLayer);
    ++layer;
  }
  p.clip = ClipPlane{c, Vec3(1, 0, 0)};
  for (std::size_t i : body_tris_) {
    const auto& tri = b.faces[i].nodes;
    const double x =
        (b.nodes[static_cast<std::size_t>(tri[0])] + b.nodes[static_cast<std::size_t>(tri[1])] +
         b.nodes[static_cast<std::size_t>(tri[2])])
            .x() /
        3;
    if (x < c.x()) continue;
    p.triangles.push_back(tri);
    p.triangle_colours.push_back(kSurface);
  }
  p.curves = cad_curves();
  p.title = "NEFEM layer: curved tets, clipped at x = " + number(c.x());
  p.legend = {{"layer (curved) tets (" + std::to_string(layer) + ")", kLayer},
              {"surface mesh", kSurface}};
  return p;
}

}  // namespace nefem::io
