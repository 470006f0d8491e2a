#include "mesh/cad/summary.hpp"

#include <algorithm>

namespace nefem::cad {

ModelSummary summarize(const Model& m) {
  ModelSummary s;
  s.name = m.name();
  s.faces = m.num_faces();
  s.edges = m.num_edges();
  for (int e = 0; e < m.num_edges(); ++e) s.degenerate_edges += m.edge(e).degenerate ? 1 : 0;
  s.vertices = m.num_vertices();
  s.solids = m.num_solids();
  s.surfaces = m.num_surfaces();
  s.curves = m.num_curves();
  s.distinct_curves = m.num_distinct_curves();
  s.min_curve_length = m.min_curve_length();
  s.max_curve_length = m.max_curve_length();
  s.max_edge_gap = m.max_edge_gap();
  s.healed_edges = static_cast<int>(m.healed_edges().size());
  for (const HealedEdge& h : m.healed_edges())
    s.max_gap_healed = std::max(s.max_gap_healed, h.gap_before);
  s.volume = m.reference().volume;
  s.area = m.reference().area;
  s.closed = m.closed();
  s.closed_form = m.reference().closed_form;
  const ReferenceFigures& r = m.reference();
  const int own = r.faces_by_tensor_rule, faces = m.num_faces();
  if (r.closed_form)
    s.reference = "closed form";
  else if (own == faces)
    s.reference = "Gauss-Legendre per knot span on every face";
  else
    s.reference = "BRepGProp eps 1e-12" +
                  (own > 0 ? ", " + std::to_string(own) + " of " + std::to_string(faces) +
                                 " faces by Gauss-Legendre per knot span"
                           : std::string());
  s.reference_estimate = r.closed_form ? 0.0 : r.estimate;
  s.bbox = m.bbox();
  s.size = m.tolerances().size;
  return s;
}

}  // namespace nefem::cad
