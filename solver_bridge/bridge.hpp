// nefem — the deal.II bridge's plain interface (DESIGN.md §2, §9).
//
// This header is the only thing the two sides of the bridge share, so it is valid C++17 and
// holds nothing but std types: deal.II compiles as C++17 and never sees a nefem header, and the
// C++20 library never sees deal.II.
//   - The C++20 side (solver_bridge/export_mesh.hpp, in libnefem) fills a bridge::Mesh from a
//     VolumeMesh and its ElementRules: node coordinates, tets, the physical NEFEM rule of every
//     curved tet, and every boundary face with its exact points, weights and outward normals.
//   - The deal.II side (solver_bridge/dealii_*.cpp, in libnefem_dealii) builds a
//     Triangulation<3> of tets from it (boundary id = CAD face), FE_SimplexP<3>(p) for p = 1, 2,
//     and MappingFE<3>(FE_SimplexP<3>(1)) passed explicitly everywhere. Debian's deal.II 9.4.1
//     has no cubic tet (FE_SimplexP<3>(3) crashes; it arrived in 9.6), so p = 3 is the same
//     equispaced Lagrange element built on deal.II's FE_SimplexPoly. Dofs are numbered by
//     support point (global vertices and barycentric lattice coordinates), not by a DoFHandler,
//     which keeps the cubic element clear of 9.4's simplex orientation code.
//
// Quadrature on a curved tet. The FE space is the NEFEM one: the polynomials of degree p of the
// straight tet (v0..v3), taken as polynomials in physical coordinates and evaluated on the exact,
// curved cell. The affine map x = v0 + J xi of the straight tet is inverted at every NEFEM point,
// xi_q = J^{-1} (x_q - v0), and the weights are divided by |det J|; FEValues on that
// Quadrature<3> then gives quadrature_point(q) = x_q and JxW(q) = w_q. The points may lie
// outside the reference simplex (shape functions are polynomials; DESIGN §9). Straight tets use
// QGaussSimplex. Boundary terms on a curved face use the face rule (points, weights, exact
// normals) in the same way: the cell's shape functions at the face points, through FEValues on a
// per-face Quadrature<3> of those reference points.
//
// Weak boundary conditions (Poisson, -lap u = f):
//   Dirichlet (symmetric Nitsche), on every boundary point whose CAD face is not Neumann:
//     a(u,v) += int_G [ -(grad u . n) v - (grad v . n) u + sigma u v ],
//     l(v)   += int_G [ -(grad v . n) g + sigma g v ],      sigma = penalty p^2 / h_F,
//     h_F = 3 |K| / |F| (the height of the cell over the face, from the same rules);
//   Neumann, on the CAD faces listed in PoissonProblem::neumann_faces and at the points of
//   PoissonProblem::neumann_region: l(v) += int_G (grad u . n) v.
//
// Curved interior faces. A tet with a curved edge has curved faces inside the domain too (the
// face through a curved edge is its edge blend: the ruled surface from the opposite vertex for
// one curved edge). The NEFEM space (polynomials of each straight tet, continuous on the straight
// faces) is then discontinuous across those curved faces, by O(h^2 |grad v|), and plain Galerkin
// is inconsistent there: in a test, H1 errors stall at rate 1 whatever p. So on every interior
// face with a curved edge (Mesh::interior_faces) the symmetric interior-penalty terms are added,
//     a(u,v) += int_F [ -{grad u . n}[v] - {grad v . n}[u] + sigma [u][v] ],
// [w] = w_0 - w_1, {w} = (w_0 + w_1) / 2, n out of tets[0], sigma = penalty p^2 / min(h_0, h_1),
// which vanish for the exact solution and restore consistency; the discrete space and its dofs
// are unchanged. On straight faces [v] = 0 and no term is needed.
//
// Straight baseline (Geometry::Straight): the same mesh as straight tets, QGaussSimplex on the
// cells and on the straight boundary faces (FEFaceValues, straight normals), Nitsche on the
// straight faces; errors are integrated over the straight domain against the exact u there.
// Boundary data come from the true boundary, as they would for any code that does not know the
// exact geometry: g(x) = u(P x) and g_N(x) = grad u(P x) . n(P x), where P is the closest-point
// projection onto the B-rep (Mesh::to_boundary). Without a projector (or with
// SolveOptions::project_boundary_data = false) g = u(x) on the polyhedral boundary: then u itself
// solves the straight problem and no geometric error shows.
//
// Errors: l2_error = ||u - u_h||_{L2}, h1_error = |u - u_h|_{H1} (the seminorm,
// ||grad(u - u_h)||_{L2}), integrated with the same rules as the assembly (exact geometry for
// Geometry::Nefem).
//
// P2 isoparametric baseline (Geometry::P2): the same mesh with a quadratic geometry, deal.II's
// MappingFEField on FESystem(FE_SimplexP<3>(2), 3): vertices at the nodes, the midpoint of every
// boundary mesh edge snapped to the B-rep (Mesh::boundary_edges: the closest point of the CAD
// face to the chord's midpoint, or the middle of the CAD edge), every other midpoint straight.
// Cells and boundary faces use QGaussSimplex through that mapping (so normals are the P2
// surface's), boundary data come from the true boundary as for the straight baseline, and errors
// are integrated over the P2 domain. Its geometric error (distance to the B-rep O(h^3)) caps the L2
// rate near 3.
//
// MPI. The Trilinos linear algebra needs MPI; the bridge initialises it (deal.II's
// MPI_InitFinalize, one thread) on first use if the caller has not. With more than one process in
// MPI_COMM_WORLD (under mpirun) solve_poisson distributes the work: every process holds the same
// Mesh; the serial Triangulation is partitioned by METIS with each cell weighted by its quadrature
// cost (its volume points plus its boundary and curved interior face points), process 0's
// partition is broadcast, and a parallel::fullydistributed::Triangulation is built from it. Each
// process assembles its locally owned cells (and the curved interior faces whose tets[0] it
// owns) into distributed Trilinos matrices; the dofs (numbered as in serial, by support point)
// are renumbered so each process owns a contiguous range (a dof belongs to the owner of the first
// tet that has it); CG with Trilinos AMG (ML, higher_order_elements) or SSOR; the errors are
// summed over the processes. The result is the serial one up to the linear solver's tolerance
// and round-off. Every process gets the same SolveResult. One thread per process.
//
// Errors are thrown as bridge::Error with a kind that maps onto nefem's (BadInput: an
// inconsistent Mesh; SolverFailure: no convergence).
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace nefem::bridge {

using Point = std::array<double, 3>;
using ScalarFunction = std::function<double(const Point&)>;
using VectorFunction = std::function<Point(const Point&)>;

class Error : public std::runtime_error {
 public:
  enum class Kind { BadUsage, BadInput, SolverFailure, Internal };
  Error(Kind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  Kind kind() const noexcept { return kind_; }

 private:
  Kind kind_;
};

/// A physical quadrature on a volume: points and positive weights.
struct CellRule {
  std::vector<Point> points;
  std::vector<double> weights;
};

/// One boundary face of the mesh and its exact rule.
struct BoundaryFace {
  int tet = -1;                ///< the tet it bounds
  int local_face = -1;         ///< nefem local face of that tet: the one opposite vertex local_face
  std::array<int, 3> nodes{};  ///< node ids, ordered so the straight normal points out
  int cad_face = -1;           ///< CAD face of its first cell: the deal.II boundary id
  std::vector<Point> points;   ///< exact points on the B-rep
  std::vector<double> weights;      ///< exact area weights
  std::vector<Point> normals;       ///< exact outward unit normals
  std::vector<int> point_cad_face;  ///< CAD face of each point (a traversing face spans several)
};

/// An interior face with a curved edge. Its geometry is canonical (the edge blend of its curved
/// edges, DESIGN.md §3), shared by the curved cells on both sides; but the two cells'
/// polynomials agree only on the straight triangle, so the FE space jumps across the curved face
/// and the method adds interior-penalty terms there (see the header comment).
struct InteriorFace {
  std::array<int, 2> tets{};   ///< the two tets; normals point out of tets[0]
  std::array<int, 3> nodes{};  ///< node ids, ordered outward from tets[0]
  std::vector<Point> points;
  std::vector<double> weights;
  /// Unit normals of the face's map, out of tets[0] (back where the map folds over: the
  /// weight times the normal is the oriented area element either way).
  std::vector<Point> normals;
};

/// A boundary mesh edge and a point of the B-rep at its middle (see export_mesh.hpp): the P2
/// baseline's snapped edge node.
struct BoundaryEdge {
  std::array<int, 2> nodes{};
  Point midpoint{};
};

/// A point on the exact boundary and its outward unit normal.
struct BoundaryPoint {
  Point x{};
  Point normal{};
};

/// The plain mesh: what deal.II needs of a NEFEM mesh.
struct Mesh {
  std::vector<Point> nodes;
  std::vector<std::array<int, 4>> tets;  ///< positively oriented
  std::vector<char> curved;              ///< per tet: 1 if its geometry is curved (a NEFEM element)
  int order = 0;                         ///< quadrature order of cell_rules and faces
  std::vector<CellRule> cell_rules;      ///< per tet: its exact rule (empty for a straight tet)
  std::vector<BoundaryFace> faces;       ///< every boundary face
  std::vector<InteriorFace> interior_faces;  ///< every interior face with a curved edge
  std::vector<BoundaryEdge> boundary_edges;  ///< every boundary mesh edge (P2 baseline)
  double exact_volume = 0, exact_area = 0;   ///< reference figures of the model (0: unknown)
  /// Closest point on the exact boundary to x, near boundary face `face` (an index into faces);
  /// used for the straight baseline's boundary data. May be empty.
  std::function<BoundaryPoint(int face, const Point& x)> to_boundary;
};

/// Nefem: exact geometry (the NEFEM rules). Straight: straight tets and faces. P2: the
/// isoparametric quadratic geometry with boundary edge nodes on the B-rep.
enum class Geometry { Nefem, Straight, P2 };
enum class Preconditioner { AMG, SSOR };

/// -lap u = f with the exact solution u (Dirichlet data g = u, Neumann data grad u . n).
struct PoissonProblem {
  std::string name = "poisson";
  ScalarFunction u, f;
  VectorFunction grad_u;
  std::vector<int>
      neumann_faces;  ///< CAD face ids with Neumann data; every other face is Dirichlet
  /// Optional: Neumann data also at the boundary points x where this holds (e.g. one side of a
  /// plane, for models of a single CAD face), whatever their CAD face. Asked at the exact points
  /// (Nefem) or at the closest boundary point of each baseline face point.
  std::function<bool(const Point& x)> neumann_region;
};

struct SolveOptions {
  int degree = 1;  ///< FE_SimplexP degree p, 1..3
  Geometry geometry = Geometry::Nefem;
  double penalty = 10;  ///< Nitsche gamma: sigma = gamma p^2 / h_F
  Preconditioner preconditioner = Preconditioner::AMG;
  double tolerance = 1e-14;  ///< CG: relative to the right-hand side's norm (MPI = serial to 1e-10)
  int max_iterations = 20000;
  bool project_boundary_data = true;  ///< baselines: g from the true boundary (see header)
  bool distribute = true;  ///< with > 1 MPI process: distribute (see header); else serial
};

struct SolveResult {
  int degree = 0;
  std::string geometry;                                  ///< "nefem", "straight" or "p2"
  int processes = 1;                                     ///< MPI processes that shared the work
  std::size_t max_owned_cells = 0, min_owned_cells = 0;  ///< cells per process
  double weight_imbalance = 1;  ///< max over processes of quadrature cost / mean
  std::size_t dofs = 0, cells = 0, curved_cells = 0, boundary_faces = 0;
  std::size_t interior_faces = 0;  ///< curved interior faces with interior-penalty terms
  /// Cells whose mapping has JxW <= 0 at a quadrature point: a P2 baseline tet that the snapped
  /// edge nodes fold (a thin boundary tet); 0 for Nefem and Straight on a valid mesh.
  std::size_t folded_cells = 0;
  std::size_t quadrature_points = 0;  ///< volume points over all cells
  double l2_error = 0, h1_error = 0;
  double l2_norm = 0, h1_seminorm = 0;  ///< of the exact u, same rules (for relative errors)
  double volume = 0, area = 0;          ///< sums of the rules' weights actually used
  double max_point_error = 0;  ///< max |quadrature_point(q) - x_q| over curved cells (map check)
  int iterations = 0;
  double residual = 0;
  std::string preconditioner;
  double seconds = 0;  ///< total
  double setup_seconds = 0, assemble_seconds = 0, solve_seconds = 0, error_seconds = 0;
};

/// Assembles and solves the problem, then integrates the errors.
SolveResult solve_poisson(const Mesh& mesh, const PoissonProblem& problem,
                          const SolveOptions& options);

struct Integrals {
  double volume = 0;    ///< sum of JxW over the cells
  double area = 0;      ///< sum of the boundary weights
  double integral = 0;  ///< of g over the volume
  double flux = 0;      ///< of F . n over the boundary
  std::size_t cells = 0, boundary_faces = 0;
};

/// Integrates `g` and 1 over the volume, and 1 and F . n over the boundary, through deal.II
/// FEValues (quadrature_point, JxW): Geometry::Nefem with the mesh's exact rules on curved tets
/// (the inverse-affine Quadrature<3>), QGaussSimplex on straight ones, and the exact face rules
/// (weights, normals) on the boundary; Geometry::Straight and Geometry::P2 with QGaussSimplex
/// through their mappings, FEFaceValues on the boundary. A check of the whole quadrature path.
/// `g` and `F` may be empty. Runs on the calling process only.
Integrals integrate(const Mesh& mesh, const ScalarFunction& g, Geometry geometry = Geometry::Nefem,
                    const VectorFunction& F = {});

/// This process and the number of processes in MPI_COMM_WORLD (initialises MPI if needed).
struct Processes {
  int rank = 0, size = 1;
};
Processes mpi_processes();

/// Whether the Trilinos AMG preconditioner is available (deal.II built with Trilinos).
bool have_amg();

/// "9.4.1": the deal.II version the bridge was built with.
std::string dealii_version();

const char* to_string(Geometry g);
const char* to_string(Preconditioner p);

}  // namespace nefem::bridge
