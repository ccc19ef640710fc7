#pragma once
// The paper's vibration dynamics (16) (load, robot at the tip) zero-order-hold
// discretised at an MPC rate, with the LQR weights of the default ControlGains
// (control::vibration_lqr_problem: Q = diag(I, Kbar), R = 1e-3): the plant of the
// MPC tests and benchmarks.
#include <Eigen/Core>

#include "magmas/control/linear_system.hpp"
#include "magmas/control/magmas_controllers.hpp"
#include "magmas/model/system_config.hpp"
#include "magmas/model/magmas_model.hpp"

namespace magmas::test {

struct VibrationPlant {
  Eigen::MatrixXd A, B, Q, R;
  Eigen::MatrixXd C;  ///< tip deflection w(L) = C x = Phi(L)^T (delta - delta_e), 1 x 2m
  explicit VibrationPlant(double dt) {
    const MagmasModel model = MagmasModel::build(paper_system());
    const control::VibrationLqrProblem p = control::vibration_lqr_problem(model, control::ControlGains{});
    const control::DiscreteSystem d = control::zoh_discretise(p.F, p.G, dt);
    A = d.Ad;
    B = d.Bd;
    Q = p.Q;
    R = p.R;
    const Eigen::Index m = model.phi_tip().size();
    C = Eigen::MatrixXd::Zero(1, 2 * m);
    C.rightCols(m) = model.phi_tip().transpose();
  }
  /// x^T Q x + u^T R u.
  double stage(const Eigen::VectorXd& x, const Eigen::VectorXd& u) const { return x.dot(Q * x) + u.dot(R * u); }
};

}  // namespace magmas::test
