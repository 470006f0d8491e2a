// nefem — the B-rep summary of the paper's Tables 1, 3 and 5 (`nefem info`).
#pragma once

#include <string>

#include "mesh/cad/model.hpp"

namespace nefem::cad {

struct ModelSummary {
  std::string name;
  int faces = 0, edges = 0, degenerate_edges = 0, vertices = 0, solids = 0;
  int surfaces = 0;         ///< distinct underlying surfaces (two faces on one cylinder count once)
  int curves = 0;           ///< curves as the paper counts them: non-degenerate edges
  int distinct_curves = 0;  ///< distinct underlying 3D curves
  double min_curve_length = 0, max_curve_length = 0;
  double max_edge_gap = 0;    ///< largest measured distance between an edge and its pcurves' images
  int healed_edges = 0;       ///< edges closed by LoadOptions::heal_gaps
  double max_gap_healed = 0;  ///< the largest of their gaps before healing
  double volume = 0, area = 0;
  bool closed = false, closed_form = false;
  /// How volume and area were found: "closed form", "BRepGProp eps 1e-12" (with how many of
  /// the faces took Gauss-Legendre per knot span), or that rule on every face (integrate_figures).
  std::string reference;
  double reference_estimate = 0;  ///< their estimated relative error
  Box3 bbox;
  double size = 0;  ///< bounding-box diagonal, the length scale of the tolerances
};

ModelSummary summarize(const Model& m);

}  // namespace nefem::cad
