// Pictures and plots drawn by VTK (mesh/io/vtk_render.hpp, `nefem render`), headless: with no
// X display the adapter starts a private Xvfb. Every PNG is decoded by VTK's reader and must be
// of the asked size and non-uniform.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

#include "core/error.hpp"
#include "mesh/io/vtk_render.hpp"
#include "tests/support/errors.hpp"
#include "tests/support/run_cli.hpp"
#include "tests/support/temp_dir.hpp"

using namespace nefem;

namespace {

struct TempDir : test::TempDir {
  TempDir() : test::TempDir("nefem_render_test") {}
};

// One tet and its four faces, with a CAD-like curve and a marker.
io::Panel tet_panel() {
  io::Panel p;
  p.title = "one tet";
  p.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  p.triangles = {{0, 2, 1}, {0, 1, 3}};
  p.triangle_colours = {io::palette(0), io::palette(1)};
  p.tets = {{0, 1, 2, 3}};
  p.tet_colours = {io::palette(2)};
  p.curves = {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}};
  p.markers = {{0, 0, 1}};
  p.legend = {{"tet", io::palette(2)}};
  return p;
}

void check_png(const std::string& path, int w, int h) {
  const io::PngSummary s = io::read_png_summary(path);
  CHECK(s.width == w);
  CHECK(s.height == h);
  CHECK(s.channels == 3);
  CHECK(s.distinct_colours > 8);  // not a blank canvas: background, shades, edges, text
}

}  // namespace

TEST_CASE("render: a picture of a tet, drawn headlessly, decodes as a non-uniform PNG") {
  TempDir d;
  io::Picture pic;
  pic.panels = {tet_panel(), tet_panel()};
  pic.panels[1].clip = io::ClipPlane{{0.2, 0.2, 0.2}, {1, 0, 0}};
  pic.width = 640;
  pic.height = 360;
  io::write_picture_png(pic, d / "tet.png");
  check_png(d / "tet.png", 640, 360);
  CHECK(d.files() == std::vector<std::string>{"tet.png"});  // no temporary file left
}

TEST_CASE("render: the same picture twice gives the same pixels (fixed camera)") {
  TempDir d;
  io::Picture pic;
  pic.panels = {tet_panel()};
  pic.width = pic.height = 200;
  io::write_picture_png(pic, d / "a.png");
  io::write_picture_png(pic, d / "b.png");
  auto bytes = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  CHECK(bytes(d / "a.png").size() > 100);
  CHECK(bytes(d / "a.png") == bytes(d / "b.png"));
}

TEST_CASE("render: a convergence plot (vtkChartXY, log-log) decodes as a non-uniform PNG") {
  TempDir d;
  io::Plot plot;
  plot.title = "L2 error";
  plot.x_label = "h";
  plot.y_label = "error";
  plot.width = 500;
  plot.height = 400;
  for (int p = 1; p <= 2; ++p)
    for (io::LineStyle s : {io::LineStyle::Solid, io::LineStyle::Dashed}) {
      io::PlotSeries series{
          "p = " + std::to_string(p), {0.5, 0.25, 0.125}, {}, io::palette(p), s, true};
      for (double h : series.x)
        series.y.push_back((s == io::LineStyle::Solid ? 1 : 3) * std::pow(h, p + 1));
      plot.series.push_back(series);
    }
  plot.series.push_back({"left out on a log axis",
                         {0.0, -1.0},
                         {1.0, 2.0},
                         io::palette(5),
                         io::LineStyle::Dotted,
                         true});
  io::write_plot_png(plot, d / "plot.png");
  check_png(d / "plot.png", 500, 400);
}

TEST_CASE("render: bad pictures, plots and paths are errors naming the remedy") {
  TempDir d;
  io::Picture pic;
  CHECK(test::kind_of_error([&] { io::write_picture_png(pic, d / "x.png"); }) ==
        ErrorKind::BadUsage);
  pic.panels = {tet_panel()};
  pic.panels[0].tet_colours.clear();
  CHECK(test::kind_of_error([&] { io::write_picture_png(pic, d / "x.png"); }) ==
        ErrorKind::BadInput);
  pic.panels = {tet_panel()};
  pic.panels[0].triangles[0][1] = 7;
  CHECK(test::kind_of_error([&] { io::write_picture_png(pic, d / "x.png"); }) ==
        ErrorKind::BadInput);
  pic.panels = {tet_panel()};
  pic.width = 4;
  CHECK(test::kind_of_error([&] { io::write_picture_png(pic, d / "x.png"); }) ==
        ErrorKind::BadUsage);
  pic.width = 100;
  CHECK(test::kind_of_error([&] { io::write_picture_png(pic, d / "missing/x.png"); }) ==
        ErrorKind::BadUsage);
  io::Plot plot;
  plot.series = {{"bad", {1, 2}, {1}, {}, io::LineStyle::Solid, true}};
  CHECK(test::kind_of_error([&] { io::write_plot_png(plot, d / "p.png"); }) == ErrorKind::BadInput);
  plot.series = {{"nothing on log axes", {0}, {1}, {}, io::LineStyle::Solid, true}};
  CHECK(test::kind_of_error([&] { io::write_plot_png(plot, d / "p.png"); }) == ErrorKind::BadInput);
  CHECK(test::kind_of_error([&] { io::read_png_summary(d / "none.png"); }) == ErrorKind::BadInput);
  CHECK(d.files().empty());
}

TEST_CASE("render: nefem render draws every view of a small mesh") {
  TempDir d;
  const std::string mesh = d / "s.nefem.h5";
  const auto m = test::run_cli("mesh builtin:sphere --size 0.6 -o " + mesh + " --quiet");
  INFO(m.err);
  REQUIRE(m.code == 0);
  for (const std::string view : {"surface", "clip", "layer", "compare"}) {
    const std::string png = d / (view + ".png");
    const auto r = test::run_cli("render " + mesh + " --view " + view +
                                 " --width 480 --height 360 -o " + png + " --json --quiet");
    INFO(view << ": " << r.err);
    REQUIRE(r.code == 0);
    const auto j = nlohmann::json::parse(r.out);
    CHECK(j["output"] == png);
    check_png(png, 480, 360);
    if (view == "compare") CHECK(j["gmsh"]["triangles"].get<int>() > 0);
  }
  const auto bad = test::run_cli("render " + mesh + " --view sideways -o " + (d / "x.png"));
  CHECK(bad.code == 2);
}
