// nefem — the deal.II half of the bridge: grids, partitions, elements, dofs and mappings
// (C++17; sees only bridge.hpp and deal.II). See solver_bridge/bridge.hpp for the method.
#include "solver_bridge/dealii_grid.hpp"

#include <deal.II/base/multithread_info.h>
#include <deal.II/base/polynomials_barycentric.h>
#include <deal.II/distributed/fully_distributed_tria.h>
#include <deal.II/dofs/dof_accessor.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/mapping_fe_field.h>
#include <deal.II/grid/grid_tools.h>
#include <deal.II/grid/tria_description.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/trilinos_vector.h>
#include <deal.II/lac/vector_memory.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

namespace nefem::bridge::detail {

using namespace dealii;

void bad_input(const std::string& m) {
  throw Error(Error::Kind::BadInput, "bridge: " + m);
}
void internal(const std::string& m) {
  throw Error(Error::Kind::Internal, "bridge: " + m);
}

void ensure_mpi() {
  int flag = 0;
  MPI_Initialized(&flag);
  if (flag) return;
  // The vector pools that CG uses are function-local statics too, and MPI_InitFinalize's
  // destructor releases them: create them first, so that they are destroyed after it.
  { const GrowingVectorMemory<TrilinosWrappers::MPI::Vector> pool; }
  { const GrowingVectorMemory<Vector<double>> pool; }
  // A function-local static: destroyed (MPI finalised) before deal.II's own statics.
  static int argc = 1;
  static char name[] = "nefem";
  static char* args[] = {name, nullptr};
  static char** argv = args;
  static Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
}

void one_thread() {
  static const bool once = [] {
    MultithreadInfo::set_thread_limit(1);
    return true;
  }();
  (void)once;
}

Grid::Grid() = default;
Grid::~Grid() = default;
const Triangulation<3>& Grid::active() const {
  if (dist) return *dist;
  return tria;
}

// ---------------------------------------------------------------------------------------------
// The serial triangulation.

namespace {

std::string str(std::size_t i) {
  return std::to_string(i);
}

void check_mesh(const Mesh& m) {
  const int n = static_cast<int>(m.nodes.size());
  if (m.tets.empty()) bad_input("the mesh has no tets");
  if (m.curved.size() != m.tets.size() || m.cell_rules.size() != m.tets.size())
    bad_input("curved/cell_rules must have one entry per tet");
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    for (int v : m.tets[t])
      if (v < 0 || v >= n)
        bad_input("tet " + str(t) + " has node " + std::to_string(v) + " out of range");
    const CellRule& r = m.cell_rules[t];
    if (r.points.size() != r.weights.size())
      bad_input("tet " + str(t) + ": rule points and weights differ in size");
    if (m.curved[t] && r.points.empty()) bad_input("curved tet " + str(t) + " has no rule");
    for (double w : r.weights)
      if (!(w > 0)) bad_input("tet " + str(t) + " has a non-positive weight");
  }
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    const BoundaryFace& b = m.faces[f];
    if (b.tet < 0 || b.tet >= static_cast<int>(m.tets.size()) || b.local_face < 0 ||
        b.local_face > 3)
      bad_input("boundary face " + str(f) + " names no tet face");
    const std::size_t nq = b.points.size();
    if (b.weights.size() != nq || b.normals.size() != nq || b.point_cad_face.size() != nq)
      bad_input("boundary face " + str(f) + ": points, weights, normals, CAD faces differ in size");
  }
  for (std::size_t f = 0; f < m.interior_faces.size(); ++f) {
    const InteriorFace& F = m.interior_faces[f];
    for (int t : F.tets)
      if (t < 0 || t >= static_cast<int>(m.tets.size()))
        bad_input("interior face " + str(f) + " names no tet");
    const std::size_t nq = F.points.size();
    if (F.weights.size() != nq || F.normals.size() != nq)
      bad_input("interior face " + str(f) + ": points, weights, normals differ in size");
  }
  for (std::size_t e = 0; e < m.boundary_edges.size(); ++e)
    for (int v : m.boundary_edges[e].nodes)
      if (v < 0 || v >= n) bad_input("boundary edge " + str(e) + " has a node out of range");
}

}  // namespace

std::unique_ptr<Grid> make_grid(const Mesh& m) {
  check_mesh(m);
  auto g = std::make_unique<Grid>();
  // deal.II rejects unused vertices: number the used nodes only.
  std::vector<int> vertex_of(m.nodes.size(), -1), node_of;
  std::vector<dealii::Point<3>> vertices;
  for (const auto& t : m.tets)
    for (int v : t)
      if (vertex_of[v] < 0) {
        vertex_of[v] = static_cast<int>(vertices.size());
        node_of.push_back(v);
        vertices.push_back(to_dealii(m.nodes[v]));
      }
  std::vector<CellData<3>> cells;
  cells.reserve(m.tets.size());
  for (const auto& t : m.tets) {
    CellData<3> c(4);
    for (int i = 0; i < 4; ++i) c.vertices[i] = static_cast<unsigned int>(vertex_of[t[i]]);
    cells.push_back(c);
  }
  g->tria.create_triangulation(vertices, cells, SubCellData());

  // Level-0 cells are numbered in input order; check it by vertex sets.
  const std::size_t nt = m.tets.size();
  g->cells.reserve(nt);
  for (const auto& cell : g->tria.active_cell_iterators()) g->cells.push_back(cell);
  if (g->cells.size() != nt)
    bad_input("deal.II made " + str(g->cells.size()) + " cells of " + str(nt) + " tets");
  g->nodes.resize(nt);
  for (std::size_t t = 0; t < nt; ++t) {
    std::set<int> a, b(m.tets[t].begin(), m.tets[t].end());
    for (unsigned int i = 0; i < 4; ++i)
      a.insert(g->nodes[t][i] = node_of[g->cells[t]->vertex_index(i)]);
    if (a != b) internal("deal.II cell " + str(t) + " is not tet " + str(t));
  }
  g->owned.assign(nt, 1);
  g->relevant.assign(nt, 1);
  g->owner.assign(nt, 0);
  g->min_owned = g->max_owned = nt;

  // Boundary ids, face by face (set_all_manifold_ids_on_boundary is broken on tets, DESIGN §9).
  g->face_of.assign(nt, std::array<int, 4>{{-1, -1, -1, -1}});
  g->dealii_face.assign(m.faces.size(), -1);
  for (std::size_t fi = 0; fi < m.faces.size(); ++fi) {
    const BoundaryFace& b = m.faces[fi];
    std::set<unsigned int> want;
    for (int v : b.nodes) {
      if (v < 0 || v >= static_cast<int>(m.nodes.size()) || vertex_of[v] < 0)
        bad_input("boundary face " + str(fi) + " has a node that is in no tet");
      want.insert(static_cast<unsigned int>(vertex_of[v]));
    }
    const CellIt& cell = g->cells[b.tet];
    for (unsigned int f = 0; f < cell->n_faces(); ++f) {
      std::set<unsigned int> have;
      for (unsigned int k = 0; k < cell->face(f)->n_vertices(); ++k)
        have.insert(cell->face(f)->vertex_index(k));
      if (have != want) continue;
      if (!cell->face(f)->at_boundary())
        bad_input("boundary face " + str(fi) + " (tet " + std::to_string(b.tet) +
                  ") is interior in deal.II's triangulation");
      if (g->face_of[b.tet][f] >= 0) bad_input("boundary face " + str(fi) + " is given twice");
      g->face_of[b.tet][f] = static_cast<int>(fi);
      g->dealii_face[fi] = static_cast<int>(f);
      cell->face(f)->set_boundary_id(static_cast<types::boundary_id>(std::max(b.cad_face, 0)));
    }
    if (g->dealii_face[fi] < 0)
      bad_input("boundary face " + str(fi) + " is not a face of tet " + std::to_string(b.tet));
  }
  std::size_t boundary = 0;
  for (const auto& cell : g->tria.active_cell_iterators())
    for (unsigned int f = 0; f < cell->n_faces(); ++f)
      if (cell->face(f)->at_boundary()) ++boundary;
  if (boundary != m.faces.size())
    bad_input("deal.II's triangulation has " + str(boundary) + " boundary faces, the mesh lists " +
              str(m.faces.size()));
  return g;
}

// ---------------------------------------------------------------------------------------------
// The partition and the fully distributed triangulation.

void distribute(Grid& g, const Mesh& m, Geometry geometry, MPI_Comm comm) {
  g.comm = comm;
  g.rank = static_cast<int>(Utilities::MPI::this_mpi_process(comm));
  g.size = static_cast<int>(Utilities::MPI::n_mpi_processes(comm));
  const std::size_t nt = m.tets.size();
  if (g.size <= 1) return;
  if (nt < static_cast<std::size_t>(g.size))
    bad_input("the mesh has fewer tets than MPI processes");

  // Quadrature cost of each cell: its volume points, its boundary face points, and both sides'
  // points of its curved interior faces (Geometry::Nefem only).
  const bool nefem = geometry == Geometry::Nefem;
  const unsigned int straight_cell = QGaussSimplex<3>(kStraightPoints).size();
  const unsigned int straight_face = QGaussSimplex<2>(kStraightPoints).size();
  std::vector<unsigned int> weight(nt);
  for (std::size_t t = 0; t < nt; ++t)
    weight[t] = nefem && m.curved[t] ? static_cast<unsigned int>(m.cell_rules[t].points.size())
                                     : straight_cell;
  for (const BoundaryFace& b : m.faces)
    weight[b.tet] += nefem ? static_cast<unsigned int>(b.points.size()) : straight_face;
  if (nefem)
    for (const InteriorFace& F : m.interior_faces)
      for (int t : F.tets) weight[t] += static_cast<unsigned int>(F.points.size());
  GridTools::partition_triangulation(static_cast<unsigned int>(g.size), weight, g.tria,
                                     SparsityTools::Partitioner::metis);

  // METIS is deterministic, but every process must use the very same partition: take process 0's.
  std::vector<unsigned int> owner(nt);
  for (std::size_t t = 0; t < nt; ++t) owner[t] = g.cells[t]->subdomain_id();
  const int ierr = MPI_Bcast(owner.data(), static_cast<int>(nt), MPI_UNSIGNED, 0, comm);
  if (ierr != MPI_SUCCESS) internal("MPI_Bcast of the partition failed");
  for (std::size_t t = 0; t < nt; ++t) g.cells[t]->set_subdomain_id(owner[t]);
  g.owner = owner;

  std::vector<double> cost(g.size, 0.0);
  std::vector<std::size_t> count(g.size, 0);
  for (std::size_t t = 0; t < nt; ++t) {
    cost[owner[t]] += weight[t];
    ++count[owner[t]];
  }
  g.min_owned = *std::min_element(count.begin(), count.end());
  g.max_owned = *std::max_element(count.begin(), count.end());
  g.imbalance = *std::max_element(cost.begin(), cost.end()) /
                (std::accumulate(cost.begin(), cost.end(), 0.0) / g.size);
  if (g.min_owned == 0) bad_input("METIS left an MPI process without cells; use fewer processes");

  const auto description =
      TriangulationDescription::Utilities::create_description_from_triangulation(g.tria, comm);
  g.dist = std::make_unique<parallel::fullydistributed::Triangulation<3>>(comm);
  g.dist->create_triangulation(description);

  // Coarse cell t of the distributed triangulation is tet t (DESIGN §9), with the same vertex
  // order: so local dof numbers, face numbers and the affine maps carry over.
  g.owned.assign(nt, 0);
  g.relevant.assign(nt, 0);
  for (const auto& cell : g.dist->active_cell_iterators()) {
    if (cell->is_artificial()) continue;
    const std::size_t t = static_cast<std::size_t>(cell->id().get_coarse_cell_id());
    if (t >= nt) internal("distributed cell " + cell->id().to_string() + " is no tet");
    for (unsigned int k = 0; k < 4; ++k)
      if (cell->vertex(k).distance(g.cells[t]->vertex(k)) > 0)
        internal("distributed cell " + str(t) + " does not keep tet " + str(t) + "'s vertex order");
    g.cells[t] = cell;
    g.relevant[t] = 1;
    g.owned[t] = cell->is_locally_owned();
    if (g.owned[t] && owner[t] != static_cast<unsigned int>(g.rank))
      internal("tet " + str(t) + " owned by the wrong process");
  }
  for (std::size_t t = 0; t < nt; ++t)
    if (owner[t] == static_cast<unsigned int>(g.rank) && !g.owned[t])
      internal("tet " + str(t) + " is missing on its process");
}

// ---------------------------------------------------------------------------------------------
// Affine maps of the straight tets.

Affine affine(const CellIt& cell) {
  // MappingFE with FE_SimplexP(1): x = v0 + sum_i xi_i (v_{i+1} - v0), vertices in cell order.
  Affine a;
  a.v0 = cell->vertex(0);
  Tensor<2, 3> J;
  for (unsigned int c = 0; c < 3; ++c) {
    const Tensor<1, 3> e = cell->vertex(c + 1) - a.v0;
    for (unsigned int r = 0; r < 3; ++r) J[r][c] = e[r];
  }
  const double det = determinant(J);
  if (!(std::abs(det) > 0)) bad_input("a tet has zero volume");
  a.jacobian = J;
  a.inverse = invert(J);
  a.inverse_transpose = transpose(a.inverse);
  a.abs_det = std::abs(det);
  return a;
}

namespace {
dealii::Point<3> reference_point(const Affine& a, const bridge::Point& x) {
  const Tensor<1, 3> d = to_dealii(x) - a.v0;
  return dealii::Point<3>(a.inverse * d);
}
}  // namespace

// ---------------------------------------------------------------------------------------------
// The finite element. FE_SimplexP<3>(p) for p = 1, 2. Debian's deal.II 9.4.1 has no cubic
// tetrahedron (FE_SimplexP<3>(3) crashes in its constructor; cubic simplices arrived in 9.6), so
// p = 3 is the same Lagrange element built here on deal.II's own simplex machinery:
// FE_SimplexPoly with the equispaced cubic Lagrange basis in barycentric coordinates,
//   phi_a = prod_k prod_{m < a_k} (p l_k - m) / (m + 1),   |a| = p,  support point sum_k a_k v_k /
//   p,
// all of its dofs declared interior so that no DoFHandler orientation logic is involved.

namespace {

/// The equispaced Lagrange element of degree p on the reference tet (nodes: vertices, then edges,
/// then faces, then the interior).
class LagrangeSimplex3 : public FE_SimplexPoly<3> {
 public:
  explicit LagrangeSimplex3(unsigned int p)
      : FE_SimplexPoly<3>(basis(p),
                          FiniteElementData<3>(dpo(p), ReferenceCells::Tetrahedron, 1, p,
                                               FiniteElementData<3>::L2),
                          points(p), std::vector<std::vector<dealii::Point<2>>>(4),
                          FullMatrix<double>()),
        p_(p) {}
  std::unique_ptr<FiniteElement<3, 3>> clone() const override {
    return std::make_unique<LagrangeSimplex3>(*this);
  }
  std::string get_name() const override {
    return "LagrangeSimplex3<3>(" + std::to_string(p_) + ")";
  }

 private:
  static std::vector<unsigned int> dpo(unsigned int p) {
    return {0, 0, 0, static_cast<unsigned int>(lattice(p).size())};
  }
  /// Multi-indices a, |a| = p, ordered by the number of non-zero entries (vertices first).
  static std::vector<std::array<unsigned int, 4>> lattice(unsigned int p) {
    std::vector<std::array<unsigned int, 4>> all;
    for (unsigned int a = 0; a <= p; ++a)
      for (unsigned int b = 0; a + b <= p; ++b)
        for (unsigned int c = 0; a + b + c <= p; ++c) all.push_back({{p - a - b - c, a, b, c}});
    std::stable_sort(all.begin(), all.end(), [](const auto& x, const auto& y) {
      auto nz = [](const auto& v) {
        return std::count_if(v.begin(), v.end(), [](unsigned int k) { return k > 0; });
      };
      return nz(x) < nz(y);
    });
    return all;
  }
  static std::vector<dealii::Point<3>> points(unsigned int p) {
    std::vector<dealii::Point<3>> out;
    for (const auto& a : lattice(p))
      out.emplace_back(double(a[1]) / p, double(a[2]) / p, double(a[3]) / p);
    return out;
  }
  static BarycentricPolynomials<3> basis(unsigned int p) {
    std::vector<BarycentricPolynomial<3>> phi;
    for (const auto& a : lattice(p)) {
      BarycentricPolynomial<3> f(TableIndices<4>(0, 0, 0, 0), 1.0);
      for (unsigned int k = 0; k < 4; ++k)
        for (unsigned int m = 0; m < a[k]; ++m)
          f = f * ((BarycentricPolynomial<3>::monomial(k) * double(p) - double(m)) / double(m + 1));
      phi.push_back(f);
    }
    return BarycentricPolynomials<3>(phi);
  }
  unsigned int p_;
};

std::unique_ptr<FiniteElement<3>> make_fe(int degree) {
  std::unique_ptr<FiniteElement<3>> fe;
  if (degree <= 2)
    fe = std::make_unique<FE_SimplexP<3>>(degree);
  else
    fe = std::make_unique<LagrangeSimplex3>(degree);
  // A nodal basis: phi_i(x_j) = delta_ij at the unit support points (checks the barycentric
  // convention of the hand-made element, and FE_SimplexP's support points that the numbering uses).
  const auto& x = fe->get_unit_support_points();
  if (x.size() != fe->n_dofs_per_cell()) internal(fe->get_name() + " has no support points");
  for (unsigned int i = 0; i < x.size(); ++i)
    for (unsigned int j = 0; j < x.size(); ++j)
      if (std::abs(fe->shape_value(i, x[j]) - (i == j ? 1.0 : 0.0)) > 1e-10)
        internal(fe->get_name() + " is not nodal at its support points");
  return fe;
}

/// Barycentric coordinates of the reference point x, times p, rounded (the support lattice).
std::array<int, 4> lattice_index(const dealii::Point<3>& x, unsigned int p) {
  const double l[4] = {1 - x[0] - x[1] - x[2], x[0], x[1], x[2]};
  std::array<int, 4> a{};
  for (int k = 0; k < 4; ++k) a[k] = static_cast<int>(std::lround(l[k] * p));
  return a;
}

/// Global dofs of a continuous Lagrange space, numbered by support point: a local dof with
/// barycentric coordinates l (multiples of 1/p) is identified by the set of pairs
/// (bridge node, p l_k) over l_k > 0. Two cells sharing a vertex, edge or face then share the
/// dofs on it whatever their vertex orders, so the space is conforming by construction. Every
/// process numbers every tet the same way; a dof belongs to the owner of the first tet that has
/// it, and the dofs are then renumbered by owner (keeping their order within an owner).
Numbering number_dofs(const Grid& g, const FiniteElement<3>& fe) {
  std::vector<std::array<int, 4>> local(fe.n_dofs_per_cell());
  for (unsigned int i = 0; i < local.size(); ++i)
    local[i] = lattice_index(fe.get_unit_support_points()[i], fe.degree);
  Numbering n;
  std::map<std::vector<std::pair<int, int>>, types::global_dof_index> ids;
  std::vector<unsigned int> dof_owner;
  n.cell_dofs.resize(g.cells.size());
  for (std::size_t t = 0; t < g.cells.size(); ++t) {
    n.cell_dofs[t].resize(local.size());
    for (unsigned int i = 0; i < local.size(); ++i) {
      std::vector<std::pair<int, int>> key;
      for (unsigned int k = 0; k < 4; ++k)
        if (local[i][k] > 0) key.emplace_back(g.nodes[t][k], local[i][k]);
      std::sort(key.begin(), key.end());
      const auto it = ids.emplace(std::move(key), n.n_dofs).first;
      if (it->second == n.n_dofs) {
        ++n.n_dofs;
        dof_owner.push_back(g.owner[t]);
      }
      n.cell_dofs[t][i] = it->second;
    }
  }
  std::vector<types::global_dof_index> start(g.size + 1, 0);
  for (unsigned int o : dof_owner) ++start[o + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<types::global_dof_index> next(start.begin(), start.end() - 1), renumber(n.n_dofs);
  for (types::global_dof_index i = 0; i < n.n_dofs; ++i) renumber[i] = next[dof_owner[i]]++;
  n.owned = IndexSet(n.n_dofs);
  n.owned.add_range(start[g.rank], start[g.rank + 1]);
  n.relevant = n.owned;
  std::vector<types::global_dof_index> seen;
  for (std::size_t t = 0; t < g.cells.size(); ++t) {
    for (auto& i : n.cell_dofs[t]) i = renumber[i];
    if (g.relevant[t]) seen.insert(seen.end(), n.cell_dofs[t].begin(), n.cell_dofs[t].end());
  }
  std::sort(seen.begin(), seen.end());
  seen.erase(std::unique(seen.begin(), seen.end()), seen.end());
  n.relevant.add_indices(seen.begin(), seen.end());
  n.owned.compress();
  n.relevant.compress();
  return n;
}

/// The P2 geometry: FESystem(FE_SimplexP<3>(2), 3) positions, vertices at the nodes, boundary
/// edge midpoints on the B-rep, the others straight; on every tet this process sees.
void make_p2_geometry(Discretisation& d) {
  const Grid& g = d.grid;
  std::map<std::pair<int, int>, bridge::Point> mid;
  for (const BoundaryEdge& e : d.mesh.boundary_edges)
    mid[{std::min(e.nodes[0], e.nodes[1]), std::max(e.nodes[0], e.nodes[1])}] = e.midpoint;
  const FESystem<3> fes(FE_SimplexP<3>(2), 3);
  d.geometry_dofs = std::make_unique<DoFHandler<3>>(g.active());
  d.geometry_dofs->distribute_dofs(fes);
  d.positions.reinit(d.geometry_dofs->n_dofs());
  const FiniteElement<3>& base = fes.base_element(0);
  std::vector<types::global_dof_index> idx(fes.n_dofs_per_cell());
  for (std::size_t t = 0; t < g.cells.size(); ++t) {
    if (!g.relevant[t]) continue;
    const CellIt& c = g.cells[t];
    const DoFHandler<3>::active_cell_iterator dc(&g.active(), c->level(), c->index(),
                                                 d.geometry_dofs.get());
    dc->get_dof_indices(idx);
    for (unsigned int i = 0; i < idx.size(); ++i) {
      const auto [component, j] = fes.system_to_component_index(i);
      const std::array<int, 4> a = lattice_index(base.get_unit_support_points()[j], 2);
      std::vector<unsigned int> at;  // the vertices the support point depends on
      for (unsigned int k = 0; k < 4; ++k)
        if (a[k] > 0) at.push_back(k);
      dealii::Point<3> x;
      if (at.size() == 1) {
        x = c->vertex(at[0]);
      } else if (at.size() == 2) {
        const int n0 = g.nodes[t][at[0]], n1 = g.nodes[t][at[1]];
        const auto it = mid.find({std::min(n0, n1), std::max(n0, n1)});
        x = it != mid.end() ? to_dealii(it->second)
                            : dealii::Point<3>(0.5 * (c->vertex(at[0]) + c->vertex(at[1])));
      } else {
        internal("FE_SimplexP<3>(2) has a support point inside a face");
      }
      d.positions[idx[i]] = x[component];
    }
  }
  d.p2_mapping =
      std::make_unique<MappingFEField<3, 3, Vector<double>>>(*d.geometry_dofs, d.positions);
}

}  // namespace

Discretisation::Discretisation(const Mesh& m, const Grid& g, int degree, Geometry geo)
    : mesh(m),
      grid(g),
      geometry(geo),
      fe_ptr(make_fe(degree)),
      fe(*fe_ptr),
      fe_linear(1),
      affine_mapping(fe_linear),
      basis(fe),
      dofs(number_dofs(g, fe)),
      cell_quad(kStraightPoints),
      face_quad(kStraightPoints) {
  if (!basis.valid())
    internal("the degree-" + std::to_string(degree) +
             " element's shape functions are not the monomial basis of P_p (dealii_basis.hpp)");
  if (geo == Geometry::P2) make_p2_geometry(*this);
}

Discretisation::~Discretisation() {
  p2_mapping.reset();  // it subscribes to the geometry's DoFHandler
  geometry_dofs.reset();
}

void shapes_at(const Discretisation& d, const Affine& a, const std::vector<bridge::Point>& x,
               std::vector<double>& phi, std::vector<Tensor<1, 3>>& grad,
               std::vector<dealii::Point<3>>* mapped) {
  const unsigned int n = d.fe.n_dofs_per_cell();
  phi.resize(x.size() * n);
  grad.resize(x.size() * n);
  if (mapped) mapped->resize(x.size());
  for (std::size_t q = 0; q < x.size(); ++q) {
    const dealii::Point<3> xi = reference_point(a, x[q]);
    Tensor<1, 3>* g = &grad[q * n];
    d.basis.evaluate(xi, &phi[q * n], g);
    for (unsigned int i = 0; i < n; ++i) g[i] = a.inverse_transpose * g[i];
    if (mapped) (*mapped)[q] = a.v0 + a.jacobian * Tensor<1, 3>(xi);
  }
}

const Mapping<3>& Discretisation::mapping() const {
  if (geometry == Geometry::P2) return *p2_mapping;
  return affine_mapping;
}

}  // namespace nefem::bridge::detail
