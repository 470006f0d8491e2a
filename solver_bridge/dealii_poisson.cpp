// nefem — the deal.II half of the bridge: Poisson assembly, solve and errors, and integrals
// (C++17; sees only bridge.hpp and deal.II). See solver_bridge/bridge.hpp for the method;
// examples/dealii_tutorial.md walks through it.
#include <deal.II/base/config.h>
#include <deal.II/base/exceptions.h>
#include <deal.II/base/tensor.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/solver_cg.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/sparsity_tools.h>
#include <deal.II/lac/vector.h>
#ifndef DEAL_II_WITH_TRILINOS
#error "nefem's deal.II bridge needs deal.II with Trilinos (Debian's libdeal.ii-dev has it)"
#endif
#include <deal.II/lac/trilinos_precondition.h>
#include <deal.II/lac/trilinos_sparse_matrix.h>
#include <deal.II/lac/trilinos_vector.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "solver_bridge/bridge.hpp"
#include "solver_bridge/dealii_grid.hpp"

namespace nefem::bridge {
namespace {

using namespace dealii;
using namespace detail;
using Clock = std::chrono::steady_clock;
using Matrix = TrilinosWrappers::SparseMatrix;
using DistVector = TrilinosWrappers::MPI::Vector;

double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// One cell's values at its quadrature points. A curved cell under Geometry::Nefem: its NEFEM
/// rule, the shape functions at the rule's own points by shapes_at (no FEValues, whose shape
/// tables would be rebuilt for every cell). Every other cell: QGaussSimplex through the
/// geometry's mapping, an FEValues whose tables are built once.
class CellValues {
 public:
  CellValues(const Discretisation& d, UpdateFlags flags)
      : d_(d), flags_(flags), straight_(d.mapping(), d.fe, d.cell_quad, flags) {}
  void reinit(std::size_t tet) {
    const CellIt& cell = d_.grid.cells[tet];
    curved_ = d_.geometry == Geometry::Nefem && d_.mesh.curved[tet];
    if (!curved_) {
      straight_.reinit(cell);
      return;
    }
    rule_ = &d_.mesh.cell_rules[tet];
    if (flags_ & (update_values | update_gradients | update_quadrature_points))
      shapes_at(d_, affine(cell), rule_->points, phi_, grad_, &mapped_);
  }
  unsigned int n_points() const {
    return curved_ ? static_cast<unsigned int>(rule_->weights.size())
                   : straight_.n_quadrature_points;
  }
  double JxW(unsigned int q) const { return curved_ ? rule_->weights[q] : straight_.JxW(q); }
  /// The point, mapped from the reference cell (a curved cell: the rule's point, round trip).
  const dealii::Point<3>& point(unsigned int q) const {
    return curved_ ? mapped_[q] : straight_.quadrature_point(q);
  }
  /// phi_i and grad phi_i at point q, i < n_dofs_per_cell.
  void shape(unsigned int q, double* phi, Tensor<1, 3>* grad) const {
    const unsigned int n = d_.fe.n_dofs_per_cell();
    if (curved_) {
      std::copy_n(&phi_[std::size_t(q) * n], n, phi);
      std::copy_n(&grad_[std::size_t(q) * n], n, grad);
      return;
    }
    for (unsigned int i = 0; i < n; ++i) {
      phi[i] = straight_.shape_value(i, q);
      grad[i] = straight_.shape_grad(i, q);
    }
  }

 private:
  const Discretisation& d_;
  UpdateFlags flags_;
  FEValues<3> straight_;
  bool curved_ = false;
  const CellRule* rule_ = nullptr;
  std::vector<double> phi_;
  std::vector<Tensor<1, 3>> grad_;
  std::vector<dealii::Point<3>> mapped_;
};

// ---------------------------------------------------------------------------------------------
// Assembly, on the cells this process owns.

struct Assembly {
  std::size_t quadrature_points = 0, curved_cells = 0, interior_faces = 0, folded_cells = 0;
  double volume = 0, area = 0, max_point_error = 0;
};

Assembly assemble(const Discretisation& d, const PoissonProblem& pb, const SolveOptions& o,
                  Matrix& A, DistVector& rhs) {
  const Mesh& m = d.mesh;
  const Grid& grid = d.grid;
  const bool nefem = o.geometry == Geometry::Nefem;
  const unsigned int n = d.fe.n_dofs_per_cell();
  const double p2 = static_cast<double>(o.degree) * o.degree;
  const std::set<int> neumann(pb.neumann_faces.begin(), pb.neumann_faces.end());
  auto neumann_at = [&](int cad_face, const bridge::Point& x) {
    return neumann.count(cad_face) > 0 || (pb.neumann_region && pb.neumann_region(x));
  };
  Assembly out;
  CellValues values(
      d, update_values | update_gradients | update_quadrature_points | update_JxW_values);
  FEFaceValues<3> mapped_face(d.mapping(), d.fe, d.face_quad,
                              update_values | update_gradients | update_quadrature_points |
                                  update_normal_vectors | update_JxW_values);
  FullMatrix<double> Ak(n, n);
  Vector<double> bk(n);
  std::vector<double> phi(n);
  std::vector<Tensor<1, 3>> grad(n);
  std::vector<double> face_phi;
  std::vector<Tensor<1, 3>> face_grad;

  // One boundary point's Nitsche or Neumann contribution.
  auto boundary_point = [&](double w, const Tensor<1, 3>& normal, bool is_neumann, double g,
                            double g_n, double sigma) {
    for (unsigned int i = 0; i < n; ++i) {
      const double dn_i = grad[i] * normal;
      if (is_neumann) {
        bk(i) += w * g_n * phi[i];
        continue;
      }
      bk(i) += w * (-dn_i * g + sigma * g * phi[i]);
      for (unsigned int j = 0; j < n; ++j)
        Ak(i, j) += w * (-(grad[j] * normal) * phi[i] - dn_i * phi[j] + sigma * phi[i] * phi[j]);
    }
  };

  std::vector<double> measure(m.tets.size(), 0.0);
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    if (!grid.owned[t]) continue;
    const CellIt& cell = grid.cells[t];
    values.reinit(t);
    Ak = 0;
    bk = 0;
    double cell_measure = 0;
    const bool curved_rule = nefem && m.curved[t];
    if (curved_rule) ++out.curved_cells;
    bool folded = false;  // a mapping whose Jacobian is not positive at every point
    const unsigned int nq = values.n_points();
    for (unsigned int q = 0; q < nq; ++q) {
      const double w = values.JxW(q);
      const dealii::Point<3>& x = values.point(q);
      if (curved_rule)
        out.max_point_error =
            std::max(out.max_point_error, x.distance(to_dealii(m.cell_rules[t].points[q])));
      const double fx = pb.f(to_plain(x));
      folded = folded || !(w > 0);
      cell_measure += w;
      values.shape(q, phi.data(), grad.data());
      for (unsigned int i = 0; i < n; ++i) {
        const Tensor<1, 3> gi = w * grad[i];
        for (unsigned int j = 0; j < n; ++j) Ak(i, j) += gi * grad[j];
        bk(i) += w * fx * phi[i];
      }
    }
    out.volume += cell_measure;
    out.folded_cells += folded;
    measure[t] = cell_measure;
    out.quadrature_points += nq;

    for (unsigned int f = 0; f < 4; ++f) {
      const int bi = grid.face_of[t][f];
      if (bi < 0) continue;
      const BoundaryFace& b = m.faces[bi];
      if (nefem) {
        double face_area = 0;
        for (double w : b.weights) face_area += w;
        out.area += face_area;
        const double sigma = o.penalty * p2 * face_area / (3.0 * cell_measure);  // h_F = 3|K|/|F|
        shapes_at(d, affine(cell), b.points, face_phi, face_grad);
        for (std::size_t q = 0; q < b.points.size(); ++q) {
          std::copy_n(&face_phi[q * n], n, phi.begin());
          std::copy_n(&face_grad[q * n], n, grad.begin());
          const bridge::Point& x = b.points[q];
          const bool is_neumann = neumann_at(b.point_cad_face[q], x);
          const Tensor<1, 3> normal = to_tensor(b.normals[q]);
          const double g = is_neumann ? 0.0 : pb.u(x);
          const double g_n = is_neumann ? to_tensor(pb.grad_u(x)) * normal : 0.0;
          boundary_point(b.weights[q], normal, is_neumann, g, g_n, sigma);
        }
      } else {  // the baselines: their own faces and normals, data from the true boundary
        mapped_face.reinit(cell, f);
        double face_area = 0;
        for (unsigned int q = 0; q < mapped_face.n_quadrature_points; ++q)
          face_area += mapped_face.JxW(q);
        out.area += face_area;
        const double sigma = o.penalty * p2 * face_area / (3.0 * cell_measure);
        const bool project = o.project_boundary_data && static_cast<bool>(m.to_boundary);
        for (unsigned int q = 0; q < mapped_face.n_quadrature_points; ++q) {
          for (unsigned int i = 0; i < n; ++i) {
            phi[i] = mapped_face.shape_value(i, q);
            grad[i] = mapped_face.shape_grad(i, q);
          }
          const bridge::Point x = to_plain(mapped_face.quadrature_point(q));
          const Tensor<1, 3> normal = mapped_face.normal_vector(q);
          double g = 0, g_n = 0;
          bool is_neumann = false;
          if (project) {
            const BoundaryPoint bp = m.to_boundary(bi, x);
            is_neumann = neumann_at(b.cad_face, bp.x);
            if (is_neumann)
              g_n = to_tensor(pb.grad_u(bp.x)) * to_tensor(bp.normal);
            else
              g = pb.u(bp.x);
          } else {
            is_neumann = neumann_at(b.cad_face, x);
            if (is_neumann)
              g_n = to_tensor(pb.grad_u(x)) * normal;
            else
              g = pb.u(x);
          }
          boundary_point(mapped_face.JxW(q), normal, is_neumann, g, g_n, sigma);
        }
      }
    }
    const std::vector<types::global_dof_index>& dofs = d.dofs.cell_dofs[t];
    A.add(dofs, Ak);
    rhs.add(dofs, bk);
  }
  if (!nefem) return out;

  // Curved interior faces: symmetric interior penalty on the jump of the space (bridge.hpp),
  // assembled by the owner of tets[0]; tets[1], its face neighbour, is then a ghost at worst.
  FullMatrix<double> Af(2 * n, 2 * n);
  std::vector<types::global_dof_index> both(2 * n);
  std::vector<double> jump(2 * n), avg_dn(2 * n);
  std::vector<double> side_phi[2];
  std::vector<Tensor<1, 3>> side_grad[2];
  for (const InteriorFace& F : m.interior_faces) {
    if (!grid.owned[F.tets[0]]) continue;
    if (!grid.relevant[F.tets[1]])
      internal("tet " + std::to_string(F.tets[1]) + " is no ghost of its neighbour's process");
    double area = 0;
    for (double w : F.weights) area += w;
    double m1 = measure[F.tets[1]];
    if (!grid.owned[F.tets[1]]) {  // a ghost: measure it here
      CellValues ghost(d, update_JxW_values);
      ghost.reinit(F.tets[1]);
      m1 = 0;
      for (unsigned int q = 0; q < ghost.n_points(); ++q) m1 += ghost.JxW(q);
    }
    const double h = 3.0 * std::min(measure[F.tets[0]], m1) / area;
    const double sigma = o.penalty * p2 / h;
    for (int s = 0; s < 2; ++s) {
      const CellIt& cell = grid.cells[F.tets[s]];
      shapes_at(d, affine(cell), F.points, side_phi[s], side_grad[s]);
      const auto& dofs = d.dofs.cell_dofs[F.tets[s]];
      std::copy(dofs.begin(), dofs.end(), both.begin() + s * n);
    }
    Af = 0;
    for (unsigned int q = 0; q < F.points.size(); ++q) {
      const Tensor<1, 3> normal = to_tensor(F.normals[q]);
      for (unsigned int i = 0; i < n; ++i) {
        jump[i] = side_phi[0][q * n + i];
        jump[n + i] = -side_phi[1][q * n + i];
        avg_dn[i] = 0.5 * (side_grad[0][q * n + i] * normal);
        avg_dn[n + i] = 0.5 * (side_grad[1][q * n + i] * normal);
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
      slot[i] = static_cast<unsigned int>(std::lower_bound(unique.begin(), unique.end(), both[i]) -
                                          unique.begin());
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

/// Squared errors and norms over the cells this process owns (uh holds their dofs).
Errors errors(const Discretisation& d, const PoissonProblem& pb, const DistVector& uh) {
  CellValues values(
      d, update_values | update_gradients | update_quadrature_points | update_JxW_values);
  const unsigned int n = d.fe.n_dofs_per_cell();
  std::vector<double> U(n), phi(n);
  std::vector<Tensor<1, 3>> grad(n);
  Errors e;
  for (std::size_t t = 0; t < d.mesh.tets.size(); ++t) {
    if (!d.grid.owned[t]) continue;
    values.reinit(t);
    // u_h = sum_i U_i phi_i, with the nodal numbering (no DoFHandler: see Numbering).
    const std::vector<types::global_dof_index>& dofs = d.dofs.cell_dofs[t];
    for (unsigned int i = 0; i < n; ++i) U[i] = uh(dofs[i]);
    for (unsigned int q = 0; q < values.n_points(); ++q) {
      values.shape(q, phi.data(), grad.data());
      double v = 0;
      Tensor<1, 3> gv;
      for (unsigned int i = 0; i < n; ++i) {
        v += U[i] * phi[i];
        gv += U[i] * grad[i];
      }
      const bridge::Point x = to_plain(values.point(q));
      const double u = pb.u(x);
      const Tensor<1, 3> gu = to_tensor(pb.grad_u(x));
      const double w = values.JxW(q);
      e.l2 += w * (u - v) * (u - v);
      e.h1 += w * (gu - gv).norm_square();
      e.l2_norm += w * u * u;
      e.h1_norm += w * gu.norm_square();
    }
  }
  return e;
}

template <class Preconditioner>
int cg(const Matrix& A, DistVector& x, const DistVector& b, const Preconditioner& P,
       const SolveOptions& o, double& residual) {
  SolverControl control(static_cast<unsigned int>(o.max_iterations), o.tolerance * b.l2_norm(),
                        false, false);
  SolverCG<DistVector> solver(control);
  try {
    solver.solve(A, x, b, P);
  } catch (const SolverControl::NoConvergence& e) {
    throw Error(Error::Kind::SolverFailure,
                "bridge: CG did not converge in " + std::to_string(e.last_step) +
                    " iterations (residual " + std::to_string(e.last_residual) +
                    "); try --preconditioner amg or a larger --penalty");
  }
  residual = control.last_value();
  return static_cast<int>(control.last_step());
}

}  // namespace

bool have_amg() {
  return true;
}

std::string dealii_version() {
  return DEAL_II_PACKAGE_VERSION;
}

Processes mpi_processes() {
  ensure_mpi();
  Processes p;
  p.rank = static_cast<int>(Utilities::MPI::this_mpi_process(MPI_COMM_WORLD));
  p.size = static_cast<int>(Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD));
  return p;
}

SolveResult solve_poisson(const Mesh& mesh, const PoissonProblem& pb, const SolveOptions& o) {
  const auto t0 = Clock::now();
  if (o.degree < 1 || o.degree > 3)
    throw Error(Error::Kind::BadUsage,
                "bridge: --degree must be 1, 2 or 3, got " + std::to_string(o.degree));
  if (!pb.u || !pb.f || !pb.grad_u)
    throw Error(Error::Kind::BadUsage, "bridge: the problem needs u, grad u and f");
  if (!(o.penalty > 0))
    throw Error(Error::Kind::BadUsage, "bridge: the Nitsche penalty must be > 0");
  if (o.geometry == Geometry::P2 && mesh.boundary_edges.empty())
    throw Error(Error::Kind::BadInput,
                "bridge: the P2 baseline needs Mesh::boundary_edges (export_mesh fills them)");
  ensure_mpi();
  one_thread();
  SolveResult r;
  r.degree = o.degree;
  r.geometry = to_string(o.geometry);
  r.preconditioner = to_string(o.preconditioner);
  const std::unique_ptr<Grid> grid = make_grid(mesh);
  if (o.distribute) distribute(*grid, mesh, o.geometry, MPI_COMM_WORLD);
  const MPI_Comm comm = grid->comm;
  r.processes = grid->size;
  r.min_owned_cells = grid->min_owned;
  r.max_owned_cells = grid->max_owned;
  r.weight_imbalance = grid->imbalance;
  const Discretisation d(mesh, *grid, o.degree, o.geometry);
  r.dofs = d.dofs.n_dofs;
  r.cells = mesh.tets.size();
  r.boundary_faces = mesh.faces.size();

  // Sparsity: the rows this process writes (its cells' dofs), sent to their owners.
  DynamicSparsityPattern dsp(d.dofs.relevant);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    if (!grid->owned[t]) continue;
    const auto& dofs = d.dofs.cell_dofs[t];
    for (const auto i : dofs) dsp.add_entries(i, dofs.begin(), dofs.end());
  }
  // Curved interior faces couple their two cells. Every entry this process writes must be in
  // its own pattern (Trilinos keeps a separate graph for the rows it writes but does not own), so
  // the whole block of both cells goes in, not only the coupling.
  if (o.geometry == Geometry::Nefem)
    for (const InteriorFace& F : mesh.interior_faces) {
      if (!grid->owned[F.tets[0]]) continue;
      std::vector<types::global_dof_index> both(d.dofs.cell_dofs[F.tets[0]]);
      both.insert(both.end(), d.dofs.cell_dofs[F.tets[1]].begin(),
                  d.dofs.cell_dofs[F.tets[1]].end());
      for (const auto i : both) dsp.add_entries(i, both.begin(), both.end());
    }
  SparsityTools::distribute_sparsity_pattern(dsp, d.dofs.owned, comm, d.dofs.relevant);
  Matrix A;
  A.reinit(d.dofs.owned, d.dofs.owned, dsp, comm);
  DistVector rhs(d.dofs.owned, comm), x(d.dofs.owned, comm);
  r.setup_seconds = since(t0);

  auto t1 = Clock::now();
  const Assembly a = assemble(d, pb, o, A, rhs);
  A.compress(VectorOperation::add);
  rhs.compress(VectorOperation::add);
  r.assemble_seconds = since(t1);
  t1 = Clock::now();
  if (o.preconditioner == Preconditioner::SSOR) {
    TrilinosWrappers::PreconditionSSOR ssor;
    ssor.initialize(A, TrilinosWrappers::PreconditionSSOR::AdditionalData(1.2));
    r.iterations = cg(A, x, rhs, ssor, o, r.residual);
  } else {
    TrilinosWrappers::PreconditionAMG amg;
    TrilinosWrappers::PreconditionAMG::AdditionalData data;
    data.elliptic = true;
    data.higher_order_elements = true;
    data.smoother_sweeps = 2;
    data.aggregation_threshold = 0.02;
    amg.initialize(A, data);
    r.iterations = cg(A, x, rhs, amg, o, r.residual);
  }
  r.solve_seconds = since(t1);
  r.curved_cells = Utilities::MPI::sum(a.curved_cells, comm);
  r.interior_faces = Utilities::MPI::sum(a.interior_faces, comm);
  r.folded_cells = Utilities::MPI::sum(a.folded_cells, comm);
  r.quadrature_points = Utilities::MPI::sum(a.quadrature_points, comm);
  r.volume = Utilities::MPI::sum(a.volume, comm);
  r.area = Utilities::MPI::sum(a.area, comm);
  r.max_point_error = Utilities::MPI::max(a.max_point_error, comm);

  const auto t2 = Clock::now();
  DistVector uh(d.dofs.owned, d.dofs.relevant, comm);
  uh = x;
  const Errors e = errors(d, pb, uh);
  r.error_seconds = since(t2);
  r.l2_error = std::sqrt(Utilities::MPI::sum(e.l2, comm));
  r.h1_error = std::sqrt(Utilities::MPI::sum(e.h1, comm));
  r.l2_norm = std::sqrt(Utilities::MPI::sum(e.l2_norm, comm));
  r.h1_seminorm = std::sqrt(Utilities::MPI::sum(e.h1_norm, comm));
  r.seconds = since(t0);
  return r;
}

Integrals integrate(const Mesh& mesh, const ScalarFunction& g, Geometry geometry,
                    const VectorFunction& F) {
  one_thread();
  if (geometry == Geometry::P2 && mesh.boundary_edges.empty())
    throw Error(Error::Kind::BadInput,
                "bridge: the P2 geometry needs Mesh::boundary_edges (export_mesh fills them)");
  const std::unique_ptr<Grid> grid = make_grid(mesh);
  const Discretisation d(mesh, *grid, 1, geometry);
  CellValues values(d, update_quadrature_points | update_JxW_values);
  FEFaceValues<3> mapped_face(d.mapping(), d.fe, d.face_quad,
                              update_quadrature_points | update_normal_vectors | update_JxW_values);
  Integrals r;
  r.cells = mesh.tets.size();
  r.boundary_faces = mesh.faces.size();
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    values.reinit(t);
    for (unsigned int q = 0; q < values.n_points(); ++q) {
      r.volume += values.JxW(q);
      if (g) r.integral += values.JxW(q) * g(to_plain(values.point(q)));
    }
    for (unsigned int f = 0; f < 4; ++f) {
      const int bi = grid->face_of[t][f];
      if (bi < 0) continue;
      if (geometry == Geometry::Nefem) {
        const BoundaryFace& b = mesh.faces[bi];
        for (std::size_t q = 0; q < b.points.size(); ++q) {
          r.area += b.weights[q];
          if (F) r.flux += b.weights[q] * (to_tensor(F(b.points[q])) * to_tensor(b.normals[q]));
        }
      } else {
        mapped_face.reinit(grid->cells[t], f);
        for (unsigned int q = 0; q < mapped_face.n_quadrature_points; ++q) {
          r.area += mapped_face.JxW(q);
          if (F)
            r.flux +=
                mapped_face.JxW(q) * (to_tensor(F(to_plain(mapped_face.quadrature_point(q)))) *
                                      mapped_face.normal_vector(q));
        }
      }
    }
  }
  return r;
}

}  // namespace nefem::bridge
