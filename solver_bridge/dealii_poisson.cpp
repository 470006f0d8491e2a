// nefem — the deal.II half of the bridge (C++17; sees only bridge.hpp and deal.II).
// See solver_bridge/bridge.hpp for the method; examples/dealii_tutorial.md walks through it.
#include <deal.II/base/config.h>
#include <deal.II/base/exceptions.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/multithread_info.h>
#include <deal.II/base/quadrature.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/base/tensor.h>
#include <deal.II/base/polynomials_barycentric.h>
#include <deal.II/fe/fe_simplex_p.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping_fe.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/precondition.h>
#include <deal.II/lac/solver_cg.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/sparsity_pattern.h>
#include <deal.II/lac/vector.h>
#ifdef DEAL_II_WITH_TRILINOS
#  include <deal.II/lac/trilinos_precondition.h>
#  include <deal.II/lac/trilinos_sparse_matrix.h>
#endif

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "solver_bridge/bridge.hpp"

namespace nefem::bridge {
namespace {

using namespace dealii;
using Clock = std::chrono::steady_clock;
using CellIt = Triangulation<3>::active_cell_iterator;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

[[noreturn]] void bad_input(const std::string& m) { throw Error(Error::Kind::BadInput, "bridge: " + m); }

/// MPI for Trilinos: initialised once, with one thread, unless the caller did it. The object is
/// a function-local static, so it is destroyed (and MPI finalised) before deal.II's own statics.
void ensure_mpi() {
  int flag = 0;
  MPI_Initialized(&flag);
  if (flag) return;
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

dealii::Point<3> to_dealii(const bridge::Point& p) { return dealii::Point<3>(p[0], p[1], p[2]); }
Tensor<1, 3> to_tensor(const bridge::Point& p) {
  Tensor<1, 3> t;
  for (int d = 0; d < 3; ++d) t[d] = p[d];
  return t;
}
bridge::Point to_plain(const dealii::Point<3>& p) { return {{p[0], p[1], p[2]}}; }

// ---------------------------------------------------------------------------------------------
// The triangulation, and where each bridge face sits in it.

struct Grid {
  Triangulation<3> tria;
  std::vector<CellIt> cells;                  // by tet index
  std::vector<std::array<int, 4>> face_of;    // [tet][deal.II face] -> bridge face or -1
  std::vector<int> dealii_face;               // bridge face -> deal.II face number in its cell
};

void check_mesh(const Mesh& m) {
  const int n = static_cast<int>(m.nodes.size());
  if (m.tets.empty()) bad_input("the mesh has no tets");
  if (m.curved.size() != m.tets.size() || m.cell_rules.size() != m.tets.size())
    bad_input("curved/cell_rules must have one entry per tet");
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    for (int v : m.tets[t])
      if (v < 0 || v >= n) bad_input("tet " + std::to_string(t) + " has node " + std::to_string(v) + " out of range");
    const CellRule& r = m.cell_rules[t];
    if (r.points.size() != r.weights.size()) bad_input("tet " + std::to_string(t) + ": rule points and weights differ in size");
    if (m.curved[t] && r.points.empty()) bad_input("curved tet " + std::to_string(t) + " has no rule");
    for (double w : r.weights)
      if (!(w > 0)) bad_input("tet " + std::to_string(t) + " has a non-positive weight");
  }
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    const BoundaryFace& b = m.faces[f];
    if (b.tet < 0 || b.tet >= static_cast<int>(m.tets.size()) || b.local_face < 0 || b.local_face > 3)
      bad_input("boundary face " + std::to_string(f) + " names no tet face");
    const std::size_t nq = b.points.size();
    if (b.weights.size() != nq || b.normals.size() != nq || b.point_cad_face.size() != nq)
      bad_input("boundary face " + std::to_string(f) + ": points, weights, normals, CAD faces differ in size");
  }
  for (std::size_t f = 0; f < m.interior_faces.size(); ++f) {
    const InteriorFace& F = m.interior_faces[f];
    for (int t : F.tets)
      if (t < 0 || t >= static_cast<int>(m.tets.size())) bad_input("interior face " + std::to_string(f) + " names no tet");
    const std::size_t nq = F.points.size();
    if (F.weights.size() != nq || F.normals.size() != nq)
      bad_input("interior face " + std::to_string(f) + ": points, weights, normals differ in size");
  }
}

std::unique_ptr<Grid> make_grid(const Mesh& m) {
  check_mesh(m);
  auto g = std::make_unique<Grid>();
  // deal.II rejects unused vertices: number the used nodes only.
  std::vector<int> vertex_of(m.nodes.size(), -1);
  std::vector<dealii::Point<3>> vertices;
  for (const auto& t : m.tets)
    for (int v : t)
      if (vertex_of[v] < 0) {
        vertex_of[v] = static_cast<int>(vertices.size());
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
  g->cells.reserve(m.tets.size());
  for (const auto& cell : g->tria.active_cell_iterators()) g->cells.push_back(cell);
  if (g->cells.size() != m.tets.size()) bad_input("deal.II made " + std::to_string(g->cells.size()) + " cells of " + std::to_string(m.tets.size()) + " tets");
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    std::set<unsigned int> a, b;
    for (int i = 0; i < 4; ++i) {
      a.insert(g->cells[t]->vertex_index(i));
      b.insert(static_cast<unsigned int>(vertex_of[m.tets[t][i]]));
    }
    if (a != b) throw Error(Error::Kind::Internal, "bridge: deal.II cell " + std::to_string(t) + " is not tet " + std::to_string(t));
  }

  // Boundary ids, face by face (set_all_manifold_ids_on_boundary is broken on tets, DESIGN §9).
  g->face_of.assign(m.tets.size(), std::array<int, 4>{{-1, -1, -1, -1}});
  g->dealii_face.assign(m.faces.size(), -1);
  for (std::size_t fi = 0; fi < m.faces.size(); ++fi) {
    const BoundaryFace& b = m.faces[fi];
    std::set<unsigned int> want;
    for (int v : b.nodes) {
      if (v < 0 || v >= static_cast<int>(m.nodes.size()) || vertex_of[v] < 0)
        bad_input("boundary face " + std::to_string(fi) + " has a node that is in no tet");
      want.insert(static_cast<unsigned int>(vertex_of[v]));
    }
    const CellIt& cell = g->cells[b.tet];
    for (unsigned int f = 0; f < cell->n_faces(); ++f) {
      std::set<unsigned int> have;
      for (unsigned int k = 0; k < cell->face(f)->n_vertices(); ++k) have.insert(cell->face(f)->vertex_index(k));
      if (have != want) continue;
      if (!cell->face(f)->at_boundary())
        bad_input("boundary face " + std::to_string(fi) + " (tet " + std::to_string(b.tet) + ") is interior in deal.II's triangulation");
      if (g->face_of[b.tet][f] >= 0) bad_input("boundary face " + std::to_string(fi) + " is given twice");
      g->face_of[b.tet][f] = static_cast<int>(fi);
      g->dealii_face[fi] = static_cast<int>(f);
      cell->face(f)->set_boundary_id(static_cast<types::boundary_id>(std::max(b.cad_face, 0)));
    }
    if (g->dealii_face[fi] < 0)
      bad_input("boundary face " + std::to_string(fi) + " is not a face of tet " + std::to_string(b.tet));
  }
  std::size_t boundary = 0;
  for (const auto& cell : g->tria.active_cell_iterators())
    for (unsigned int f = 0; f < cell->n_faces(); ++f)
      if (cell->face(f)->at_boundary()) ++boundary;
  if (boundary != m.faces.size())
    bad_input("deal.II's triangulation has " + std::to_string(boundary) + " boundary faces, the mesh lists " +
              std::to_string(m.faces.size()));
  return g;
}

// ---------------------------------------------------------------------------------------------
// The inverse affine map of a straight tet: physical NEFEM points -> reference coordinates.

struct Affine {
  dealii::Point<3> v0;
  Tensor<2, 3> inverse;
  double abs_det = 0;
};

template <class Cell>
Affine affine(const Cell& cell) {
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
  a.inverse = invert(J);
  a.abs_det = std::abs(det);
  return a;
}

dealii::Point<3> reference_point(const Affine& a, const bridge::Point& x) {
  const Tensor<1, 3> d = to_dealii(x) - a.v0;
  return dealii::Point<3>(a.inverse * d);
}

/// The NEFEM rule of a curved cell as a Quadrature<3> on its straight tet's reference cell.
Quadrature<3> cell_quadrature(const Affine& a, const CellRule& r) {
  std::vector<dealii::Point<3>> p(r.points.size());
  std::vector<double> w(r.points.size());
  for (std::size_t q = 0; q < p.size(); ++q) {
    p[q] = reference_point(a, r.points[q]);
    w[q] = r.weights[q] / a.abs_det;
  }
  return Quadrature<3>(p, w);
}

/// Face points in the cell's reference coordinates (weights unused: the face rule's are).
Quadrature<3> face_points_quadrature(const Affine& a, const std::vector<bridge::Point>& points) {
  std::vector<dealii::Point<3>> p(points.size());
  for (std::size_t q = 0; q < p.size(); ++q) p[q] = reference_point(a, points[q]);
  return Quadrature<3>(p, std::vector<double>(p.size(), 1.0));
}

constexpr unsigned int kStraightPoints = 4;  // QGaussSimplex<3>(4): 35 points; <2>(4): 15 points

// ---------------------------------------------------------------------------------------------
// The finite element. FE_SimplexP<3>(p) for p = 1, 2. Debian's deal.II 9.4.1 has no cubic
// tetrahedron (FE_SimplexP<3>(3) crashes in its constructor; cubic simplices arrived in 9.6), so
// p = 3 is the same Lagrange element built here on deal.II's own simplex machinery:
// FE_SimplexPoly with the equispaced cubic Lagrange basis in barycentric coordinates,
//   phi_a = prod_k prod_{m < a_k} (p l_k - m) / (m + 1),   |a| = p,  support point sum_k a_k v_k / p,
// all of its dofs declared interior so that no DoFHandler orientation logic is involved.

/// The equispaced Lagrange element of degree p on the reference tet (nodes: vertices, then edges,
/// then faces, then the interior).
class LagrangeSimplex3 : public FE_SimplexPoly<3> {
 public:
  explicit LagrangeSimplex3(unsigned int p)
      : FE_SimplexPoly<3>(basis(p), FiniteElementData<3>(dpo(p), ReferenceCells::Tetrahedron, 1, p, FiniteElementData<3>::L2),
                          points(p), std::vector<std::vector<dealii::Point<2>>>(4), FullMatrix<double>()),
        p_(p) {}
  std::unique_ptr<FiniteElement<3, 3>> clone() const override { return std::make_unique<LagrangeSimplex3>(*this); }
  std::string get_name() const override { return "LagrangeSimplex3<3>(" + std::to_string(p_) + ")"; }

 private:
  static std::vector<unsigned int> dpo(unsigned int p) { return {0, 0, 0, static_cast<unsigned int>(lattice(p).size())}; }
  /// Multi-indices a, |a| = p, ordered by the number of non-zero entries (vertices first).
  static std::vector<std::array<unsigned int, 4>> lattice(unsigned int p) {
    std::vector<std::array<unsigned int, 4>> all;
    for (unsigned int a = 0; a <= p; ++a)
      for (unsigned int b = 0; a + b <= p; ++b)
        for (unsigned int c = 0; a + b + c <= p; ++c) all.push_back({{p - a - b - c, a, b, c}});
    std::stable_sort(all.begin(), all.end(), [](const auto& x, const auto& y) {
      auto nz = [](const auto& v) { return std::count_if(v.begin(), v.end(), [](unsigned int k) { return k > 0; }); };
      return nz(x) < nz(y);
    });
    return all;
  }
  static std::vector<dealii::Point<3>> points(unsigned int p) {
    std::vector<dealii::Point<3>> out;
    for (const auto& a : lattice(p)) out.emplace_back(double(a[1]) / p, double(a[2]) / p, double(a[3]) / p);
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
  if (degree <= 2) fe = std::make_unique<FE_SimplexP<3>>(degree);
  else fe = std::make_unique<LagrangeSimplex3>(degree);
  // A nodal basis: phi_i(x_j) = delta_ij at the unit support points (checks the barycentric
  // convention of the hand-made element, and FE_SimplexP's support points that the numbering uses).
  const auto& x = fe->get_unit_support_points();
  if (x.size() != fe->n_dofs_per_cell()) throw Error(Error::Kind::Internal, "bridge: " + fe->get_name() + " has no support points");
  for (unsigned int i = 0; i < x.size(); ++i)
    for (unsigned int j = 0; j < x.size(); ++j)
      if (std::abs(fe->shape_value(i, x[j]) - (i == j ? 1.0 : 0.0)) > 1e-10)
        throw Error(Error::Kind::Internal, "bridge: " + fe->get_name() + " is not nodal at its support points");
  return fe;
}

/// Global dofs of a continuous Lagrange space, numbered by support point: a local dof with
/// barycentric coordinates l (multiples of 1/p) is identified by the set of pairs
/// (global vertex, p l_k) over l_k > 0. Two cells sharing a vertex, edge or face then share the
/// dofs on it whatever their vertex orders, so the space is conforming by construction.
struct Numbering {
  std::vector<std::vector<types::global_dof_index>> cell_dofs;  // by tet
  types::global_dof_index n_dofs = 0;
};

Numbering number_dofs(const Grid& g, const FiniteElement<3>& fe) {
  const unsigned int p = fe.degree;
  std::vector<std::array<int, 4>> local(fe.n_dofs_per_cell());
  for (unsigned int i = 0; i < local.size(); ++i) {
    const dealii::Point<3>& x = fe.get_unit_support_points()[i];
    const double l[4] = {1 - x[0] - x[1] - x[2], x[0], x[1], x[2]};
    for (int k = 0; k < 4; ++k) local[i][k] = static_cast<int>(std::lround(l[k] * p));
  }
  Numbering n;
  std::map<std::vector<std::pair<unsigned int, int>>, types::global_dof_index> ids;
  n.cell_dofs.resize(g.cells.size());
  for (std::size_t t = 0; t < g.cells.size(); ++t) {
    n.cell_dofs[t].resize(local.size());
    for (unsigned int i = 0; i < local.size(); ++i) {
      std::vector<std::pair<unsigned int, int>> key;
      for (unsigned int k = 0; k < 4; ++k)
        if (local[i][k] > 0) key.emplace_back(g.cells[t]->vertex_index(k), local[i][k]);
      std::sort(key.begin(), key.end());
      const auto it = ids.emplace(std::move(key), n.n_dofs).first;
      if (it->second == n.n_dofs) ++n.n_dofs;
      n.cell_dofs[t][i] = it->second;
    }
  }
  return n;
}

struct Discretisation {
  const Mesh& mesh;
  const Grid& grid;
  std::unique_ptr<FiniteElement<3>> fe_ptr;
  const FiniteElement<3>& fe;
  FE_SimplexP<3> fe_linear;
  MappingFE<3> mapping;
  Numbering dofs;
  QGaussSimplex<3> cell_quad;
  QGaussSimplex<2> face_quad;
  Discretisation(const Mesh& m, const Grid& g, int degree)
      : mesh(m), grid(g), fe_ptr(make_fe(degree)), fe(*fe_ptr), fe_linear(1), mapping(fe_linear),
        dofs(number_dofs(g, fe)), cell_quad(kStraightPoints), face_quad(kStraightPoints) {}
};

/// One cell's FEValues: on the NEFEM rule (curved, Geometry::Nefem) or QGaussSimplex. The
/// curved FEValues is built per cell, since its quadrature is the cell's own.
class CellValues {
 public:
  CellValues(const Discretisation& d, UpdateFlags flags) : d_(d), flags_(flags), straight_(d.mapping, d.fe, d.cell_quad, flags) {}
  const FEValues<3>& reinit(std::size_t tet, bool nefem) {
    const CellIt& cell = d_.grid.cells[tet];
    if (nefem && d_.mesh.curved[tet]) {
      curved_ = std::make_unique<FEValues<3>>(d_.mapping, d_.fe, cell_quadrature(affine(cell), d_.mesh.cell_rules[tet]), flags_);
      curved_->reinit(cell);
      return *curved_;
    }
    straight_.reinit(cell);
    return straight_;
  }

 private:
  const Discretisation& d_;
  UpdateFlags flags_;
  FEValues<3> straight_;
  std::unique_ptr<FEValues<3>> curved_;
};

// ---------------------------------------------------------------------------------------------
// Assembly.

struct Assembly {
  std::size_t quadrature_points = 0, curved_cells = 0, interior_faces = 0;
  double volume = 0, area = 0, max_point_error = 0;
};

template <class Matrix>
Assembly assemble(const Discretisation& d, const PoissonProblem& pb, const SolveOptions& o, Matrix& A, Vector<double>& rhs) {
  const Mesh& m = d.mesh;
  const bool nefem = o.geometry == Geometry::Nefem;
  const unsigned int n = d.fe.n_dofs_per_cell();
  const double p2 = static_cast<double>(o.degree) * o.degree;
  std::set<int> neumann(pb.neumann_faces.begin(), pb.neumann_faces.end());
  Assembly out;
  CellValues values(d, update_values | update_gradients | update_quadrature_points | update_JxW_values);
  FEFaceValues<3> straight_face(d.mapping, d.fe, d.face_quad,
                                update_values | update_gradients | update_quadrature_points | update_normal_vectors | update_JxW_values);
  FullMatrix<double> Ak(n, n);
  Vector<double> bk(n);
  std::vector<double> phi(n);
  std::vector<Tensor<1, 3>> grad(n);

  // One boundary point's Nitsche or Neumann contribution.
  auto boundary_point = [&](double w, const Tensor<1, 3>& normal, bool is_neumann, double g, double g_n, double sigma) {
    for (unsigned int i = 0; i < n; ++i) {
      const double dn_i = grad[i] * normal;
      if (is_neumann) {
        bk(i) += w * g_n * phi[i];
        continue;
      }
      bk(i) += w * (-dn_i * g + sigma * g * phi[i]);
      for (unsigned int j = 0; j < n; ++j) Ak(i, j) += w * (-(grad[j] * normal) * phi[i] - dn_i * phi[j] + sigma * phi[i] * phi[j]);
    }
  };

  std::vector<double> measure(m.tets.size(), 0.0);
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    const CellIt& cell = d.grid.cells[t];
    const FEValues<3>& fv = values.reinit(t, nefem);
    Ak = 0;
    bk = 0;
    double cell_measure = 0;
    const bool curved_rule = nefem && m.curved[t];
    if (curved_rule) ++out.curved_cells;
    for (unsigned int q = 0; q < fv.n_quadrature_points; ++q) {
      const double w = fv.JxW(q);
      const dealii::Point<3>& x = fv.quadrature_point(q);
      if (curved_rule) out.max_point_error = std::max(out.max_point_error, x.distance(to_dealii(m.cell_rules[t].points[q])));
      const double fx = pb.f(to_plain(x));
      cell_measure += w;
      for (unsigned int i = 0; i < n; ++i) {
        const Tensor<1, 3> gi = fv.shape_grad(i, q);
        for (unsigned int j = 0; j < n; ++j) Ak(i, j) += w * (gi * fv.shape_grad(j, q));
        bk(i) += w * fx * fv.shape_value(i, q);
      }
    }
    out.volume += cell_measure;
    measure[t] = cell_measure;
    out.quadrature_points += fv.n_quadrature_points;

    for (unsigned int f = 0; f < 4; ++f) {
      const int bi = d.grid.face_of[t][f];
      if (bi < 0) continue;
      const BoundaryFace& b = m.faces[bi];
      if (nefem) {
        double face_area = 0;
        for (double w : b.weights) face_area += w;
        out.area += face_area;
        const double sigma = o.penalty * p2 * face_area / (3.0 * cell_measure);  // h_F = 3|K|/|F|
        FEValues<3> fb(d.mapping, d.fe, face_points_quadrature(affine(cell), b.points), update_values | update_gradients);
        fb.reinit(cell);
        for (unsigned int q = 0; q < fb.n_quadrature_points; ++q) {
          for (unsigned int i = 0; i < n; ++i) {
            phi[i] = fb.shape_value(i, q);
            grad[i] = fb.shape_grad(i, q);
          }
          const bridge::Point& x = b.points[q];
          const bool is_neumann = neumann.count(b.point_cad_face[q]) > 0;
          const Tensor<1, 3> normal = to_tensor(b.normals[q]);
          const double g = is_neumann ? 0.0 : pb.u(x);
          const double g_n = is_neumann ? to_tensor(pb.grad_u(x)) * normal : 0.0;
          boundary_point(b.weights[q], normal, is_neumann, g, g_n, sigma);
        }
      } else {
        straight_face.reinit(cell, f);
        double face_area = 0;
        for (unsigned int q = 0; q < straight_face.n_quadrature_points; ++q) face_area += straight_face.JxW(q);
        out.area += face_area;
        const double sigma = o.penalty * p2 * face_area / (3.0 * cell_measure);
        const bool is_neumann = neumann.count(b.cad_face) > 0;
        const bool project = o.project_boundary_data && static_cast<bool>(m.to_boundary);
        for (unsigned int q = 0; q < straight_face.n_quadrature_points; ++q) {
          for (unsigned int i = 0; i < n; ++i) {
            phi[i] = straight_face.shape_value(i, q);
            grad[i] = straight_face.shape_grad(i, q);
          }
          const bridge::Point x = to_plain(straight_face.quadrature_point(q));
          const Tensor<1, 3> normal = straight_face.normal_vector(q);
          double g = 0, g_n = 0;
          if (project) {
            const BoundaryPoint bp = m.to_boundary(bi, x);
            if (is_neumann) g_n = to_tensor(pb.grad_u(bp.x)) * to_tensor(bp.normal);
            else g = pb.u(bp.x);
          } else {
            if (is_neumann) g_n = to_tensor(pb.grad_u(x)) * normal;
            else g = pb.u(x);
          }
          boundary_point(straight_face.JxW(q), normal, is_neumann, g, g_n, sigma);
        }
      }
    }
    const std::vector<types::global_dof_index>& dofs = d.dofs.cell_dofs[t];
    A.add(dofs, Ak);
    for (unsigned int i = 0; i < n; ++i) rhs(dofs[i]) += bk(i);
  }
  if (!nefem) return out;

  // Curved interior faces: symmetric interior penalty on the jump of the space (bridge.hpp).
  FullMatrix<double> Af(2 * n, 2 * n);
  std::vector<types::global_dof_index> both(2 * n);
  std::vector<double> jump(2 * n), avg_dn(2 * n);
  for (const InteriorFace& F : m.interior_faces) {
    double area = 0;
    for (double w : F.weights) area += w;
    const double h = 3.0 * std::min(measure[F.tets[0]], measure[F.tets[1]]) / area;
    const double sigma = o.penalty * p2 / h;
    std::unique_ptr<FEValues<3>> side[2];
    for (int s = 0; s < 2; ++s) {
      const CellIt& cell = d.grid.cells[F.tets[s]];
      side[s] = std::make_unique<FEValues<3>>(d.mapping, d.fe, face_points_quadrature(affine(cell), F.points),
                                              update_values | update_gradients);
      side[s]->reinit(cell);
      const auto& dofs = d.dofs.cell_dofs[F.tets[s]];
      std::copy(dofs.begin(), dofs.end(), both.begin() + s * n);
    }
    Af = 0;
    for (unsigned int q = 0; q < F.points.size(); ++q) {
      const Tensor<1, 3> normal = to_tensor(F.normals[q]);
      for (unsigned int i = 0; i < n; ++i) {
        jump[i] = side[0]->shape_value(i, q);
        jump[n + i] = -side[1]->shape_value(i, q);
        avg_dn[i] = 0.5 * (side[0]->shape_grad(i, q) * normal);
        avg_dn[n + i] = 0.5 * (side[1]->shape_grad(i, q) * normal);
      }
      const double w = F.weights[q];
      for (unsigned int i = 0; i < 2 * n; ++i)
        for (unsigned int j = 0; j < 2 * n; ++j)
          Af(i, j) += w * (-avg_dn[j] * jump[i] - avg_dn[i] * jump[j] + sigma * jump[i] * jump[j]);
    }
    // The two cells share the dofs of their straight face: merge them before adding.
    std::vector<types::global_dof_index> unique(both);
    std::sort(unique.begin(), unique.end());
    unique.erase(std::unique(unique.begin(), unique.end()), unique.end());
    std::vector<unsigned int> slot(2 * n);
    for (unsigned int i = 0; i < 2 * n; ++i)
      slot[i] = static_cast<unsigned int>(std::lower_bound(unique.begin(), unique.end(), both[i]) - unique.begin());
    FullMatrix<double> Au(unique.size(), unique.size());
    for (unsigned int i = 0; i < 2 * n; ++i)
      for (unsigned int j = 0; j < 2 * n; ++j) Au(slot[i], slot[j]) += Af(i, j);
    A.add(unique, Au);
    ++out.interior_faces;
  }
  return out;
}

struct Errors {
  double l2 = 0, h1 = 0, l2_norm = 0, h1_norm = 0;
};

Errors errors(const Discretisation& d, const PoissonProblem& pb, const SolveOptions& o, const Vector<double>& uh) {
  const bool nefem = o.geometry == Geometry::Nefem;
  CellValues values(d, update_values | update_gradients | update_quadrature_points | update_JxW_values);
  std::vector<double> v;
  std::vector<Tensor<1, 3>> gv;
  Errors e;
  for (std::size_t t = 0; t < d.mesh.tets.size(); ++t) {
    const FEValues<3>& fv = values.reinit(t, nefem);
    v.resize(fv.n_quadrature_points);
    gv.resize(fv.n_quadrature_points);
    // u_h = sum_i U_i phi_i, with the nodal numbering (no DoFHandler: see Numbering).
    const std::vector<types::global_dof_index>& dofs = d.dofs.cell_dofs[t];
    for (unsigned int q = 0; q < fv.n_quadrature_points; ++q) {
      v[q] = 0;
      gv[q] = Tensor<1, 3>();
      for (unsigned int i = 0; i < dofs.size(); ++i) {
        v[q] += uh(dofs[i]) * fv.shape_value(i, q);
        gv[q] += uh(dofs[i]) * fv.shape_grad(i, q);
      }
    }
    for (unsigned int q = 0; q < fv.n_quadrature_points; ++q) {
      const bridge::Point x = to_plain(fv.quadrature_point(q));
      const double u = pb.u(x);
      const Tensor<1, 3> gu = to_tensor(pb.grad_u(x));
      const double w = fv.JxW(q);
      e.l2 += w * (u - v[q]) * (u - v[q]);
      e.h1 += w * (gu - gv[q]).norm_square();
      e.l2_norm += w * u * u;
      e.h1_norm += w * gu.norm_square();
    }
  }
  e.l2 = std::sqrt(e.l2);
  e.h1 = std::sqrt(e.h1);
  e.l2_norm = std::sqrt(e.l2_norm);
  e.h1_norm = std::sqrt(e.h1_norm);
  return e;
}

template <class Matrix, class Preconditioner>
int cg(const Matrix& A, Vector<double>& x, const Vector<double>& b, const Preconditioner& P, const SolveOptions& o,
       double& residual) {
  SolverControl control(static_cast<unsigned int>(o.max_iterations), o.tolerance * b.l2_norm(), false, false);
  SolverCG<Vector<double>> solver(control);
  try {
    solver.solve(A, x, b, P);
  } catch (const SolverControl::NoConvergence& e) {
    throw Error(Error::Kind::SolverFailure, "bridge: CG did not converge in " + std::to_string(e.last_step) +
                                                " iterations (residual " + std::to_string(e.last_residual) +
                                                "); try --preconditioner amg or a larger --penalty");
  }
  residual = control.last_value();
  return static_cast<int>(control.last_step());
}

}  // namespace


bool have_amg() {
#ifdef DEAL_II_WITH_TRILINOS
  return true;
#else
  return false;
#endif
}

std::string dealii_version() { return DEAL_II_PACKAGE_VERSION; }

SolveResult solve_poisson(const Mesh& mesh, const PoissonProblem& pb, const SolveOptions& o) {
  const auto t0 = Clock::now();
  if (o.degree < 1 || o.degree > 3) throw Error(Error::Kind::BadUsage, "bridge: --degree must be 1, 2 or 3, got " + std::to_string(o.degree));
  if (!pb.u || !pb.f || !pb.grad_u) throw Error(Error::Kind::BadUsage, "bridge: the problem needs u, grad u and f");
  if (!(o.penalty > 0)) throw Error(Error::Kind::BadUsage, "bridge: the Nitsche penalty must be > 0");
  if (o.preconditioner == Preconditioner::AMG && !have_amg())
    throw Error(Error::Kind::BadUsage, "bridge: deal.II was built without Trilinos; use --preconditioner ssor");
  one_thread();
  SolveResult r;
  r.degree = o.degree;
  r.geometry = to_string(o.geometry);
  r.preconditioner = to_string(o.preconditioner);
  const std::unique_ptr<Grid> grid = make_grid(mesh);
  Discretisation d(mesh, *grid, o.degree);
  r.dofs = d.dofs.n_dofs;
  r.cells = mesh.tets.size();
  r.boundary_faces = mesh.faces.size();
  DynamicSparsityPattern dsp(d.dofs.n_dofs);
  for (const auto& dofs : d.dofs.cell_dofs)
    for (const auto i : dofs) dsp.add_entries(i, dofs.begin(), dofs.end());
  if (o.geometry == Geometry::Nefem)  // curved interior faces couple their two cells
    for (const InteriorFace& F : mesh.interior_faces) {
      const auto& a = d.dofs.cell_dofs[F.tets[0]];
      const auto& b = d.dofs.cell_dofs[F.tets[1]];
      for (const auto i : a) dsp.add_entries(i, b.begin(), b.end());
      for (const auto i : b) dsp.add_entries(i, a.begin(), a.end());
    }
  Vector<double> rhs(d.dofs.n_dofs), x(d.dofs.n_dofs);
  r.setup_seconds = since(t0);

  Assembly a;
  if (o.preconditioner == Preconditioner::SSOR) {
    SparsityPattern sp;
    sp.copy_from(dsp);
    SparseMatrix<double> A(sp);
    auto t1 = Clock::now();
    a = assemble(d, pb, o, A, rhs);
    r.assemble_seconds = since(t1);
    t1 = Clock::now();
    PreconditionSSOR<SparseMatrix<double>> ssor;
    ssor.initialize(A, 1.2);
    r.iterations = cg(A, x, rhs, ssor, o, r.residual);
    r.solve_seconds = since(t1);
  } else {
#ifdef DEAL_II_WITH_TRILINOS
    ensure_mpi();
    TrilinosWrappers::SparseMatrix A;
    A.reinit(dsp);
    auto t1 = Clock::now();
    a = assemble(d, pb, o, A, rhs);
    A.compress(VectorOperation::add);
    r.assemble_seconds = since(t1);
    t1 = Clock::now();
    TrilinosWrappers::PreconditionAMG amg;
    TrilinosWrappers::PreconditionAMG::AdditionalData data;
    data.elliptic = true;
    data.higher_order_elements = true;
    data.smoother_sweeps = 2;
    data.aggregation_threshold = 0.02;
    amg.initialize(A, data);
    r.iterations = cg(A, x, rhs, amg, o, r.residual);
    r.solve_seconds = since(t1);
#endif
  }
  r.curved_cells = a.curved_cells;
  r.interior_faces = a.interior_faces;
  r.quadrature_points = a.quadrature_points;
  r.volume = a.volume;
  r.area = a.area;
  r.max_point_error = a.max_point_error;

  const auto t2 = Clock::now();
  const Errors e = errors(d, pb, o, x);
  r.error_seconds = since(t2);
  r.l2_error = e.l2;
  r.h1_error = e.h1;
  r.l2_norm = e.l2_norm;
  r.h1_seminorm = e.h1_norm;
  r.seconds = since(t0);
  return r;
}

Integrals integrate(const Mesh& mesh, const ScalarFunction& g, Geometry geometry) {
  one_thread();
  const std::unique_ptr<Grid> grid = make_grid(mesh);
  Discretisation d(mesh, *grid, 1);
  const bool nefem = geometry == Geometry::Nefem;
  CellValues values(d, update_quadrature_points | update_JxW_values);
  FEFaceValues<3> straight_face(d.mapping, d.fe, d.face_quad, update_JxW_values);
  Integrals r;
  r.cells = mesh.tets.size();
  r.boundary_faces = mesh.faces.size();
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const CellIt& cell = grid->cells[t];
    const FEValues<3>& fv = values.reinit(t, nefem);
    for (unsigned int q = 0; q < fv.n_quadrature_points; ++q) {
      r.volume += fv.JxW(q);
      if (g) r.integral += fv.JxW(q) * g(to_plain(fv.quadrature_point(q)));
    }
    for (unsigned int f = 0; f < 4; ++f) {
      const int bi = grid->face_of[t][f];
      if (bi < 0) continue;
      if (nefem) {
        for (double w : mesh.faces[bi].weights) r.area += w;
      } else {
        straight_face.reinit(cell, f);
        for (unsigned int q = 0; q < straight_face.n_quadrature_points; ++q) r.area += straight_face.JxW(q);
      }
    }
  }
  return r;
}

}  // namespace nefem::bridge
