// nefem — the TetGen adapter (the only file that includes tetgen.h): a closed, straight,
// piecewise linear complex of triangles -> a tetrahedral mesh of the region it bounds, with the
// input triangles kept as faces (TetGen -pY: no Steiner point on the boundary, so the first
// nodes of the result are the input nodes, in order, and stitching is renumbering).
//
// Which side is meshed. The triangles are oriented with their normal (b-a) x (c-a) pointing out
// of the domain. TetGen meshes every region the facets enclose (-A numbers them); a region is
// kept when the tets on its boundary faces lie on the inner side of those faces (majority of the
// faces, an exact orientation test each), so a flow domain needs no hole point inside the body.
//
// Sizes. sizes[i] > 0 is the wanted edge length at node i (TetGen -m, interpolated inside);
// -q bounds the radius-edge ratio and the smallest dihedral angle of the new tets.
//
// Errors. The PLC is checked exactly first (plc_check.hpp: closed, manifold, no intersecting
// facets), since TetGen 1.5 can crash on its own failure path. TetGen's int codes become
// Error(MeshingFailure) naming the cause and the remedy (3: self-intersecting facets, 4: a feature
// below TetGen's tolerance, 5: two facets too close, 1: out of memory, 2 and others: an internal
// error). TetGen's own messages, which it prints on stdout, are sent to stderr while it runs
// (stdout is kept for --json). Not thread-safe: the adapter redirects the process's stdout while
// TetGen runs.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "core/cancel.hpp"
#include "core/vec.hpp"

namespace nefem::volume {

struct Plc {
  std::vector<Vec3> nodes;
  std::vector<std::array<int, 3>> triangles;  ///< oriented out of the domain
  std::vector<double> sizes;                  ///< wanted edge length per node (empty: none)
};

struct TetgenOptions {
  double radius_edge = 2.0;  ///< -q: max radius-edge ratio of new tets (TetGen's default 2.0)
  double min_dihedral = 0;   ///< -q: min dihedral angle of new tets, degrees
  long max_steiner = -1;     ///< -S: cap on inserted interior points (-1: none)
  double epsilon = 1e-10;    ///< -T: coplanarity tolerance, relative
  /// Check the PLC exactly first (plc_check.hpp). Only a caller that has just run check_plc on
  /// these very triangles may skip it.
  bool check_input = true;
  /// Checked before and after TetGen (it cannot be stopped from inside).
  CancelToken cancel;
};

struct TetgenResult {
  /// The input nodes first, then TetGen's interior nodes that a kept tet uses (in its order).
  std::vector<Vec3> nodes;
  std::vector<std::array<int, 4>> tets;  ///< positively oriented
  int regions = 0;                       ///< regions TetGen found
  int kept_regions = 0;                  ///< regions inside the domain
  double seconds = 0;
};

/// A MeshingFailure of TetGen with the PLC's nodes and facets it involves (empty when TetGen
/// does not say), so that the caller can name their CAD entities.
class TetgenFailure : public Error {
 public:
  TetgenFailure(const std::string& message, std::vector<int> nodes, std::vector<int> facets)
      : Error(ErrorKind::MeshingFailure, message),
        nodes_(std::move(nodes)),
        facets_(std::move(facets)) {}
  const std::vector<int>& nodes() const { return nodes_; }
  const std::vector<int>& facets() const { return facets_; }

 private:
  std::vector<int> nodes_, facets_;
};

/// TetGen meshed the PLC but some facets are not faces of its tets (boundary recovery left a
/// Steiner point on a segment): `facets()` lists them. The caller may change the PLC there and
/// mesh again.
class TetgenBoundaryLost : public TetgenFailure {
 public:
  TetgenBoundaryLost(const std::string& message, std::vector<int> facets)
      : TetgenFailure(message, {}, std::move(facets)) {}
};

/// Throws Error(BadInput) on a malformed PLC (indices, sizes) and TetgenFailure when TetGen
/// fails or changes the boundary.
TetgenResult tetgen_mesh(const Plc& plc, const TetgenOptions& options = {});

}  // namespace nefem::volume
