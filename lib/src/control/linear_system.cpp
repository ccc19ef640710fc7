// Exact ZOH discretisation and Van Loan Gramians: see magmas/control/linear_system.hpp.
#include "magmas/control/linear_system.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

#include "magmas/core/error.hpp"

namespace magmas::control {

namespace {
void check(const char* where, const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double t, const char* tname) {
  const auto n = A.rows();
  if (n == 0 || A.cols() != n || B.rows() != n)
    throw NumericalError(std::string(where) + ": A must be nxn (n >= 1) and B nxm, found " +
                         std::to_string(A.rows()) + "x" + std::to_string(A.cols()) + " and " +
                         std::to_string(B.rows()) + "x" + std::to_string(B.cols()));
  if (!A.allFinite() || !B.allFinite())
    throw NumericalError(std::string(where) + ": A and B must be finite (NaN or Inf found)");
  if (!(std::isfinite(t) && t > 0.0))
    throw NumericalError(std::string(where) + ": " + tname + " must be a positive time in s, found " +
                         std::to_string(t));
}
}  // namespace

DiscreteSystem zoh_discretise(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double dt) {
  check("zoh_discretise", A, B, dt, "dt");
  const auto n = A.rows(), m = B.cols();
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = A * dt;
  M.topRightCorner(n, m) = B * dt;
  const Eigen::MatrixXd E = M.exp();
  return {E.topLeftCorner(n, n), E.topRightCorner(n, m), dt};
}

Eigen::MatrixXd finite_horizon_gramian(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double T) {
  check("finite_horizon_gramian", A, B, T, "T");
  const auto n = A.rows();
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  M.topLeftCorner(n, n) = -A * T;
  M.topRightCorner(n, n) = B * B.transpose() * T;
  M.bottomRightCorner(n, n) = A.transpose() * T;
  const Eigen::MatrixXd E = M.exp();
  const Eigen::MatrixXd W = E.bottomRightCorner(n, n).transpose() * E.topRightCorner(n, n);
  return 0.5 * (W + W.transpose());
}

}  // namespace magmas::control
