// nefem — Gmsh 4.1 ASCII export of the straight mesh of a .nefem.h5 (docs/FORMAT.md, "Exports").
//
// The file holds the straight tetrahedra and boundary triangles only (no exact geometry): for
// Gmsh and other readers of the format. Layout:
//   $MeshFormat 4.1 0 8;
//   $PhysicalNames: 3 1 "domain" when there are tets, and 2 (i+1) "cad_face_<i>" per CAD face i;
//   $Entities: no points or curves, one surface per CAD face i with tag i+1 (physical tag i+1),
//     and, when there are tets, volume 1 (physical tag 1) bounded by every surface;
//   $Nodes: one block, all N nodes, tags 1..N (node i of /mesh/nodes is tag i+1), on volume 1
//     (on surface 1 for a mesh without tets);
//   $Elements: type 4 tets on volume 1, tags 1..T (tet t is tag t+1), then per CAD face one
//     block of type 2 triangles, boundary face j with tag T+j+1. A boundary face's CAD face is
//     that of its first integration cell. Triangles keep the outward order of /boundary/faces.
// Coordinates are written in the shortest form that reads back bitwise (std::to_chars), so the
// text is deterministic: the same content gives byte-identical files. The write is atomic
// (PATH.tmp.<pid>, then a rename). Gmsh itself is not used here (DESIGN.md §2: only mesh/surface).
#pragma once

#include <string>

#include "mesh/io/nefem_file.hpp"

namespace nefem::io {

/// Writes the straight mesh of `f` as a Gmsh 4.1 ASCII file. Validates `f` first
/// (Error(Internal) if inconsistent). Throws Error(BadUsage) when the file cannot be created,
/// written or renamed into place; then neither the temporary file nor any change to an existing
/// `path` is left behind.
void write_msh(const NefemFile& f, const std::string& path);
/// write_msh() without its final rename (atomic_file.hpp): commit() moves it into place.
AtomicFile stage_msh(const NefemFile& f, const std::string& path);

}  // namespace nefem::io
