#pragma once
/// \file plan_task.hpp
/// A planning task of the MAGMaS (magmas_plan.hpp): horizon, start and target
/// poses, waypoints, cost weights (PlanWeights), bounds and the solver options.
/// SI units, radians. The task file schema: magmas/io/task_file.hpp.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "magmas/ocp/collocation.hpp"

namespace magmas::ocp {

struct PlanWeights {
  double effort = 1.0;            ///< w_e on (tau / tau_max)^2 (1/s of cost)
  double thrust_deviation = 1.0;  ///< w_f on |f - f^s|^2 / thrust_max^2
  double vibration = 10.0;        ///< w_v on the modal kinetic energy (1/(J s))
  double smoothness = 1e-3;       ///< s on (du / u_max)^2 / dt0 for every control
};

struct TipWaypoint {
  double time = 0.0;                                  ///< s, in (0, T)
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  ///< m, world
};

/// A planning task (experiments/tasks/*.yaml). See parse_task for the schema.
struct PlanTask {
  static CollocationGrid task_grid() {
    CollocationGrid g;
    g.final_time = 3.0;
    return g;
  }
  /// Transcription, N and horizon (the collocation's own defaults, except a task's
  /// default horizon T = 3 s; T is the guess of a free T).
  CollocationGrid grid = task_grid();
  Eigen::Vector3d initial_tip = Eigen::Vector3d::Zero();  ///< x, y (m), angle (rad): rigid IK gives theta_0
  std::optional<Eigen::VectorXd> initial_joint_angles;    ///< overrides initial_tip if given (dim n)
  Eigen::Vector2d target_tip = Eigen::Vector2d::Zero();   ///< final tip position, m
  std::optional<double> target_tip_angle;                 ///< final tip angle, rad (free if absent)
  /// Final tip deflection w(L), m (free if absent). 0: the final rest is the
  /// equilibrium of the feedforward (15) (k = 1: the thrust normal to the load
  /// that zeroes w(L) is unique), the one the paper's controllers hold after T.
  std::optional<double> target_tip_deflection;
  /// bounds.min_height (m, world y): no arm joint and no checked load point
  /// (MagmasOutputs::height_points) below it at any collocation point. Absent: unchecked.
  std::optional<double> min_height;
  std::vector<TipWaypoint> waypoints;
  PlanWeights weights;
  Eigen::VectorXd joint_angle_lower, joint_angle_upper;  ///< rad, dim n
  Eigen::VectorXd joint_velocity_max;                    ///< rad/s, dim n
  Eigen::VectorXd torque_max;                            ///< N m, dim n
  Eigen::VectorXd thrust_max;                            ///< N, dim k (from the system config unless given)
  Eigen::VectorXd thrust_min;                            ///< N, dim k
  int elbow = 1;            ///< IK branch of the initial pose and the guess (+1: theta_2 <= 0)
  SolverOptions solver;
  std::string source = "<task>";  ///< file name, for messages
};

}  // namespace magmas::ocp
