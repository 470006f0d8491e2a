// Link shim for clang builds of the deal.II bridge (build-asan, `./run test-asan`).
//
// Debian's deal.II is built with GCC. Clang 14 mangles a `std::` that stands inside an
// unresolved name of a template signature as "3std" where GCC (and the Itanium ABI) use the
// abbreviation "St", so the two deal.II member templates below, whose return type is such a
// std::enable_if, are looked up under names libdeal.ii.so does not have (the link of
// libnefem_dealii failed). The bridge calls them through SolverCG and the matrix set-up; their
// instantiations are in libdeal.ii.so under GCC's names. This file defines clang's names as
// forwarders to GCC's. It is empty for GCC, and for a clang newer than the one tested.
#if defined(__clang__) && __clang_major__ <= 14

#include <deal.II/base/index_set.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/trilinos_sparse_matrix.h>
#include <deal.II/lac/trilinos_vector.h>

namespace {
using Matrix = dealii::TrilinosWrappers::SparseMatrix;
using Vector = dealii::TrilinosWrappers::MPI::Vector;
}  // namespace

extern "C" {

// void SparseMatrix::vmult<MPI::Vector>(MPI::Vector& dst, const MPI::Vector& src) const
void nefem_gcc_vmult(const Matrix*, Vector&, const Vector&) __asm__(
    "_ZNK6dealii16TrilinosWrappers12SparseMatrix5vmultINS0_3MPI6VectorEEENSt9enable_ifIXsrSt7is_"
    "sameINT_10value_typeEdE5valueEvE4typeERS7_RKS7_");
void nefem_clang_vmult(const Matrix*, Vector&, const Vector&) __asm__(
    "_ZNK6dealii16TrilinosWrappers12SparseMatrix5vmultINS0_3MPI6VectorEEENSt9enable_ifIXsr3std7is_"
    "sameINT_10value_typeEdEE5valueEvE4typeERS6_RKS6_");
void nefem_clang_vmult(const Matrix* m, Vector& dst, const Vector& src) {
  nefem_gcc_vmult(m, dst, src);
}

// void SparseMatrix::reinit<DynamicSparsityPattern>(const IndexSet& rows, const IndexSet& cols,
//                                                   const DynamicSparsityPattern&, const MPI_Comm&,
//                                                   bool exchange_data)
void nefem_gcc_reinit(Matrix*, const dealii::IndexSet&, const dealii::IndexSet&, const dealii::DynamicSparsityPattern&, const MPI_Comm&, bool) __asm__(
    "_ZN6dealii16TrilinosWrappers12SparseMatrix6reinitINS_22DynamicSparsityPatternEEENSt9enable_"
    "ifIXntsrSt7is_sameIT_NS_12SparseMatrixIdEEE5valueEvE4typeERKNS_8IndexSetESE_RKS6_RKP19ompi_"
    "communicator_tb");
void nefem_clang_reinit(Matrix*, const dealii::IndexSet&, const dealii::IndexSet&, const dealii::DynamicSparsityPattern&, const MPI_Comm&, bool) __asm__(
    "_ZN6dealii16TrilinosWrappers12SparseMatrix6reinitINS_22DynamicSparsityPatternEEENSt9enable_"
    "ifIXntsr3std7is_sameIT_NS_12SparseMatrixIdEEEE5valueEvE4typeERKNS_8IndexSetESC_RKS5_RKP19ompi_"
    "communicator_tb");
void nefem_clang_reinit(Matrix* m, const dealii::IndexSet& rows, const dealii::IndexSet& cols,
                        const dealii::DynamicSparsityPattern& dsp, const MPI_Comm& comm,
                        bool exchange) {
  nefem_gcc_reinit(m, rows, cols, dsp, comm, exchange);
}

}  // extern "C"

#endif
