#pragma once
// The linear closed loop the workspace control (12) imposes, Lambda e'' + D_e e' + K_e e = 0,
// as x' = A x with x = [e; e'] (6 x 6), Lambda the task-space inertia frozen at one pose:
// the independent prediction the controller tests compare simulated errors with.
#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "magmas/control/control_gains.hpp"

namespace magmas::testing {

inline Eigen::MatrixXd workspace_error_dynamics(const Eigen::MatrixXd& Lambda, const control::ControlGains& gains) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(6, 6);
  A.topRightCorner(3, 3).setIdentity();
  const Eigen::LLT<Eigen::MatrixXd> llt(Lambda);
  A.bottomLeftCorner(3, 3) = -llt.solve(Eigen::MatrixXd(gains.Ke.asDiagonal()));
  A.bottomRightCorner(3, 3) = -llt.solve(Eigen::MatrixXd(gains.De.asDiagonal()));
  return A;
}

}  // namespace magmas::testing
