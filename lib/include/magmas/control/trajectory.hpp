#pragma once
/// \file trajectory.hpp
/// Reference trajectories of the paper's manipulator control (Sec. IV-A, V):
/// the end-effector pose xi = (x_e, y_e, theta_e) (m, m, rad, world frame) and
/// its first two time derivatives, the rigid-load map from a desired load-tip
/// pose to the end-effector pose, the inverse kinematics of a planar
/// 3-link arm (n = 3, non-redundant as in the paper) and, for n > 3, the posture
/// and the damped-least-squares IK (inverse_kinematics.hpp) the studies use.
#include <Eigen/Core>

#include "magmas/model/magmas_model.hpp"

namespace magmas::control {

/// xi_d(t), its rate and its acceleration.
struct PoseReference {
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();          ///< (x, y, theta): m, m, rad
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      ///< m/s, m/s, rad/s
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  ///< m/s^2, m/s^2, rad/s^2
};

/// The paper's eight-shaped end-effector trajectory (Sec. V, docs/paper-corrections.md C16):
///   xi_d(t) = nominal + (0.1 sin t, 0.1 cos 0.5t, 0.2 sin 0.5t),
/// with `amplitude` scaling all three offsets (1 = the paper's).
class EightShapedTrajectory {
 public:
  explicit EightShapedTrajectory(const Eigen::Vector3d& nominal, double amplitude = 1.0)
      : nominal_(nominal), amplitude_(amplitude) {}
  PoseReference operator()(double t) const;
  const Eigen::Vector3d& nominal() const { return nominal_; }

 private:
  Eigen::Vector3d nominal_;
  double amplitude_;
};

/// Rest-to-rest minimum-jerk interpolation between two poses over [0, T]:
/// s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = t / T (clamped to [0, 1]).
class MinimumJerkTrajectory {
 public:
  MinimumJerkTrajectory(const Eigen::Vector3d& start, const Eigen::Vector3d& goal, double duration);
  PoseReference operator()(double t) const;

 private:
  Eigen::Vector3d start_, goal_;
  double T_;
};

/// The end-effector pose that puts the tip of the load, treated as rigid
/// (w = 0, Sec. IV-A), at `tip` = (x, y, angle of the load): p_e = p_tip -
/// R(theta_tip) [L; 0], theta_e = theta_tip - clamp_angle. Derivatives map
/// through the same rigid relation.
PoseReference end_effector_from_rigid_tip(const MagmasModel& model, const PoseReference& tip);
/// The inverse: the rigid-load tip pose of an end-effector pose.
Eigen::Vector3d rigid_tip_from_end_effector(const MagmasModel& model, const Eigen::Vector3d& xi);

/// Joint angles theta (dim 3, relative, rad) of a 3-link arm reaching the
/// end-effector pose xi: wrist p_w = p_e - l_3 (cos, sin)(theta_e), then the
/// 2-link solution with elbow branch `elbow` (+1: theta_2 <= 0, -1: theta_2 >= 0).
/// Throws InputError if the arm does not have 3 links or the pose is out of
/// reach (naming the pose and the reach).
Eigen::Vector3d inverse_kinematics_3link(const MagmasModel& model, const Eigen::Vector3d& xi, int elbow = 1);

/// A posture of an n-link arm (n >= 2) toward the end-effector pose xi (rad, dim n):
/// the wrist p_w = p_e - l_n (cos, sin)(theta_e) is reached by the first n - 1 links
/// bent as a circular arc, equal relative angles theta_i = -elbow beta (i = 2..n-1),
/// theta_1 = atan2(p_w) + elbow (n - 2) beta / 2, beta in [0, 2 pi / (n - 1)) solving
/// lbar sin((n - 1) beta / 2) / sin(beta / 2) = |p_w| (lbar the mean of l_1..l_{n-1};
/// beta = 0, stretched, if |p_w| is beyond (n - 1) lbar), and theta_n = theta_e - the
/// rest. It reaches xi exactly when l_1..l_{n-1} are equal and the wrist is in reach
/// (for n = 3 it is then inverse_kinematics_3link's elbow branch); otherwise it is the
/// start the IK corrects. Smooth in xi away from the base and the stretched arm.
Eigen::VectorXd arm_posture(const MagmasModel& model, const Eigen::Vector3d& xi, int elbow = 1);

/// Joint angles (rad, dim n) reaching the end-effector pose xi with the load rigid:
/// for n = 3 inverse_kinematics_3link(xi, elbow) (closed form); for n > 3 the
/// damped-least-squares IK rigid_inverse_kinematics to the load angle
/// theta_e + clamp_angle with the posture arm_posture(xi, elbow), started from `seed`
/// (dim n, e.g. the solution at the previous reference time; empty: the posture).
/// Throws InputError for n < 3, a seed of the wrong size, or a pose the IK does not
/// reach (naming the pose and the residual).
Eigen::VectorXd arm_inverse_kinematics(const MagmasModel& model, const Eigen::Vector3d& xi, int elbow = 1,
                                       const Eigen::VectorXd& seed = {});

/// The minimum-norm joint rates theta' = J^+ xi' = J^T (J J^T)^-1 xi' of a 3 x n
/// end-effector Jacobian of full row rank (n >= 3; for n = 3 J^-1 xi').
Eigen::VectorXd minimum_norm_joint_rates(const Eigen::Ref<const Eigen::MatrixXd>& J, const Eigen::Vector3d& xi_dot);

}  // namespace magmas::control
