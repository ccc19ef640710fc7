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

/// Solves A x = b for symmetric positive definite A by A = L D L^T (L unit lower
/// triangular): the same contract as cholesky_solve_in_place (the upper triangle of A is
/// read, A untouched), with F(i, j) = L(j, i) for i < j and F(j, j) = 1 / D(j) stored in the
/// upper triangle of `F`. No square root and one division a pivot, so the dependency chain
/// of long-latency operations is half the Cholesky's (the forward dynamics' n x n Schur
/// complement, n = 1..5). Returns false if a pivot is not positive (or not finite).
/// kN > 0: the dimension known at compile time (must equal A.rows()), so the loops unroll.
template <int kN = -1, typename MatA, typename MatF, typename VecB, typename VecX>
bool ldlt_solve_in_place(const MatA& A, MatF&& F, const VecB& b, VecX&& x) {
  using Scalar = typename std::remove_reference_t<MatF>::Scalar;
  const Eigen::Index N = kN > 0 ? kN : A.rows(), ldf = F.outerStride();
  Scalar* f = F.data();
  // Column j: w_p = L(j, p) D(p) for p < j is kept in x(p) (scratch before the solve).
  for (Eigen::Index j = 0; j < N; ++j) {
    Scalar* fj = f + j * ldf;
    for (Eigen::Index i = 0; i < j; ++i) {  // w_i = A(i, j) - sum_{p<i} L(i, p) w_p
      const Scalar* fi = f + i * ldf;
      Scalar s = A(i, j);
      for (Eigen::Index p = 0; p < i; ++p) s = s - fi[p] * x(p);
      x(i) = s;
    }
    Scalar d = A(j, j);
    for (Eigen::Index i = 0; i < j; ++i) {
      const Scalar l = x(i) * f[i * ldf + i];  // L(j, i) = w_i / D(i)
      d = d - l * x(i);
      fj[i] = l;
    }
    if (!(value_of(d) > 0.0)) return false;
    fj[j] = Scalar(1.0) / d;
  }
  for (Eigen::Index i = 0; i < N; ++i) {  // L y = b
    const Scalar* fi = f + i * ldf;
    Scalar s = b(i);
    for (Eigen::Index p = 0; p < i; ++p) s = s - fi[p] * x(p);
    x(i) = s;
  }
  for (Eigen::Index i = 0; i < N; ++i) x(i) = x(i) * f[i * ldf + i];  // D z = y
  for (Eigen::Index i = N - 1; i >= 0; --i) {  // L^T x = z, by columns
    const Scalar* fi = f + i * ldf;
    const Scalar xi = x(i);
    for (Eigen::Index p = 0; p < i; ++p) x(p) = x(p) - fi[p] * xi;
  }
  return true;
}

}  // namespace magmas
