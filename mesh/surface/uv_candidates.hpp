// nefem — the (u,v) a classified node can have on one CAD face.
//
// A node inside face f has one (u,v). A node on a CAD edge or vertex has one per pcurve of the
// edges through it on f: two on a seam, and a whole segment at a pole (a degenerate edge), of
// which the candidate holds one end. Callers pick the candidate that fits the element they build.
#pragma once

#include <array>
#include <vector>

#include "core/vec.hpp"
#include "mesh/cad/model.hpp"
#include "mesh/surface/boundary_mesh.hpp"

namespace nefem::surface {

struct UvCandidate {
  Vec2 uv{0, 0};
  int edge = -1, use = -1;  ///< the pcurve it came from (-1 for a face node)
  double t = 0;             ///< the parameter on that edge
  bool pole = false;        ///< from a degenerate edge: the node is a singular point of the face
};

/// Every (u,v) of a node classified `c` on face f (empty when the node does not touch f).
std::vector<UvCandidate> uv_candidates(const cad::Model& m, const NodeClass& c, int f);

/// One candidate per corner of a triangle on one face, the most compact combination in (u,v)
/// (pole candidates left out of the measure): so a seam resolves to the triangle's side.
/// Every list must be non-empty.
std::array<int, 3> pick_compact(const std::array<std::vector<UvCandidate>, 3>& c);

/// pick_compact, then at a corner next to a side that lies on CAD edge e (side_edge[k]: the CAD
/// edge under side (k, k+1), or -1) the candidate of e's pcurve: a cell's corner must be the end
/// of its pcurve side, and in real files the pcurves of the edges at a CAD vertex miss each
/// other by the edges' gaps.
std::array<int, 3> pick_for_triangle(const std::array<std::vector<UvCandidate>, 3>& c,
                                     const std::array<int, 3>& side_edge);

/// A corner's (u,v): candidate c's, or for a pole candidate the point of its degenerate pcurve's
/// segment nearest `toward` (the iso-line through a neighbouring corner).
Vec2 corner_uv(const cad::Model& m, const UvCandidate& c, const Vec2& toward);

/// sigma * twice the (u,v) area of a triangle on face f whose corners, in this order, take the
/// candidates c (sigma = -1 on a reversed face); a pole corner adds the quad along its segment.
/// Positive when the triangle runs counter-clockwise on the face as it is oriented in the shell.
double oriented_uv_area(const cad::Model& m, int f, std::array<UvCandidate, 3> c);

/// The parameter of a node classified `c` along CAD edge e: its own t on e, or the end of e at
/// its vertex (the end nearer `near` when e is closed).
double edge_parameter(const cad::Model& m, const NodeClass& c, int e, double near);

/// Whether a node classified `c` lies on CAD edge e (on it, or at one of its vertices).
bool lies_on_edge(const cad::Model& m, const NodeClass& c, int e);

}  // namespace nefem::surface
