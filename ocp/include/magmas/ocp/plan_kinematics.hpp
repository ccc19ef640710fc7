#pragma once
/// \file plan_kinematics.hpp
/// Kinematics of the planner: the rigid-load inverse kinematics of the start
/// pose and of the guess's path, the rigid tip Jacobian of the guess's joint
/// rates, and the points whose heights bounds.min_height checks.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "magmas/control/inverse_kinematics.hpp"
#include "magmas/model/magmas_model.hpp"

namespace magmas::ocp {

/// Rigid-load inverse kinematics of a 3-link arm: tip pose (x, y (m), load angle (rad))
/// -> theta (rad, dim 3). Throws InputError naming the pose if it is out of reach, or if n != 3.
Eigen::Vector3d rigid_tip_inverse_kinematics(const MagmasModel& model, const Eigen::Vector3d& tip_pose,
                                             int elbow = 1);

/// Whether the planner's rigid IK and guess fix the load angle: an arm of n >= 3
/// joints can; one of n < 3 reaches a tip position only (the angle follows).
inline bool plan_controls_tip_angle(const MagmasModel& model) { return model.n() >= 3; }

/// The planner's rigid-load IK of a load-tip pose `tip` = (x, y (m), theta_bar_l (rad);
/// the angle ignored when n < 3) for any n >= 1: control::rigid_inverse_kinematics with
/// lever = L (the load tip), the joint bounds [lower, upper] (rad, dim n; the angles
/// wrapped into them), angle_weight 1 m/rad (0 when n < 3: position only) and, for a
/// redundant arm, the posture term toward `posture` (rad, dim n; empty: `seed`).
/// Start: `seed` (rad, dim n, e.g. the previous path point); for n = 3, the closed-form
/// inverse_kinematics_3link of branch `elbow` (wrapped into the bounds nearest `seed`)
/// when the pose is in its reach, so the paper's 3-link plans keep their guess.
/// An unreachable pose is not an error here (IkResult::converged = false, message).
control::IkResult plan_tip_inverse_kinematics(const MagmasModel& model, const Eigen::Vector3d& tip,
                                              const Eigen::VectorXd& seed, const Eigen::VectorXd& lower,
                                              const Eigen::VectorXd& upper, const Eigen::VectorXd& posture,
                                              int elbow);

/// A start for plan_tip_inverse_kinematics of a pose with no previous path point
/// (rad, dim n): joints 2..n bent equally on the `elbow` side (theta_2 <= 0 for
/// elbow = +1, at least 0.6 rad in all) so the arm's chord is as long as the distance
/// to the end effector of the pose (n >= 3; to the tip itself for n < 3), joint 1
/// turned so the chord points at it.
Eigen::VectorXd plan_ik_seed(const MagmasModel& model, const Eigen::Vector3d& tip, int elbow);

/// Jacobian (3 x n) of the rigid load tip (x, y (m), theta_bar_l (rad)) in the joint
/// angles at arm pose theta (dim n): the end-effector Jacobian moved by the lever L.
Eigen::MatrixXd rigid_tip_jacobian(const MagmasModel& model, const Eigen::VectorXd& theta);

/// The points whose height y the outputs height0 .. height0 + heights - 1 give, in
/// that order: arm joint i (the far end of link i, i = 1..n: elbow, wrist, end
/// effector / clamp), then load points at distance x (m) from the clamp along the
/// load (deflected: p_e + R (x, w(x))). `name` is for messages ("elbow", "load tip").
struct HeightPoint {
  std::string name;
  int joint = -1;    ///< arm joint index 1..n, or -1 for a load point
  double x = 0.0;    ///< load point, m from the clamp
};
std::vector<HeightPoint> height_points(const MagmasModel& model);

}  // namespace magmas::ocp
