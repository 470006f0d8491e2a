// nefem — each face's area and volume cone by Green's theorem on nefem's own geometry interfaces
// (FaceGeometry, PCurve; no OpenCASCADE), so that a model whose pcurves were replaced in memory
// (heal.hpp) gets reference figures of its own.
//
// With h(u,v) = |S_u x S_v| (area) or g(u,v) = (S - o) . (S_u x S_v) (volume) and
// H(u,v) = int_{u0}^{u} h(s,v) ds (u0: the least u of the pcurves' end points),
//   int_D h du dv = eps oint_{dD} H dv,
// eps = +-1 the loops' orientation in (u,v), taken so that the area is positive. The face's cone
// is (1/3) int_F (x - o) . n dA = sigma eps oint G dv / 3, sigma = -1 if the face is reversed
// (n = sigma (S_u x S_v) / |S_u x S_v|). The loop runs over every use of the face's loops, in
// loop order (EdgeUse::forward: t from range.lo to range.hi, else back), degenerate edges
// included (S collapses there, but dv need not vanish).
// The inner integral is cut at the surface's u knots (u_breaks), the loop at each pcurve's
// breaks inside its range and where it crosses a knot line u = k or v = k of the face (sign
// changes over 32 samples per piece, bisected to 1e-15 relative): both integrands are smooth on
// every piece. Gauss-Legendre at n = 8, 16, 24, 32, 48 points on every piece (inner and outer)
// until two successive orders agree to 1e-13 (area: of the area; volume: of area x radius).
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include "core/vec.hpp"
#include "mesh/cad/model.hpp"

namespace nefem::cad {

/// One face's figures by the Green rule; the errors are absolute (the last two orders apart).
struct GreenFigures {
  double area = 0;
  double volume = 0;  ///< the cone (1/3) int_F (x - o) . n dA, n outward
  double area_error = 0, volume_error = 0;
};

/// The most work the rule takes on one face: outer pieces times inner u spans (each costs
/// n^2 surface evaluations per order; 4224 over the five orders).
inline constexpr std::size_t kMaxGreenWork = 200000;

/// Face f's area and its cone from o by the rule above; `radius` bounds |x - o| on the face (it
/// scales the volume's tolerance). Nothing when an edge use has no pcurve, the face is too
/// costly (kMaxGreenWork) or the orders do not agree.
std::optional<GreenFigures> green_figures(const std::vector<Face>& faces,
                                          const std::vector<Edge>& edges, int f, const Vec3& o,
                                          double radius);
std::optional<GreenFigures> green_figures(const Model& m, int f, const Vec3& o, double radius);

/// Every face's figures, coned from the box's centre (radius: half its diagonal), and their
/// sums: area, face_area (by face id), volume = sum of the cones, estimate = the larger of
/// sum_f area_error / area and sum_f volume_error / |volume|; faces_by_green_rule = every face,
/// volume_by_faces = true. The volume is the solid's only when the faces meet (the caller
/// decides: otherwise the sum depends on o). face_area_bound is left empty. Nothing if any face
/// fails.
std::optional<ReferenceFigures> own_figures(const std::vector<Face>& faces,
                                            const std::vector<Edge>& edges, const Box3& box);
/// The same on a model, from its bounding box.
std::optional<ReferenceFigures> own_figures(const Model& m);

}  // namespace nefem::cad
