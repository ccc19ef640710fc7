// Lyapunov equation of magmas/control/riccati.hpp, by SLICOT SB03MD (slicot.hpp). The former
// hand-written Bartels-Stewart solver on the complex Schur form was deleted: on the Newton-Kleinman
// steps of the battery its relative residual reached 0.9 (EI x 100, m = 20) where SB03MD's is
// <= 3.5e-8, in a quarter of the time (tests/control/test_control_numerics.cpp, commit bd1841e).
#include <cmath>
#include <limits>

#include "riccati_detail.hpp"
#include "magmas/control/riccati.hpp"
#include "magmas/control/slicot.hpp"

namespace magmas::control {

using detail::dims;
using detail::kEps;
using detail::require;
using Eigen::MatrixXd;

MatrixXd solve_continuous_lyapunov(const MatrixXd& A, const MatrixXd& C) {
  const auto n = A.rows();
  require(A.cols() == n && C.rows() == n && C.cols() == n, "solve_continuous_lyapunov",
          "A and C must be square of one size, found " + dims(A) + " and " + dims(C));
  require(A.allFinite() && C.allFinite(), "solve_continuous_lyapunov", "A and C must be finite");
  // SB03MD solves A^T X + X A = scale * C'; here C' = -C.
  const slicot::LyapunovSolution s = slicot::sb03md(false, A, -C);
  if (s.outcome.status == slicot::Status::kSchurFailed || s.outcome.status == slicot::Status::kIllegalArgument)
    throw NumericalError("solve_continuous_lyapunov: " + s.outcome.message);
  // Uniqueness: lambda_i + lambda_j != 0 for all eigenvalue pairs of A. SB03MD reports a
  // perturbed solve (INFO = N + 1) only when its 2x2 solves meet it; test the spectrum as well.
  const double scale = std::max(A.norm(), std::numeric_limits<double>::min());
  double dmin = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = i; j < n; ++j) dmin = std::min(dmin, std::abs(s.eigenvalues(i) + s.eigenvalues(j)));
  if (s.outcome.status == slicot::Status::kNearlySingular || !(dmin > 1e3 * kEps * scale))
    throw NumericalError("solve_continuous_lyapunov: A has eigenvalues lambda_i, lambda_j with |lambda_i + lambda_j| = " +
                         format_number(dmin, 6) + " ~ 0 (e.g. on the imaginary axis): no unique solution");
  if (!(s.scale > 0.0)) throw NumericalError("solve_continuous_lyapunov: SB03MD returned scale 0 (overflow)");
  return s.X / s.scale;
}

}  // namespace magmas::control
