#pragma once
/// \file task_file.hpp
/// A planning task of the MAGMaS planner (ocp::PlanTask, magmas/ocp/magmas_plan.hpp) read
/// from YAML (experiments/tasks/*.yaml) through the key-path reader of yaml_reader.hpp, so
/// that every error names file, line, key, the value found and what was expected.
#include <string>

#include "magmas/model/system_config.hpp"
#include "magmas/ocp/plan_task.hpp"

namespace magmas::io {

/// Reads and checks a task file against `system` (its dimensions n, k and its limits give
/// the defaults of the bounds). Schema (SI units, radians):
///   transcription: hermite-simpson | trapezoidal        (default hermite-simpson)
///   intervals: N                                         (default 50, 1..5000)
///   horizon: {final_time: T}  or  {free: true, min: a, max: b, guess: T, time_weight: w}
///   initial: {tip: [x, y, angle]}  or  {tip: [x, y]}  or  {joint_angles: [..n..]}
///   target: {tip: [x, y]}  or  {tip: [x, y, angle]}, optional tip_deflection: w (m)
///            (x, y: the load tip, m; angle: the rigid load angle theta_bar_l, rad,
///            for both initial and target; an angle needs n >= 3 joints, [x, y] leaves it
///            free: ocp::transcribe refuses an angle for n < 3)
///   waypoints: [{time: t, tip: [x, y]}, ...]             (optional, fixed horizon only)
///   weights: {effort, thrust_deviation, vibration, smoothness}   (optional, >= 0)
///   bounds: {joint_angle: {lower: .., upper: ..}, joint_velocity: .., torque: ..,
///            thrust_max: .., thrust_min: .., min_height: h}    (scalar or one per joint/robot;
///            defaults: +-pi, 5 rad/s, the config's torque_limit or 200 N m,
///            the config's thrust limits, no height bound). thrust_max / thrust_min:
///            a scalar (every robot) or a list of k values (aerial_robots' order); a
///            list of another size is an error naming the key, the value and k; a
///            thrust_max above a robot's aerial_robots[j].thrust_max is an error; with
///            k = 0 the keys are errors (no robot to bound)
///   elbow: 1 | -1                                        (default 1)
///   solver: {hessian: exact | limited-memory, max_iterations, tolerance,
///            mu_strategy: monotone | adaptive, scaling: gradient-based | none}
/// Unknown keys are errors with a did-you-mean; every error names file, line and key.
ocp::PlanTask load_task(const std::string& path, const SystemConfig& system);
/// The same from YAML text (`source` names it in messages and in PlanTask::source).
ocp::PlanTask parse_task(const std::string& yaml, const SystemConfig& system, const std::string& source = "<string>");

}  // namespace magmas::io
