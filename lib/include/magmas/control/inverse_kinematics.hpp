#pragma once
/// \file inverse_kinematics.hpp
/// Inverse kinematics of a planar n-link arm carrying the load as RIGID (w = 0,
/// paper Sec. IV-A) by damped least squares, for any n >= 1.
///
/// Task point: the point at distance `lever` (m) from the clamp along the rigid
/// load's axis (lever = 0: the end effector; lever = L: the load tip), and the
/// load angle theta_l = sum(theta) + clamp_angle (rad). For a target
///     y* = (x, y, theta_l)           (angle_weight > 0), or (x, y)   (angle_weight = 0)
/// the task is solved by Levenberg-Marquardt on the weighted error
/// e = W (y* - y(theta)), W = diag(1, 1, angle_weight m/rad):
///     dtheta = J^T (J J^T + mu^2 I)^-1 e,
/// mu adapted (halved after a step that lowers |e|, x4 and the step rejected
/// otherwise), theta clamped into [lower, upper] after every step. Then, for a
/// redundant arm (n > 3, or n > 2 with no angle), the posture: projected steps
/// dtheta = N g (posture - theta), N = I - J^+ J the task's null-space projector,
/// each followed by a re-projection onto the task; a step is kept when the
/// re-projection converges and |theta - posture| drops (g doubles, up to 1),
/// else g halves. This converges to a pose reaching the target nearest the
/// posture locally (the first-order condition N^T (theta - posture) = 0, tested).
/// For n < 3 with the angle requested (or n = 1) the target is in general not
/// reachable exactly: the result is the weighted least-squares pose and
/// converged = false unless the residual is below tolerance.
///
/// Angles: the start is moved by whole turns into [lower, upper] where a turn
/// allows (the wrapped representative nearest the start). Deterministic; no
/// allocation-free promise (it is for guesses and set-up, not a control loop).
#include <Eigen/Core>
#include <string>

#include "magmas/model/magmas_model.hpp"

namespace magmas::control {

struct IkOptions {
  double lever = 0.0;           ///< m along the rigid load from the clamp (0: end effector, L: load tip)
  double angle_weight = 1.0;    ///< m/rad weight of the load-angle error; 0: position only
  Eigen::VectorXd lower, upper; ///< joint bounds, rad, dim n (empty: unbounded; entries may be +-inf)
  Eigen::VectorXd posture;      ///< preferred joint angles, rad, dim n (empty: the start)
  double posture_gain = 0.1;    ///< g, first fraction of the posture error stepped (null space only)
  double damping = 1e-3;        ///< initial mu, m
  int max_iterations = 300;
  double tolerance = 1e-10;     ///< on |e| (m), the weighted task error
};

struct IkResult {
  Eigen::VectorXd theta;   ///< rad, dim n (inside the bounds)
  double residual = 0.0;   ///< |e| at theta, m (weighted as above)
  int iterations = 0;
  bool converged = false;  ///< residual <= tolerance
  std::string message;     ///< empty if converged, else why not (unreachable, bound active, ...)
};

/// The rigid task point y(theta) = (x, y, theta_l) (m, m, rad) of `opt.lever`.
Eigen::Vector3d rigid_task_point(const MagmasModel& model, const Eigen::VectorXd& theta, double lever);

/// Damped-least-squares IK from `start` (rad, dim n) to `target` = (x, y, theta_l)
/// (theta_l ignored when angle_weight = 0). Throws InputError on wrong sizes or
/// non-finite input; an unreachable target is not an error (converged = false).
IkResult rigid_inverse_kinematics(const MagmasModel& model, const Eigen::Vector3d& target,
                                  const Eigen::VectorXd& start, const IkOptions& opt = {});

/// The whole-turn representative of angle a nearest `ref`, moved into [lo, hi]
/// by whole turns if one fits there (rad); otherwise the one nearest ref.
double wrap_angle_into(double a, double ref, double lo, double hi);

}  // namespace magmas::control
