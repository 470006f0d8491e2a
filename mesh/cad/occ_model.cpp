// OpenCASCADE adapter: reading files, sewing, orienting, topology extraction, reference figures.
#include <BRepAlgoAPI_Cut.hxx>
#include <BRepBndLib.hxx>
#include <BRepBuilderAPI_MakeSolid.hxx>
#include <BRepBuilderAPI_NurbsConvert.hxx>
#include <BRepBuilderAPI_Sewing.hxx>
#include <BRepCheck_Analyzer.hxx>
#include <BRepGProp.hxx>
#include <BRepLib.hxx>
#include <BRepPrimAPI_MakeBox.hxx>
#include <BRepPrimAPI_MakeSphere.hxx>
#include <BRepTools.hxx>
#include <BRepTools_WireExplorer.hxx>
#include <BRep_Builder.hxx>
#include <BRep_Tool.hxx>
#include <Bnd_Box.hxx>
#include <GProp_GProps.hxx>
#include <IFSelect_WorkLibrary.hxx>
#include <IGESControl_Reader.hxx>
#include <Interface_Check.hxx>
#include <Interface_CheckIterator.hxx>
#include <Interface_InterfaceModel.hxx>
#include <Interface_Static.hxx>
#include <Message.hxx>
#include <Message_Messenger.hxx>
#include <Message_PrinterOStream.hxx>
#include <STEPControl_Reader.hxx>
#include <Standard_Failure.hxx>
#include <StepGeom_BSplineCurveWithKnots.hxx>
#include <StepGeom_BSplineCurveWithKnotsAndRationalBSplineCurve.hxx>
#include <StepGeom_BSplineSurfaceWithKnots.hxx>
#include <StepGeom_BSplineSurfaceWithKnotsAndRationalBSplineSurface.hxx>
#include <StepGeom_Direction.hxx>
#include <StepGeom_RationalBSplineCurve.hxx>
#include <StepGeom_RationalBSplineSurface.hxx>
#include <StepShape_BrepWithVoids.hxx>
#include <StepShape_EdgeLoop.hxx>
#include <TopExp.hxx>
#include <TopExp_Explorer.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Compound.hxx>
#include <TopoDS_Shell.hxx>
#include <TopoDS_Solid.hxx>
#include <XSControl_WorkSession.hxx>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <map>
#include <mutex>
#include <numbers>
#include <set>
#include <sstream>
#include <utility>

#include "core/error.hpp"
#include "mesh/cad/face_figures.hpp"
#include "mesh/cad/heal.hpp"
#include "mesh/cad/iges_precheck.hpp"
#include "mesh/cad/occ_adapter.hpp"
#include "mesh/cad/occ_geometry.hpp"

namespace nefem::cad {

Model::Model() : impl_(std::make_unique<Impl>()) {}
Model::~Model() = default;
Model::Model(Model&&) noexcept = default;
Model& Model::operator=(Model&&) noexcept = default;

const void* Model::native_shape() const {
  return &impl_->shape;
}

std::vector<int> Model::face_edges(int f) const {
  std::set<int> s;
  for (const Loop& l : face(f).loops) s.insert(l.edges.begin(), l.edges.end());
  return {s.begin(), s.end()};
}

std::vector<int> Model::edge_faces(int e) const {
  std::set<int> s;
  for (const EdgeUse& u : edge(e).uses) s.insert(u.face);
  return {s.begin(), s.end()};
}

std::vector<int> Model::free_edges() const {
  std::vector<int> out;
  for (int e = 0; e < num_edges(); ++e)
    if (!edges_[e].degenerate && edges_[e].uses.size() < 2) out.push_back(e);
  return out;
}

double Model::min_curve_length() const {
  double m = INFINITY;
  for (const Edge& e : edges_)
    if (!e.degenerate) m = std::min(m, e.length);
  return std::isfinite(m) ? m : 0.0;
}

double Model::max_edge_gap() const {
  double m = 0;
  for (const Edge& e : edges_) m = std::max(m, e.gap);
  return m;
}

double Model::max_curve_length() const {
  double m = 0;
  for (const Edge& e : edges_)
    if (!e.degenerate) m = std::max(m, e.length);
  return m;
}

std::string brep_text(const Model& m, const std::vector<int>& faces) {
  TopoDS_Shape s = m.impl().shape;
  if (!faces.empty()) {
    BRep_Builder b;
    TopoDS_Compound c;
    b.MakeCompound(c);
    for (int f : faces) {
      if (f < 0 || f >= m.num_faces())
        throw_bad_usage(m.name() + ": face " + std::to_string(f) + " does not exist");
      b.Add(c, m.impl().faces(f + 1));
    }
    s = c;
  }
  std::ostringstream os;
  BRepTools::Write(s, os);
  return os.str();
}

void quiet_occt_messages() {
  static std::once_flag once;  // the messenger is OpenCASCADE's process-wide state
  std::call_once(once, [] {
    const Handle(Message_Messenger)& m = Message::DefaultMessenger();
    m->RemovePrinters(STANDARD_TYPE(Message_PrinterOStream));
  });
}

// ------------------------------------------------------------------------------------------
class ModelBuilder {
 public:
  static Model build(const TopoDS_Shape& shape, const std::string& name, ModelSource source,
                     const std::optional<ReferenceFigures>& closed_form, bool heal_gaps) {
    Model m;
    m.name_ = name;
    m.source_ = source;
    Model::Impl& impl = *m.impl_;
    impl.shape = shape;
    TopExp::MapShapes(shape, TopAbs_FACE, impl.faces);
    TopExp::MapShapes(shape, TopAbs_EDGE, impl.edges);
    TopExp::MapShapes(shape, TopAbs_VERTEX, impl.vertices);
    for (TopExp_Explorer ex(shape, TopAbs_SOLID); ex.More(); ex.Next()) ++m.num_solids_;

    Bnd_Box bb;
    BRepBndLib::AddOptimal(shape, bb, false, false);
    if (bb.IsVoid()) throw_bad_input(name + ": the model has no geometry (empty bounding box)");
    double x0, y0, z0, x1, y1, z1;
    bb.Get(x0, y0, z0, x1, y1, z1);
    m.bbox_ = {{x0, y0, z0}, {x1, y1, z1}};
    m.tol_.size = m.bbox_.diagonal();

    m.vertices_.resize(impl.vertices.Extent());
    for (int i = 1; i <= impl.vertices.Extent(); ++i) {
      const gp_Pnt p = BRep_Tool::Pnt(TopoDS::Vertex(impl.vertices(i)));
      m.vertices_[i - 1].x = {p.X(), p.Y(), p.Z()};
    }

    std::map<const Standard_Transient*, int> curve_ids;
    m.edges_.resize(impl.edges.Extent());
    for (int i = 1; i <= impl.edges.Extent(); ++i) {
      const TopoDS_Edge e = TopoDS::Edge(impl.edges(i).Oriented(TopAbs_FORWARD));
      Edge& edge = m.edges_[i - 1];
      TopoDS_Vertex a, b;
      TopExp::Vertices(e, a, b);
      edge.v0 = a.IsNull() ? -1 : impl.vertices.FindIndex(a) - 1;
      edge.v1 = b.IsNull() ? -1 : impl.vertices.FindIndex(b) - 1;
      edge.degenerate = BRep_Tool::Degenerated(e) || !BRep_Tool::IsGeometric(e);
      edge.tolerance = BRep_Tool::Tolerance(e);
      if (edge.v0 >= 0) m.vertices_[edge.v0].edges.push_back(i - 1);
      if (edge.v1 >= 0 && edge.v1 != edge.v0) m.vertices_[edge.v1].edges.push_back(i - 1);
      if (edge.degenerate) continue;
      auto geom = std::make_unique<OccCurve>(e);
      edge.length = geom->length();
      edge.geometry = std::move(geom);
      TopLoc_Location loc;
      double f, l;
      const Handle(Geom_Curve) c = BRep_Tool::Curve(e, loc, f, l);
      edge.curve = curve_ids.try_emplace(c.get(), static_cast<int>(curve_ids.size())).first->second;
    }
    m.num_distinct_curves_ = static_cast<int>(curve_ids.size());
    m.num_curves_ = static_cast<int>(std::count_if(m.edges_.begin(), m.edges_.end(),
                                                   [](const Edge& e) { return !e.degenerate; }));

    std::map<const Standard_Transient*, int> surface_ids;
    m.faces_.resize(impl.faces.Extent());
    const double tol = m.tol_.length();
    for (int i = 1; i <= impl.faces.Extent(); ++i) {
      // Keep the face's orientation as it sits in the shell: that is what "outward" means.
      TopoDS_Face f;
      for (TopExp_Explorer ex(shape, TopAbs_FACE); ex.More(); ex.Next())
        if (ex.Current().IsSame(impl.faces(i))) {
          f = TopoDS::Face(ex.Current());
          break;
        }
      Face& face = m.faces_[i - 1];
      face.geometry = std::make_unique<OccFace>(f, tol);
      TopLoc_Location loc;
      const Handle(Geom_Surface) s = BRep_Tool::Surface(f, loc);
      face.surface =
          surface_ids.try_emplace(s.get(), static_cast<int>(surface_ids.size())).first->second;
      const TopoDS_Wire outer = BRepTools::OuterWire(f);
      for (TopExp_Explorer wx(f, TopAbs_WIRE); wx.More(); wx.Next()) {
        const TopoDS_Wire w = TopoDS::Wire(wx.Current());
        Loop loop;
        loop.outer = w.IsSame(outer);
        const int loop_id = static_cast<int>(face.loops.size());
        for (BRepTools_WireExplorer we(w, f); we.More(); we.Next()) {
          const TopoDS_Edge& ce = we.Current();
          const int eid = impl.edges.FindIndex(ce) - 1;
          double t0, t1;
          Handle(Geom2d_Curve) pc = BRep_Tool::CurveOnSurface(ce, f, t0, t1);
          EdgeUse use;
          use.face = i - 1;
          use.loop = loop_id;
          use.forward = ce.Orientation() == TopAbs_FORWARD;
          use.range = {t0, t1};
          if (!pc.IsNull()) use.pcurve = std::make_shared<OccPCurve>(pc);
          Edge& edge = m.edges_[eid];
          loop.edges.push_back(eid);
          loop.uses.push_back(static_cast<int>(edge.uses.size()));
          edge.uses.push_back(std::move(use));
        }
        face.loops.push_back(std::move(loop));
      }
    }
    m.num_surfaces_ = static_cast<int>(surface_ids.size());
    for (Edge& edge : m.edges_) edge.gap = measure_gap(m.faces_, edge);
    m.heal_gaps_ = heal_gaps;
    // Closed: at least one solid, no free edges, positive volume. The file's figures are taken
    // before healing (integrate_figures judges by the gaps whether its faces meet).
    m.reference_ = integrate_figures(m);
    if (heal_gaps) {
      const double on_surface = 1e-12 * m.tol_.size;
      m.healed_ = heal_by_traces(m.faces_, m.edges_, m.vertices_, m.tol_.length(), on_surface);
      const std::vector<HealedEdge> more = heal_by_intersections(
          m.faces_, m.edges_, m.vertices_, 0.1 * on_surface, on_surface, 10 * on_surface);
      m.healed_.insert(m.healed_.end(), more.begin(), more.end());
      std::sort(m.healed_.begin(), m.healed_.end(),
                [](const HealedEdge& a, const HealedEdge& b) { return a.edge < b.edge; });
    }

    if (!m.healed_.empty()) {
      // The file's figures are of the faces before healing; the healed faces' own are computed
      // on nefem's geometry (face_figures.hpp), their volume only where the faces now meet.
      if (std::optional<ReferenceFigures> own = own_figures(m.faces_, m.edges_, m.bbox_)) {
        m.reference_.file_volume = m.reference_.volume;
        m.reference_.file_area = m.reference_.area;
        if (m.num_solids_ == 0 || !(m.max_edge_gap() <= m.tol_.length())) {
          own->volume = m.reference_.volume;
          own->volume_by_faces = false;
        }
        own->file_volume = m.reference_.file_volume;
        own->file_area = m.reference_.file_area;
        m.reference_ = std::move(*own);
      }
    }
    m.closed_ = m.num_solids_ > 0 && m.free_edges().empty() && m.reference_.volume > 0;
    if (closed_form) {
      ReferenceFigures integrated = std::move(m.reference_);
      m.reference_ = *closed_form;
      m.reference_.face_area = std::move(integrated.face_area);
      m.reference_.faces_by_tensor_rule = integrated.faces_by_tensor_rule;
      m.reference_.faces_by_green_rule = integrated.faces_by_green_rule;
    }
    for (int f = 0; f < m.num_faces(); ++f)
      m.reference_.face_area_bound.push_back(loop_closure_bound(m.faces_, m.edges_, f));
    return m;
  }
};

Model build_model(const TopoDS_Shape& shape, const std::string& name, ModelSource source,
                  const std::optional<ReferenceFigures>& closed_form, const LoadOptions& options) {
  Model m = ModelBuilder::build(shape, name, source, closed_form, options.heal_gaps);
  if (!m.closed() && !options.allow_open) {
    const auto fe = m.free_edges();
    std::string what = m.num_solids() == 0 ? "an open shell" : "a solid that is not closed";
    std::string detail;
    if (!fe.empty()) {
      const Edge& e = m.edge(fe.front());
      detail = ", " + std::to_string(fe.size()) + " free edge(s), e.g. edge " +
               std::to_string(fe.front()) + " of face " +
               (e.uses.empty() ? std::string("?") : std::to_string(e.uses.front().face));
    }
    throw_bad_input(name + ": " + what + detail +
                    "; a volume is needed. Close the model in CAD (or raise the sewing tolerance),"
                    " or pass --allow-open to summarise the surfaces only");
  }
  return m;
}

// ------------------------------------------------------------------------------------------
namespace {

std::string lower_ext(const std::filesystem::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

// The failures of the session's complete check list (the parser's syntax errors, unresolved or
// ill-typed references, and the semantic checks' failures): how many, and the first one's text.
std::pair<int, std::string> load_failures(STEPControl_Reader& reader) {
  int n = 0;
  std::string first;
  Interface_CheckIterator checks = reader.WS()->ModelCheckList();
  for (checks.Start(); checks.More(); checks.Next()) {
    const Handle(Interface_Check)& c = checks.Value();
    if (c.IsNull() || !c->HasFailed()) continue;
    if (n++ == 0) first = c->CFail(1);
  }
  return {n, first};
}

// The list OpenCASCADE's semantic check of a STEP entity reads that the file left empty, or
// nullptr. The parser records no failure for an empty list "()", but leaves the entity's array
// handle null, and the checks that IFSelect_WorkSession::SetModel runs on every entity (those
// RWStepAP214_GeneralModule::CheckCase dispatches to) dereference it: DIRECTION('',()) is a
// SEGV in StepGeom_Direction::NbDirectionRatios under RWStepGeom_RWDirection::Check; an empty
// EDGE_LOOP or knot list crashes the same way (StepShape_EdgeLoop::EdgeListValue,
// StepGeom_BSplineCurveWithKnots::NbKnots).
const char* empty_checked_list(const Handle(Standard_Transient) & e);

// The name of the first list that is null, or nullptr.
const char* first_null(std::initializer_list<std::pair<bool, const char*>> lists) {
  for (const auto& [null, name] : lists)
    if (null) return name;
  return nullptr;
}

// A complex B-spline entity (with knots and rational): both parts, then the lists of each.
const char* empty_in_parts(const Handle(Standard_Transient) & with_knots, const char* knots_name,
                           const Handle(Standard_Transient) & rational, const char* rational_name) {
  if (const char* part =
          first_null({{with_knots.IsNull(), knots_name}, {rational.IsNull(), rational_name}}))
    return part;
  const char* list = empty_checked_list(with_knots);
  return list ? list : empty_checked_list(rational);
}

const char* empty_checked_list(const Handle(Standard_Transient) & e) {
  if (const auto d = Handle(StepGeom_Direction)::DownCast(e))
    return first_null({{d->DirectionRatios().IsNull(), "direction_ratios"}});
  if (const auto l = Handle(StepShape_EdgeLoop)::DownCast(e))
    return first_null({{l->EdgeList().IsNull(), "edge_list"}});
  if (const auto v = Handle(StepShape_BrepWithVoids)::DownCast(e))
    return first_null({{v->Voids().IsNull(), "voids"}});
  if (const auto c = Handle(StepGeom_BSplineCurve)::DownCast(e)) {
    if (c->ControlPointsList().IsNull()) return "control_points_list";
    if (const auto k = Handle(StepGeom_BSplineCurveWithKnots)::DownCast(e))
      return first_null({{k->KnotMultiplicities().IsNull(), "knot_multiplicities"},
                         {k->Knots().IsNull(), "knots"}});
    if (const auto r = Handle(StepGeom_RationalBSplineCurve)::DownCast(e))
      return first_null({{r->WeightsData().IsNull(), "weights_data"}});
    if (const auto kr = Handle(StepGeom_BSplineCurveWithKnotsAndRationalBSplineCurve)::DownCast(e))
      return empty_in_parts(kr->BSplineCurveWithKnots(), "b_spline_curve_with_knots",
                            kr->RationalBSplineCurve(), "rational_b_spline_curve");
  } else if (const auto f = Handle(StepGeom_BSplineSurface)::DownCast(e)) {
    if (f->ControlPointsList().IsNull()) return "control_points_list";
    if (const auto k = Handle(StepGeom_BSplineSurfaceWithKnots)::DownCast(e))
      return first_null({{k->UMultiplicities().IsNull(), "u_multiplicities"},
                         {k->VMultiplicities().IsNull(), "v_multiplicities"},
                         {k->UKnots().IsNull(), "u_knots"},
                         {k->VKnots().IsNull(), "v_knots"}});
    if (const auto r = Handle(StepGeom_RationalBSplineSurface)::DownCast(e))
      return first_null({{r->WeightsData().IsNull(), "weights_data"}});
    if (const auto kr =
            Handle(StepGeom_BSplineSurfaceWithKnotsAndRationalBSplineSurface)::DownCast(e))
      return empty_in_parts(kr->BSplineSurfaceWithKnots(), "b_spline_surface_with_knots",
                            kr->RationalBSplineSurface(), "rational_b_spline_surface");
  }
  return nullptr;
}

// Reads a STEP file into the reader's session as XSControl_Reader::ReadFile does (the parse,
// then IFSelect_WorkSession::SetModel, then InitTransferReader), but refuses the file between
// the parse and SetModel, whose semantic checks of every entity dereference what the parser
// left null: when the parser recorded failures (a syntax error or a bad reference nulls the
// parameter: the fuzz finding was a SEGV in StepGeom_Direction::NbDirectionRatios under
// RWStepGeom_RWDirection::Check), or a list such a check reads is empty (empty_checked_list).
void read_step(STEPControl_Reader& reader, const std::string& path) {
  const Handle(XSControl_WorkSession)& ws = reader.WS();
  Handle(Interface_InterfaceModel) model;
  if (ws->WorkLibrary()->ReadFile(path.c_str(), model, ws->Protocol()) != 0 || model.IsNull())
    throw_bad_input(path +
                    ": not a readable STEP file (parse failed); re-export it as AP203/AP214");
  const auto label = [&](int i) {
    return std::string(model->StringLabel(model->Value(i))->ToCString());
  };
  int n = 0;
  std::string first;
  for (int i = 0; i <= model->NbEntities(); ++i) {
    const Handle(Interface_Check)& c = i == 0 ? model->GlobalCheck(true) : model->Check(i, true);
    if (c.IsNull() || !c->HasFailed()) continue;
    if (n++ == 0) first = (i > 0 ? "entity " + label(i) + ": " : std::string()) + c->CFail(1);
  }
  const auto refuse_failures = [&](int failures, const std::string& what) {
    if (failures > 0)
      throw_bad_input(path + ": damaged STEP file, " + std::to_string(failures) +
                      " parse failure(s), the first: " + what +
                      "; repair it or re-export it as AP203/AP214");
  };
  refuse_failures(n, first);
  for (int i = 1; i <= model->NbEntities(); ++i)
    if (const char* list = empty_checked_list(model->Value(i)))
      throw_bad_input(path + ": damaged STEP file, entity " + label(i) + " (" +
                      model->Value(i)->DynamicType()->Name() + ") leaves its list " + list +
                      " empty; repair it or re-export it as AP203/AP214");
  ws->SetModel(model);
  ws->SetLoadedFile(path.c_str());
  ws->InitTransferReader(4);
  // OpenCASCADE's translator, too, dereferences the null entities of a failed parse (a segfault
  // in StepToGeom / StepToTopoDS); the complete check list also holds the semantic failures.
  // (IGES is not checked so: real files, like the ONERA wing's, carry benign parse failures.)
  const auto [failures, what] = load_failures(reader);
  refuse_failures(failures, what);
}

TopoDS_Shape read_file(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw_bad_input(path + ": no such file; check the path (built-in models are builtin:NAME)");
  if (!fs::is_regular_file(path, ec)) throw_bad_input(path + ": not a regular file");
  if (fs::file_size(path, ec) == 0) throw_bad_input(path + ": the file is empty");
  if (!std::ifstream(path).good()) throw_bad_input(path + ": cannot be read (permissions?)");
  const std::string ext = lower_ext(path);
  TopoDS_Shape shape;
  if (ext == ".step" || ext == ".stp") {
    STEPControl_Reader reader;
    read_step(reader, path);
    if (reader.TransferRoots() == 0 || reader.NbShapes() == 0)
      throw_bad_input(path + ": the STEP file holds no shape that can be transferred");
    shape = reader.OneShape();
  } else if (ext == ".iges" || ext == ".igs") {
    // OpenCASCADE's IGES parser writes through a stale pointer when parameter data come before
    // any directory entry (iges_precheck.hpp); such a file holds no entity, so it is refused.
    if (const int line = iges_parameters_before_directory(path); line > 0)
      throw_bad_input(path + ": damaged IGES file, line " + std::to_string(line) +
                      " starts the parameter data section (P) before any directory entry (D),"
                      " so no entity can be read; the sections must run S, G, D, P, T: repair"
                      " the file or re-export it");
    IGESControl_Reader reader;
    if (reader.ReadFile(path.c_str()) != IFSelect_RetDone)
      throw_bad_input(path + ": not a readable IGES file (parse failed)");
    if (reader.TransferRoots() == 0 || reader.NbShapes() == 0)
      throw_bad_input(path + ": the IGES file holds no shape that can be transferred");
    shape = reader.OneShape();
  } else if (ext == ".brep" || ext == ".brp") {
    BRep_Builder builder;
    if (!BRepTools::Read(shape, path.c_str(), builder) || shape.IsNull())
      throw_bad_input(path + ": not a readable OpenCASCADE BREP file");
  } else {
    throw_bad_input(path + ": unknown extension '" + ext +
                    "'; nefem reads .step/.stp, .iges/.igs and .brep/.brp");
  }
  if (shape.IsNull()) throw_bad_input(path + ": the file holds no shape");
  return shape;
}

int count(const TopoDS_Shape& s, TopAbs_ShapeEnum kind) {
  int n = 0;
  for (TopExp_Explorer ex(s, kind); ex.More(); ex.Next()) ++n;
  return n;
}

double signed_volume(const TopoDS_Shape& s) {
  GProp_GProps vp;
  BRepGProp::VolumeProperties(s, vp, 1e-12);
  return vp.Mass();
}

// Solids as they are; loose faces and shells are sewn, and every closed shell becomes a solid
// oriented outward. Shells left open are kept (the caller decides whether that is an error).
TopoDS_Shape make_solids(const TopoDS_Shape& shape, double sew_tol) {
  if (count(shape, TopAbs_SOLID) > 0) {
    BRep_Builder b;
    TopoDS_Compound c;
    b.MakeCompound(c);
    int n = 0;
    TopoDS_Shape single;
    for (TopExp_Explorer ex(shape, TopAbs_SOLID); ex.More(); ex.Next(), ++n) {
      TopoDS_Solid s = TopoDS::Solid(ex.Current());
      if (signed_volume(s) < 0) s.Reverse();
      b.Add(c, s);
      single = s;
    }
    return n == 1 ? single : TopoDS_Shape(c);
  }
  if (count(shape, TopAbs_FACE) == 0) return shape;
  BRepBuilderAPI_Sewing sew(sew_tol);
  for (TopExp_Explorer ex(shape, TopAbs_FACE); ex.More(); ex.Next()) sew.Add(ex.Current());
  sew.Perform();
  TopoDS_Shape sewn = sew.SewedShape();
  if (count(sewn, TopAbs_SHELL) == 0) {  // a lone face (a closed sphere patch, say): shell it
    BRep_Builder sb;
    TopoDS_Shell sh;
    sb.MakeShell(sh);
    for (TopExp_Explorer ex(sewn, TopAbs_FACE); ex.More(); ex.Next()) sb.Add(sh, ex.Current());
    sh.Closed(BRep_Tool::IsClosed(sh));
    sewn = sh;
  }
  BRep_Builder b;
  TopoDS_Compound c;
  b.MakeCompound(c);
  int solids = 0, shells = 0;
  TopoDS_Shape single;
  for (TopExp_Explorer ex(sewn, TopAbs_SHELL); ex.More(); ex.Next()) {
    const TopoDS_Shell sh = TopoDS::Shell(ex.Current());
    ++shells;
    if (BRep_Tool::IsClosed(sh)) {
      BRepBuilderAPI_MakeSolid mk(sh);
      if (mk.IsDone()) {
        TopoDS_Solid s = mk.Solid();
        BRepLib::OrientClosedSolid(s);
        if (signed_volume(s) < 0) s.Reverse();
        b.Add(c, s);
        single = s;
        ++solids;
        continue;
      }
    }
    b.Add(c, sh);
    single = sh;
  }
  return (shells == 1) ? single : TopoDS_Shape(c);
}

}  // namespace

Model load_model(const std::string& spec, const LoadOptions& options) {
  quiet_occt_messages();
  try {
    if (spec.rfind("builtin:", 0) == 0) {
      std::optional<ReferenceFigures> ref;
      TopoDS_Shape s = make_builtin_shape(spec.substr(8), ref);
      if (options.convert_to_nurbs) s = BRepBuilderAPI_NurbsConvert(s, true).Shape();
      return build_model(s, spec, ModelSource::Builtin, ref, options);
    }
    const TopoDS_Shape raw = read_file(spec);
    Bnd_Box bb;
    BRepBndLib::AddOptimal(raw, bb, false, false);
    if (bb.IsVoid()) throw_bad_input(spec + ": the file holds no geometry");
    const double size = std::sqrt(bb.SquareExtent());
    TopoDS_Shape shape = make_solids(raw, options.sew_rel_tolerance * size);
    if (options.convert_to_nurbs) shape = BRepBuilderAPI_NurbsConvert(shape, true).Shape();
    return build_model(shape, spec, ModelSource::File, std::nullopt, options);
  } catch (const Standard_Failure& f) {
    throw_bad_input(spec + ": OpenCASCADE failed to process the model (" +
                    std::string(f.GetMessageString()) + "); the file may be corrupt");
  }
}

Model load_brep_text(const std::string& text, const std::string& name, const LoadOptions& options,
                     const std::optional<ReferenceFigures>& reference) {
  quiet_occt_messages();
  std::istringstream in(text);
  BRep_Builder builder;
  TopoDS_Shape shape;
  try {
    BRepTools::Read(shape, in, builder);
  } catch (const Standard_Failure& f) {
    throw_bad_input(name + ": the embedded B-rep is not readable (" +
                    std::string(f.GetMessageString()) + ")");
  }
  if (shape.IsNull()) throw_bad_input(name + ": the embedded B-rep is empty or corrupt");
  try {  // as load_model: OpenCASCADE's failures while building the model are bad input too
    return build_model(shape, name, ModelSource::File, reference, options);
  } catch (const Standard_Failure& f) {
    throw_bad_input(name + ": OpenCASCADE failed to process the embedded B-rep (" +
                    std::string(f.GetMessageString()) + "); the file may be corrupt");
  }
}

// ------------------------------------------------------------------------------------------
FarfieldSpec parse_farfield(const std::string& text) {
  const auto colon = text.find(':');
  const std::string kind = text.substr(0, colon);
  FarfieldSpec spec;
  if (kind == "box")
    spec.shape = FarfieldShape::Box;
  else if (kind == "sphere")
    spec.shape = FarfieldShape::Sphere;
  else
    throw_bad_usage("--farfield '" + text + "': expected box:K or sphere:K, e.g. box:10");
  if (colon == std::string::npos) throw_bad_usage("--farfield '" + text + "': missing factor K");
  try {
    std::size_t used = 0;
    spec.factor = std::stod(text.substr(colon + 1), &used);
    if (used != text.size() - colon - 1) throw std::invalid_argument("trailing");
  } catch (const std::exception&) {
    throw_bad_usage("--farfield '" + text + "': K must be a number, e.g. box:10");
  }
  if (!(spec.factor > 1)) throw_bad_usage("--farfield '" + text + "': K must be > 1");
  return spec;
}

Model make_farfield(const Model& body, const FarfieldSpec& spec) {
  if (!body.closed())
    throw_bad_input(body.name() + ": a farfield domain needs a closed body; this one is open");
  const double L = body.bbox().max_extent();
  const Vec3 c = body.bbox().centre();
  const double half = 0.5 * spec.factor * L;
  TopoDS_Shape outer;
  ReferenceFigures ref;
  ref.closed_form = body.reference().closed_form;
  if (spec.shape == FarfieldShape::Box) {
    const Vec3 e = body.bbox().extent();
    if (half <= 0.5 * e.maxCoeff())
      throw_bad_usage("--farfield box:K: K is too small to enclose the body");
    outer = BRepPrimAPI_MakeBox(gp_Pnt(c.x() - half, c.y() - half, c.z() - half), 2 * half,
                                2 * half, 2 * half)
                .Shape();
    ref.volume = 8 * half * half * half;
    ref.area = 24 * half * half;
  } else {
    if (half <= 0.5 * body.bbox().diagonal())
      throw_bad_usage("--farfield sphere:K: K is too small to enclose the body");
    outer = BRepPrimAPI_MakeSphere(gp_Pnt(c.x(), c.y(), c.z()), half).Shape();
    ref.volume = 4.0 / 3.0 * std::numbers::pi * half * half * half;
    ref.area = 4 * std::numbers::pi * half * half;
  }
  ref.volume -= body.reference().volume;
  ref.area += body.reference().area;
  ref.estimate = body.reference().estimate;  // relative to the body's figures: an upper bound
  BRepAlgoAPI_Cut cut(outer, *static_cast<const TopoDS_Shape*>(body.native_shape()));
  if (!cut.IsDone() || cut.HasErrors())
    throw Error(ErrorKind::MeshingFailure, body.name() + ": the farfield boolean cut failed");
  TopoDS_Shape domain = make_solids(cut.Shape(), 0);
  // Outer boundary in closed form minus the body's reference figures: more accurate than
  // integrating over the big cut solid. Exact when the body's figures are exact.
  LoadOptions lo;
  lo.heal_gaps = body.heal_gaps();
  return build_model(domain, body.name() + " in farfield", ModelSource::Farfield, ref, lo);
}

}  // namespace nefem::cad
