#pragma once
/// \file mpc_tracking_problem.hpp
/// The receding-horizon tracking problem of the nonlinear MPCs (nonlinear_mpc.hpp,
/// solved by Ipopt; rti_mpc.hpp, by real-time iterations): one definition, so that
/// both solve the same NLP (a real-time iteration iterated to convergence reaches the
/// Ipopt solution, tests/ocp/test_rti_mpc.cpp).
///
/// From the state x0 = (q, qdot) at the tick t:
///     min  int_0^Th |x - x_ref|^2_Wx + |u - u_ref|^2_Wu dt + |x(Th) - x_ref(Th)|^2_Wf
///     s.t. xdot = f(x, u) (collocated), x(0) = x0,
///          thrust_min_j^2 <= |f_j|^2 <= thrust_max_j^2 at every point,
///          |tau_i| <= torque_limit_i (if the config has torque limits),
/// x = (theta, delta, thetadot, deltadot), u = (tau, f_1, ..., f_k), f_j the 2-D thrust
/// force (magmas_plan.hpp). Reference: the end-effector reference xi_d(t) of the
/// paper's controllers, theta_ref = control::arm_inverse_kinematics(xi_d) (n = 3: the
/// closed form; n > 3: the DLS IK toward control::arm_posture, seeded by the previous
/// reference solution), thetadot_ref = J_xi^-1 xi_d' (n > 3: the minimum-norm
/// J^+ xi_d'), and at each reference pose the static equilibrium of the feedforward
/// (15): x_ref = (theta_ref, delta_e, thetadot_ref, 0), u_ref = (tau_e, f_e).
/// Weights (NmpcWeights): on delta - delta_e and deltadot the LQR's (19) (q_d Kbar and
/// q_v, control.lqr) times vibration_scale, on the thrust deviation f - f_e its r; the
/// joint weights are the MPC's own. Sizes: n >= 3, m >= 1, k >= 1.
#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>

#include "magmas/control/magmas_controllers.hpp"
#include "magmas/control/trajectory.hpp"
#include "magmas/core/error.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/ocp/collocation_problem.hpp"
#include "magmas/ocp/point_function.hpp"

namespace magmas::ocp {

/// Diagonal weights of the tracking cost (SI units; per second of the integral).
struct NmpcWeights {
  double joint_angle = 1e4;     ///< on (theta - theta_ref)^2, 1/rad^2
  double joint_rate = 10.0;     ///< on (thetadot - thetadot_ref)^2, s^2/rad^2
  double torque = 1e-4;         ///< on (tau - tau_e)^2, 1/(N m)^2
  /// Multiplies the LQR's weights on delta - delta_e and deltadot (1: those of (19)).
  /// Default 10: measured on the pulse of the paper's scenario 2 at 50 Hz, the post-pulse RMS
  /// tip deflection falls from 12.3 mm (1) to 7.1 mm (10) at the same solve time.
  double vibration_scale = 10.0;
  /// The terminal weight is terminal_factor x the running state weights (s).
  double terminal_factor = 1.0;
  /// Empty when every weight is finite and >= 0, else the message naming it (prefixed by `who`).
  [[nodiscard]] ValidationError validate(const std::string& who) const;
};

/// The timing both nonlinear MPCs share, checked once: rate > 0 Hz, control_rate >= rate,
/// horizon > 0 s, intervals in 2..500, delay_ticks 0 or 1. Empty when they hold, else the
/// message "<who>: <field> = <value>, expected ...".
[[nodiscard]] ValidationError validate_receding_horizon(const std::string& who, double rate, double control_rate,
                                                        double horizon, int intervals, int delay_ticks);

class MpcTrackingProblem {
 public:
  using Reference = std::function<control::PoseReference(double)>;
  /// Keeps a reference to `model`. `who` prefixes the messages ("nmpc", "rti"). Throws
  /// InputError on a system outside n >= 3, m >= 1, k >= 1, no reference, or a bad grid.
  MpcTrackingProblem(const MagmasModel& model, const control::ControlGains& gains, Reference reference,
                     const NmpcWeights& weights, Transcription transcription, int intervals, double horizon,
                     int elbow, std::string who);

  /// The collocation problem (x_initial and the references are set per tick).
  CollocationProblem& problem() { return problem_; }
  const CollocationProblem& problem() const { return problem_; }
  /// The MAGMaS point function of the problem (no running cost of its own).
  const PointFunction& point_function() const { return *fn_; }
  /// The reference state and control at time t (x dim 2(n+m), u dim n+2k).
  void reference_at(double t, Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> u) const;
  /// Fill the problem's references at the points of the horizon starting at t, and x_initial
  /// from `state`. Throws NumericalError naming the time if the reference or the state is not finite.
  void set_tick(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qdot);
  /// The two halves of set_tick: the references only (a real-time iteration's preparation,
  /// before the measurement), and x_initial only.
  void set_references(double t);
  void set_initial_state(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qdot);

  const MagmasModel& model() const { return model_; }
  const Eigen::VectorXd& thrust_min() const { return thrust_min_; }  ///< N per robot
  const Eigen::VectorXd& thrust_max() const { return thrust_max_; }  ///< N per robot
  bool torque_limited() const { return torque_limited_; }
  const Eigen::VectorXd& torque_limit() const { return torque_scale_; }  ///< N m per joint (200 when unlimited)
  const std::string& who() const { return who_; }

 private:
  const MagmasModel& model_;
  Reference reference_;
  int elbow_;
  std::string who_;
  std::unique_ptr<PointFunction> fn_;
  CollocationProblem problem_;
  Eigen::VectorXd thrust_min_, thrust_max_, torque_scale_;
  bool torque_limited_ = false;
  mutable MagmasData<double> ref_data_;  ///< workspace of reference_at (kinematics of J_xi)
  mutable Eigen::MatrixXd ref_J_;        ///< 3 x n
  mutable Eigen::VectorXd ref_theta_;    ///< the last reference joint angles (the IK's seed, n > 3); empty at first
};

}  // namespace magmas::ocp
