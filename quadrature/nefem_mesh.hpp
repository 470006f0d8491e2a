// nefem — the NEFEM mesh end to end (DESIGN.md §2): the standard surface mesh (Gmsh), the NEFEM
// remesher (traversing elements), the grown layer and TetGen's interior (mesh/volume), and the
// element rules with their validity (quadrature).
//
// The remesher's new cells must pass the dense orientation test of their surface map, and the
// layer's top nodes must see their face: apex_quality is the smallest validity ratio of the
// cones from the top over the face's cells.
// A remeshed surface whose straight triangles cross each other (a coarse mesh of a thin feature)
// gets the spacing halved around the crossing triangles and is meshed again (a pass), before any
// volume work.
// Tets that pass the validity sampling but whose rule at weight_order has a non-positive weight
// (what nefem verify finds) get the spacing halved around them in the same way.
// Where a tet has no valid cone decomposition, the layer is first grown over the boundary faces
// that share an edge with it (at most local_rounds times: the surface is kept, only the layer
// and the interior are made again), then their longest interior edges are split, then those left
// (and the tets with a non-positive weight) are mended in place: a star over a curved edge from a
// new node, or an edge removal (refine.hpp).
// If tets are still invalid, the spacing is refined around the tets that were invalid before the
// mending (a point source at its centroid, radius its longest edge, ratio 2: gentle_refinement h
// on trial, first_refinement h if the trial is not valid, then halved; from the second respacing
// on also along the whole of their curved CAD edges, refine_cad_edges) and everything is meshed
// again, at most max_passes times; the last attempt is returned either way (check
// rules->validity()). Of the two layers a pass may try, a valid one is kept over an invalid one,
// and otherwise the one with fewer bad tets before the mending: where the mending does not make a
// pass valid, the passes go exactly as without it. A valid mesh's free nodes
// are then moved off their short edges (relax.hpp), against the spacing as given.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "core/cancel.hpp"
#include "mesh/cad/model.hpp"
#include "mesh/surface/remesh.hpp"
#include "mesh/surface/standard_mesh.hpp"
#include "mesh/volume/metrics.hpp"
#include "mesh/volume/nefem_volume.hpp"
#include "quadrature/collapse.hpp"
#include "quadrature/element_rules.hpp"
#include "quadrature/refine.hpp"
#include "quadrature/relax.hpp"

namespace nefem::quad {

struct NefemMeshOptions {
  surface::GmshOptions gmsh{.dim = 2};
  surface::RemeshOptions remesh;
  volume::LayerOptions layer;
  volume::TetgenOptions tetgen;
  int local_rounds = 3;  ///< rounds that grow the layer over the faces at invalid tets, per pass
  int split_rounds = 4;  ///< rounds of interior edge splits at invalid tets (refine.hpp), per pass
  /// Local mending of invalid tets (stars over their curved edges, edge removals; refine.hpp),
  /// after the splits; its check_order and weight_order are taken from this struct's.
  MendOptions mend;
  /// Respacing passes after the first (5 left cone.brep in farfield at 17.2 and crank_arm.brep at
  /// 12.5 with an invalid tet; both are valid after 6 and 8).
  int max_passes = 8;
  /// The spacing around the invalid tets after the first pass is this times h (later passes:
  /// halved): most tets need little, and the mesh keeps more of the spacing asked for.
  double first_refinement = 0.7;
  /// The first respacing is tried at this times h first (the trial, when above
  /// first_refinement): a tet that needs little gets little, and more of the spacing asked for is
  /// kept (plate-cylinders in its farfield box at 0.4: valid after it, min normalised edge 0.536
  /// against 0.352 at 0.7, both with the moves of `relax`). A trial pass that is not valid is
  /// undone: the passes go on from the spacing as given with the first pass's sources at
  /// first_refinement, as without the trial.
  /// The trial does not count towards max_passes.
  double gentle_refinement = 0.9;
  /// From the second respacing on, an invalid tet at a curved CAD edge refines the whole edge
  /// (sources_along_cad_edges, at 0.5 h like the point sources): the passes then stop moving the
  /// failures along it.
  bool refine_cad_edges = true;
  int check_order = 8;  ///< sampling order of the cell and apex checks
  /// Checked between the stages and passed on to Gmsh, the remesher and TetGen: a cancelled run
  /// throws Error(Cancelled).
  CancelToken cancel;
  /// Every tet's rule at this order must have positive weights (nefem verify's default order): a
  /// cone can pass the validity samples and still be negative at a quadrature point between them.
  int weight_order = 20;
  /// The element rules (ElementRulesOptions::threads; 0: one worker per core). The mesh is the
  /// same bytes for any count.
  int threads = 0;
  /// The valid mesh's short edges at free nodes, lengthened by moving those nodes (relax.hpp).
  RelaxOptions relax;
  /// Then the short edges left at free nodes, collapsed (collapse.hpp), and the moves once more
  /// where any were. Each step leaves the smallest normalised edge at a free node as it was or
  /// longer.
  FreeCollapseOptions collapse;
  /// Told one line after each pass that leads to another ("pass 2 of at most 9: 3 invalid tets,
  /// the spacing refined at 3 points, 12.4 s"), for a progress display; may be empty.
  std::function<void(const std::string&)> on_pass;
};

struct NefemMesh {
  std::unique_ptr<volume::VolumeMesh> mesh;  ///< a stable address: `rules` points into it
  std::unique_ptr<ElementRules> rules;
  volume::EdgeLengthStats fem_surface;  ///< Gmsh's standard surface mesh, first pass
  int fem_triangles = 0;
  surface::RemeshReport remesh;
  volume::NefemVolumeReport volume;
  int refined_tets = 0;          ///< point sources added at invalid tets, over all passes
  int refined_line_sources = 0;  ///< chords of CAD edges refined at invalid tets (line sources)
  int refined_triangles = 0;     ///< point sources added at self-crossing surface triangles
  int passes = 0;                ///< meshings after the first (an undone trial's too)
  int local_rounds = 0;          ///< layer regrowths, over all passes
  int split_edges = 0;           ///< interior edges split, last pass
  int mended = 0;                ///< stars and edge removals kept (mend_invalid_tets), last pass
  /// Valid tets whose rule at weight_order has a non-positive weight, last pass: the mesh is not
  /// valid unless this is empty.
  std::vector<int> weak_tets;
  /// The tets the pass respaces at, by their nodes: those invalid (or, when none is, those with
  /// a non-positive weight) before mend_invalid_tets, so that a pass it does not make valid
  /// refines the spacing as without it. Empty when the pass is valid.
  std::vector<std::array<int, 4>> respace_at;
  RelaxReport relax;            ///< the free nodes moved in the valid mesh (nothing when not valid)
  FreeCollapseReport collapse;  ///< the free nodes removed from the valid mesh, after relax
  /// Wall time of each stage, summed over every pass and layer round: surface = Gmsh's
  /// standard surface mesh (and the FEM figure); remesh = the NEFEM remesher and the surface's
  /// self-crossing check; layer = nefem_volume less its interior (the layer, the PLC checks, the
  /// stitching); interior = TetGen and the short-edge collapse; rules = the element rules, the
  /// interior edge splits, the weight check and the free nodes' moves (relax). respace = the whole
  /// of the passes whose mesh was not kept (already in the stages' sums).
  double surface_seconds = 0, remesh_seconds = 0, layer_seconds = 0, interior_seconds = 0,
         rules_seconds = 0, respace_seconds = 0;
};

/// Throws what the stages throw (Error(MeshingFailure) from the layer or TetGen, ...).
NefemMesh nefem_mesh(const cad::Model& model, surface::Spacing& h,
                     const NefemMeshOptions& options = {});

/// The layer's apex search samples each face cell's base once (ConeBaseSamples, at the check
/// order's validity points) and tests every candidate top against those samples: j is affine in
/// the apex, so the result is bit for bit that of validity(ConeCell{cell, p}) per candidate.
using CellSamples = std::vector<ConeBaseSamples>;
/// `lift_poles`: see ConeBaseSamples (the layer's second try at triangles over poles).
CellSamples sample_cells(const std::vector<SurfaceCell>& cells, const CellRules& rules,
                         bool lift_poles = false);

/// Smallest validity ratio of the cones from p over the sampled cells (of `faces`); -1 when there
/// are none.
double apex_quality(const CellSamples& cells, const Vec3& p);
double apex_quality(const std::vector<const CellSamples*>& faces, const Vec3& p);

/// A point that sees every cell: the cone from it has j = (F_xi x F_eta) . (F - a) > 0 at the
/// validity samples, each half-space n_k . a <= n_k . F_k - margin |n_k| (n_k = F_xi x F_eta),
/// reached from `preferred` by cyclic projections onto the violated half-spaces (at most
/// `sweeps` sweeps). Returns the point when every cone is valid, else nothing.
/// `also`: further half-spaces n . a <= bound the point must meet (tested in the same sweeps; the
/// caller checks them exactly).
std::optional<Vec3> visible_apex(const std::vector<const CellSamples*>& faces,
                                 const Vec3& preferred, double margin, int sweeps = 100,
                                 const std::vector<HalfSpace>& also = {});

/// deepest_apex (cells.hpp) over every sample of the cells of `faces`.
std::optional<DeepestApex> deepest_apex(const std::vector<const CellSamples*>& faces,
                                        const Vec3& centre, double reach,
                                        const std::vector<HalfSpace>& also = {});

/// A point of the half-spaces n . a <= bound near `preferred`, by the same cyclic projections;
/// nothing when the sweeps end with one violated.
std::optional<Vec3> point_in(const std::vector<HalfSpace>& halfspaces, const Vec3& preferred,
                             int sweeps = 100);

}  // namespace nefem::quad
