#pragma once
// The linear closed loop the workspace control (12) imposes, Lambda e'' + D_e e' + K_e e = 0,
// as x' = A x with x = [e; e'] (6 x 6), Lambda the task-space inertia frozen at one pose:
// the independent prediction the controller tests compare simulated errors with.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <string>

#include "magmas/control/control_gains.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/sim/simulator.hpp"

namespace magmas::testing {

inline Eigen::MatrixXd workspace_error_dynamics(const Eigen::MatrixXd& Lambda, const control::ControlGains& gains) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(6, 6);
  A.topRightCorner(3, 3).setIdentity();
  const Eigen::LLT<Eigen::MatrixXd> llt(Lambda);
  A.bottomLeftCorner(3, 3) = -llt.solve(Eigen::MatrixXd(gains.Ke.asDiagonal()));
  A.bottomRightCorner(3, 3) = -llt.solve(Eigen::MatrixXd(gains.De.asDiagonal()));
  return A;
}

/// The end-effector pose error xi(T) - pose after simulating `controller` from s0 for T s
/// (RK4 at 0.2 ms, controller at 5 kHz: fine enough for the linear prediction above);
/// `ok` false (with the simulator's message) if the run did not succeed.
struct PoseErrorRun {
  bool ok = false;
  std::string message;
  Eigen::Vector3d error = Eigen::Vector3d::Zero();
};
inline PoseErrorRun simulated_pose_error(const MagmasModel& model, const sim::SimState& s0, sim::Controller& controller,
                                         double T, const Eigen::Vector3d& pose) {
  sim::SimulationOptions so;
  so.duration = T;
  so.dt = 2e-4;
  so.control_rate = 5000.0;
  sim::Simulator simulator(model, so);
  const auto r = simulator.run(s0, controller);
  PoseErrorRun out;
  out.ok = r.ok();
  out.message = r.message;
  MagmasData<double> d(model);
  out.error = end_effector_pose<double>(model, d, r.final_state.q) - pose;
  return out;
}

}  // namespace magmas::testing
