// Lyapunov equation of magmas/control/riccati.hpp (Bartels-Stewart on the complex Schur form).
// A unit of its own for build time (ComplexSchur<MatrixXcd>): see riccati_detail.hpp.
#include <Eigen/Eigenvalues>
#include <complex>
#include <limits>

#include "riccati_detail.hpp"
#include "magmas/control/riccati.hpp"

namespace magmas::control {

using detail::dims;
using detail::kEps;
using detail::require;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;

MatrixXd solve_continuous_lyapunov(const MatrixXd& A, const MatrixXd& C) {
  const auto n = A.rows();
  require(A.cols() == n && C.rows() == n && C.cols() == n, "solve_continuous_lyapunov",
          "A and C must be square of one size, found " + dims(A) + " and " + dims(C));
  require(A.allFinite() && C.allFinite(), "solve_continuous_lyapunov", "A and C must be finite");
  // A = U T U^H (complex Schur), Y = U^H X U: T^H Y + Y T = -U^H C U, solved column by column,
  // each column a lower-triangular system (T^H + t_jj I) y_j = rhs_j.
  const Eigen::ComplexSchur<MatrixXcd> schur(A.cast<std::complex<double>>());
  const MatrixXcd& T = schur.matrixT();
  const MatrixXcd& U = schur.matrixU();
  const MatrixXcd Ct = -(U.adjoint() * C.cast<std::complex<double>>() * U);
  const MatrixXcd Th = T.adjoint();
  const double scale = std::max(A.norm(), std::numeric_limits<double>::min());
  MatrixXcd Y(n, n);
  MatrixXcd L(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    Eigen::VectorXcd rhs = Ct.col(j);
    if (j > 0) rhs.noalias() -= Y.leftCols(j) * T.col(j).head(j);
    L = Th;
    L.diagonal().array() += T(j, j);
    const double dmin = L.diagonal().cwiseAbs().minCoeff();
    if (!(dmin > 1e3 * kEps * scale))
      throw NumericalError("solve_continuous_lyapunov: A has eigenvalues lambda_i, lambda_j with lambda_i + "
                           "conj(lambda_j) = " + format_number(dmin, 6) + " ~ 0 (e.g. on the imaginary axis): no unique solution");
    Y.col(j) = L.triangularView<Eigen::Lower>().solve(rhs);
  }
  return (U * Y * U.adjoint()).real();
}

}  // namespace magmas::control
