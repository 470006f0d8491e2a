// nefem — a tetrahedral mesh with its exact boundary (DESIGN.md §3).
//
// Nodes are shared with the boundary mesh: boundary.nodes holds every node of the mesh, and
// boundary.classes says which lie on the B-rep. Tets are positively oriented:
// (x1-x0) . ((x2-x0) x (x3-x0)) > 0.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "mesh/surface/boundary_mesh.hpp"

namespace nefem::volume {

/// How a tet's geometry is built (DESIGN.md §3, "Curved tetrahedron").
enum class TetKind {
  Straight,  ///< no boundary face or edge: a standard rule
  FaceCone,  ///< one boundary face, no curved edge at the opposite vertex: cones from it
  Split,     ///< anything else curved: four cones from an interior point
};

const char* to_string(TetKind k);

struct VolumeMesh {
  surface::BoundaryMesh boundary;
  std::vector<std::array<int, 4>> tets;
};

/// Whether (a, b) is an edge of the boundary mesh: a boundary edge, a traversing chain, or a side
/// of a boundary face.
bool is_boundary_edge(const VolumeMesh& mesh, int a, int b);

/// Splits the mesh edge (a, b), which must not be a boundary edge, at its midpoint
/// m = (x_a + x_b) / 2: m is appended as an interior node, and every tet (.., a, .., b, ..) is
/// replaced by (.., m, .., b, ..) (in place) and (.., a, .., m, ..) (appended). Each half keeps
/// the orientation, with half the straight volume: det is affine in each vertex, and the vertex
/// swapped for m leaves the other end in the tet. Boundary faces and edges are unchanged, so the
/// meshed domain is too; only interior faces through (a, b) are cut in two. Returns m's id, or
/// -1 (nothing changed) if no tet holds the edge. Throws Error(BadInput) on a boundary edge or
/// a node id out of range.
int split_interior_edge(VolumeMesh& mesh, int a, int b);

/// The star that would replace the shell of the mesh edge (a, b): the tets holding both a and b
/// are removed, and a new node p is joined to every face of the cavity they leave: each shell
/// tet's two faces away from the edge, and its faces through (a, b) that are boundary faces.
/// A shell tet (v0..v3) and the face opposite its vertex v_i give the star tet with v_i replaced by
/// p, positively oriented iff p lies on v_i's side of that face. The edge (a, b) is then held only
/// by the tets over its boundary faces (a curved edge no longer bounds a tet alone), and the
/// meshed domain is unchanged when every star tet is positive.
struct EdgeStar {
  std::vector<int> shell;                ///< the tets holding (a, b), ascending
  std::vector<std::array<int, 4>> tets;  ///< the star's tets, kApex where p goes
  std::vector<int> faces;                ///< the boundary faces through (a, b), ascending
  std::vector<std::size_t> face_tets;    ///< the star tet over each of `faces`
  static constexpr int kApex = -1;
};

/// Nothing when no tet holds (a, b), or when a face through (a, b) lies in one shell tet and is not
/// a boundary face (the shell is not closed around the edge: a broken mesh). Throws
/// Error(BadInput) on node ids out of range.
std::optional<EdgeStar> edge_star(const VolumeMesh& mesh, int a, int b);

/// Edge removal (Shewchuk's): the shell of an interior edge (c, d), whose other vertices form a
/// closed polygon (the link, k = 3..max_link vertices), is replaced by the tets (T, c) and (T, d)
/// over the triangles T of a triangulation of the link, every one of them positively oriented
/// (exact test: c and d strictly on either side of each T). Of the link's triangulations (the
/// Catalan number of them), the one whose worst tet has the largest normalised volume
/// 6 sqrt(2) V / l_rms^3 is taken; the edge is then gone, and with it the slivers that held it.
/// Nothing when (c, d) is a boundary edge, its shell is not a closed ring, the link is longer
/// than max_link, or no triangulation gives positive tets of the shell's volume. `tets` are
/// ordinary node ids (no new node).
struct EdgeRemoval {
  std::vector<int> shell;                ///< the tets holding (c, d), ascending
  std::vector<std::array<int, 4>> tets;  ///< 2 (k - 2) tets
  double quality = 0;                    ///< their smallest normalised volume
};
std::optional<EdgeRemoval> edge_removal(const VolumeMesh& mesh, int c, int d, int max_link = 7);

/// The 2-3 flip of the face opposite vertex `opposite` of tet t: with u the other tet on that
/// face (p, q, r) and a, b the two tets' vertices off it, the tets t and u are replaced by
/// (a, b, p, q), (a, b, q, r), (a, b, r, p), positively oriented, when the segment ab crosses the
/// face's interior (exact orientation tests: the three have one nonzero sign; they then tile the
/// two). A tet with three boundary faces has no interior edge for edge_removal: this gives each
/// of its boundary faces a tet of its own, with the apex b. Nothing when the face is a boundary
/// face (no u) or ab misses it. Throws Error(BadInput) on a tet id or vertex out of range.
struct FaceFlip {
  std::vector<int> shell;                ///< t and u, ascending
  std::vector<std::array<int, 4>> tets;  ///< the three new tets
};
std::optional<FaceFlip> face_flip(const VolumeMesh& mesh, int t, int opposite);

/// Replaces the tets `old` (ids) by `tets`, in which a node id -(k + 1) stands for the new
/// interior node points[k] (appended in order): the ids in `old` are overwritten by the first
/// tets, the rest appended; when there are fewer tets than ids, the ids left over hold
/// kDeadTet (remove_dead_tets takes them out). Returns the ids of the tets in `tets`' order.
/// Throws Error(BadInput), changing nothing, on an id or node out of range.
inline constexpr std::array<int, 4> kDeadTet{-1, -1, -1, -1};
std::vector<int> replace_tets(VolumeMesh& mesh, const std::vector<int>& old,
                              const std::vector<std::array<int, 4>>& tets,
                              const std::vector<Vec3>& points);

/// Removes the kDeadTet entries, keeping the order of the others; returns each old id's new id
/// (-1 for a removed one).
std::vector<int> remove_dead_tets(VolumeMesh& mesh);

}  // namespace nefem::volume
