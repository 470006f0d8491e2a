// nefem — local refinement of the spacing where a tet has no valid cone decomposition.
//
// One point source per invalid tet: centred at its vertex centroid c, size factor * h(c) (0.5
// unless asked), radius its longest edge, ratio 2. The size is read from h as it is before the
// sources are added, so a pass refines h at most once locally.
#pragma once

#include <memory>
#include <vector>

#include "mesh/cad/model.hpp"
#include "mesh/surface/spacing.hpp"
#include "mesh/volume/volume_mesh.hpp"
#include "quadrature/element_rules.hpp"

namespace nefem::quad {

std::vector<surface::PointSource> sources_at_invalid_tets(const volume::VolumeMesh& mesh,
                                                          const ElementRules& rules,
                                                          const surface::Spacing& h,
                                                          double factor = 0.5);

/// The same at the given tets.
std::vector<surface::PointSource> sources_at_tets(const volume::VolumeMesh& mesh,
                                                  const std::vector<int>& tets,
                                                  const surface::Spacing& h, double factor = 0.5);

/// The same, one source per triangle of the straight surface that crosses another one (exact
/// test, volume/plc_check.hpp; at most `limit` pairs): a coarse mesh of a thin feature, by Gmsh
/// or by the remesher, whose sides meet through the material. Empty when none cross.
std::vector<surface::PointSource> sources_at_crossing_triangles(const surface::BoundaryMesh& b,
                                                                const surface::Spacing& h,
                                                                std::size_t limit = 64);

/// Split rounds until every tet is valid, no invalid tet has an interior edge left, or a round
/// leaves as many invalid tets as before, which is then undone (mesh and rules as before it);
/// returns the number of edges split and kept. `rules` is rebuilt on `mesh` after each round,
/// taking the results of the tets the splits left (ElementRulesCache).
int split_invalid_tets(const cad::Model& model, volume::VolumeMesh& mesh,
                       std::unique_ptr<ElementRules>& rules, int rounds);

}  // namespace nefem::quad
