// nefem — pictures and plots as PNG files, drawn by VTK (the adapter: VTK and Xlib stay in
// vtk_render.cpp; nothing here includes them).
//
// A Picture is one or more Panels side by side, each a scene in model coordinates: coloured
// triangles, tets (drawn as the outer faces of the tets a crinkle clip keeps), polylines and
// points. Every panel gets the same fixed camera: a parallel (orthographic) projection along
// Picture::view through the centre of the bounding box of all panels, so the same input gives the
// same picture and panels side by side are at one scale (the scale fits every drawn point).
//
// Display. Debian's VTK 9.1 renders through GLX only (it is built without EGL and OSMesa), so
// it needs an X server. The functions here use $DISPLAY when it can be opened; otherwise they
// start a private Xvfb for the duration of the call (`Xvfb -displayfd`, output discarded) and
// stop it afterwards. Neither found: Error(BadUsage) naming the remedy (install xvfb, as
// `./run deps` does, or run under `xvfb-run -a`). Not thread-safe.
//
// Output files are written atomically (path + ".tmp.<pid>", then rename); a failed write throws
// Error(BadUsage) naming the path and leaves no temporary file behind.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "core/vec.hpp"

namespace nefem::io {

/// A colour, each channel in [0, 1].
struct Rgb {
  double r = 0, g = 0, b = 0;
};

struct LegendEntry {
  std::string label;
  Rgb colour;
};

/// A plane n . (x - origin) = 0.
struct ClipPlane {
  Vec3 origin{0, 0, 0};
  Vec3 normal{0, 1, 0};
};

/// One scene. Triangles and tets index `points`; colours are one per triangle and per tet.
struct Panel {
  std::string title;  ///< drawn at the top of the panel (may be empty)
  std::vector<Vec3> points;
  std::vector<std::array<int, 3>> triangles;
  std::vector<Rgb> triangle_colours;
  std::vector<std::array<int, 4>> tets;
  std::vector<Rgb> tet_colours;
  /// Crinkle clip of the tets: a tet is kept when one of its vertices lies on the side of the
  /// plane opposite its normal (whole tets, as ParaView's "Crinkle clip"). None: all tets.
  std::optional<ClipPlane> clip;
  bool mesh_edges = true;                 ///< draw the edges of triangles and tets
  std::vector<std::vector<Vec3>> curves;  ///< polylines, e.g. sampled CAD edges
  Rgb curve_colour{0, 0, 0};
  double curve_width = 3;     ///< pixels
  std::vector<Vec3> markers;  ///< points, e.g. GS-points
  Rgb marker_colour{0.85, 0.05, 0.05};
  double marker_size = 9;  ///< pixels
  std::vector<LegendEntry> legend;
};

struct Picture {
  std::vector<Panel> panels;       ///< side by side, left to right; at least one
  int width = 1200, height = 900;  ///< pixels of the whole picture, 16..8000
  Vec3 view{-1, 1, 1};  ///< direction from the scene to the camera (isometric by default)
  Vec3 up{0, 0, 1};
};

/// Draws `picture` to a PNG file. Throws Error(BadUsage) on an empty picture, a size out of
/// range or an unwritable path; Error(BadInput) when a panel indexes a missing point or has no
/// colour per element; Error(Internal) when VTK reports an error while drawing.
void write_picture_png(const Picture& picture, const std::string& path);

enum class LineStyle { Solid, Dashed, Dotted, DashDot };

/// One line of a plot: points (x[i], y[i]); on a log axis, points with a value <= 0 are left out.
/// An empty label keeps the line out of the legend.
struct PlotSeries {
  std::string label;
  std::vector<double> x, y;
  Rgb colour;
  LineStyle style = LineStyle::Solid;
  bool markers = true;
};

struct Plot {
  std::string title, x_label, y_label;
  bool log_x = true, log_y = true;
  std::vector<PlotSeries> series;  ///< at least one with a drawable point
  int width = 1000, height = 750;  ///< pixels, 16..8000
};

/// Draws `plot` as an XY chart (VTK's vtkChartXY) with a legend, to a PNG file. Errors as
/// write_picture_png; a series with x.size() != y.size() is Error(BadInput).
void write_plot_png(const Plot& plot, const std::string& path);

/// What a PNG file holds, decoded by VTK's PNG reader (for tests and checks of outputs).
struct PngSummary {
  int width = 0, height = 0, channels = 0;
  std::size_t distinct_colours = 0;  ///< distinct pixel values
};
/// Throws Error(BadInput) naming the path when it is not a readable PNG file.
PngSummary read_png_summary(const std::string& path);

/// The colour `i` of a fixed palette of well-separated colours (cycling).
Rgb palette(int i);

}  // namespace nefem::io
