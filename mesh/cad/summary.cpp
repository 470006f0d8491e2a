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
  const int tensor = r.faces_by_tensor_rule, green = r.faces_by_green_rule, faces = m.num_faces(),
            occ = faces - tensor - green;
  // "areas: 9 faces by Gauss-Legendre per knot span, 44 by Green's theorem, 0 by BRepGProp".
  std::string how = std::to_string(tensor) + " faces by Gauss-Legendre per knot span, " +
                    std::to_string(green) + " by Green's theorem, " + std::to_string(occ) +
                    " by BRepGProp";
  if (r.closed_form)
    s.reference = "closed form";
  else if (m.source() == ModelSource::Farfield)  // make_farfield: closed form minus the body's
    s.reference = "the outer boundary in closed form and the body's figures; faces: " + how;
  else
    s.reference =
        how + (r.volume_by_faces ? "; volume the same way" : "; volume by BRepGProp eps 1e-12");
  s.reference_estimate = r.closed_form ? 0.0 : r.estimate;
  s.bbox = m.bbox();
  s.size = m.tolerances().size;
  return s;
}

}  // namespace nefem::cad
