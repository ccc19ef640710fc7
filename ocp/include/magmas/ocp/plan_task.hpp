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
  /// x, y (m), rigid load angle (rad) of the RIGID load tip: the rigid IK (lever L,
  /// plan_kinematics.hpp) gives theta_0. The deflected tip is there too when the
  /// robots hold the load under (15) (k, m >= 1, w(L) = 0); with no robot (k = 0) it
  /// sags by the static deflection under gravity (static_equilibrium.hpp).
  Eigen::Vector3d initial_tip = Eigen::Vector3d::Zero();
  /// false: initial.tip gave [x, y] only (its angle is free, the IK reaches the
  /// position). An arm of n < 3 joints needs false (it cannot fix the angle).
  bool initial_tip_has_angle = true;
  std::optional<Eigen::VectorXd> initial_joint_angles;    ///< overrides initial_tip if given (dim n)
  Eigen::Vector2d target_tip = Eigen::Vector2d::Zero();   ///< final tip position, m
  /// Final rigid load angle, rad (free if absent). Needs n >= 3 joints (refused otherwise).
  std::optional<double> target_tip_angle;
  /// Final tip deflection w(L), m (free if absent). 0: the final rest has no tip
  /// deflection, as under the feedforward (15) that the paper's controllers hold after T.
  /// Well-posedness of the terminal constraints: at rest (qdot = 0, qddot = 0) the
  /// modal rows give K delta = B_delta(f) - g_delta, so given the final arm pose and
  /// thrusts the deflection is determined, and w(L) = w is ONE more equation on the
  /// 2k final thrust components. k = 1: with the thrust's direction free it fixes a
  /// curve of thrusts (the cost picks one; under (15), normal to the load, it is
  /// unique). k > 1: the equilibria with w(L) = w form a manifold (not unique: the
  /// robots can share the load in many ways), but the constraint stays a single
  /// regular row (its gradient in f_j is Phi(L) K^-1 J_f(x_j)-row != 0 for any robot
  /// off a node), so the terminal set is still a smooth, non-degenerate constraint
  /// set (LICQ holds); nothing pins the thrusts individually (that would over-determine
  /// it), and the strictly convex cost term w_f |f_j - f_j^s|^2 selects the final
  /// share, near the static feedforward. Refused (InputError naming the key): a value
  /// other than 0 on a rigid load (m = 0: w(L) = 0 identically, and 0 adds no row), and
  /// k = 0 with the final pose fixed (a target angle, or n < 3): the deflection at
  /// rest is then fixed by gravity, an over-determined row.
  std::optional<double> target_tip_deflection;
  /// bounds.min_height (m, world y): no arm joint and no checked load point
  /// (MagmasOutputs::height_points) below it at any collocation point. Absent: unchecked.
  std::optional<double> min_height;
  std::vector<TipWaypoint> waypoints;
  PlanWeights weights;
  Eigen::VectorXd joint_angle_lower, joint_angle_upper;  ///< rad, dim n
  Eigen::VectorXd joint_velocity_max;                    ///< rad/s, dim n
  Eigen::VectorXd torque_max;                            ///< N m, dim n
  /// Per aerial robot j: thrust_min(j) <= |f_j| <= thrust_max(j) (N, dim k; the system
  /// config's aerial_robots[j] limits unless the task's bounds give a scalar or a list).
  Eigen::VectorXd thrust_max;
  Eigen::VectorXd thrust_min;                            ///< N, dim k
  /// IK branch of the initial pose and the guess (+1: theta_2 <= 0): the closed-form
  /// branch for n = 3, the side the IK's start is bent to otherwise.
  int elbow = 1;
  SolverOptions solver;
  std::string source = "<task>";  ///< file name, for messages
};

}  // namespace magmas::ocp
