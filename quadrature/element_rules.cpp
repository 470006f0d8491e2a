#include "quadrature/element_rules.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <mutex>
#include <numeric>
#include <set>
#include <string>
#include <type_traits>
#include <unordered_map>

#include "core/bezier.hpp"
#include "core/error.hpp"
#include "core/parallel.hpp"
#include "mesh/volume/nefem_volume.hpp"

namespace nefem::quad {
namespace {

using volume::TetKind;

// Local faces of a positively oriented tet, outward, opposite vertex i.
constexpr int kFaces[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

std::string nodes_text(int a, int b) {
  return "(" + std::to_string(a) + ", " + std::to_string(b) + ")";
}

// Whether b is a rotation of a (same orientation).
bool same_cycle(const std::array<int, 3>& a, const std::array<int, 3>& b) {
  for (int k = 0; k < 3; ++k)
    if (a[0] == b[k] && a[1] == b[(k + 1) % 3] && a[2] == b[(k + 2) % 3]) return true;
  return false;
}

std::array<int, 3> sorted(std::array<int, 3> f) {
  std::sort(f.begin(), f.end());
  return f;
}

void merge(JacobianReport& into, const JacobianReport& r) {
  into.min_ratio = into.samples == 0 ? r.min_ratio : std::min(into.min_ratio, r.min_ratio);
  into.negative_points += r.negative_points;
  into.samples += r.samples;
}

// Validity of a tet's cones: the merged report; returns how many cones are invalid. `samples`:
// the bases of the cones, sampled (ConeBaseSamples, one per cone, empty where not taken), or null;
// bit for bit the same report either way.
int check_cones(const std::vector<ConeCell>& cones, const CellRules& rules, JacobianReport& report,
                const std::vector<ConeBaseSamples>* samples = nullptr) {
  report = {};
  int bad = 0;
  for (std::size_t k = 0; k < cones.size(); ++k) {
    const JacobianReport r = !samples || (*samples)[k].n.empty()
                                 ? validity(cones[k], rules)
                                 : validity((*samples)[k], cones[k].apex);
    merge(report, r);
    bad += r.valid() ? 0 : 1;
  }
  return bad;
}

// Ratio (min j / mean |j|, as validity() reports it) of one cone, for apex m; `rejected` as soon
// as a sample's j falls below `cut` (none does by default).
double ratio(const ConeBaseSamples& b, const Vec3& m,
             double cut = -std::numeric_limits<double>::infinity(),
             double rejected = -std::numeric_limits<double>::infinity()) {
  double lo = std::numeric_limits<double>::infinity(), sum_abs = 0;
  for (std::size_t i = 0; i < b.n.size(); ++i) {
    const double j = b.j_affine(i, m);
    if (j < cut) return rejected;
    lo = std::min(lo, j);
    sum_abs += std::abs(j);
  }
  return sum_abs > 0 ? lo / (sum_abs / double(b.n.size())) : -1;
}

// Bounds on a cone's mean |j| for any apex m, from sums taken once (c: a reference point):
//   mean |j(m)| <= mean |j(c)| + mean |n| |m - c|   (|j_k(m)| <= |j_k(c)| + |n_k| |m - c|),
//   mean |j(m)| >= mean j(m) = (sum nx - (sum n) . m) / N,
// each widened by 1e-9 of its size against round-off. A sample j_k < floor * upper (floor < 0),
// or j_k < floor * lower (floor >= 0), proves the cone's ratio <= floor before its other samples
// are seen.
struct MeanBounds {
  Vec3 c = Vec3::Zero(), sum_n = Vec3::Zero();
  double mean_jc = 0, sum_nx = 0, sum_abs_nx = 0, sum_abs_n = 0, count = 0;
  MeanBounds(const ConeBaseSamples& b, const Vec3& ref) : c(ref) {
    count = double(b.n.size());
    for (std::size_t i = 0; i < b.n.size(); ++i) {
      mean_jc += std::abs(b.j_affine(i, c));
      sum_n += b.n[i];
      sum_nx += b.nx[i];
      sum_abs_nx += std::abs(b.nx[i]);
      sum_abs_n += b.n[i].norm();
    }
    if (count > 0) mean_jc /= count;
  }
  double upper(const Vec3& m) const {
    const double u = mean_jc + sum_abs_n / std::max(count, 1.0) * (m - c).norm();
    return u + 1e-9 * (u + (sum_abs_nx + sum_abs_n * m.norm()) / std::max(count, 1.0));
  }
  double lower(const Vec3& m) const {
    if (count == 0) return 0;
    const double slack = 1e-9 * (sum_abs_nx + sum_abs_n * m.norm()) / count;
    return std::max(0.0, (sum_nx - sum_n.dot(m)) / count - slack);
  }
  /// A j below this proves the cone's ratio at m <= floor (finite).
  double cut(double floor, const Vec3& m) const {
    return floor < 0 ? floor * upper(m) : floor * lower(m);
  }
};

// Smallest ratio over the cones, for apex m. Without a floor (-inf) every cone's ratio is
// taken. With one, the cones are tried in `order` (`bounds`: one per cone) and a value <= floor
// is returned as soon as one cone's ratio is proven <= floor; when none is, the smallest ratio,
// with each cone's in `ratios`. Whether the result is > floor does not depend on the order, and
// neither does the smallest ratio (std::min skips NaN wherever it stands, so the order changes at
// most the sign of a zero result, which the callers' `>` does not see).
double score(const std::vector<const ConeBaseSamples*>& bases, const Vec3& m) {
  double worst = std::numeric_limits<double>::infinity();
  for (const auto* b : bases) worst = std::min(worst, ratio(*b, m));
  return worst;
}
double score(const std::vector<const ConeBaseSamples*>& bases,
             const std::vector<MeanBounds>& bounds, const std::vector<std::size_t>& order,
             const Vec3& m, double floor, std::vector<double>& ratios) {
  double worst = std::numeric_limits<double>::infinity();
  for (std::size_t i : order) {
    ratios[i] = ratio(*bases[i], m, bounds[i].cut(floor, m), floor);
    worst = std::min(worst, ratios[i]);
    if (worst <= floor) return worst;
  }
  return worst;
}

}  // namespace

// ---- edge curves and cells ------------------------------------------------------------------

void EdgeCurve::add_piece(const cad::Model& model, surface::SideKind kind, int face, int edge,
                          Piece p) {
  p.kind = kind;
  switch (kind) {
    case surface::SideKind::StraightUV:
    case surface::SideKind::CubicUV:
      if (face < 0 || face >= model.num_faces())
        throw_bad_input("edge curve: face " + std::to_string(face) + " is not a face of model " +
                        model.name());
      p.face = model.face(face).geometry.get();
      if (!p.face) throw_bad_input("edge curve: face " + std::to_string(face) + " has no geometry");
      break;
    case surface::SideKind::CadEdge:
      if (edge < 0 || edge >= model.num_edges())
        throw_bad_input("edge curve: edge " + std::to_string(edge) + " is not an edge of model " +
                        model.name());
      p.curve = model.edge(edge).geometry.get();
      if (!p.curve)
        throw_bad_input("edge curve: CAD edge " + std::to_string(edge) +
                        " is degenerate; a mesh edge cannot run along it");
      break;
  }
  const double ds = p.s1 - p.s0;
  const auto add = [&](double sigma) {
    const double s = p.s0 + sigma * ds;
    if (sigma > 1e-12 && sigma < 1 - 1e-12 && s > 1e-12 && s < 1 - 1e-12) breaks_.push_back(s);
  };
  if (p.curve) {
    if (p.t1 != p.t0)
      for (double t : p.curve->breaks()) add((t - p.t0) / (p.t1 - p.t0));
  } else if (kind == surface::SideKind::CubicUV) {
    // Where the cubic crosses a knot line: sampled, then bisected to round-off.
    const std::array<std::vector<double>, 2> lines = {p.face->u_breaks(), p.face->v_breaks()};
    for (int axis = 0; axis < 2; ++axis)
      for (double c : lines[axis]) {
        const auto f = [&](double s) { return bezier(p.cubic, s)[axis] - c; };
        for (double s : sampled_roots(f, f(0), f(1), 64, 0)) add(s);
      }
  } else {
    const std::array<std::vector<double>, 2> lines = {p.face->u_breaks(), p.face->v_breaks()};
    for (int axis = 0; axis < 2; ++axis) {
      const double a = p.uv0[axis], b = p.uv1[axis];
      for (double c : lines[axis])
        if ((a - c) * (b - c) < 0) add((c - a) / (b - a));
    }
  }
  if (!pieces_.empty()) breaks_.push_back(p.s0);
  pieces_.push_back(p);
  std::sort(breaks_.begin(), breaks_.end());
}

EdgeCurve::EdgeCurve(const cad::Model& model, const surface::EdgeCurveSpec& spec) {
  Piece p;
  p.uv0 = spec.uv0;
  p.uv1 = spec.uv1;
  p.t0 = spec.t0;
  p.t1 = spec.t1;
  p.cubic = spec.cubic;
  add_piece(model, spec.kind, spec.face, spec.edge, p);
}

EdgeCurve::EdgeCurve(const cad::Model& model, const surface::EdgeChain& chain) {
  if (chain.pieces.size() != chain.s.size() + 1)
    throw_bad_input("edge chain: " + std::to_string(chain.pieces.size()) + " sub-edges for " +
                    std::to_string(chain.s.size()) + " GS-points (expected one more)");
  for (std::size_t i = 0; i < chain.pieces.size(); ++i) {
    const surface::SubEdgeSpec& e = chain.pieces[i];
    Piece p;
    p.s0 = i == 0 ? 0.0 : chain.s[i - 1];
    p.s1 = i == chain.s.size() ? 1.0 : chain.s[i];
    if (!(p.s0 < p.s1) || p.s0 < 0 || p.s1 > 1)
      throw_bad_input("edge chain: its s_k are not increasing in (0,1) at sub-edge " +
                      std::to_string(i));
    p.uv0 = e.uv0;
    p.uv1 = e.uv1;
    p.t0 = e.t0;
    p.t1 = e.t1;
    p.cubic = e.cubic;
    add_piece(model, e.kind, e.face, e.edge, p);
  }
}

cad::CurvePoint EdgeCurve::eval(double s) const {
  std::size_t i = 0;
  while (i + 1 < pieces_.size() && s > pieces_[i].s1) ++i;
  const Piece& p = pieces_[i];
  const double ds = p.s1 - p.s0, sigma = (s - p.s0) / ds;
  if (p.curve) {
    const double dt = p.t1 - p.t0;
    const cad::CurvePoint c = p.curve->eval(p.t0 + sigma * dt);
    return {c.x, (dt / ds) * c.dt};
  }
  const bool cubic = p.kind == surface::SideKind::CubicUV;
  const Vec2 d = cubic ? bezier_deriv(p.cubic, sigma) : Vec2(p.uv1 - p.uv0);
  const cad::SurfacePoint q =
      p.face->eval(cubic ? bezier(p.cubic, sigma) : Vec2((1 - sigma) * p.uv0 + sigma * p.uv1));
  return {q.x, (d.x() * q.du + d.y() * q.dv) / ds};
}

bool EdgeCurve::straight() const {
  if (pieces_.size() != 1) return false;
  const Piece& p = pieces_.front();
  if (p.kind == surface::SideKind::CubicUV) return false;
  bool hint = false;
  if (p.curve) {
    hint = p.curve->is_straight();
  } else {
    const cad::SurfaceKind k = p.face->kind();
    hint = p.face->is_planar() || (p.uv0.x() == p.uv1.x() && (k == cad::SurfaceKind::Cylinder ||
                                                              k == cad::SurfaceKind::Cone ||
                                                              k == cad::SurfaceKind::Extrusion));
  }
  if (!hint) return false;
  const Vec3 a = eval(0).x, b = eval(1).x, chord = b - a;
  const double len = chord.norm();
  if (!(len > 0)) return false;
  for (int k = 1; k <= 7; ++k) {
    const double s = k / 8.0;
    const cad::CurvePoint c = eval(s);
    if ((c.x - ((1 - s) * a + s * b)).norm() > 1e-12 * len || (c.dt - chord).norm() > 1e-9 * len)
      return false;
  }
  return true;
}

std::vector<BlendedTriangle> interior_face_pieces(
    const std::array<int, 3>& f, const std::array<Vec3, 3>& x,
    const std::array<std::shared_ptr<const EdgeCurve>, 3>& curves, double tol) {
  std::array<BlendSide, 3> sides;
  std::array<std::vector<double>, 3> breaks;  // along each side's own direction
  bool curved = false;
  for (int k = 0; k < 3; ++k) {
    if (!curves[k]) continue;
    const bool reversed = f[k] > f[(k + 1) % 3];
    sides[k] = BlendSide{curves[k], reversed};
    curved = true;
    for (double s : curves[k]->breaks()) breaks[k].push_back(reversed ? 1 - s : s);
    std::sort(breaks[k].begin(), breaks[k].end());
  }
  if (!curved) return {};
  return split_at_breaks(BlendedTriangle(x, sides, tol), breaks);
}

SurfaceCell make_cell(const cad::Model& model, const surface::CellSpec& spec, double tol) {
  if (spec.face < 0 || spec.face >= model.num_faces())
    throw_bad_input("cell: face " + std::to_string(spec.face) + " is not a face of model " +
                    model.name());
  std::array<CellSide, 3> sides;
  double uv_slack = 0;
  for (int k = 0; k < 3; ++k) {
    const surface::CellSideSpec& s = spec.sides[k];
    switch (s.kind) {
      case surface::SideKind::StraightUV:
        sides[k] = CellSide::straight();
        break;
      case surface::SideKind::CubicUV:
        sides[k] = CellSide::cubic(s.cubic[0], s.cubic[1], s.cubic[2], s.cubic[3]);
        break;
      case surface::SideKind::CadEdge: {
        const std::string where =
            "cell on face " + std::to_string(spec.face) + ", side " + std::to_string(k);
        if (s.edge < 0 || s.edge >= model.num_edges())
          throw_bad_input(where + ": edge " + std::to_string(s.edge) + " is not an edge of model " +
                          model.name());
        const auto& uses = model.edge(s.edge).uses;
        if (s.use < 0 || s.use >= int(uses.size()))
          throw_bad_input(where + ": edge " + std::to_string(s.edge) + " has no use " +
                          std::to_string(s.use));
        if (uses[s.use].face != spec.face || !uses[s.use].pcurve)
          throw_bad_input(where + ": use " + std::to_string(s.use) + " of edge " +
                          std::to_string(s.edge) + " is not a pcurve on this face");
        sides[k] = CellSide::on_pcurve(uses[s.use].pcurve, s.t0, s.t1);
        // The pcurve's ends miss the corners (the nodes' (u,v) on the face, from C(t) or from a
        // CAD vertex, whose edges may all be loose) by as much as the file's gaps: a miss that S
        // maps within twice the model's largest measured gap is accepted, in (u,v) as the cell
        // measures it (crank_arm.brep at 12.5, simple_wing.brep at every size).
        const auto& g = *model.face(spec.face).geometry;
        const double gap = 2 * model.max_edge_gap() + tol * model.tolerances().size;
        for (int end = 0; end < 2; ++end) {
          const Vec2 p = uses[s.use].pcurve->eval(end == 0 ? s.t0 : s.t1);
          const Vec2& c = spec.uv[(k + end) % 3];
          if ((g.eval(p).x - g.eval(c).x).norm() <= gap)
            uv_slack = std::max(uv_slack, (p - c).cwiseAbs().maxCoeff());
        }
        break;
      }
    }
  }
  double scale = 1;  // as SurfaceCell measures its tolerance
  for (const auto& c : spec.uv) scale = std::max(scale, c.cwiseAbs().maxCoeff());
  return SurfaceCell(model.face(spec.face).geometry.get(), spec.uv, sides,
                     std::max(tol, 1.01 * uv_slack / scale));
}

// ---- ElementRules ---------------------------------------------------------------------------

struct ElementRules::Cache {
  std::mutex mutex;
  std::map<int, std::unique_ptr<const CellRules>> rules;
  std::map<std::pair<int, int>, VolumeRule> elements;
  std::map<std::pair<int, int>, FaceRule> faces;
};

struct ElementRules::Key {
  std::array<std::uint64_t, 12> x;           // vertex coordinates, bitwise, in the tet's order
  std::array<int, 4> faces;                  // boundary face on each local face, or -1
  std::array<std::pair<int, int>, 6> edges;  // each curved edge's key, (-1, -1) if straight
  bool misoriented;
  bool operator==(const Key&) const = default;
};

struct ElementRulesCache::Data {
  struct Hash {
    std::size_t operator()(const ElementRules::Key& k) const {
      std::uint64_t h = 1469598103934665603ull;
      const auto mix = [&](std::uint64_t v) { h = (h ^ v) * 1099511628211ull; };
      for (auto v : k.x) mix(v);
      for (int f : k.faces) mix(std::uint64_t(std::int64_t(f)));
      return h;
    }
  };
  struct Entry {
    ElementRules::Key key;
    ElementRules::Tet tet;
    JacobianReport report;
    bool held = false;  // not taken yet (straight tets are never held)
  };
  const cad::Model* model = nullptr;
  ElementRulesOptions options;
  std::vector<surface::BoundaryFace> faces;
  std::map<std::pair<int, int>, surface::EdgeCurveSpec> edges;
  std::map<std::pair<int, int>, surface::EdgeChain> chains;
  // The tets by their index in the old mesh: a change that keeps most tets where they were
  // (moved nodes, the rules of a round undone) finds them there; the others by key, in a hash
  // made on the first miss.
  std::vector<Entry> tets;
  std::unordered_map<ElementRules::Key, int, Hash> index;
  bool indexed = false;
  // What depends on the boundary alone (faces, edges, options), taken whole by a rebuild on it:
  // the faces' cells and their figures, the edge curves, the face look-up, the reference rules.
  std::vector<std::vector<SurfaceCell>> face_cells;
  std::shared_ptr<ElementRules::FaceSamples> face_samples;
  ElementValidity surface;  // surface_cells, negative_surface_cells, min_surface_ratio, breaks
  decltype(ElementRules::curved_) curved;
  decltype(ElementRules::face_of_) face_of;
  std::vector<char> face_node;
  std::map<int, std::unique_ptr<const CellRules>> cell_rules;
  // The boundary edges' end nodes and where they were (the curves' ends were checked there).
  std::vector<std::pair<int, Vec3>> ends;

  bool fits(const cad::Model& m, const ElementRulesOptions& o,
            const surface::BoundaryMesh& b) const {
    ElementRulesOptions same = o;  // the worker count does not change the results
    same.threads = options.threads;
    const auto same_place = [&](const std::pair<int, Vec3>& e) {
      return e.first < static_cast<int>(b.nodes.size()) &&
             std::memcmp(b.nodes[e.first].data(), e.second.data(), sizeof(Vec3)) == 0;
    };
    return model == &m && options == same && faces == b.faces && edges == b.edges &&
           chains == b.chains && std::all_of(ends.begin(), ends.end(), same_place);
  }
  bool take(int tet, const ElementRules::Key& k, ElementRules::Tet& t, JacobianReport& report) {
    int i = tet;
    if (i >= static_cast<int>(tets.size()) || !tets[i].held || !(tets[i].key == k)) {
      if (!indexed) {
        for (int j = 0; j < static_cast<int>(tets.size()); ++j)
          if (tets[j].held) index.emplace(tets[j].key, j);
        indexed = true;
      }
      const auto it = index.find(k);
      if (it == index.end() || !tets[it->second].held) return false;
      i = it->second;
    }
    Entry& e = tets[i];
    t = std::move(e.tet);
    report = e.report;
    e.held = false;
    return true;
  }
};

ElementRulesCache::ElementRulesCache() = default;
ElementRulesCache::~ElementRulesCache() = default;
ElementRulesCache::ElementRulesCache(ElementRulesCache&&) noexcept = default;
ElementRulesCache& ElementRulesCache::operator=(ElementRulesCache&&) noexcept = default;

// Moves (rules is an rvalue) or copies the rules' results into a new Data.
template <class Rules>
void ElementRulesCache::hold(Rules&& rules) {
  constexpr bool move = !std::is_lvalue_reference_v<Rules>;
  data_ = std::make_unique<Data>();
  const surface::BoundaryMesh& b = rules.mesh_->boundary;
  Data& d = *data_;
  d.model = rules.model_;
  d.options = rules.options_;
  d.faces = b.faces;
  d.edges = b.edges;
  d.chains = b.chains;
  d.tets.resize(rules.tets_.size());
  for (int tet = 0; tet < rules.num_tets(); ++tet) {
    auto& t = rules.tets_[tet];
    if (t.kind == TetKind::Straight) continue;
    Data::Entry& e = d.tets[tet];
    e.key = rules.key(tet, t);
    e.report = rules.validity_.tets[tet];
    e.held = true;
    if constexpr (move)
      e.tet = std::move(t);
    else
      e.tet = t;
  }
  const auto keep = [&](auto& from, auto& to) {
    if constexpr (move)
      to = std::move(from);
    else
      to = from;
  };
  keep(rules.face_cells_, d.face_cells);
  keep(rules.face_samples_, d.face_samples);
  keep(rules.curved_, d.curved);
  keep(rules.face_of_, d.face_of);
  keep(rules.face_node_, d.face_node);
  if constexpr (move) {
    rules.tets_.clear();
    d.cell_rules = std::move(rules.cache_->rules);  // the reference rules are not copied
  }
  const auto end_nodes = [&](const auto& edges) {
    for (const auto& entry : edges)
      for (int v : {entry.first.first, entry.first.second})
        if (0 <= v && v < static_cast<int>(b.nodes.size())) d.ends.emplace_back(v, b.nodes[v]);
  };
  end_nodes(b.edges);
  end_nodes(b.chains);
  std::sort(d.ends.begin(), d.ends.end(),
            [](const auto& x, const auto& y) { return x.first < y.first; });
  d.ends.erase(std::unique(d.ends.begin(), d.ends.end(),
                           [](const auto& x, const auto& y) { return x.first == y.first; }),
               d.ends.end());
  d.surface = rules.validity_;
  d.surface.tets.clear();
}

ElementRulesCache::ElementRulesCache(ElementRules&& rules) {
  hold(std::move(rules));
}
ElementRulesCache::ElementRulesCache(const ElementRules& rules) {
  hold(rules);
}

int ElementRulesCache::size() const {
  if (!data_) return 0;
  return static_cast<int>(std::count_if(data_->tets.begin(), data_->tets.end(),
                                        [](const Data::Entry& e) { return e.held; }));
}

ElementRules::~ElementRules() = default;
ElementRules::ElementRules(ElementRules&&) noexcept = default;
ElementRules& ElementRules::operator=(ElementRules&&) noexcept = default;

ElementRules::ElementRules(const cad::Model& model, const volume::VolumeMesh& mesh,
                           const ElementRulesOptions& options)
    : ElementRules(model, mesh, options, ElementRulesCache{}) {}

ElementRules::ElementRules(const cad::Model& model, const volume::VolumeMesh& mesh,
                           const ElementRulesOptions& options, ElementRulesCache&& previous)
    : ElementRules(model, mesh, options, std::move(previous), Presampled{}) {}

ElementRules::ElementRules(const cad::Model& model, const volume::VolumeMesh& mesh,
                           const ElementRulesOptions& options, ElementRulesCache&& previous,
                           Presampled presampled)
    : model_(&model),
      mesh_(&mesh),
      options_(options),
      presampled_(std::move(presampled)),
      cache_(std::make_unique<Cache>()) {
  if (presampled_.order != options.validity_order) presampled_.of = nullptr;
  ElementRulesCache::Data* const reuse =
      previous.data_ && previous.data_->fits(model, options, mesh.boundary) ? previous.data_.get()
                                                                            : nullptr;
  const auto& nodes = mesh.boundary.nodes;
  const int n = static_cast<int>(nodes.size());
  if (reuse) cache_->rules = std::move(reuse->cell_rules);
  const CellRules& check = rules(options.validity_order);
  endpoint_tol_ = std::max(options.endpoint_tol * std::max(model.tolerances().size, 1e-300),
                           2 * model.max_edge_gap());

  // Curved edges.
  const auto check_ends = [&](std::pair<int, int> key, const EdgeCurve& curve) {
    const auto [a, b] = key;
    const double miss =
        std::max((curve.eval(0).x - nodes[a]).norm(), (curve.eval(1).x - nodes[b]).norm());
    if (!(miss <= endpoint_tol_))
      throw_bad_input("boundary edge " + nodes_text(a, b) + ": its curve ends miss the nodes by " +
                      std::to_string(miss) + " (tolerance " + std::to_string(endpoint_tol_) +
                      "); orient it from the smaller node id to the larger");
  };
  if (reuse) {  // the same edges, ends where they were: the same curves
    curved_ = std::move(reuse->curved);
  } else {
    const auto check_order = [&](const std::pair<int, int>& key, const char* what) {
      const auto [a, b] = key;
      if (!(0 <= a && a < b && b < n))
        throw_bad_input(what + nodes_text(a, b) +
                        ": node ids out of order or out of range (nodes: " + std::to_string(n) +
                        ")");
    };
    for (const auto& [key, spec] : mesh.boundary.edges) {
      check_order(key, "boundary edge ");
      auto curve = std::make_shared<const EdgeCurve>(model, spec);
      check_ends(key, *curve);
      if (!(options.detect_straight_edges && curve->straight()))
        curved_.emplace(key, std::move(curve));
    }
    for (const auto& [key, chain] : mesh.boundary.chains) {
      check_order(key, "traversing edge ");
      if (mesh.boundary.edges.count(key))
        throw_bad_input("traversing edge " + nodes_text(key.first, key.second) +
                        " is also a one-piece boundary edge");
      auto curve = std::make_shared<const EdgeCurve>(model, chain);
      check_ends(key, *curve);
      curved_.emplace(key, std::move(curve));
    }
  }

  curved_node_.assign(n, 0);
  for (const auto& [key, curve] : curved_) curved_node_[key.first] = curved_node_[key.second] = 1;

  // Boundary faces and their cells.
  for (std::size_t f = 0; f < mesh.boundary.faces.size(); ++f)
    for (int v : mesh.boundary.faces[f].nodes)
      if (v < 0 || v >= n)
        throw_bad_input("boundary face " + std::to_string(f) + ": node id out of range");
  if (reuse) {  // the same faces: their cells, figures and look-up
    face_cells_ = std::move(reuse->face_cells);
    face_samples_ = std::move(reuse->face_samples);
    face_of_ = std::move(reuse->face_of);
    face_node_ = std::move(reuse->face_node);
    rebuilt_ = true;
    validity_.surface_cells = reuse->surface.surface_cells;
    validity_.negative_surface_cells = reuse->surface.negative_surface_cells;
    validity_.min_surface_ratio = reuse->surface.min_surface_ratio;
    validity_.breaks = reuse->surface.breaks;
  } else {
    face_node_.assign(n, 0);
    CellSplitter splitter(check);
    face_cells_.reserve(mesh.boundary.faces.size());
    for (std::size_t f = 0; f < mesh.boundary.faces.size(); ++f) {
      const auto& bf = mesh.boundary.faces[f];
      if (bf.cells.empty())
        throw_bad_input("boundary face " + std::to_string(f) + " has no integration cells");
      for (int v : bf.nodes) face_node_[v] = 1;
      if (!face_of_.emplace(sorted(bf.nodes), int(f)).second)
        throw_bad_input("boundary face " + std::to_string(f) + " repeats another face's nodes");
      std::vector<SurfaceCell> cells;
      for (const auto& c : bf.cells) splitter.split(make_cell(model, c), cells);
      for (const auto& cell : cells) {
        const JacobianReport r = orientation(cell, check);
        ++validity_.surface_cells;
        validity_.negative_surface_cells += r.valid() ? 0 : 1;
        validity_.min_surface_ratio = std::min(validity_.min_surface_ratio, r.min_ratio);
      }
      face_cells_.push_back(std::move(cells));
    }
    validity_.breaks = splitter.stats();
  }
  face_node_.resize(n, 0);
  if (!face_samples_) face_samples_ = std::make_shared<FaceSamples>(face_cells_.size());

  // Tets: classified in order (and taken from `previous` where they match), then the ones with
  // cones to build and check on options.threads workers, each writing only its own Tet and report.
  tets_.resize(mesh.tets.size());
  validity_.tets.resize(mesh.tets.size());
  struct Pending {
    int tet, opposite;
    bool face_cone;  // one boundary face, no curved edge at its opposite vertex
  };
  std::vector<Pending> pending;
  for (std::size_t ti = 0; ti < mesh.tets.size(); ++ti) {
    const int tet = static_cast<int>(ti);
    const auto& v = mesh.tets[ti];
    for (int x : v)
      if (x < 0 || x >= n) throw_bad_input("tet " + std::to_string(tet) + ": node id out of range");
    Tet& t = tets_[ti];
    int boundary = 0, opposite = -1;
    for (int i = 0; i < 4; ++i) {
      const std::array<int, 3> f = {v[kFaces[i][0]], v[kFaces[i][1]], v[kFaces[i][2]]};
      if (!face_node_[f[0]] || !face_node_[f[1]] || !face_node_[f[2]]) continue;
      const auto it = face_of_.find(sorted(f));
      if (it == face_of_.end()) continue;
      t.faces[i] = it->second;
      ++boundary;
      opposite = i;
      t.misoriented = t.misoriented || !same_cycle(f, mesh.boundary.faces[it->second].nodes);
    }
    bool any_curved = false, apex_curved = false;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j)
        if (curved_edge(v[i], v[j])) {
          any_curved = true;
          apex_curved = apex_curved || i == opposite || j == opposite;
        }
    JacobianReport& report = validity_.tets[ti];
    if (reuse && (boundary > 0 || any_curved) && reuse->take(tet, key(tet, t), t, report)) {
      ++reused_;
    } else if (boundary == 0 && !any_curved) {
      t.kind = TetKind::Straight;
      const auto x = vertices(tet);
      const double det = (x[1] - x[0]).dot((x[2] - x[0]).cross(x[3] - x[0]));
      report.min_ratio = det > 0 ? 1.0 : (det < 0 ? -1.0 : 0.0);
      report.negative_points = det > 0 ? 0 : 1;
      report.samples = 1;
      t.valid = det > 0;
      t.bad = t.valid ? 0 : 1;
    } else {
      pending.push_back({tet, opposite, boundary == 1 && !apex_curved});
    }
  }
  parallel_for(pending.size(), options.threads, [&](std::size_t k) {
    const Pending& p = pending[k];
    Tet& t = tets_[p.tet];
    JacobianReport& report = validity_.tets[p.tet];
    if (p.face_cone) {
      t.kind = TetKind::FaceCone;
      const Vec3 apex = nodes[mesh.tets[p.tet][p.opposite]];
      const int f = t.faces[p.opposite];
      for (const auto& cell : face_cells_[f]) t.cones.push_back(ConeCell{cell, apex});
      t.bad = check_cones(t.cones, check, report, sampled(f));
      t.valid = t.bad == 0;
    } else if (t.misoriented || !options_.vertex_cones || !build_vertex_cone(p.tet, t, report)) {
      build_split(p.tet, t, report, !t.misoriented);
    }
    if (t.misoriented) {
      t.valid = false;
      t.bad = std::max(t.bad, 1);
      report.negative_points = std::max(report.negative_points, 1);
      report.min_ratio = std::min(report.min_ratio, -1.0);
    }
  });
  for (std::size_t ti = 0; ti < mesh.tets.size(); ++ti) {
    const Tet& t = tets_[ti];
    const JacobianReport& report = validity_.tets[ti];
    validity_.cells += t.kind == TetKind::Straight ? 1 : static_cast<int>(t.cones.size());
    validity_.negative_cells += t.bad;
    validity_.min_ratio = std::min(validity_.min_ratio, report.min_ratio);
    validity_.invalid_tets += t.valid ? 0 : 1;
    (t.kind == TetKind::Straight   ? counts_.straight
     : t.kind == TetKind::FaceCone ? counts_.face_cone
                                   : counts_.split)++;
  }
  previous.data_.reset();
  presampled_ = {};  // it refers to the caller's samples
}

ElementRules::Key ElementRules::key(int tet, const Tet& t) const {
  Key k{{}, t.faces, {}, t.misoriented};
  const auto x = vertices(tet);
  for (int i = 0; i < 12; ++i) k.x[i] = std::bit_cast<std::uint64_t>(x[i / 3][i % 3]);
  const auto& v = mesh_->tets[tet];
  for (int i = 0, e = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j, ++e) {
      const auto edge = surface::edge_key(v[i], v[j]);
      k.edges[e] = curved_edge(edge.first, edge.second) ? edge : std::pair{-1, -1};
    }
  return k;
}

std::array<Vec3, 4> ElementRules::vertices(int tet) const {
  const auto& v = mesh_->tets.at(tet);
  const auto& x = mesh_->boundary.nodes;
  return {x[v[0]], x[v[1]], x[v[2]], x[v[3]]};
}

bool ElementRules::curved_edge(int a, int b) const {
  const auto in = [&](int v) { return 0 <= v && v < static_cast<int>(curved_node_.size()); };
  if (in(a) && in(b) && !(curved_node_[a] && curved_node_[b])) return false;
  return curved_.count(surface::edge_key(a, b)) > 0;  // no copy of the curve's shared_ptr
}

std::shared_ptr<const EdgeCurve> ElementRules::edge_curve(int a, int b) const {
  const auto in = [&](int v) { return 0 <= v && v < static_cast<int>(curved_node_.size()); };
  if (in(a) && in(b) && !(curved_node_[a] && curved_node_[b])) return nullptr;
  const auto it = curved_.find(surface::edge_key(a, b));
  return it == curved_.end() ? nullptr : it->second;
}

std::optional<Vec3> ElementRules::split_point(int tet) const {
  return tets_.at(tet).m;
}

void ElementRules::face_cones(int tet, const Tet& t, int i, const Vec3& apex,
                              std::vector<ConeCell>& cones) const {
  const auto& v = mesh_->tets[tet];
  const auto& x = mesh_->boundary.nodes;
  const int bf = t.faces[i];
  if (bf >= 0) {
    for (const auto& cell : face_cells_[bf]) cones.push_back(ConeCell{cell, apex});
    return;
  }
  const std::array<int, 3> f = {v[kFaces[i][0]], v[kFaces[i][1]], v[kFaces[i][2]]};
  const std::array<Vec3, 3> corners = {x[f[0]], x[f[1]], x[f[2]]};
  std::array<std::shared_ptr<const EdgeCurve>, 3> curves;
  for (int k = 0; k < 3; ++k) curves[k] = edge_curve(f[k], f[(k + 1) % 3]);  // null: straight
  std::vector<BlendedTriangle> pieces = interior_face_pieces(f, corners, curves, endpoint_tol_);
  if (pieces.empty()) {
    cones.push_back(ConeCell{FlatTriangle{corners}, apex});
    return;
  }
  for (auto& piece : pieces) cones.push_back(ConeCell{std::move(piece), apex});
}

bool ElementRules::build_vertex_cone(int tet, Tet& t, JacobianReport& report) {
  const auto& v = mesh_->tets[tet];
  const CellRules& check = rules(options_.validity_order);
  // Vertices opposite a boundary face first: that is the paper's case when it applies.
  std::array<int, 4> order{0, 1, 2, 3};
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return (t.faces[a] >= 0) > (t.faces[b] >= 0); });
  for (int i : order) {
    bool ruled = true;  // every face through v_i is the cone from v_i over its opposite edge
    for (int j = 0; j < 4 && ruled; ++j) {
      if (j != i && curved_edge(v[i], v[j])) ruled = false;
      if (j != i && t.faces[j] >= 0)
        for (const auto& cell : face_cells_[t.faces[j]]) ruled = ruled && cell.face().is_planar();
    }
    if (!ruled) continue;
    std::vector<ConeCell> cones;
    const Vec3& apex = mesh_->boundary.nodes[v[i]];
    face_cones(tet, t, i, apex, cones);
    JacobianReport r;
    // The cones over a boundary face are its cells', in order.
    if (check_cones(cones, check, r, t.faces[i] >= 0 ? sampled(t.faces[i]) : nullptr) != 0)
      continue;
    t.kind = TetKind::FaceCone;
    t.cones = std::move(cones);
    t.bad = 0;
    t.valid = true;
    report = r;
    return true;
  }
  return false;
}

void ElementRules::build_split(int tet, Tet& t, JacobianReport& report, bool search) {
  t.kind = TetKind::Split;
  const auto x = vertices(tet);
  const CellRules& check = rules(options_.validity_order);
  const Vec3 centroid = 0.25 * (x[0] + x[1] + x[2] + x[3]);
  std::vector<ConeCell> cones;
  std::array<std::size_t, 5> from{};  // face i's cones are [from[i], from[i + 1])
  for (int i = 0; i < 4; ++i) {
    face_cones(tet, t, i, centroid, cones);
    from[i + 1] = cones.size();
  }
  // Each cone's samples: its boundary face's, where taken, or its own (reserved: no moves).
  std::vector<ConeBaseSamples> own;
  own.reserve(cones.size());
  std::vector<const ConeBaseSamples*> bases;
  for (int i = 0; i < 4; ++i) {
    const std::vector<ConeBaseSamples>* done = t.faces[i] >= 0 ? sampled(t.faces[i]) : nullptr;
    for (std::size_t k = from[i]; k < from[i + 1]; ++k)
      if (done && !(*done)[k - from[i]].n.empty()) {
        bases.push_back(&(*done)[k - from[i]]);
      } else {
        own.emplace_back(cones[k], check);
        bases.push_back(&own.back());
      }
  }

  Vec3 best = centroid;
  double best_score = score(bases, centroid);
  if (search && !(best_score >= options_.accept_ratio)) {
    std::vector<MeanBounds> bounds;
    std::vector<double> ratios, at_best(bases.size());
    for (const auto* b : bases) {
      bounds.emplace_back(*b, centroid);
      ratios.push_back(ratio(*b, centroid));
    }
    // The cones worst at the best apex so far first: a worse candidate likely fails there.
    std::vector<std::size_t> order(bases.size());
    const auto sort_order = [&] {
      std::iota(order.begin(), order.end(), std::size_t(0));
      std::stable_sort(order.begin(), order.end(),
                       [&](std::size_t a, std::size_t b) { return ratios[a] < ratios[b]; });
    };
    sort_order();
    const auto consider = [&](const Vec3& p) {
      const double s = score(bases, bounds, order, p, best_score, at_best);
      if (s > best_score) {
        best_score = s;
        best = p;
        ratios = at_best;
        sort_order();
      }
    };
    for (int d : {8, 12})
      for (int i = 1; i < d; ++i)
        for (int j = 1; i + j < d; ++j)
          for (int k = 1; i + j + k < d; ++k) {
            const int l = d - i - j - k;
            consider((i * x[0] + j * x[1] + k * x[2] + l * x[3]) / double(d));
          }
    // Points on the curved geometry pulled towards the centroid: a thin curved tet (a shell
    // between two boundary faces) is often star-shaped only from near its curved parts.
    Vec3 lo = x[0], hi = x[0];
    std::vector<Vec3> curved_points;
    const auto& v = mesh_->tets[tet];
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) {
        const auto it = curved_.find(surface::edge_key(v[i], v[j]));
        if (it != curved_.end())
          for (double s : {0.25, 0.5, 0.75}) curved_points.push_back(it->second->eval(s).x);
      }
    for (int i = 0; i < 4; ++i)
      if (t.faces[i] >= 0)
        for (const auto& cell : face_cells_[t.faces[i]])
          curved_points.push_back(cell.map(1.0 / 3, 1.0 / 3).x);
    for (const auto& p : curved_points) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
      for (double lambda : {0.02, 0.1, 0.25, 0.5}) consider((1 - lambda) * p + lambda * centroid);
    }
    // Compass search from the best candidate, within the bounding box of the tet and its curves.
    for (const auto& p : x) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    const double size = (hi - lo).maxCoeff();
    double h = 0.05 * size;
    for (int it = 0; it < 200 && h > 1e-4 * size; ++it) {
      const Vec3 from = best;
      for (int axis = 0; axis < 3; ++axis)
        for (double sign : {1.0, -1.0}) {
          Vec3 p = from;
          p[axis] += sign * h;
          if (p[axis] >= lo[axis] && p[axis] <= hi[axis]) consider(p);
        }
      if (best == from) h *= 0.5;
    }
    // No candidate is valid: the point that sees every cone's samples with the largest margin (a
    // linear programme; j is affine in the apex), if there is one in the box and every cone's
    // rule from it has positive weights at split_weight_order (a point valid at the samples
    // alone can still leave the tet to fail there). Only here, so a tet the candidates serve
    // keeps its apex bit for bit.
    if (!(best_score > 0))
      if (const auto lp = deepest_apex(bases, 0.5 * (lo + hi), 0.5 * size); lp && lp->margin > 0) {
        const CellRules& w = rules(options_.split_weight_order);
        bool positive = true;
        for (std::size_t i = 0; i < cones.size() && positive; ++i) {
          ConeCell c = cones[i];
          c.apex = lp->point;
          for (double wi : cone_rule(c, w).weights) positive = positive && wi > 0;
        }
        if (positive) consider(lp->point);
      }
  }
  // The validity at the chosen apex from the same samples (the base is not evaluated again).
  report = {};
  t.bad = 0;
  for (std::size_t i = 0; i < cones.size(); ++i) {
    cones[i].apex = best;
    const JacobianReport r = quad::validity(*bases[i], best);
    merge(report, r);
    t.bad += r.valid() ? 0 : 1;
  }
  t.valid = t.bad == 0;
  t.cones = std::move(cones);
  t.m = best;
}

struct ElementRules::FaceSamples {
  explicit FaceSamples(std::size_t faces)
      : samples(faces), once(std::make_unique<std::once_flag[]>(faces)) {}
  std::vector<std::vector<ConeBaseSamples>> samples;
  std::unique_ptr<std::once_flag[]> once;  // per face: the workers sample it once
};

const std::vector<ConeBaseSamples>* ElementRules::sampled(int face) const {
  const std::vector<ConeBaseSamples>* given = presampled_.of ? presampled_.of(face) : nullptr;
  if (given && given->size() != face_cells_[face].size()) given = nullptr;
  if (!rebuilt_) return given;
  std::call_once(face_samples_->once[face], [&] {
    const CellRules& check = rules(options_.validity_order);
    auto& out = face_samples_->samples[face];
    const auto& cells = face_cells_[face];
    for (std::size_t k = 0; k < cells.size(); ++k)  // a plane's cells cost little to sample again
      out.push_back(
          cells[k].face().is_planar()
              ? ConeBaseSamples{}
              : (given ? (*given)[k] : ConeBaseSamples(ConeCell{cells[k], Vec3::Zero()}, check)));
  });
  return &face_samples_->samples[face];
}

const CellRules& ElementRules::rules(int order) const {
  std::lock_guard<std::mutex> lock(cache_->mutex);
  auto it = cache_->rules.find(order);
  if (it == cache_->rules.end())
    it = cache_->rules.emplace(order, std::make_unique<const CellRules>(order)).first;
  return *it->second;
}

std::string ElementRules::describe(int tet) const {
  std::set<int> cad_faces;
  std::string faces;
  for (int i = 0; i < 4; ++i) {
    const int f = boundary_face(tet, i);
    if (f < 0) continue;
    faces += (faces.empty() ? "" : ",") + std::to_string(f) +
             (volume::traversing(mesh_->boundary, f) ? "(traversing)" : "");
    for (const auto& c : mesh_->boundary.faces[f].cells) cad_faces.insert(c.face);
  }
  // A tet that meets the boundary in curved edges alone: those edges, and the CAD faces of the
  // boundary triangles on them.
  const auto& v = mesh_->tets[tet];
  std::string edges;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      if (!curved_edge(v[i], v[j])) continue;
      edges += (edges.empty() ? "" : ",") + nodes_text(std::min(v[i], v[j]), std::max(v[i], v[j]));
      for (const auto& bf : mesh_->boundary.faces)
        if (std::count(bf.nodes.begin(), bf.nodes.end(), v[i]) &&
            std::count(bf.nodes.begin(), bf.nodes.end(), v[j]))
          for (const auto& c : bf.cells) cad_faces.insert(c.face);
    }
  std::string cf;
  for (int f : cad_faces) cf += (cf.empty() ? "" : ",") + std::to_string(f);
  const auto x = vertices(tet);
  const Vec3 c = 0.25 * (x[0] + x[1] + x[2] + x[3]);
  char at[96];
  std::snprintf(at, sizeof at, "at (%.6g, %.6g, %.6g)", c.x(), c.y(), c.z());
  return "tet " + std::to_string(tet) + " (" + volume::to_string(kind(tet)) + ", boundary faces [" +
         faces + "], curved edges [" + edges + "], CAD faces [" + cf + "], " + at +
         ", min Jacobian ratio " + std::to_string(validity_.tets.at(tet).min_ratio) + ")";
}

std::string ElementRules::describe_invalid(int limit) const {
  std::string s;
  int shown = 0;
  for (int t = 0; t < num_tets() && shown < limit; ++t)
    if (!valid(t)) s += (shown++ == 0 ? "" : "; ") + describe(t);
  return s;
}

bool ElementRules::positive_weights(int tet, int order) const {
  if (kind(tet) == volume::TetKind::Straight) return true;
  try {
    compute_element_rule(tet, order);
  } catch (const Error&) {
    return false;
  }
  return true;
}

VolumeRule ElementRules::compute_element_rule(int tet, int order) const {
  const Tet& t = tets_.at(tet);
  if (!t.valid)
    throw Error(ErrorKind::MeshingFailure,
                describe(tet) + ": no valid decomposition; remesh around it (smaller or better " +
                    "shaped elements)");
  const CellRules& r = rules(order);
  if (t.kind == TetKind::Straight) return straight_tet_rule(vertices(tet), r);
  VolumeRule out;
  for (const auto& c : t.cones) out.append(cone_rule(c, r));
  for (double w : out.weights)
    if (!(w > 0))
      throw Error(ErrorKind::MeshingFailure,
                  "tet " + std::to_string(tet) + ": a cone has a non-positive weight at order " +
                      std::to_string(order) + " though it passed the validity sampling");
  return out;
}

VolumeRule ElementRules::element_rule(int tet, int order) const {
  if (tets_.at(tet).kind == TetKind::Straight) return compute_element_rule(tet, order);
  const std::pair<int, int> key{tet, order};
  {
    std::lock_guard<std::mutex> lock(cache_->mutex);
    const auto it = cache_->elements.find(key);
    if (it != cache_->elements.end()) return it->second;
  }
  VolumeRule r = compute_element_rule(tet, order);
  std::lock_guard<std::mutex> lock(cache_->mutex);
  return cache_->elements.emplace(key, std::move(r)).first->second;
}

FaceRule ElementRules::boundary_face_rule(int face, int order) const {
  const auto& cells = face_cells_.at(face);
  const std::pair<int, int> key{face, order};
  {
    std::lock_guard<std::mutex> lock(cache_->mutex);
    const auto it = cache_->faces.find(key);
    if (it != cache_->faces.end()) return it->second;
  }
  const CellRules& r = rules(order);
  FaceRule out;
  for (const auto& c : cells) append_surface_rule(c, r, out);
  std::lock_guard<std::mutex> lock(cache_->mutex);
  return cache_->faces.emplace(key, std::move(out)).first->second;
}

double total_volume(const ElementRules& rules, int order) {
  double v = 0;
  for (int t = 0; t < rules.num_tets(); ++t)
    for (double w : rules.compute_element_rule(t, order).weights) v += w;
  return v;
}

double total_area(const ElementRules& rules, int order) {
  double a = 0;
  for (int f = 0; f < rules.num_boundary_faces(); ++f)
    for (double w : rules.boundary_face_rule(f, order).weights) a += w;
  return a;
}

}  // namespace nefem::quad
