// nefem — the .nefem.h5 file: a self-contained NEFEM mesh (DESIGN.md §6; layout in docs/FORMAT.md).
//
// write() is atomic (path + ".tmp.<pid>", then rename) and deterministic: the same content gives
// byte-identical files. read() checks every shape, index and enum code before returning; any
// violation is Error(BadInput) naming the file, the dataset and the offending index. Neither
// prints anything: both switch HDF5's automatic error printing off (process-wide, as HDF5 keeps
// it). Not thread-safe (nor is the serial-API HDF5). HDF5 stays behind this interface.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "core/vec.hpp"
#include "mesh/io/atomic_file.hpp"
#include "mesh/volume/volume_mesh.hpp"

namespace nefem::cad {
class Model;
}

namespace nefem::io {

/// The file format version this nefem writes and reads (root attribute "version").
inline constexpr int kFormatVersion = 3;
/// The oldest version read() still reads (version 1 has no GS-points and no edge chains; version
/// 2 no cubic control points of edges and sub-edges).
inline constexpr int kOldestFormatVersion = 1;

/// Entity counts of the embedded B-rep; node classes and cells are checked against them.
struct BrepCounts {
  int faces = 0, edges = 0, vertices = 0;
  bool operator==(const BrepCounts&) const = default;
};
BrepCounts counts_of(const cad::Model& m);

struct Provenance {
  std::string tool_version;  ///< e.g. "0.1.0"
  std::string input_name;    ///< the MODEL argument: a file path or "builtin:NAME"
  std::string input_hash;    ///< fnv1a64_hex of the input file's bytes (of input_name for a
                             ///< built-in); or empty
  std::string options;       ///< the command line's options, as one string
  bool operator==(const Provenance&) const = default;
};

/// Precomputed quadrature at one order Q, as physical points (CSR by entity).
///   element_offsets: size n_tets + 1, from 0, non-decreasing, back() == element_points.size();
///                    tet i's points are [element_offsets[i], element_offsets[i+1]).
///   face_offsets:    the same per boundary face (mesh.boundary.faces), with exact outward
///                    unit normals per point.
struct PrecomputedRules {
  int order = 0;  ///< Q >= 1; orders are strictly increasing within NefemFile::rules
  std::vector<std::int64_t> element_offsets;
  std::vector<Vec3> element_points;
  std::vector<double> element_weights;
  std::vector<std::int64_t> face_offsets;
  std::vector<Vec3> face_points;
  std::vector<double> face_weights;
  std::vector<Vec3> face_normals;
};

struct NefemFile {
  volume::VolumeMesh mesh;  ///< classes.size() == nodes.size()
  std::vector<std::int8_t>
      tet_kinds;           ///< one volume::TetKind code per tet (0 straight, 1 face-cone, 2 split)
  std::string brep_text;   ///< cad::brep_text(model)
  BrepCounts brep_counts;  ///< counts_of(model)
  bool heal_gaps = false;  ///< the model was loaded with cad::LoadOptions::heal_gaps
  double ref_volume = 0, ref_area = 0;
  bool closed_form = false;
  double size_h = 0;         ///< background spacing H > 0
  std::string spacing_json;  ///< JSON text (spacing file and options), or empty
  Provenance provenance;
  std::vector<PrecomputedRules> rules;
};

/// Checks `f` as read() does. Throws Error(kind) naming `where`, the dataset and the index.
void validate(const NefemFile& f, const std::string& where, ErrorKind kind = ErrorKind::BadInput);

/// Validates (Error(Internal) if the content is inconsistent), then writes atomically. Throws
/// Error(BadUsage) when the file cannot be created, written or renamed into place (the message
/// names the reason: missing directory, read-only or full file system, ...; atomic_file.hpp);
/// then neither the temporary file nor any change to an existing `path` is left behind.
void write(const NefemFile& f, const std::string& path);
/// write() without its final rename: the file is complete under its temporary name, moved onto
/// `path` by commit(), and removed if the AtomicFile is destroyed first. A run with several
/// outputs stages them all, then commits them together.
AtomicFile stage(const NefemFile& f, const std::string& path);

/// Reads and validates a file. Throws Error(BadInput) naming `path`: missing or unreadable file,
/// not HDF5, wrong "format" or "version", a missing dataset, a wrong shape, dtype, index or code.
NefemFile read(const std::string& path);

/// Rebuilds the embedded B-rep with the file's reference figures, and checks its counts against
/// brep_counts (Error(BadInput) naming `where` otherwise).
cad::Model load_model(const NefemFile& f, const std::string& where);

/// FNV-1a 64 of bytes, as 16 lowercase hex digits.
std::string fnv1a64_hex(std::string_view bytes);
/// fnv1a64_hex of a file's bytes; Error(BadInput) if it cannot be read.
std::string hash_file(const std::string& path);

}  // namespace nefem::io
