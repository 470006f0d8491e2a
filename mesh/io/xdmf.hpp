// nefem — the XDMF 3 sidecar of a .nefem.h5 file (docs/FORMAT.md, "Exports"): a small XML file
// that lets ParaView (or any XDMF reader) open the straight mesh straight from the .h5's
// datasets, without a copy:
//   Grid "volume" (when there are tets):  Tetrahedron topology /mesh/tets, XYZ geometry
//     /mesh/nodes, cell attribute "tet_kind" (/mesh/tet_kinds), node attribute "node_on"
//     (/mesh/node_class/on);
//   Grid "boundary" (when there are boundary faces): Triangle topology /boundary/faces, the same
//     geometry and "node_on", cell attribute "cad_face": the CAD face of each boundary face's
//     first integration cell. That is /boundary/cells/face itself when every face has exactly
//     one cell; otherwise (a face with several cells) the values are written inline (XML).
// The .h5 is referenced by its path relative to the sidecar's folder (its file name for the
// usual sidecar next to it), so the pair can be moved together. The text depends only on the
// content and that reference: deterministic. The write is atomic (PATH.tmp.<pid>, then a rename).
#pragma once

#include <string>

#include "mesh/io/nefem_file.hpp"

namespace nefem::io {

/// The sidecar's path for a .nefem.h5 path: "dir/OUT.nefem.h5" -> "dir/OUT.xdmf" (strips
/// ".nefem.h5", else ".h5", then appends ".xdmf").
std::string xdmf_path_for(const std::string& h5_path);

/// Writes the XDMF 3 sidecar describing `f`, which must be the content written to `h5_path`
/// (io::write), to `xdmf_path` (default: xdmf_path_for(h5_path)); returns the path written.
/// Validates `f` first (Error(Internal) if inconsistent). Throws Error(BadUsage) when the
/// reference to the .h5 contains ':' (XDMF separates file and dataset by it), or when the file
/// cannot be created, written or renamed into place; then neither the temporary file nor any
/// change to an existing sidecar is left behind.
std::string write_xdmf(const NefemFile& f, const std::string& h5_path, const std::string& xdmf_path = {});
/// write_xdmf() without its final rename (atomic_file.hpp): commit() moves it into place.
AtomicFile stage_xdmf(const NefemFile& f, const std::string& h5_path,
                      const std::string& xdmf_path = {});

}  // namespace nefem::io
