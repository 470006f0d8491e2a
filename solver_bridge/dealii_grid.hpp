// nefem — the deal.II half of the bridge, internal: the triangulation (serial, or distributed
// under MPI), the finite element, the dof numbering and the mappings (C++17; included only by
// solver_bridge/dealii_*.cpp). See solver_bridge/bridge.hpp for the method.
#pragma once

#include <deal.II/base/index_set.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/fe/fe.h>
#include <deal.II/fe/fe_simplex_p.h>
#include <deal.II/fe/mapping_fe.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/vector.h>

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "solver_bridge/bridge.hpp"
#include "solver_bridge/dealii_basis.hpp"

namespace dealii {
template <int dim, int spacedim>
class DoFHandler;
namespace parallel::fullydistributed {
template <int dim, int spacedim>
class Triangulation;
}
}  // namespace dealii

namespace nefem::bridge::detail {

using CellIt = dealii::Triangulation<3>::active_cell_iterator;

[[noreturn]] void bad_input(const std::string& m);
[[noreturn]] void internal(const std::string& m);

/// MPI for Trilinos: initialised once, with one thread, unless the caller did it.
void ensure_mpi();
/// One thread per process (deal.II's task and thread pools).
void one_thread();

inline dealii::Point<3> to_dealii(const bridge::Point& p) {
  return dealii::Point<3>(p[0], p[1], p[2]);
}
inline bridge::Point to_plain(const dealii::Point<3>& p) {
  return {{p[0], p[1], p[2]}};
}
inline dealii::Tensor<1, 3> to_tensor(const bridge::Point& p) {
  dealii::Tensor<1, 3> t;
  for (int d = 0; d < 3; ++d) t[d] = p[d];
  return t;
}

/// QGaussSimplex<3>(4): 35 points; QGaussSimplex<2>(4): 15 points.
constexpr unsigned int kStraightPoints = 4;

/// The triangulation and where each bridge tet and face sits in it. `tria` holds every tet
/// (level-0 cell t is tet t); under MPI `dist` is the fully distributed one and `cells[t]` its
/// cell for the tets this process owns or sees as ghosts (`relevant`), else tria's cell.
struct Grid {
  dealii::Triangulation<3> tria;
  std::unique_ptr<dealii::parallel::fullydistributed::Triangulation<3, 3>> dist;
  MPI_Comm comm = MPI_COMM_SELF;
  int rank = 0, size = 1;
  std::vector<CellIt> cells;                 // by tet
  std::vector<char> owned, relevant;         // by tet
  std::vector<unsigned int> owner;           // by tet: the process that owns it
  std::vector<std::array<int, 4>> nodes;     // by tet: bridge node of deal.II vertex k
  std::vector<std::array<int, 4>> face_of;   // [tet][deal.II face] -> bridge face or -1
  std::vector<int> dealii_face;              // bridge face -> deal.II face number in its cell
  std::size_t min_owned = 0, max_owned = 0;  // owned cells per process
  double imbalance = 1;                      // max quadrature cost per process / mean

  Grid();
  ~Grid();
  const dealii::Triangulation<3>& active() const;
};

/// The serial grid of a mesh (checks the mesh). Every tet owned.
std::unique_ptr<Grid> make_grid(const Mesh& m);

/// Partitions the grid over `comm` (METIS, cells weighted by their quadrature cost for
/// `geometry`) and builds the fully distributed triangulation (see bridge.hpp).
void distribute(Grid& g, const Mesh& m, Geometry geometry, MPI_Comm comm);

/// The straight tet's affine map, inverted: physical NEFEM points -> reference coordinates.
struct Affine {
  dealii::Point<3> v0;
  dealii::Tensor<2, 3> jacobian, inverse;  // x = v0 + J xi
  dealii::Tensor<2, 3> inverse_transpose;  // grad_x = J^{-T} grad_xi
  double abs_det = 0;
};
Affine affine(const CellIt& cell);

/// Global dofs of the continuous Lagrange space, numbered by support point (see
/// dealii_grid.cpp), renumbered so that each process owns a contiguous range.
struct Numbering {
  std::vector<std::vector<dealii::types::global_dof_index>> cell_dofs;  // by tet
  dealii::types::global_dof_index n_dofs = 0;
  dealii::IndexSet owned, relevant;
};

/// The finite element, the dofs and the mapping of one geometry.
struct Discretisation {
  const Mesh& mesh;
  const Grid& grid;
  Geometry geometry;
  std::unique_ptr<dealii::FiniteElement<3>> fe_ptr;
  const dealii::FiniteElement<3>& fe;
  dealii::FE_SimplexP<3> fe_linear;
  dealii::MappingFE<3> affine_mapping;
  ReferenceBasis basis;  // fe's shape functions as polynomials (the constructor checks valid())
  Numbering dofs;
  dealii::QGaussSimplex<3> cell_quad;
  dealii::QGaussSimplex<2> face_quad;
  // Geometry::P2: the quadratic geometry field and its MappingFEField.
  std::unique_ptr<dealii::DoFHandler<3, 3>> geometry_dofs;
  dealii::Vector<double> positions;
  std::unique_ptr<dealii::Mapping<3>> p2_mapping;

  Discretisation(const Mesh& m, const Grid& g, int degree, Geometry geometry);
  ~Discretisation();
  /// MappingFE(FE_SimplexP(1)) for Nefem and Straight, the MappingFEField for P2.
  const dealii::Mapping<3>& mapping() const;
};

/// The shape functions of a cell, through its straight tet's affine map `a`, at physical points x_q
/// (Geometry::Nefem and Straight): phi[q * n + i] = phi_i(x_q), grad[q * n + i] = grad_x phi_i(x_q)
/// = J^{-T} grad_xi phi_i(xi_q), by d.basis.
/// `mapped`, when given, receives v0 + J xi_q (the round trip of the map, for its check).
void shapes_at(const Discretisation& d, const Affine& a, const std::vector<bridge::Point>& x,
               std::vector<double>& phi, std::vector<dealii::Tensor<1, 3>>& grad,
               std::vector<dealii::Point<3>>* mapped = nullptr);

}  // namespace nefem::bridge::detail
