#pragma once
/// \file cholesky.hpp
/// Unblocked in-place Cholesky solve for small symmetric positive definite
/// systems (N up to a few tens), for any scalar (double, ceres::Jet,
/// Eigen::AutoDiffScalar) and for blocks of preallocated matrices, without
/// allocation. For N <= ~10 (the forward dynamics) it is several times cheaper
/// than Eigen::LLT; at N ~ 50 (the MPC's QP) Eigen's blocked in-place LLT wins.
#include <Eigen/Core>
#include <cmath>
#include <type_traits>

#include "magmas/core/scalar.hpp"

namespace magmas {

/// Solves A x = b for symmetric positive definite A (dim N <= a few tens) by
/// Cholesky A = U^T U, U upper triangular, written into the upper triangle of
/// `U` (A untouched; column-major, so every inner product runs over a
/// contiguous column). Returns false if a pivot is not positive (or not finite).
template <typename MatA, typename MatU, typename VecB, typename VecX>
bool cholesky_solve_in_place(const MatA& A, MatU&& U, const VecB& b, VecX&& x) {
  using std::sqrt;
  using Scalar = typename std::remove_reference_t<MatU>::Scalar;
  const Eigen::Index N = A.rows(), ldu = U.outerStride();
  Scalar* u = U.data();
  for (Eigen::Index j = 0; j < N; ++j) {
    Scalar* uj = u + j * ldu;  // column j of U
    for (Eigen::Index i = 0; i < j; ++i) {  // U(i, j) = (A(i, j) - U(:i, i) . U(:i, j)) / U(i, i)
      const Scalar* ui = u + i * ldu;
      Scalar s = A(i, j);
      for (Eigen::Index p = 0; p < i; ++p) s = s - ui[p] * uj[p];
      uj[i] = s / ui[i];
    }
    Scalar d = A(j, j);
    for (Eigen::Index p = 0; p < j; ++p) d = d - uj[p] * uj[p];
    if (!(value_of(d) > 0.0)) return false;
    uj[j] = sqrt(d);
  }
  for (Eigen::Index i = 0; i < N; ++i) {  // U^T y = b
    const Scalar* ui = u + i * ldu;
    Scalar s = b(i);
    for (Eigen::Index p = 0; p < i; ++p) s = s - ui[p] * x(p);
    x(i) = s / ui[i];
  }
  for (Eigen::Index i = N - 1; i >= 0; --i) {  // U x = y, by columns
    const Scalar* ui = u + i * ldu;
    x(i) = x(i) / ui[i];
    const Scalar xi = x(i);
    for (Eigen::Index p = 0; p < i; ++p) x(p) = x(p) - ui[p] * xi;
  }
  return true;
}

}  // namespace magmas
