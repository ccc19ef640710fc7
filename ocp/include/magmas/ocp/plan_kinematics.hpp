#pragma once
/// \file plan_kinematics.hpp
/// Kinematics of the planner: the rigid-load inverse kinematics of the start
/// and target poses, and the points whose heights bounds.min_height checks.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "magmas/model/magmas_model.hpp"

namespace magmas::ocp {

/// Rigid-load inverse kinematics of a 3-link arm: tip pose (x, y (m), load angle (rad))
/// -> theta (rad, dim 3). Throws InputError naming the pose if it is out of reach, or if n != 3.
Eigen::Vector3d rigid_tip_inverse_kinematics(const MagmasModel& model, const Eigen::Vector3d& tip_pose,
                                             int elbow = 1);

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
