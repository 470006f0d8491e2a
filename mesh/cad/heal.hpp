// nefem — closing the slits of a B-rep whose two faces disagree on a shared edge (mesh/cad only).
//
// An edge e bounds faces f0 and f1 with pcurves p0, p1. Ideally S0(p0(t)) = S1(p1(t)) = C(t);
// real files often miss by far more than nefem's tolerance (plate_six_holes.stp: the plate's hole
// curves are B-spline approximations 5e-5 off the cylinders, which are exact), so the faces do
// not meet and no quadrature of the B-rep can satisfy the divergence theorem to round-off.
//
// Healing by traces: when one face's trace T_k(t) = S_k(p_k(t)) lies on the other face's surface
// (distance <= on_surface) but not the other way round, T_k is the edge: the other face's pcurve
// becomes the projection of T_k onto its surface, and the edge's 3D curve becomes T_k:
//   p_j'(t) := argmin_(u,v) |S_j(u,v) - T_k(t)|   (Newton seeded by the old p_j(t)),
//   C'(t)   := T_k(t),
// both exact to round-off wherever T_k lies on S_j. Derivatives follow from the chain rule:
//   dT_k/dt = S_k,u p_k,u' + S_k,v p_k,v',   dp_j/dt = (J^T J)^-1 J^T dT_k/dt,  J = [S_j,u S_j,v].
// Vertices at the ends of a healed edge move to T_k's end points. When both traces lie on the
// other surface and agree (to `on_surface`: faces tangent along the edge, t20_part.step's edges
// 14 and 18) and only C is off them, C := T_k alone.
//
// Healing by intersections, for edges whose traces both leave the other surface (two
// approximated B-spline faces: screw.step, pump_nut.brep): the edge becomes the intersection
// curve of the two surfaces, X(t) in S_a ∩ S_b on the plane through Q(t) normal to the old
// curve's tangent C'(t),
//   S_a(w_a(t)) = S_b(w_b(t)),  (S_a(w_a(t)) - Q(t)) . C'(t) = 0,
//   Q(t) = C(t) + (1 - s)(X_0 - C(t_0)) + s (X_1 - C(t_1)),  s = (t - t_0)/(t_1 - t_0),
// with p_a := w_a, p_b := w_b and C := X (Newton on the 4x4 system at each evaluation; X' from
// the implicit function theorem), exact to round-off wherever the faces cross transversally.
// X_0, X_1 are the edge's vertices moved to where the surfaces of their three faces meet, so
// consecutive edges of a loop still end together. Every other edge at a moved vertex must end
// within `fit` of it or follow its intersection too. Where that point misses an edge that
// already lies on its two faces (they are tangent along it, so the three surfaces' point is
// ill-posed: simple_wing.brep's rounded leading and trailing edges), the vertex goes instead
// where that edge's curve crosses the third surface, C(t*) = S_c(w) (Newton in t, w; t* within a
// tenth of the range of the end, the crossing steeper than 2 degrees), and the edge slides
// along its own curve to t* (HealRule::Trim). A model this cannot close everywhere
// (t20_part.step: hyperbolae touching a circle at vertices of four faces; crank_arm.brep:
// vertices of four and five faces) is left as the file has it: healing some edges and not
// others would leave faces that disagree more than the file's.
#pragma once

#include <vector>

#include "mesh/cad/model.hpp"

namespace nefem::cad {

/// Heals every edge with two uses on two faces whose gap exceeds `gap_tol`, by the trace rule
/// above (or the curve alone).
/// Returns what it did, in edge order. `on_surface` is the distance up to which a trace counts
/// as lying on a surface (nefem: 1e-12 of the model size).
std::vector<HealedEdge> heal_by_traces(std::vector<Face>& faces, std::vector<Edge>& edges,
                                       std::vector<Vertex>& vertices, double gap_tol,
                                       double on_surface);

/// Heals by intersections (the rule above) the two-face edges whose gap exceeds `on_surface`,
/// all or nothing: when one of them cannot follow its intersection (near-tangent faces, a seam,
/// a vertex without exactly three faces), the model is left as it is and nothing is returned.
/// Edges with gaps between `gap_tol` and `on_surface` are healed too where they can be, and
/// edges that slide to a moved vertex are returned as HealRule::Trim.
/// `on_surface` is Newton's residual to reach, `fit` how close the edges at a vertex must end.
std::vector<HealedEdge> heal_by_intersections(std::vector<Face>& faces, std::vector<Edge>& edges,
                                              std::vector<Vertex>& vertices, double gap_tol,
                                              double on_surface, double fit);

/// The measured gap of an edge: the largest distance between C(t) and S_f(p_f(t)) over its uses,
/// at 17 samples each (Edge::gap).
double measure_gap(const std::vector<Face>& faces, const Edge& edge);

/// How well the file defines face f's area: its loops close only to within the gaps g_j
/// between the image of one pcurve's end and the next one's start (S_f at both), and a region
/// bounded by such a loop is fixed only up to the slivers that close them, each of area at most
/// g_j D_f, where D_f is the diagonal of the 3D box of the loops (17 samples per pcurve).
/// Returns D_f sum_j g_j (0 for loops that close exactly; ReferenceFigures::face_area_bound).
double loop_closure_bound(const std::vector<Face>& faces, const std::vector<Edge>& edges, int f);

}  // namespace nefem::cad
