// Test support: a NEFEM surface written to a .nefem.h5 file (with its B-rep and reference
// figures, as `nefem mesh --stage surface` writes it) and read back.
#pragma once

#include <filesystem>

#include "mesh/io/nefem_file.hpp"

namespace nefem::test {

inline io::NefemFile surface_round_trip(const cad::Model& model,
                                        const surface::BoundaryMesh& boundary,
                                        const std::filesystem::path& file, double H) {
  io::NefemFile f;
  f.mesh.boundary = boundary;
  f.brep_text = cad::brep_text(model);
  f.brep_counts = io::counts_of(model);
  f.ref_area = model.reference().area;
  f.ref_volume = model.reference().volume;
  f.size_h = H;
  io::write(f, file);
  return io::read(file);
}

}  // namespace nefem::test
