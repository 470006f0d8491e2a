// nefem — verification of a NEFEM mesh's geometry (`nefem verify`, DESIGN.md §7).
//
// volume: sum of the element rules' weights against the exact domain volume (and, for contrast,
//         the straight-sided mesh's volume);
// area:   sum of the boundary-face rules' weights against the exact B-rep area;
// flux:   the divergence theorem, int_V div F dV = int_dV F.n dA, for the smooth non-polynomial
//         field F = (sin X * Y^2, cos(Y) * Z, X * Y * Z^3) in scaled coordinates
//         (X, Y, Z) = (x - lo) / L, with lo the bounding box's low corner and L its largest
//         extent; relative error |V - S| / max(|V|, |S|);
// jacobians: negative 3D cells and the minimum of det / mean |det| over all cells;
// conformity of the tets with the boundary faces.
#pragma once

#include <string>
#include <vector>

#include "mesh/cad/model.hpp"
#include "mesh/volume/conformity.hpp"
#include "mesh/volume/volume_mesh.hpp"

namespace nefem::verification {

struct VerifyOptions {
  int order = 20;  ///< quadrature order: flux of the test field reaches round-off near 20
};

struct VerifyReport {
  int order = 0;
  double volume_exact = 0, volume_nefem = 0, volume_rel_error = 0;
  double volume_straight = 0, volume_straight_rel_error = 0;
  double area_exact = 0, area_nefem = 0, area_rel_error = 0;
  double flux_volume = 0, flux_surface = 0, flux_rel_error = 0;
  int negative_cells = 0, invalid_tets = 0;
  double min_jacobian_ratio = 0;
  int straight_tets = 0, face_cone_tets = 0, split_tets = 0;
  std::size_t volume_points = 0, surface_points = 0;
  volume::ConformityReport conformity;
  /// The file's widest gap between an edge's 3D curve and its faces' traces (cad::Edge::gap),
  /// that edge (-1: none) and its faces. Where the faces do not meet, the domain is defined only
  /// to about its cracks: sum_e gap_e length_e bounds the area of the holes, and a cone volume
  /// moves by up to L / 3 times that with its apex (L the model size), so
  ///   volume_defined_to = L sum_e gap_e length_e / (3 V)
  /// bounds how far any mesh's volume can be exact. open_model(): that is above 1e-12, the
  /// volume target (loading with --heal closes such edges where it can).
  double max_edge_gap = 0, model_tolerance = 0, volume_defined_to = 0;
  int gap_edge = -1;
  std::vector<int> gap_faces;
  bool open_model() const { return volume_defined_to > 1e-12; }
  double seconds = 0;
};

/// Throws Error(MeshingFailure) only for an invalid tet whose rule cannot be built; the report
/// otherwise records what failed.
VerifyReport verify(const cad::Model& model, const volume::VolumeMesh& mesh,
                    const VerifyOptions& options = {});

/// Checks of a surface mesh (`nefem mesh --stage surface`): the cells' area per CAD face by the
/// quadrature (cells cut at knot lines), their orientation, and that the triangles form a closed,
/// consistently oriented 2-manifold whose every edge has exactly one curve (single or chain).
struct SurfaceReport {
  double area_exact = 0, area_nefem = 0, area_rel_error = 0;
  std::vector<double> face_area;  ///< per CAD face
  /// max_f |face_area[f] - A_f| / A_f against the model's per-face reference areas A_f
  /// (cad::ReferenceFigures::face_area), and the face where it is reached (-1: no reference).
  double max_face_rel_error = 0;
  int worst_face = -1;
  /// max_f |face_area[f] - A_f| / max(1e-12 A_f, B_f), where B_f is how far the file itself
  /// defines the face's area (cad::ReferenceFigures::face_area_bound: its loops' closure gaps).
  /// <= 1: every face tiles to 1e-12, or to the file's own definition; and the face where the
  /// largest ratio is reached (-1: no reference).
  double max_face_error_ratio = 0;
  int worst_ratio_face = -1;
  int inverted_cells = 0;  ///< cells with a non-positive Jacobian at a sample point
  double min_jacobian_ratio = 0;
  int traversing = 0;   ///< triangles with cells on more than one CAD face
  std::string problem;  ///< first manifold or curve problem; empty when none
  bool valid() const { return inverted_cells == 0 && problem.empty(); }
};
SurfaceReport verify_surface(const cad::Model& model, const surface::BoundaryMesh& b,
                             int order = 16);

}  // namespace nefem::verification
