// The smallest normalised edge |x_a - x_b| / h((x_a + x_b) / 2) with a free end (NodeOn::Volume:
// a layer top or an interior node), as quadrature/relax.hpp and collapse.hpp define it; 1 when
// there is none.
#pragma once

#include <algorithm>

#include "mesh/surface/spacing.hpp"
#include "mesh/volume/volume_mesh.hpp"

namespace nefem::test {

inline double free_minimum(const volume::VolumeMesh& m, const surface::Spacing& h) {
  double f = 1;
  for (const auto& t : m.tets)
    for (int i = 0; i < 4; ++i)
      for (int k = i + 1; k < 4; ++k) {
        const int a = t[i], b = t[k];
        if (m.boundary.classes[a].on != surface::NodeOn::Volume &&
            m.boundary.classes[b].on != surface::NodeOn::Volume)
          continue;
        const Vec3 &x = m.boundary.nodes[a], &y = m.boundary.nodes[b];
        f = std::min(f, (x - y).norm() / h(0.5 * (x + y)));
      }
  return f;
}

}  // namespace nefem::test
