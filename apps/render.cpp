// nefem render MESH.nefem.h5 --view surface|layer|clip -o F.png: a software rasteriser
// (orthographic, z-buffer, flat shading, mesh edges), so pictures need no GPU or display.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <memory>

#include "apps/commands.hpp"
#include "apps/common.hpp"
#include "core/error.hpp"
#include "mesh/io/nefem_file.hpp"
#include "mesh/io/png.hpp"

namespace nefem::app {
namespace {

struct RenderArgs {
  std::string mesh, view = "surface", output;
  int width = 1200, height = 900;
  bool json = false, quiet = false;
};

struct Tri {
  std::array<Vec3, 3> x;
  std::array<std::uint8_t, 3> colour;
};

std::array<std::uint8_t, 3> palette(int i) {
  static const std::array<std::array<std::uint8_t, 3>, 10> p = {{{76, 114, 176}, {221, 132, 82}, {85, 168, 104},
                                                                  {196, 78, 82}, {129, 114, 179}, {147, 120, 96},
                                                                  {218, 139, 195}, {140, 140, 140}, {204, 185, 116},
                                                                  {100, 181, 205}}};
  return p[static_cast<std::size_t>(i) % p.size()];
}

class Canvas {
 public:
  Canvas(const RenderArgs& a, const Vec3& eye_dir, const std::vector<Tri>& tris)
      : img_(a.width, a.height), depth_(static_cast<std::size_t>(a.width) * a.height, std::numeric_limits<double>::infinity()) {
    e_ = eye_dir.normalized();
    const Vec3 f = -e_;
    r_ = f.cross(Vec3(0, 0, 1)).normalized();
    u_ = r_.cross(f);
    Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
    for (const Tri& t : tris)
      for (const Vec3& x : t.x) lo = lo.cwiseMin(x), hi = hi.cwiseMax(x);
    c_ = 0.5 * (lo + hi);
    double sx = 1e-300, sy = 1e-300;
    for (const Tri& t : tris)
      for (const Vec3& x : t.x) sx = std::max(sx, std::abs((x - c_).dot(r_))), sy = std::max(sy, std::abs((x - c_).dot(u_)));
    scale_ = 0.46 * std::min(a.width / sx, a.height / sy);
  }

  void fill(const Tri& t) {
    std::array<Vec3, 3> p;
    for (int k = 0; k < 3; ++k) p[k] = project(t.x[k]);
    const Vec3 n = (t.x[1] - t.x[0]).cross(t.x[2] - t.x[0]).normalized();
    const double shade = 0.3 + 0.7 * std::abs(n.dot((e_ + 0.4 * u_ + 0.3 * r_).normalized()));
    const int x0 = std::max(0, (int)std::floor(std::min({p[0].x(), p[1].x(), p[2].x()})));
    const int x1 = std::min(img_.width - 1, (int)std::ceil(std::max({p[0].x(), p[1].x(), p[2].x()})));
    const int y0 = std::max(0, (int)std::floor(std::min({p[0].y(), p[1].y(), p[2].y()})));
    const int y1 = std::min(img_.height - 1, (int)std::ceil(std::max({p[0].y(), p[1].y(), p[2].y()})));
    const double area = edge(p[0], p[1], p[2]);
    if (std::abs(area) < 1e-12) return;
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const Vec3 q(x + 0.5, y + 0.5, 0);
        const double w0 = edge(p[1], p[2], q) / area, w1 = edge(p[2], p[0], q) / area, w2 = 1 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const double z = w0 * p[0].z() + w1 * p[1].z() + w2 * p[2].z();
        // Darken near the triangle's edges: the mesh lines.
        const double edge_dist = std::min({w0 * std::abs(area) / (p[1] - p[2]).head<2>().norm(),
                                           w1 * std::abs(area) / (p[2] - p[0]).head<2>().norm(),
                                           w2 * std::abs(area) / (p[0] - p[1]).head<2>().norm()});
        const double k = shade * (edge_dist < 0.7 ? 0.45 : 1.0);
        auto& d = depth_[static_cast<std::size_t>(y) * img_.width + x];
        if (z >= d) continue;
        d = z;
        img_.set(x, y, static_cast<std::uint8_t>(t.colour[0] * k), static_cast<std::uint8_t>(t.colour[1] * k),
                 static_cast<std::uint8_t>(t.colour[2] * k));
      }
  }
  const io::Image& image() const { return img_; }

 private:
  Vec3 project(const Vec3& x) const {
    const Vec3 d = x - c_;
    return {0.5 * img_.width + scale_ * d.dot(r_), 0.5 * img_.height - scale_ * d.dot(u_), -d.dot(e_)};
  }
  static double edge(const Vec3& a, const Vec3& b, const Vec3& c) {
    return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
  }
  io::Image img_;
  std::vector<double> depth_;
  Vec3 e_, r_, u_, c_;
  double scale_ = 1;
};

int run_render(const RenderArgs& a) {
  Progress progress(a.quiet);
  if (a.view != "surface" && a.view != "layer" && a.view != "clip")
    throw_bad_usage("--view '" + a.view + "': expected surface, layer or clip");
  if (a.width < 16 || a.height < 16 || a.width > 8000 || a.height > 8000) throw_bad_usage("--size: 16..8000 pixels");
  const io::NefemFile f = io::read(a.mesh);
  const auto& nodes = f.mesh.boundary.nodes;
  // A farfield's outer faces would hide the body: leave out boundary faces lying on the
  // domain's bounding box.
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (const Vec3& x : nodes) lo = lo.cwiseMin(x), hi = hi.cwiseMax(x);
  const double tol = 1e-9 * (hi - lo).norm();
  auto on_box = [&](const Vec3& x) {
    for (int d = 0; d < 3; ++d)
      if (std::abs(x[d] - lo[d]) <= tol || std::abs(x[d] - hi[d]) <= tol) return true;
    return false;
  };
  const bool farfield = f.spacing_json.find("\"farfield\":\"\"") == std::string::npos;
  std::vector<Tri> tris;
  static constexpr int kFaces[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  const std::array<std::array<std::uint8_t, 3>, 3> kind_colour = {{{205, 205, 205}, {235, 150, 60}, {200, 60, 60}}};
  Vec3 eye(1.0, -1.6, 1.1);
  if (a.view == "surface") {
    for (const auto& bf : f.mesh.boundary.faces) {
      const Tri t{{nodes[bf.nodes[0]], nodes[bf.nodes[1]], nodes[bf.nodes[2]]}, palette(bf.cells.front().face)};
      if (farfield && on_box(t.x[0]) && on_box(t.x[1]) && on_box(t.x[2])) continue;
      tris.push_back(t);
    }
  } else {
    // clip: the tets on one side of the mid-plane y = c; layer: the curved tets near the body.
    // In a farfield domain both look at the body: the box around its boundary, grown by half.
    Vec3 blo = lo, bhi = hi;
    if (farfield) {
      blo = Vec3::Constant(1e300), bhi = Vec3::Constant(-1e300);
      for (const auto& bf : f.mesh.boundary.faces)
        for (int v : bf.nodes)
          if (!on_box(nodes[v])) blo = blo.cwiseMin(nodes[v]), bhi = bhi.cwiseMax(nodes[v]);
      const Vec3 grow = 0.5 * (bhi - blo);
      blo -= grow, bhi += grow;
    }
    const double cy = 0.5 * (blo.y() + bhi.y());
    for (std::size_t t = 0; t < f.mesh.tets.size(); ++t) {
      const auto& tet = f.mesh.tets[t];
      const int kind = t < f.tet_kinds.size() ? f.tet_kinds[t] : 0;
      Vec3 c = Vec3::Zero();
      bool outer = false;
      for (int v : tet) c += nodes[v] / 4.0, outer = outer || (farfield && on_box(nodes[v]));
      if (a.view == "clip" && c.y() > cy) continue;
      if (farfield && ((c - blo).minCoeff() < 0 || (bhi - c).minCoeff() < 0)) continue;
      if (a.view == "layer" && (kind == 0 || outer)) continue;
      for (const auto& fc : kFaces)
        tris.push_back({{nodes[tet[fc[0]]], nodes[tet[fc[1]]], nodes[tet[fc[2]]]}, kind_colour[std::clamp(kind, 0, 2)]});
    }
    if (a.view == "clip") eye = Vec3(0.35, 1.0, 0.45);  // looking at the cut face (normal +y)
  }
  if (tris.empty()) throw_bad_input(a.mesh + ": nothing to draw in the " + a.view + " view");
  Canvas canvas(a, eye, tris);
  for (const Tri& t : tris) canvas.fill(t);
  io::write_png(canvas.image(), a.output);
  progress.say("render", a.view + " view of " + std::to_string(tris.size()) + " triangles -> " + a.output);
  if (a.json) print_json({{"output", a.output}, {"view", a.view}, {"triangles", tris.size()}});
  return 0;
}

}  // namespace

void register_render(CLI::App& app, Commands& cmds) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* sub = app.add_subcommand("render", "draw a mesh as a PNG picture");
  sub->add_option("mesh", a->mesh, "a .nefem.h5 file")->required();
  sub->add_option("--view", a->view, "surface (boundary by CAD face), layer (curved tets) or clip (cut at mid-plane)");
  sub->add_option("-o,--output", a->output, "output .png")->required();
  sub->add_option("--width", a->width, "pixels (default 1200)");
  sub->add_option("--height", a->height, "pixels (default 900)");
  sub->add_flag("--json", a->json, "print one JSON object on stdout");
  sub->add_flag("--quiet", a->quiet, "no progress on stderr");
  sub->callback([a, &cmds] { cmds.run = [a] { return run_render(*a); }; });
}

}  // namespace nefem::app
