// nefem — integration cells cut where the geometry is not smooth (DESIGN.md §4).
//
// Gauss rules converge exponentially only on smooth integrands. A B-spline surface is piecewise
// polynomial (rational): across a knot line u = u_k or v = v_k it is only C^(p-m), so a cell
// that straddles one converges algebraically (sphere_bspline.brep, C0 at its knots: 1e-6 at
// order 24 without cuts). The same holds for a pcurve side with interior knots, and for the
// curved sides of a blended interior face (an edge curve with knots, or a straight-in-(u,v)
// edge that crosses a knot line).
//
// Surface cells are cut in their face's (u,v) plane, where every break is exact:
//   - the cell is the curvilinear polygon bounded by its three sides (straight, cubic or pcurve
//     pieces); a pcurve side is first cut at its own knots (a vertex inserted);
//   - each knot line of the face that meets the polygon's (u,v) box cuts it: the crossings of
//     each side are found exactly for straight sides and by sampling plus bisection (to round-
//     off) for curved ones; a line that meets the boundary exactly twice splits the polygon into
//     two, joined by the straight segment of the knot line between the crossings;
//   - each piece is triangulated by a fan from the vertex that gives the best-shaped cells among
//     those whose cells are all positively oriented (curved cells checked by quad::orientation);
//     the fan's diagonals are straight in (u,v); a two-vertex piece (a curved side cut off by a
//     line) first gets a vertex at its curved side's midpoint.
// The pieces are ordinary SurfaceCells on the same face, whose sides are pieces of the cell's
// sides or straight segments inside it: they tile the cell's region exactly, neighbours that
// share a side still share its points, and the cones over them with a common apex tile the cone
// over the cell. A cell whose (u,v) box meets no knot line and whose pcurve sides have no knot
// inside their range is returned as it is: it costs what it did before (the fast path).
// A line that crosses a piece's boundary more than twice (a wiggling curved side) is not used on
// that piece, and a piece that no fan triangulates validly makes the whole cell stay uncut: the
// rule is then still correct, only slower to converge; both are counted (BreakStats::unsplit).
//
// Blended triangles (interior faces) are cut in their reference triangle: the blend
// X(l) = sum l_i x_i + sum_k (l_a + l_b) c_k(l_b/(l_a+l_b)) depends on side k's curve only
// through s = l_b/(l_a+l_b), so a break s* of side k is non-smooth along the straight ray from
// the opposite corner to the side's point s*. The reference triangle is cut along those rays into
// convex pieces and fanned; each piece is BlendedTriangle::piece(), the same surface X
// integrated piecewise, so the face's geometry (shared with the neighbouring tet) is unchanged.
#pragma once

#include <array>
#include <functional>
#include <map>
#include <vector>

#include "quadrature/cells.hpp"

namespace nefem::quad {

/// A polygon in a parameter plane: edge i runs from v[i] to v[i+1 mod n], straight (the chord)
/// or along a curved CellSide whose ends are those vertices.
struct CurvedPolygon {
  std::vector<Vec2> v;
  std::vector<CellSide> e;
  std::size_t size() const { return v.size(); }
};

/// The roots in (0,1) of f (f(0) = f0, f(1) = f1): between `samples` equal steps, each pair of
/// samples of opposite sign beyond eps (samples within eps of 0 skipped) is bisected to
/// round-off. Knot-line crossings of curved sides (cut) and of cubic edge curves (EdgeCurve).
std::vector<double> sampled_roots(const std::function<double(double)>& f, double f0, double f1,
                                  int samples, double eps);

enum class CutResult { Missed, Cut, NotSimple };

/// Cuts p along the line n.x = c (points within eps of it count as on it). Cut: the two pieces
/// are appended to `out`. Missed: the line does not separate p. NotSimple: it meets p's boundary
/// more than twice. Only on Cut is `out` changed.
CutResult cut(const CurvedPolygon& p, const Vec2& n, double c, double eps,
              std::vector<CurvedPolygon>& out);

struct BreakStats {
  int split = 0;    ///< cells cut into pieces
  int pieces = 0;   ///< pieces those cells were cut into
  int unsplit = 0;  ///< cells left straddling a break (see the header comment)
};

/// Cuts surface cells along their face's knot lines and their pcurve sides' knots. Caches the
/// breaks per face and per pcurve; not thread-safe (one per construction of a mesh's rules).
class CellSplitter {
 public:
  /// `check`: the rules whose sampling decides whether a curved piece is positively oriented.
  explicit CellSplitter(const CellRules& check) : check_(&check) {}
  /// Appends to `out` the cells that tile `cell` and straddle no break: `cell` itself when it
  /// meets none.
  void split(const SurfaceCell& cell, std::vector<SurfaceCell>& out);
  const BreakStats& stats() const { return stats_; }

 private:
  const std::array<std::vector<double>, 2>& face_breaks(const cad::FaceGeometry& face);
  const std::vector<double>& pcurve_breaks(const cad::PCurve& p);
  const CellRules* check_;
  std::map<const cad::FaceGeometry*, std::array<std::vector<double>, 2>> faces_;
  std::map<const cad::PCurve*, std::vector<double>> pcurves_;
  BreakStats stats_;
};

/// The pieces of a blended triangle whose side k is not smooth at the values breaks[k] of its
/// own parameter s (sorted, inside (0,1); ignored for straight sides): { tri } if there are none.
std::vector<BlendedTriangle> split_at_breaks(const BlendedTriangle& tri,
                                             const std::array<std::vector<double>, 3>& breaks);

}  // namespace nefem::quad
