#pragma once
/// \file plan_transcription.hpp
/// Transcription of a planning task into a collocation problem: bounds, the
/// MAGMaS point function, the boundary conditions and the initial guess
/// (the decisions listed in magmas_plan.hpp).
#include <memory>

#include "magmas/model/magmas_model.hpp"
#include "magmas/ocp/collocation.hpp"
#include "magmas/ocp/plan_task.hpp"
#include "magmas/ocp/point_function.hpp"
#include "magmas/ocp/static_equilibrium.hpp"

namespace magmas::ocp {

/// A transcribed task: the problem, the point function and the initial guess.
struct TranscribedTask {
  CollocationProblem problem;
  std::unique_ptr<PointFunction> point_function;
  CollocationGuess guess;
  StaticEquilibrium initial;
};
/// Throws InputError (naming the task file and key) on a task the system cannot
/// do before any solve: an unreachable initial pose (initial.tip and the IK's
/// message) or target out of reach, bounds of the wrong size (key, values,
/// expected size), an initial hold thrust above a robot's thrust_max, a start pose
/// or target below bounds.min_height, a tip angle (initial.tip, target.tip) for an
/// arm of n < 3 joints, a target.tip_deflection the system cannot take
/// (plan_task.hpp), sizes outside n >= 1, m <= 10, k <= 4.
TranscribedTask transcribe(const MagmasModel& model, const PlanTask& task);

/// theta_0 of a task (rad, dim n): initial.joint_angles, or the rigid IK of
/// initial.tip (plan_tip_inverse_kinematics: for n = 3 the closed form of the task's
/// elbow branch, else damped least squares from plan_ik_seed on both sides), wrapped
/// into bounds.joint_angle. Throws InputError naming initial.tip if unreachable.
Eigen::VectorXd plan_initial_joint_angles(const MagmasModel& model, const PlanTask& task);

/// The initial guess of transcribe on `points` collocation points (magmas_plan.hpp):
/// from theta0 (rad, dim n) along the minimum-jerk rigid tip path to the target over
/// task.grid.final_time, states (q, qdot) (dim 2(n+m) x points) and controls
/// (dim n + 2k x points) at the static equilibrium of each IK pose, at rest at both ends.
CollocationGuess plan_initial_guess(const MagmasModel& model, const PlanTask& task, const Eigen::VectorXd& theta0,
                                    int points);

}  // namespace magmas::ocp
