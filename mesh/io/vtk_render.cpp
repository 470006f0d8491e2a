// nefem — the VTK adapter: pictures and plots as PNG (vtk_render.hpp). VTK and Xlib are
// included here only (tests/architecture/check_includes.sh).
#include "mesh/io/vtk_render.hpp"

#include <X11/Xlib.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vtkActor.h>
#include <vtkActor2D.h>
#include <vtkAxis.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkChartLegend.h>
#include <vtkChartXY.h>
#include <vtkCommand.h>
#include <vtkContextScene.h>
#include <vtkContextView.h>
#include <vtkCoordinate.h>
#include <vtkDataSetSurfaceFilter.h>
#include <vtkDoubleArray.h>
#include <vtkExtractGeometry.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGReader.h>
#include <vtkPNGWriter.h>
#include <vtkPen.h>
#include <vtkPlane.h>
#include <vtkPlot.h>
#include <vtkPlotPoints.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkPolyDataMapper2D.h>
#include <vtkProperty.h>
#include <vtkProperty2D.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkTable.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>
#include <vtkUnstructuredGrid.h>
#include <vtkWindowToImageFilter.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <thread>
#include <unordered_set>

#include "core/error.hpp"
#include "mesh/io/atomic_file.hpp"

extern char** environ;

namespace nefem::io {
namespace {

// ---------------------------------------------------------------------------------------------
// The X display VTK draws on: $DISPLAY when it opens, else a private Xvfb for this call.
class XDisplay {
 public:
  explicit XDisplay(const std::string& what) {
    if (const char* d = std::getenv("DISPLAY"); d && *d) dpy_ = XOpenDisplay(d);
    // A display Xvfb has just reported can refuse the first connections when other Xvfb servers
    // start or stop beside it (two renders at once under ctest -j2 gave "cannot open Xvfb's
    // display :1"): a few tries, then a new server, before giving up.
    for (int attempt = 0; !dpy_; ++attempt) {
      std::string name;
      try {
        name = start_xvfb(what);
      } catch (...) {
        stop_xvfb();  // a server that did not report its display is not left running
        throw;
      }
      for (int k = 0; k < 20 && !dpy_; ++k) {
        if (k > 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
        dpy_ = XOpenDisplay(name.c_str());
      }
      if (dpy_) break;
      stop_xvfb();
      if (attempt == 2)
        throw no_display(ErrorKind::BadUsage, what,
                         "cannot open Xvfb's display " + name + " (3 servers tried)");
    }
  }
  ~XDisplay() {
    if (dpy_) XCloseDisplay(dpy_);
    stop_xvfb();
  }
  XDisplay(const XDisplay&) = delete;
  XDisplay& operator=(const XDisplay&) = delete;
  void* id() const { return dpy_; }

 private:
  // The error of `what` without a display, for the reason `why`.
  static Error no_display(ErrorKind kind, const std::string& what, const std::string& why) {
    const char* d = std::getenv("DISPLAY");
    return Error(kind, what + ": VTK needs an X display and none could be opened (DISPLAY='" +
                           std::string(d ? d : "") + "'), and no private Xvfb could be started (" +
                           why + "); install xvfb (./run deps does) or run under `xvfb-run -a`");
  }

  // Starts a private Xvfb and returns its display name once it reports one.
  std::string start_xvfb(const std::string& what) {
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0)
      throw no_display(ErrorKind::Internal, what, std::string("pipe: ") + std::strerror(errno));
    const int target = fds[1] == 3 ? 4 : 3;  // the fd Xvfb writes its display number to
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_adddup2(&fa, fds[1], target);
    const std::string fd_text = std::to_string(target);
    std::vector<std::string> args = {"Xvfb", "-displayfd",   fd_text,     "-screen",
                                     "0",    "1920x1200x24", "-nolisten", "tcp"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = -1;
    const int rc = posix_spawnp(&pid, "Xvfb", &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    close(fds[1]);
    if (rc != 0) {
      close(fds[0]);
      throw no_display(ErrorKind::BadUsage, what, std::string("Xvfb: ") + std::strerror(rc));
    }
    xvfb_ = pid;
    // Xvfb writes "N\n" once it accepts connections.
    std::string number;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (number.find('\n') == std::string::npos) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      pollfd p{fds[0], POLLIN, 0};
      if (left.count() <= 0 || poll(&p, 1, static_cast<int>(left.count())) <= 0) break;
      char buf[32];
      const ssize_t n = read(fds[0], buf, sizeof buf);
      if (n <= 0) break;
      number.append(buf, static_cast<std::size_t>(n));
    }
    close(fds[0]);
    if (number.find('\n') == std::string::npos)
      throw no_display(ErrorKind::BadUsage, what, "Xvfb did not report a display within 30 s");
    return ":" + number.substr(0, number.find('\n'));
  }

  void stop_xvfb() {
    if (xvfb_ <= 0) return;
    kill(xvfb_, SIGTERM);
    int status = 0;
    while (waitpid(xvfb_, &status, 0) < 0 && errno == EINTR) {
    }
    xvfb_ = -1;
  }

  Display* dpy_ = nullptr;
  pid_t xvfb_ = -1;
};

// The first error VTK reports on the objects it watches (VTK would only print it).
class ErrorCatcher : public vtkCommand {
 public:
  static ErrorCatcher* New() { return new ErrorCatcher; }
  void Execute(vtkObject*, unsigned long, void* data) override {
    if (message.empty()) message = data ? static_cast<const char*>(data) : "unknown VTK error";
  }
  void watch(vtkObject* o) { o->AddObserver(vtkCommand::ErrorEvent, this); }
  void check(const std::string& what) const {
    if (!message.empty()) throw Error(ErrorKind::Internal, what + ": VTK: " + message);
  }
  std::string message;
};

void check_size(int w, int h, const std::string& path) {
  if (w < 16 || h < 16 || w > 8000 || h > 8000)
    throw Error(ErrorKind::BadUsage, path + ": picture size " + std::to_string(w) + "x" +
                                         std::to_string(h) + " out of range; give 16..8000 pixels");
}

// Grabs the window and writes it as PNG, atomically.
void write_window_png(vtkRenderWindow* window, ErrorCatcher& errors, const std::string& path) {
  AtomicFile out(path);
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  errors.watch(grab);
  grab->Update();
  vtkNew<vtkPNGWriter> writer;
  errors.watch(writer);
  writer->SetFileName(out.temporary().c_str());
  writer->SetInputConnection(grab->GetOutputPort());
  errno = 0;
  writer->Write();
  const int err = errno;
  out.adopt();
  std::error_code ec;
  if (writer->GetErrorCode() != 0 || !std::filesystem::exists(out.temporary(), ec) ||
      std::filesystem::file_size(out.temporary(), ec) == 0)
    out.fail("cannot write the PNG file", err);
  errors.check(path);
  out.commit();
}

vtkSmartPointer<vtkUnsignedCharArray> colour_array(const std::vector<Rgb>& colours) {
  auto a = vtkSmartPointer<vtkUnsignedCharArray>::New();
  a->SetName("colour");
  a->SetNumberOfComponents(3);
  a->SetNumberOfTuples(static_cast<vtkIdType>(colours.size()));
  auto byte = [](double c) {
    return static_cast<unsigned char>(std::lround(255 * std::clamp(c, 0.0, 1.0)));
  };
  for (std::size_t i = 0; i < colours.size(); ++i) {
    const unsigned char v[3] = {byte(colours[i].r), byte(colours[i].g), byte(colours[i].b)};
    a->SetTypedTuple(static_cast<vtkIdType>(i), v);
  }
  return a;
}

vtkSmartPointer<vtkPoints> vtk_points(const std::vector<Vec3>& xs) {
  auto p = vtkSmartPointer<vtkPoints>::New();
  p->SetDataTypeToDouble();
  p->SetNumberOfPoints(static_cast<vtkIdType>(xs.size()));
  for (std::size_t i = 0; i < xs.size(); ++i) p->SetPoint(static_cast<vtkIdType>(i), xs[i].data());
  return p;
}

template <std::size_t N>
void check_cells(const std::vector<std::array<int, N>>& cells, std::size_t colours,
                 std::size_t points, const std::string& what) {
  if (colours != cells.size())
    throw Error(ErrorKind::BadInput, what + ": " + std::to_string(cells.size()) + " cells but " +
                                         std::to_string(colours) +
                                         " colours; give one colour per cell");
  for (std::size_t c = 0; c < cells.size(); ++c)
    for (int v : cells[c])
      if (v < 0 || static_cast<std::size_t>(v) >= points)
        throw Error(ErrorKind::BadInput, what + ": cell " + std::to_string(c) + " uses point " +
                                             std::to_string(v) + " of " + std::to_string(points));
}

void style_surface(vtkActor* actor, vtkPolyDataMapper* mapper, bool edges) {
  mapper->SetScalarModeToUseCellData();
  mapper->SetColorModeToDirectScalars();
  mapper->SetResolveCoincidentTopologyToPolygonOffset();
  mapper->SetRelativeCoincidentTopologyPolygonOffsetParameters(2, 2);
  vtkProperty* p = actor->GetProperty();
  p->SetInterpolationToFlat();
  p->SetAmbient(0.25);
  p->SetDiffuse(0.8);
  p->SetSpecular(0.0);
  if (edges) {
    p->EdgeVisibilityOn();
    p->SetEdgeColor(0.18, 0.18, 0.2);
    p->SetLineWidth(1.0);
  }
}

vtkSmartPointer<vtkActor> triangle_actor(const Panel& panel, vtkPoints* points) {
  vtkNew<vtkCellArray> cells;
  for (const auto& t : panel.triangles) {
    const vtkIdType ids[3] = {t[0], t[1], t[2]};
    cells->InsertNextCell(3, ids);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetPolys(cells);
  poly->GetCellData()->SetScalars(colour_array(panel.triangle_colours));
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputData(poly);
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  style_surface(actor, mapper, panel.mesh_edges);
  return actor;
}

vtkSmartPointer<vtkActor> tet_actor(const Panel& panel, vtkPoints* points, ErrorCatcher& errors) {
  vtkNew<vtkUnstructuredGrid> grid;
  grid->SetPoints(points);
  grid->Allocate(static_cast<vtkIdType>(panel.tets.size()));
  for (const auto& t : panel.tets) {
    const vtkIdType ids[4] = {t[0], t[1], t[2], t[3]};
    grid->InsertNextCell(VTK_TETRA, 4, ids);
  }
  grid->GetCellData()->SetScalars(colour_array(panel.tet_colours));
  vtkNew<vtkDataSetSurfaceFilter> surface;
  errors.watch(surface);
  vtkNew<vtkExtractGeometry> extract;
  if (panel.clip) {
    errors.watch(extract);
    vtkNew<vtkPlane> plane;
    plane->SetOrigin(panel.clip->origin.data());
    plane->SetNormal(panel.clip->normal.data());
    extract->SetInputData(grid);
    extract->SetImplicitFunction(plane);
    extract->ExtractInsideOn();
    extract->ExtractBoundaryCellsOn();
    surface->SetInputConnection(extract->GetOutputPort());
  } else {
    surface->SetInputData(grid);
  }
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputConnection(surface->GetOutputPort());
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  style_surface(actor, mapper, panel.mesh_edges);
  return actor;
}

vtkSmartPointer<vtkActor> curve_actor(const Panel& panel) {
  std::vector<Vec3> xs;
  vtkNew<vtkCellArray> lines;
  for (const auto& c : panel.curves) {
    if (c.size() < 2) continue;
    std::vector<vtkIdType> ids;
    for (const Vec3& x : c) ids.push_back(static_cast<vtkIdType>(xs.size())), xs.push_back(x);
    lines->InsertNextCell(static_cast<vtkIdType>(ids.size()), ids.data());
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(vtk_points(xs));
  poly->SetLines(lines);
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputData(poly);
  mapper->ScalarVisibilityOff();
  mapper->SetResolveCoincidentTopologyToPolygonOffset();
  mapper->SetRelativeCoincidentTopologyLineOffsetParameters(-2, -40);
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetColor(panel.curve_colour.r, panel.curve_colour.g, panel.curve_colour.b);
  actor->GetProperty()->SetLineWidth(static_cast<float>(panel.curve_width));
  actor->GetProperty()->LightingOff();
  return actor;
}

vtkSmartPointer<vtkActor> marker_actor(const Panel& panel) {
  vtkNew<vtkCellArray> verts;
  for (std::size_t i = 0; i < panel.markers.size(); ++i) {
    const vtkIdType id = static_cast<vtkIdType>(i);
    verts->InsertNextCell(1, &id);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(vtk_points(panel.markers));
  poly->SetVerts(verts);
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputData(poly);
  mapper->ScalarVisibilityOff();
  mapper->SetResolveCoincidentTopologyToPolygonOffset();
  mapper->SetRelativeCoincidentTopologyPointOffsetParameter(-60);
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetColor(panel.marker_colour.r, panel.marker_colour.g,
                                 panel.marker_colour.b);
  actor->GetProperty()->SetPointSize(static_cast<float>(panel.marker_size));
  actor->GetProperty()->RenderPointsAsSpheresOn();
  return actor;
}

// The legend, bottom left: a colour swatch and a dark label per entry (normalised viewport).
void add_legend(vtkRenderer* ren, const std::vector<LegendEntry>& entries) {
  const double x0 = 0.03, w = 0.022, h = 0.03, dy = 0.048;
  const std::size_t n = entries.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double y = 0.03 + dy * static_cast<double>(n - 1 - i);
    vtkNew<vtkPoints> pts;
    pts->InsertNextPoint(x0, y, 0), pts->InsertNextPoint(x0 + w, y, 0);
    pts->InsertNextPoint(x0 + w, y + h, 0), pts->InsertNextPoint(x0, y + h, 0);
    vtkNew<vtkCellArray> quad;
    const vtkIdType ids[4] = {0, 1, 2, 3};
    quad->InsertNextCell(4, ids);
    vtkNew<vtkPolyData> poly;
    poly->SetPoints(pts);
    poly->SetPolys(quad);
    vtkNew<vtkCoordinate> coord;
    coord->SetCoordinateSystemToNormalizedViewport();
    vtkNew<vtkPolyDataMapper2D> mapper;
    mapper->SetInputData(poly);
    mapper->SetTransformCoordinate(coord);
    vtkNew<vtkActor2D> swatch;
    swatch->SetMapper(mapper);
    swatch->GetProperty()->SetColor(entries[i].colour.r, entries[i].colour.g, entries[i].colour.b);
    ren->AddViewProp(swatch);
    vtkNew<vtkTextActor> label;
    label->SetInput(entries[i].label.c_str());
    label->GetTextProperty()->SetFontSize(18);
    label->GetTextProperty()->SetColor(0.1, 0.1, 0.1);
    label->GetTextProperty()->SetVerticalJustificationToCentered();
    label->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
    label->GetPositionCoordinate()->SetValue(x0 + w + 0.012, y + 0.5 * h);
    ren->AddViewProp(label);
  }
}

vtkSmartPointer<vtkTextActor> title_actor(const std::string& text) {
  auto t = vtkSmartPointer<vtkTextActor>::New();
  t->SetInput(text.c_str());
  vtkTextProperty* p = t->GetTextProperty();
  p->SetFontSize(22);
  p->SetColor(0.1, 0.1, 0.1);
  p->SetJustificationToCentered();
  p->SetVerticalJustificationToTop();
  t->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
  t->GetPositionCoordinate()->SetValue(0.5, 0.97);
  return t;
}

// Every point a panel draws (triangles, tets, curves, markers), for the camera's fit.
void add_drawn_points(const Panel& panel, std::vector<Vec3>& out) {
  for (const auto& t : panel.triangles)
    for (int v : t) out.push_back(panel.points[static_cast<std::size_t>(v)]);
  for (const auto& t : panel.tets)
    for (int v : t) out.push_back(panel.points[static_cast<std::size_t>(v)]);
  for (const auto& c : panel.curves) out.insert(out.end(), c.begin(), c.end());
  out.insert(out.end(), panel.markers.begin(), panel.markers.end());
}

// The fixed camera: parallel projection along `view` through the centre of the drawn points'
// box, scaled so that every drawn point is in view.
void set_camera(vtkCamera* cam, const Picture& pic, const std::vector<Vec3>& drawn, double aspect,
                bool titles) {
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (const Vec3& x : drawn) lo = lo.cwiseMin(x), hi = hi.cwiseMax(x);
  const Vec3 c = 0.5 * (lo + hi);
  const Vec3 d = pic.view.normalized();
  const Vec3 right = (-d).cross(pic.up).normalized();
  const Vec3 up = right.cross(-d).normalized();
  double half_w = 0, half_h = 0;
  for (const Vec3& x : drawn) {
    half_w = std::max(half_w, std::abs((x - c).dot(right)));
    half_h = std::max(half_h, std::abs((x - c).dot(up)));
  }
  const double diag = std::max((hi - lo).norm(), 1e-300);
  double scale = std::max(half_h, half_w / aspect) * 1.06;
  if (titles) scale *= 1.12;
  cam->ParallelProjectionOn();
  cam->SetFocalPoint(c.data());
  const Vec3 eye = c + 2 * diag * d;
  cam->SetPosition(eye.data());
  cam->SetViewUp(up.data());
  cam->SetParallelScale(std::max(scale, 1e-12 * diag));
  cam->SetClippingRange(0.5 * diag, 3.5 * diag);
}

}  // namespace

Rgb palette(int i) {
  static const Rgb p[] = {{0.30, 0.45, 0.69}, {0.87, 0.52, 0.32}, {0.33, 0.66, 0.41},
                          {0.77, 0.31, 0.32}, {0.51, 0.45, 0.70}, {0.58, 0.47, 0.38},
                          {0.85, 0.55, 0.76}, {0.55, 0.55, 0.55}, {0.80, 0.73, 0.45},
                          {0.39, 0.71, 0.80}};
  constexpr int n = sizeof p / sizeof p[0];
  return p[((i % n) + n) % n];
}

void write_picture_png(const Picture& pic, const std::string& path) {
  if (pic.panels.empty())
    throw Error(ErrorKind::BadUsage, path + ": a picture needs at least one panel");
  check_size(pic.width, pic.height, path);
  if (pic.view.norm() == 0 || pic.view.normalized().cross(pic.up).norm() < 1e-6)
    throw Error(ErrorKind::BadUsage,
                path + ": the view direction must be non-zero and not along `up`");
  std::vector<Vec3> drawn;
  for (std::size_t i = 0; i < pic.panels.size(); ++i) {
    const Panel& p = pic.panels[i];
    const std::string what = path + ": panel " + std::to_string(i);
    check_cells(p.triangles, p.triangle_colours.size(), p.points.size(), what + " triangles");
    check_cells(p.tets, p.tet_colours.size(), p.points.size(), what + " tets");
    add_drawn_points(p, drawn);
  }
  if (drawn.empty())
    throw Error(ErrorKind::BadInput, path + ": nothing to draw (every panel is empty)");

  XDisplay display(path);
  vtkNew<ErrorCatcher> errors;
  vtkNew<vtkRenderWindow> window;
  errors->watch(window);
  window->SetDisplayId(display.id());
  window->SetOffScreenRendering(1);
  window->SetMultiSamples(0);
  window->SetSize(pic.width, pic.height);
  const int n = static_cast<int>(pic.panels.size());
  const double aspect = (static_cast<double>(pic.width) / n) / pic.height;
  bool titles = false;
  for (const Panel& p : pic.panels) titles = titles || !p.title.empty();
  for (int i = 0; i < n; ++i) {
    const Panel& p = pic.panels[static_cast<std::size_t>(i)];
    vtkNew<vtkRenderer> ren;
    errors->watch(ren);
    ren->SetViewport(static_cast<double>(i) / n, 0, static_cast<double>(i + 1) / n, 1);
    ren->SetBackground(1, 1, 1);
    ren->UseFXAAOn();
    auto points = vtk_points(p.points);
    if (!p.triangles.empty()) ren->AddActor(triangle_actor(p, points));
    if (!p.tets.empty()) ren->AddActor(tet_actor(p, points, *errors));
    if (!p.curves.empty()) ren->AddActor(curve_actor(p));
    if (!p.markers.empty()) ren->AddActor(marker_actor(p));
    if (!p.title.empty()) ren->AddViewProp(title_actor(p.title));
    add_legend(ren, p.legend);
    set_camera(ren->GetActiveCamera(), pic, drawn, aspect, titles);
    ren->ResetCameraClippingRange();
    window->AddRenderer(ren);
  }
  window->Render();
  errors->check(path);
  write_window_png(window, *errors, path);
}

void write_plot_png(const Plot& plot, const std::string& path) {
  check_size(plot.width, plot.height, path);
  std::size_t drawable = 0;
  for (const PlotSeries& s : plot.series) {
    if (s.x.size() != s.y.size())
      throw Error(ErrorKind::BadInput, path + ": series '" + s.label + "' has " +
                                           std::to_string(s.x.size()) + " x values and " +
                                           std::to_string(s.y.size()) + " y values");
    for (std::size_t i = 0; i < s.x.size(); ++i)
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i]) && (!plot.log_x || s.x[i] > 0) &&
          (!plot.log_y || s.y[i] > 0))
        ++drawable;
  }
  if (drawable == 0) throw Error(ErrorKind::BadInput, path + ": the plot has no drawable point");

  XDisplay display(path);
  vtkNew<ErrorCatcher> errors;
  vtkNew<vtkContextView> view;
  vtkRenderWindow* window = view->GetRenderWindow();
  errors->watch(window);
  window->SetDisplayId(display.id());
  window->SetOffScreenRendering(1);
  window->SetMultiSamples(0);
  window->SetSize(plot.width, plot.height);
  view->GetRenderer()->SetBackground(1, 1, 1);
  vtkNew<vtkChartXY> chart;
  view->GetScene()->AddItem(chart);
  chart->SetTitle(plot.title);
  chart->GetTitleProperties()->SetFontSize(22);
  chart->GetTitleProperties()->SetColor(0.1, 0.1, 0.1);
  chart->SetShowLegend(true);
  chart->GetLegend()->SetHorizontalAlignment(vtkChartLegend::RIGHT);
  chart->GetLegend()->SetVerticalAlignment(vtkChartLegend::BOTTOM);
  chart->GetLegend()->GetLabelProperties()->SetFontSize(16);
  struct AxisSpec {
    int which;
    const std::string& label;
    bool log;
  };
  for (const AxisSpec& a : {AxisSpec{vtkAxis::BOTTOM, plot.x_label, plot.log_x},
                            AxisSpec{vtkAxis::LEFT, plot.y_label, plot.log_y}}) {
    vtkAxis* axis = chart->GetAxis(a.which);
    axis->SetTitle(a.label);
    axis->SetLogScale(a.log);
    axis->GetTitleProperties()->SetFontSize(18);
    axis->GetLabelProperties()->SetFontSize(15);
    axis->SetGridVisible(true);
  }
  std::vector<vtkSmartPointer<vtkTable>> tables;
  for (const PlotSeries& s : plot.series) {
    auto table = vtkSmartPointer<vtkTable>::New();
    vtkNew<vtkDoubleArray> xs, ys;
    xs->SetName("x");
    ys->SetName(s.label.empty() ? "y" : s.label.c_str());
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      if ((plot.log_x && s.x[i] <= 0) || (plot.log_y && s.y[i] <= 0)) continue;
      xs->InsertNextValue(s.x[i]);
      ys->InsertNextValue(s.y[i]);
    }
    if (xs->GetNumberOfTuples() == 0) continue;
    table->AddColumn(xs);
    table->AddColumn(ys);
    tables.push_back(table);
    vtkPlot* line = chart->AddPlot(vtkChart::LINE);
    line->SetInputData(table, 0, 1);
    line->SetLabel(s.label);
    line->SetLegendVisibility(!s.label.empty());
    line->SetColor(s.colour.r, s.colour.g, s.colour.b);
    line->SetWidth(2.5);
    const int pen[] = {vtkPen::SOLID_LINE, vtkPen::DASH_LINE, vtkPen::DOT_LINE,
                       vtkPen::DASH_DOT_LINE};
    const int marker[] = {vtkPlotPoints::CIRCLE, vtkPlotPoints::SQUARE, vtkPlotPoints::DIAMOND,
                          vtkPlotPoints::CROSS};
    const auto style = static_cast<std::size_t>(s.style);
    line->GetPen()->SetLineType(pen[style]);
    if (auto* pts = vtkPlotPoints::SafeDownCast(line)) {
      pts->SetMarkerStyle(s.markers ? marker[style] : vtkPlotPoints::NONE);
      pts->SetMarkerSize(8);
    }
  }
  window->Render();
  errors->check(path);
  write_window_png(window, *errors, path);
}

PngSummary read_png_summary(const std::string& path) {
  vtkNew<vtkPNGReader> reader;
  if (!std::filesystem::exists(path) || !reader->CanReadFile(path.c_str()))
    throw Error(ErrorKind::BadInput, path + ": not a readable PNG file");
  vtkNew<ErrorCatcher> errors;
  errors->watch(reader);
  reader->SetFileName(path.c_str());
  reader->Update();
  errors->check(path);
  vtkImageData* img = reader->GetOutput();
  vtkDataArray* scalars = img ? img->GetPointData()->GetScalars() : nullptr;
  if (!scalars) throw Error(ErrorKind::BadInput, path + ": the PNG file holds no pixels");
  int dims[3];
  img->GetDimensions(dims);
  PngSummary s;
  s.width = dims[0];
  s.height = dims[1];
  s.channels = scalars->GetNumberOfComponents();
  std::unordered_set<std::uint64_t> colours;
  for (vtkIdType i = 0; i < scalars->GetNumberOfTuples(); ++i) {
    std::uint64_t key = 0;
    for (int c = 0; c < s.channels && c < 4; ++c)
      key = (key << 16) | static_cast<std::uint64_t>(scalars->GetComponent(i, c));
    colours.insert(key);
  }
  s.distinct_colours = colours.size();
  return s;
}

}  // namespace nefem::io
