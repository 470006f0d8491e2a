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

/// One cell's FEValues: on the NEFEM rule (a curved cell, Geometry::Nefem) or QGaussSimplex
/// through the geometry's mapping. The curved FEValues is built per cell, since its quadrature is
/// the cell's own.
class CellValues {
 public:
  CellValues(const Discretisation& d, UpdateFlags flags)
      : d_(d), flags_(flags), straight_(d.mapping(), d.fe, d.cell_quad, flags) {}
  const FEValues<3>& reinit(std::size_t tet) {
    const CellIt& cell = d_.grid.cells[tet];
    if (d_.geometry == Geometry::Nefem && d_.mesh.curved[tet]) {
      curved_ = std::make_unique<FEValues<3>>(
          d_.mapping(), d_.fe, cell_quadrature(affine(cell), d_.mesh.cell_rules[tet]), flags_);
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
    const FEValues<3>& fv = values.reinit(t);
    Ak = 0;
    bk = 0;
    double cell_measure = 0;
    const bool curved_rule = nefem && m.curved[t];
    if (curved_rule) ++out.curved_cells;
    bool folded = false;  // a mapping whose Jacobian is not positive at every point
    for (unsigned int q = 0; q < fv.n_quadrature_points; ++q) {
      const double w = fv.JxW(q);
      const dealii::Point<3>& x = fv.quadrature_point(q);
      if (curved_rule)
        out.max_point_error =
            std::max(out.max_point_error, x.distance(to_dealii(m.cell_rules[t].points[q])));
      const double fx = pb.f(to_plain(x));
      folded = folded || !(w > 0);
      cell_measure += w;
      for (unsigned int i = 0; i < n; ++i) {
        const Tensor<1, 3> gi = fv.shape_grad(i, q);
        for (unsigned int j = 0; j < n; ++j) Ak(i, j) += w * (gi * fv.shape_grad(j, q));
        bk(i) += w * fx * fv.shape_value(i, q);
      }
    }
    out.volume += cell_measure;
    out.folded_cells += folded;
    measure[t] = cell_measure;
    out.quadrature_points += fv.n_quadrature_points;

    for (unsigned int f = 0; f < 4; ++f) {
      const int bi = grid.face_of[t][f];
      if (bi < 0) continue;
      const BoundaryFace& b = m.faces[bi];
      if (nefem) {
        double face_area = 0;
        for (double w : b.weights) face_area += w;
        out.area += face_area;
        const double sigma = o.penalty * p2 * face_area / (3.0 * cell_measure);  // h_F = 3|K|/|F|
        FEValues<3> fb(d.mapping(), d.fe, face_points_quadrature(affine(cell), b.points),
                       update_values | update_gradients);
        fb.reinit(cell);
        for (unsigned int q = 0; q < fb.n_quadrature_points; ++q) {
          for (unsigned int i = 0; i < n; ++i) {
            phi[i] = fb.shape_value(i, q);
            grad[i] = fb.shape_grad(i, q);
          }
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
  std::vector<double> other_measure;
  for (const InteriorFace& F : m.interior_faces) {
    if (!grid.owned[F.tets[0]]) continue;
    if (!grid.relevant[F.tets[1]])
      internal("tet " + std::to_string(F.tets[1]) + " is no ghost of its neighbour's process");
    double area = 0;
    for (double w : F.weights) area += w;
    double m1 = measure[F.tets[1]];
    if (!grid.owned[F.tets[1]]) {  // a ghost: measure it here
      CellValues ghost(d, update_JxW_values);
      const FEValues<3>& fv = ghost.reinit(F.tets[1]);
      m1 = 0;
      for (unsigned int q = 0; q < fv.n_quadrature_points; ++q) m1 += fv.JxW(q);
    }
    const double h = 3.0 * std::min(measure[F.tets[0]], m1) / area;
    const double sigma = o.penalty * p2 / h;
    std::unique_ptr<FEValues<3>> side[2];
    for (int s = 0; s < 2; ++s) {
      const CellIt& cell = grid.cells[F.tets[s]];
      side[s] = std::make_unique<FEValues<3>>(d.mapping(), d.fe,
                                              face_points_quadrature(affine(cell), F.points),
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
  std::vector<double> v;
  std::vector<Tensor<1, 3>> gv;
  Errors e;
  for (std::size_t t = 0; t < d.mesh.tets.size(); ++t) {
    if (!d.grid.owned[t]) continue;
    const FEValues<3>& fv = values.reinit(t);
    v.assign(fv.n_quadrature_points, 0.0);
    gv.assign(fv.n_quadrature_points, Tensor<1, 3>());
    // u_h = sum_i U_i phi_i, with the nodal numbering (no DoFHandler: see Numbering).
    const std::vector<types::global_dof_index>& dofs = d.dofs.cell_dofs[t];
    for (unsigned int i = 0; i < dofs.size(); ++i) {
      const double U = uh(dofs[i]);
      for (unsigned int q = 0; q < fv.n_quadrature_points; ++q) {
        v[q] += U * fv.shape_value(i, q);
        gv[q] += U * fv.shape_grad(i, q);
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
    const FEValues<3>& fv = values.reinit(t);
    for (unsigned int q = 0; q < fv.n_quadrature_points; ++q) {
      r.volume += fv.JxW(q);
      if (g) r.integral += fv.JxW(q) * g(to_plain(fv.quadrature_point(q)));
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
