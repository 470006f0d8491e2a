// Test support: a remeshed surface tiles every CAD face as the standard mesh does.
#pragma once

#include <catch2/catch.hpp>

#include <cmath>

#include "verification/verify.hpp"

namespace nefem::test {

/// Checks that the cells of `nefem` cover each CAD face of `model` with the area the cells of
/// `standard` cover, to 1e-12 of the model's reference area (one CHECK per face); returns the
/// surface report of `nefem` for further checks.
inline verification::SurfaceReport check_face_tiling(const cad::Model& model,
                                                     const surface::BoundaryMesh& nefem,
                                                     const surface::BoundaryMesh& standard) {
  const auto ours = verification::verify_surface(model, nefem);
  const auto theirs = verification::verify_surface(model, standard);
  const double A = model.reference().area;
  for (int f = 0; f < model.num_faces(); ++f) {
    INFO("face " << f);
    CHECK(std::abs(ours.face_area[f] - theirs.face_area[f]) <= 1e-12 * A);
  }
  return ours;
}

}  // namespace nefem::test
