#include "quadrature/nefem_mesh.hpp"

#include "quadrature/refine.hpp"

#include "core/error.hpp"
#include "core/parallel.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <set>
#include <tuple>
#include <utility>

namespace nefem::quad {
namespace {

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// Tets whose rule at `order` has a non-positive weight (the rule throws for them), uncached.
std::vector<int> tets_with_nonpositive_weights(const ElementRules& rules, int order) {
  std::vector<char> weak(rules.num_tets(), 0);
  parallel_for(weak.size(), rules.options().threads,
               [&](std::size_t t) { weak[t] = rules.positive_weights(int(t), order) ? 0 : 1; });
  std::vector<int> out;
  for (std::size_t t = 0; t < weak.size(); ++t)
    if (weak[t]) out.push_back(int(t));
  return out;
}

}  // namespace

CellSamples sample_cells(const std::vector<SurfaceCell>& cells, const CellRules& rules,
                         bool lift_poles) {
  CellSamples out;
  out.reserve(cells.size());
  for (const auto& c : cells) out.emplace_back(ConeCell{c, Vec3::Zero()}, rules, lift_poles);
  return out;
}

double apex_quality(const CellSamples& cells, const Vec3& p) {
  double worst = cells.empty() ? -1.0 : 1.0;
  for (const auto& s : cells) worst = std::min(worst, validity(s, p).min_ratio);
  return worst;
}

double apex_quality(const std::vector<const CellSamples*>& faces, const Vec3& p) {
  double worst = -1.0;
  bool any = false;
  for (const CellSamples* f : faces)
    if (!f->empty()) {
      worst = any ? std::min(worst, apex_quality(*f, p)) : apex_quality(*f, p);
      any = true;
    }
  return worst;
}

namespace {

// The half-spaces as columns (n_x, n_y, n_z, bound, |n|^2), n . a <= bound.
struct HalfSpaceColumns {
  std::vector<double> nx, ny, nz, bound, sq;
  void reserve(std::size_t n) {
    for (auto* v : {&nx, &ny, &nz, &bound, &sq}) v->reserve(n);
  }
  void add(const Vec3& n, double b) {
    if (!(n.norm() > 0)) return;
    nx.push_back(n.x());
    ny.push_back(n.y());
    nz.push_back(n.z());
    bound.push_back(b);
    sq.push_back(n.squaredNorm());
  }
};

// Cyclic projections in order, from `preferred`; the point, and whether the last sweep moved it
// (a half-space still violated).
std::pair<Vec3, bool> project(const HalfSpaceColumns& h, const Vec3& preferred, int sweeps) {
  const std::size_t count = h.nx.size();
  const auto excess = [&](std::size_t k, const Vec3& a) {
    return h.nx[k] * a.x() + h.ny[k] * a.y() + h.nz[k] * a.z() - h.bound[k];
  };
  // A block of half-spaces none of which is violated at the current point leaves it where it is,
  // so each block is tested first (a branch-free pass over the columns, the same expression as
  // the walk's) and walked one by one only when it holds a violated one: the point moves exactly
  // as over every half-space in turn.
  constexpr std::size_t kBlock = 16;
  Vec3 a = preferred;
  bool moved = true;
  for (int sweep = 0; sweep < sweeps && moved; ++sweep) {
    moved = false;
    for (std::size_t b = 0; b < count; b += kBlock) {
      const std::size_t e = std::min(count, b + kBlock);
      int violated = 0;
      const double ax = a.x(), ay = a.y(), az = a.z();
      const double *px = h.nx.data(), *py = h.ny.data(), *pz = h.nz.data(), *pb = h.bound.data();
      for (std::size_t k = b; k < e; ++k)
        violated |= px[k] * ax + py[k] * ay + pz[k] * az - pb[k] > 0;
      if (!violated) continue;
      for (std::size_t k = b; k < e; ++k) {
        const double x = excess(k, a);
        if (x > 0) {
          a -= (x / h.sq[k]) * Vec3(h.nx[k], h.ny[k], h.nz[k]);
          moved = true;
        }
      }
    }
  }
  return {a, moved};
}

}  // namespace

std::optional<Vec3> visible_apex(const std::vector<const CellSamples*>& faces,
                                 const Vec3& preferred, double margin, int sweeps,
                                 const std::vector<HalfSpace>& also) {
  HalfSpaceColumns h;
  std::size_t total = also.size();
  for (const CellSamples* f : faces)
    for (const auto& s : *f) total += s.n.size();
  h.reserve(total);
  for (const CellSamples* f : faces)
    for (const auto& s : *f)
      for (std::size_t k = 0; k < s.n.size(); ++k) h.add(s.n[k], s.nx[k] - margin * s.n[k].norm());
  for (const HalfSpace& s : also) h.add(s.n, s.bound);
  const Vec3 a = project(h, preferred, sweeps).first;
  if (!(apex_quality(faces, a) > 0)) return std::nullopt;
  return a;
}

std::optional<DeepestApex> deepest_apex(const std::vector<const CellSamples*>& faces,
                                        const Vec3& centre, double reach,
                                        const std::vector<HalfSpace>& also) {
  std::vector<const ConeBaseSamples*> samples;
  for (const CellSamples* f : faces)
    for (const auto& s : *f) samples.push_back(&s);
  return deepest_apex(samples, centre, reach, also);
}

std::optional<Vec3> point_in(const std::vector<HalfSpace>& halfspaces, const Vec3& preferred,
                             int sweeps) {
  HalfSpaceColumns h;
  h.reserve(halfspaces.size());
  for (const HalfSpace& s : halfspaces) h.add(s.n, s.bound);
  const auto [a, moved] = project(h, preferred, sweeps);
  if (moved) return std::nullopt;
  return a;
}

NefemMesh nefem_mesh(const cad::Model& model, surface::Spacing& h,
                     const NefemMeshOptions& options) {
  NefemMesh out;
  const surface::Spacing given = h;  // before the passes refine it
  const CellRules check(options.check_order);
  ElementRulesOptions rules_options;
  rules_options.threads = options.threads;
  surface::RemeshOptions ropt = options.remesh;
  RelaxOptions ropt_relax = options.relax;
  ropt_relax.weight_order = options.weight_order;
  FreeCollapseOptions copt = options.collapse;
  copt.weight_order = options.weight_order;
  surface::GmshOptions gopt = options.gmsh;
  volume::TetgenOptions topt = options.tetgen;
  ropt.cancel = gopt.cancel = topt.cancel = options.cancel;
  if (!ropt.cell_check)
    ropt.cell_check = [&](const surface::CellSpec& c) {
      return orientation(make_cell(model, c), check).negative_points == 0;
    };
  const auto tell = [&](int pass, const std::string& what, std::size_t sources,
                        std::chrono::steady_clock::time_point since) {
    if (!options.on_pass) return;
    char secs[32];
    std::snprintf(secs, sizeof secs, "%.1f s", seconds_since(since));
    options.on_pass("pass " + std::to_string(pass + 1) + " of at most " +
                    std::to_string(options.max_passes + 1) + ": " + what +
                    ", the spacing refined at " + std::to_string(sources) +
                    (sources == 1 ? " point, " : " points, ") + secs);
  };
  // The first respacing is tried at gentle_refinement (the trial); a trial pass that is not
  // valid is undone: the spacing as given and the first pass's sources at first_refinement.
  std::vector<surface::PointSource> fallback;
  bool trial = false;
  int trial_sources = 0;
  const auto undo_trial = [&](std::chrono::steady_clock::time_point since) {
    if (!trial) return false;
    trial = false;
    h = given;
    h.add(fallback);
    out.refined_tets += static_cast<int>(fallback.size()) - trial_sources;
    out.respace_seconds += seconds_since(since);
    if (options.on_pass) {
      char line[160];
      std::snprintf(line, sizeof line,
                    "the trial of a respacing to %.2g h is not valid: the spacing as given, "
                    "refined to %.2g h at %zu points instead, %.1f s",
                    options.gentle_refinement, options.first_refinement, fallback.size(),
                    seconds_since(since));
      options.on_pass(line);
    }
    return true;
  };
  for (int pass = 0;; ++pass) {
    const auto pass_start = std::chrono::steady_clock::now();
    if (pass > 0) ++out.passes;
    auto t = pass_start;
    const surface::RawSurface raw = surface::gmsh_mesh_raw(model, h, gopt);
    if (pass == 0) {  // the FEM figure: Gmsh's mesh of the spacing as given
      std::vector<std::array<int, 3>> tris;
      for (const auto& tr : raw.triangles) tris.push_back(tr.v);
      out.fem_surface = volume::normalized_edge_lengths(raw.nodes, tris, h);
      out.fem_triangles = static_cast<int>(tris.size());
    }
    out.surface_seconds += seconds_since(t);
    t = std::chrono::steady_clock::now();
    surface::BoundaryMesh surface = surface::remesh(model, raw, h, ropt, &out.remesh);
    if (pass < options.max_passes) {
      // A straight surface that crosses itself has no interior mesh: refine there first (the
      // last pass goes on, and the layer's check names the triangles).
      const auto crossing = sources_at_crossing_triangles(surface, h);
      if (!crossing.empty()) {
        out.remesh_seconds += seconds_since(t);
        if (undo_trial(pass_start)) {
          --pass;
          continue;
        }
        h.add(crossing);
        out.refined_triangles += static_cast<int>(crossing.size());
        out.respace_seconds += seconds_since(pass_start);
        tell(pass, "the straight surface crosses itself", crossing.size(), pass_start);
        continue;
      }
    }
    out.remesh_seconds += seconds_since(t);
    t = std::chrono::steady_clock::now();

    // The layer's apex test on each face's cells (cut at knot lines as the rules cut them),
    // sampled once per face.
    std::vector<std::optional<CellSamples>> samples(surface.faces.size()),
        lifted(surface.faces.size());
    CellSplitter splitter(check);
    volume::LayerOptions lopt = options.layer;
    const auto cells_of = [&](int f) {
      std::vector<SurfaceCell> cells;
      for (const auto& c : surface.faces[f].cells) splitter.split(make_cell(model, c), cells);
      return cells;
    };
    const auto samples_of = [&](int f) -> const CellSamples* {
      if (!samples[f]) samples[f] = sample_cells(cells_of(f), check);
      return &*samples[f];
    };
    if (!lopt.apex_quality)
      lopt.apex_quality = [&](int f, const Vec3& p) { return apex_quality(*samples_of(f), p); };
    if (!lopt.apex_quality_at_poles)
      lopt.apex_quality_at_poles = [&](int f, const Vec3& p) {
        if (!lifted[f]) lifted[f] = sample_cells(cells_of(f), check, /*lift_poles=*/true);
        return apex_quality(*lifted[f], p);
      };
    // The layer's regrowth rounds place the same shared tops again (same faces, same start):
    // those results are kept for the pass, keyed by the exact arguments.
    std::map<std::tuple<std::vector<int>, double, double, double, double>, std::optional<Vec3>>
        placed;
    if (!lopt.place_apex)
      lopt.place_apex = [&](const std::vector<int>& faces, const Vec3& p, double margin) {
        const auto key = std::make_tuple(faces, p.x(), p.y(), p.z(), margin);
        if (const auto it = placed.find(key); it != placed.end()) return it->second;
        std::vector<const CellSamples*> of;
        for (int f : faces) of.push_back(samples_of(f));
        return placed[key] = visible_apex(of, p, margin);
      };
    if (!lopt.deepest_apex)
      lopt.deepest_apex = [&](int f, const Vec3& centre, double reach, const Vec3& inward,
                              double depth) -> std::optional<Vec3> {
        const std::vector<HalfSpace> into{{-inward, -inward.dot(centre) - depth}};
        const auto best = quad::deepest_apex({samples_of(f)}, centre, reach, into);
        if (!best || !(best->margin > 0)) return std::nullopt;
        return best->point;
      };
    std::set<std::pair<int, int>> curved;  // the element rules' curved boundary edges
    for (const auto& [key, spec] : surface.edges)
      if (!EdgeCurve(model, spec).straight()) curved.insert(key);
    for (const auto& [key, chain] : surface.chains) curved.insert(key);
    if (!lopt.curved_edge)
      lopt.curved_edge = [&](int a, int b) { return curved.count(surface::edge_key(a, b)) > 0; };
    std::map<std::pair<int, int>, std::vector<int>> faces_at;  // boundary edge -> its faces
    for (std::size_t f = 0; f < surface.faces.size(); ++f)
      for (int k = 0; k < 3; ++k)
        faces_at[surface::edge_key(surface.faces[f].nodes[k], surface.faces[f].nodes[(k + 1) % 3])]
            .push_back(int(f));
    bool fell_back = false;  // the layer over every curved face crossed itself: traversing only
    // One layer, its regrowth rounds and edge splits, into out (the weak tets too).
    // `seed`: rules of the same surface whose tets' results the first round may take.
    const auto attempt = [&](volume::LayerOptions lopt, ElementRulesCache seed) {
      std::set<int> extra;                  // faces to grow on
      std::set<std::pair<int, int>> pairs;  // and pairs of them to give one top first
      for (int round = 0;; ++round) {
        // The tets the regrowth leaves as they were keep their results (same surface).
        ElementRulesCache previous = std::move(seed);
        if (round > 0) previous = ElementRulesCache(std::move(*out.rules));
        out.rules.reset();  // it points into the mesh it replaces
        options.cancel.check("the NEFEM layer");
        t = std::chrono::steady_clock::now();
        try {
          out.mesh = std::make_unique<volume::VolumeMesh>(
              volume::nefem_volume(model, surface, h, lopt, topt, &out.volume));
        } catch (const Error& e) {
          // A layer over every curved face can cross itself in a thin part that the traversing
          // faces' layer clears: that one is tried before the failure stands.
          if (e.kind() != ErrorKind::MeshingFailure || !lopt.grow_curved) throw;
          lopt.grow_curved = false;
          fell_back = true;
          out.mesh = std::make_unique<volume::VolumeMesh>(
              volume::nefem_volume(model, surface, h, lopt, topt, &out.volume));
        }
        out.interior_seconds += out.volume.interior_seconds;
        out.layer_seconds += seconds_since(t) - out.volume.interior_seconds;
        t = std::chrono::steady_clock::now();
        // The faces' samples of the layer's apex tests are the rules' own (same cells, order).
        ElementRules::Presampled presampled;
        if (out.mesh->boundary.faces == surface.faces)
          presampled = {check.order(), [&](int f) -> const CellSamples* {
                          return samples[f] ? &*samples[f] : nullptr;
                        }};
        out.rules = std::make_unique<ElementRules>(model, *out.mesh, rules_options,
                                                   std::move(previous), std::move(presampled));
        options.cancel.check("the element rules");
        out.rules_seconds += seconds_since(t);
        if (out.rules->validity().invalid_tets == 0 || round >= options.local_rounds) break;
        // Grow the layer over the boundary faces that share an edge with an invalid tet.
        const std::size_t before = extra.size() + pairs.size();
        for (int tet = 0; tet < out.rules->num_tets(); ++tet) {
          if (out.rules->valid(tet)) continue;
          const auto& v = out.mesh->tets[tet];
          for (int i = 0; i < 4; ++i)
            for (int k = i + 1; k < 4; ++k) {
              const auto it = faces_at.find(surface::edge_key(v[i], v[k]));
              if (it == faces_at.end()) continue;
              extra.insert(it->second.begin(), it->second.end());
              if (it->second.size() == 2)
                pairs.insert({std::min(it->second[0], it->second[1]),
                              std::max(it->second[0], it->second[1])});
            }
        }
        if (extra.size() + pairs.size() == before) break;
        lopt.also_grow.assign(extra.begin(), extra.end());
        lopt.merge_first = pairs;
        ++out.local_rounds;
      }
      // Slivers the layer did not take: split their longest interior edge (the boundary is kept).
      t = std::chrono::steady_clock::now();
      out.split_edges = split_invalid_tets(model, *out.mesh, out.rules, options.split_rounds);
      options.cancel.check("the interior edge splits");
      const auto weak_check = [&] {
        out.weak_tets.clear();
        if (out.rules->validity().invalid_tets == 0)
          out.weak_tets = tets_with_nonpositive_weights(*out.rules, options.weight_order);
      };
      weak_check();
      // What the pass respaces at if it stays invalid, and how bad it is, before mending.
      out.respace_at.clear();
      for (int tet = 0; tet < out.rules->num_tets(); ++tet)
        if (!out.rules->valid(tet)) out.respace_at.push_back(out.mesh->tets[tet]);
      for (int tet : out.weak_tets) out.respace_at.push_back(out.mesh->tets[tet]);
      const int unmended = static_cast<int>(out.respace_at.size());
      // Mended in place (stars, edge removals): the invalid tets, then those with a weight <= 0.
      MendOptions mopt = options.mend;
      mopt.check_order = options.check_order;
      mopt.weight_order = options.weight_order;
      out.mended = 0;
      if (out.rules->validity().invalid_tets > 0) {
        out.mended = mend_invalid_tets(model, *out.mesh, out.rules, mopt);
        weak_check();
      }
      if (!out.weak_tets.empty())
        out.mended += mend_invalid_tets(model, *out.mesh, out.rules, mopt, &out.weak_tets);
      options.cancel.check("the mending of invalid tets");
      out.rules_seconds += seconds_since(t);
      const int bad = out.rules->validity().invalid_tets + static_cast<int>(out.weak_tets.size());
      if (bad == 0) out.respace_at.clear();
      return std::pair{bad, unmended};
    };
    auto [bad, unmended] = attempt(lopt, ElementRulesCache{});
    if (unmended > 0 && lopt.grow_curved && !fell_back) {
      // The layer over the traversing faces alone may be valid where the one over every curved
      // face is not (or the other way round): the better of the two is kept, and only then is
      // the spacing changed.
      const auto swap_layer = [](NefemMesh& a, NefemMesh& b) {
        std::swap(a.mesh, b.mesh);
        std::swap(a.rules, b.rules);
        std::swap(a.volume, b.volume);
        std::swap(a.split_edges, b.split_edges);
        std::swap(a.mended, b.mended);
        std::swap(a.weak_tets, b.weak_tets);
        std::swap(a.respace_at, b.respace_at);
      };
      NefemMesh first;
      swap_layer(first, out);
      volume::LayerOptions traversing_only = lopt;
      traversing_only.grow_curved = false;
      // Same surface: its tets that the other layer leaves as they were keep their results.
      // A valid one (after mending) wins over an invalid one; between two valid or two invalid
      // ones, the one with fewer bad tets before mending.
      const auto [second, second_unmended] =
          attempt(traversing_only, ElementRulesCache(*first.rules));
      if ((second == 0) != (bad == 0) ? second == 0 : second_unmended < unmended)
        bad = second;
      else
        swap_layer(out, first);
    }
    const bool valid = bad == 0;
    if (valid) {
      t = std::chrono::steady_clock::now();
      out.relax = relax_short_edges(
          model, *out.mesh, out.rules, [&](const Vec3& x) { return given(x); }, ropt_relax);
      out.collapse = collapse_free_edges(
          model, *out.mesh, out.rules, [&](const Vec3& x) { return given(x); }, copt);
      if (out.collapse.collapsed > 0) {  // the nodes left move again, from where they are
        const RelaxReport again = relax_short_edges(
            model, *out.mesh, out.rules, [&](const Vec3& x) { return given(x); }, ropt_relax);
        out.relax.moved += again.moved;
        out.relax.undone += again.undone;
        out.relax.after = again.after;
      }
      out.rules_seconds += seconds_since(t);
      return out;
    }
    if (undo_trial(pass_start)) {
      --pass;
      continue;
    }
    if (pass >= options.max_passes) return out;
    const auto sources_at = [&](double factor) {
      return sources_at_tets(out.mesh->boundary.nodes, out.respace_at, h, factor);
    };
    std::vector<surface::PointSource> sources =
        sources_at(pass == 0 ? options.first_refinement : 0.5);
    if (pass == 0 && options.gentle_refinement > options.first_refinement &&
        options.max_passes > 0) {
      fallback = std::move(sources);
      sources = sources_at(options.gentle_refinement);
      trial = true;
      trial_sources = static_cast<int>(sources.size());
    }
    std::vector<surface::LineSource> lines;
    if (pass > 0 && options.refine_cad_edges)
      lines = sources_along_cad_edges(model, out.mesh->boundary, out.respace_at, h, 0.5);
    h.add(sources, lines);
    out.refined_tets += static_cast<int>(sources.size());
    out.refined_line_sources += static_cast<int>(lines.size());
    out.respace_seconds += seconds_since(pass_start);
    tell(pass,
         (out.rules->validity().invalid_tets > 0
              ? std::to_string(out.rules->validity().invalid_tets) + " invalid of " +
                    std::to_string(out.rules->num_tets()) + " tets"
              : std::to_string(out.weak_tets.size()) + " tets with a negative weight") +
             (lines.empty() ? std::string()
                            : ", the spacing refined along their CAD edges (" +
                                  std::to_string(lines.size()) + " chords)"),
         sources.size(), pass_start);
  }
}

}  // namespace nefem::quad
