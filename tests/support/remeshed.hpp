// Test support: a model's standard surface mesh and its NEFEM remeshing at a uniform spacing.
#pragma once

#include <string>
#include <utility>

#include "mesh/surface/remesh.hpp"

namespace nefem::test {

struct Remeshed {
  cad::Model model;
  surface::RawSurface raw;
  surface::BoundaryMesh standard, nefem;
  surface::RemeshReport report;
};

/// Meshes `model` with Gmsh at spacing h and remeshes it with `options`.
inline Remeshed remeshed(cad::Model model, const surface::Spacing& h,
                         const surface::RemeshOptions& options) {
  Remeshed r{std::move(model), {}, {}, {}, {}};
  surface::GmshOptions o;
  o.dim = 2;
  r.raw = surface::gmsh_mesh_raw(r.model, h, o);
  r.standard = surface::build_boundary(r.model, r.raw);
  r.nefem = surface::remesh(r.model, r.raw, h, options, &r.report);
  return r;
}

/// Meshes `model` with Gmsh at a uniform spacing H and remeshes it with the default options.
inline Remeshed remeshed(cad::Model model, double H) {
  return remeshed(std::move(model), surface::Spacing(H), {});
}

}  // namespace nefem::test
