#pragma once
/// \file control_gains.hpp
/// Gains of the paper's controllers (Sec. IV) and the eight-shaped reference
/// (Sec. V). The paper gives none of them (docs/paper-corrections.md C16); these defaults are
/// documented in README.md ("Control") and can be set in a system file's
/// optional `control:` block. SI units, radians.
#include <Eigen/Core>

namespace magmas::control {

struct ControlGains {
  /// Workspace stiffness K_e and damping D_e of eq. (12) (diagonal), on
  /// e = xi - xi_d with xi = (x_e, y_e, theta_e): N/m, N/m, N m/rad and
  /// N s/m, N s/m, N m s/rad. Used unchanged by the PD baseline of [18], so
  /// the comparison of controllers is fair. Default: an arm loop of about
  /// 1.6 Hz (K/M ~ 100 / 1 kg-equivalent), critically damped-ish.
  Eigen::Vector3d Ke{400.0, 400.0, 100.0};
  Eigen::Vector3d De{60.0, 60.0, 12.0};
  /// Attitude gain k of the angular-rate law d theta_ar/dt = d theta_e^d/dt +
  /// k (theta_l^d - theta_ar) (Sec. IV-C), 1/s.
  double attitude_gain = 20.0;
  /// LQR weights on (16), x = [delta_dot_tilde; delta_tilde]:
  /// Q = diag(q_velocity I, q_deflection Kbar) (so x^T Q x is twice the modal
  /// vibration energy when both are 1), R = r_thrust (1/N^2 scale).
  double lqr_q_velocity = 1.0;
  double lqr_q_deflection = 1.0;
  double lqr_r_thrust = 1e-3;
  /// Nominal end-effector pose (x_e, y_e, theta_e) about which the paper's
  /// eight-shaped offsets (0.1 sin t, 0.1 cos 0.5t, 0.2 sin 0.5t) are applied, m, m, rad.
  Eigen::Vector3d nominal_pose{0.7, 0.4, 0.0};
  /// Elbow branch of the 3-link inverse kinematics: +1 elbow up (theta_2 < 0 with
  /// the wrist to the right), -1 elbow down. For n > 3 the side the redundant arm's
  /// posture bends to (trajectory.hpp, arm_posture).
  int elbow = 1;
  /// Null-space joint damping d_N of the workspace control (12) on a redundant arm
  /// (n > 3; unused for n = 3, which has no null space), 1/s: the torque term
  /// -M_bar N d_N theta' makes the self-motion N theta' decay as exp(-d_N t) once the
  /// workspace error has converged (magmas_controllers.hpp). Default 10 1/s: a time
  /// constant of 0.1 s, faster than the arm loop of K_e, D_e (~1.6 Hz) and far below
  /// the control rate.
  double null_space_damping = 10.0;
};

}  // namespace magmas::control
