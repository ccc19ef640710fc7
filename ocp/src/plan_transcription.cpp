#include "magmas/ocp/plan_transcription.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "magmas/control/trajectory.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/ocp/magmas_point_function.hpp"
#include "magmas/ocp/plan_kinematics.hpp"
#include "plan_detail.hpp"

namespace magmas::ocp {

using detail::check_plan_sizes;
using detail::wrap_angle;

namespace {

std::string vec_text(const Eigen::VectorXd& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + format_number(v(i));
  return s + "]";
}

}  // namespace

Eigen::VectorXd plan_initial_joint_angles(const MagmasModel& model, const PlanTask& task) {
  const int n = model.n();
  const std::string& src = task.source;
  Eigen::VectorXd theta0;
  if (task.initial_joint_angles) {
    theta0 = *task.initial_joint_angles;
    if (theta0.size() != n)
      throw InputError("task " + src + ": key `initial.joint_angles` = " + vec_text(theta0) + " has " +
                       std::to_string(theta0.size()) + " values, expected n = " + std::to_string(n));
  } else {
    const Eigen::Vector3d& tip = task.initial_tip;
    const Eigen::VectorXd shown = task.initial_tip_has_angle ? Eigen::VectorXd(tip) : Eigen::VectorXd(tip.head<2>());
    // The first seed: for n = 3 the closed form of the task's branch itself (the
    // paper's start pose, unchanged); else a bent arm on the elbow side, then the other side.
    std::vector<Eigen::VectorXd> seeds;
    if (n == 3) {
      try {
        seeds.push_back(rigid_tip_inverse_kinematics(model, tip, task.elbow));
      } catch (const InputError&) {
      }
    }
    seeds.push_back(plan_ik_seed(model, tip, task.elbow));
    seeds.push_back(plan_ik_seed(model, tip, -task.elbow));
    control::IkResult best;
    best.residual = std::numeric_limits<double>::infinity();
    for (const Eigen::VectorXd& seed : seeds) {
      control::IkResult r = plan_tip_inverse_kinematics(model, tip, seed, task.joint_angle_lower,
                                                        task.joint_angle_upper, Eigen::VectorXd(), task.elbow);
      if (r.residual < best.residual) best = std::move(r);
      if (best.converged) break;
    }
    if (!best.converged)
      throw InputError("task " + src + ": key `initial.tip` = " + vec_text(shown) +
                       " is not reachable by the arm inside bounds.joint_angle (rigid-load inverse kinematics): " +
                       best.message);
    theta0 = best.theta;
  }
  for (int i = 0; i < n; ++i)
    theta0(i) = control::wrap_angle_into(theta0(i), theta0(i), task.joint_angle_lower(i), task.joint_angle_upper(i));
  for (int i = 0; i < n; ++i)
    if (theta0(i) < task.joint_angle_lower(i) || theta0(i) > task.joint_angle_upper(i))
      throw InputError("task " + src + ": the initial joint angle " + std::to_string(i + 1) + " = " +
                       format_number(theta0(i), 6) + " rad is outside bounds.joint_angle [" +
                       format_number(task.joint_angle_lower(i), 6) + ", " +
                       format_number(task.joint_angle_upper(i), 6) + "]");
  return theta0;
}

namespace {

/// The task's keys the system's sizes rule out (plan_task.hpp), before any computation.
void check_task_against_sizes(const MagmasModel& model, const PlanTask& task) {
  const int n = model.n(), m = model.m(), k = model.k();
  const std::string& src = task.source;
  auto size_text = [&](const Eigen::VectorXd& v, int want, const char* key) {
    if (v.size() != want)
      throw InputError("task " + src + ": key `" + key + "` has " + std::to_string(v.size()) + " values " +
                       vec_text(v) + ", expected " + std::to_string(want) + " (the system has n = " +
                       std::to_string(n) + " joints, k = " + std::to_string(k) + " aerial robots)");
  };
  size_text(task.torque_max, n, "bounds.torque");
  size_text(task.joint_angle_lower, n, "bounds.joint_angle.lower");
  size_text(task.joint_angle_upper, n, "bounds.joint_angle.upper");
  size_text(task.joint_velocity_max, n, "bounds.joint_velocity");
  size_text(task.thrust_max, k, "bounds.thrust_max");
  size_text(task.thrust_min, k, "bounds.thrust_min");
  if (!plan_controls_tip_angle(model)) {
    if (task.target_tip_angle)
      throw InputError("task " + src + ": key `target.tip`: an arm of n = " + std::to_string(n) +
                       " joint(s) cannot fix the load-tip angle (it needs n >= 3), found the angle " +
                       format_number(*task.target_tip_angle) + " rad; give the target as [x, y]");
    if (!task.initial_joint_angles && task.initial_tip_has_angle)
      throw InputError("task " + src + ": key `initial.tip`: an arm of n = " + std::to_string(n) +
                       " joint(s) cannot fix the load-tip angle (it needs n >= 3), found the angle " +
                       format_number(task.initial_tip(2)) + " rad; give the start as [x, y]");
  }
  if (task.target_tip_deflection) {
    const double w = *task.target_tip_deflection;
    if (m == 0 && w != 0.0)
      throw InputError("task " + src + ": key `target.tip_deflection` = " + format_number(w) +
                       " m: the load is rigid (load.modes = 0), its tip deflection is 0");
    const bool pose_fixed = task.target_tip_angle.has_value() || !plan_controls_tip_angle(model);
    if (m > 0 && k == 0 && pose_fixed)
      throw InputError("task " + src + ": key `target.tip_deflection` = " + format_number(w) +
                       " m: with no aerial robot the deflection at rest is the static one under gravity, "
                       "fixed by the final load angle, which target.tip already fixes; remove one of them");
  }
}

}  // namespace

CollocationGuess plan_initial_guess(const MagmasModel& model, const PlanTask& task, const Eigen::VectorXd& theta0,
                                    int points) {
  const int n = model.n(), nq = model.nq(), nx = 2 * nq, nu = n + 2 * model.k(), P = points;
  if (theta0.size() != n || P < 2)
    throw InputError("plan_initial_guess: theta0 has size " + std::to_string(theta0.size()) + " (expected n = " +
                     std::to_string(n) + ") and points = " + std::to_string(P) + " (expected >= 2)");
  // Rigid-load IK of a minimum-jerk tip path (plan_tip_inverse_kinematics, seeded by
  // the previous point, posture: the start pose), joint rates by the least-squares
  // pseudo-inverse of the rigid tip Jacobian (rows x, y, and the angle when n >= 3),
  // the static equilibrium (deflection, feedforward) at every point.
  CollocationGuess g;
  g.states = Eigen::MatrixXd::Zero(nx, P);
  g.controls = Eigen::MatrixXd::Zero(nu, P);
  g.final_time = task.grid.final_time;
  // The rigid path starts from the rigid tip of the initial arm pose.
  const Eigen::Vector3d rigid0 = control::rigid_task_point(model, theta0, model.load_length());
  const Eigen::Vector3d tip1(task.target_tip(0), task.target_tip(1),
                             task.target_tip_angle ? *task.target_tip_angle : rigid0(2));
  const control::MinimumJerkTrajectory path(rigid0, tip1, task.grid.final_time);
  const int rows = plan_controls_tip_angle(model) ? 3 : 2;
  Eigen::VectorXd theta_prev = theta0;
  for (int p = 0; p < P; ++p) {
    const double t = task.grid.final_time * p / (P - 1);
    const control::PoseReference ref = path(t);
    // An unreachable intermediate pose (the straight tip path leaves the workspace)
    // gives the closest pose inside the bounds: the solver finds the way.
    const Eigen::VectorXd theta =
        p == 0 ? theta0
               : plan_tip_inverse_kinematics(model, ref.pose, theta_prev, task.joint_angle_lower,
                                             task.joint_angle_upper, theta0, task.elbow)
                     .theta;
    const Eigen::MatrixXd J = rigid_tip_jacobian(model, theta).topRows(rows);
    const Eigen::VectorXd thetadot = J.completeOrthogonalDecomposition().solve(ref.velocity.head(rows));
    theta_prev = theta;
    const StaticEquilibrium eq = static_equilibrium(model, theta);
    g.states.col(p).head(nq) = eq.q;
    g.states.col(p).segment(nq, n) = thetadot;
    g.controls.col(p) = eq.u;
  }
  g.states.col(0).tail(nq).setZero();  // rest to rest
  g.states.col(P - 1).tail(nq).setZero();
  return g;
}

TranscribedTask transcribe(const MagmasModel& model, const PlanTask& task) {
  const int n = model.n(), m = model.m(), k = model.k(), nq = n + m, nx = 2 * nq, nu = n + 2 * k;
  const std::string& src = task.source;
  check_plan_sizes(model, "task " + src);
  check_task_against_sizes(model, task);

  // Geometric reach: no load-tip point is farther from the base than the arm plus the load.
  const double reach = model.link_length().sum() + model.load_length();
  auto check_reach = [&](const Eigen::Vector2d& p, const char* key) {
    if (p.norm() > reach)
      throw InputError("task " + src + ": key `" + key + "` = [" + format_number(p(0)) + ", " +
                       format_number(p(1)) + "] m is out of reach: it is " + format_number(p.norm(), 4) +
                       " m from the arm base, the arm and the load reach at most " + format_number(reach, 4) + " m");
  };
  check_reach(task.target_tip, "target.tip");
  for (const TipWaypoint& wp : task.waypoints) check_reach(wp.position, "waypoints.tip");

  TranscribedTask tt;
  const Eigen::VectorXd theta0 = plan_initial_joint_angles(model, task);
  tt.initial = static_equilibrium(model, theta0);
  // Each robot's hold thrust (its static feedforward) inside its own bounds.
  for (int j = 0; j < k; ++j) {
    const double hold = tt.initial.u.segment(n + 2 * j, 2).norm();
    if (hold > task.thrust_max(j))
      throw InputError("task " + src + ": key `bounds.thrust_max`: aerial robot " + std::to_string(j + 1) +
                       " needs " + format_number(hold, 5) + " N to hold the load at rest in the initial pose "
                       "(static equilibrium, static_equilibrium.hpp), but thrust_max = " +
                       format_number(task.thrust_max(j), 5) + " N: the thrust cannot hold the load");
    if (hold < task.thrust_min(j))
      throw InputError("task " + src + ": key `bounds.thrust_min`: aerial robot " + std::to_string(j + 1) +
                       " holds the initial pose at rest with " + format_number(hold, 5) + " N (static "
                       "equilibrium, static_equilibrium.hpp), below thrust_min = " +
                       format_number(task.thrust_min(j), 5) + " N");
  }
  for (int i = 0; i < n; ++i)
    if (std::abs(tt.initial.u(i)) > task.torque_max(i))
      throw InputError("task " + src + ": key `bounds.torque`: joint " + std::to_string(i + 1) + " needs " +
                       format_number(std::abs(tt.initial.u(i)), 5) + " N m to hold the initial pose, but the "
                       "bound is " + format_number(task.torque_max(i), 5) + " N m");
  const std::vector<HeightPoint> hpts = height_points(model);
  if (task.min_height) {
    if (task.target_tip(1) < *task.min_height)
      throw InputError("task " + src + ": key `target.tip`: y = " + format_number(task.target_tip(1)) +
                       " m is below bounds.min_height = " + format_number(*task.min_height) + " m");
    for (const TipWaypoint& wp : task.waypoints)
      if (wp.position(1) < *task.min_height)
        throw InputError("task " + src + ": key `waypoints.tip`: y = " + format_number(wp.position(1)) +
                         " m is below bounds.min_height = " + format_number(*task.min_height) + " m");
  }
  const Eigen::VectorXd fs = tt.initial.u.tail(2 * k);
  tt.point_function = make_magmas_point_function(model, task.weights, task.torque_max, task.thrust_max, fs);
  const MagmasOutputs out(model);
  if (task.min_height) {  // the start pose itself (its equilibrium deflection included)
    Eigen::VectorXd z0(out.nx + nu), F0(out.size());
    z0 << tt.initial.q, Eigen::VectorXd::Zero(nq), tt.initial.u;
    tt.point_function->eval(z0.data(), F0.data());
    for (int c = 0; c < out.heights; ++c)
      if (F0(out.height0 + c) < *task.min_height)
        throw InputError("task " + src + ": the start pose has the " + hpts[c].name + " at y = " +
                         format_number(F0(out.height0 + c), 4) + " m, below bounds.min_height = " +
                         format_number(*task.min_height) + " m");
  }

  CollocationProblem& pb = tt.problem;
  pb.transcription = task.grid.transcription;
  pb.intervals = task.grid.intervals;
  pb.final_time = task.grid.final_time;
  pb.free_final_time = task.grid.free_final_time;
  pb.final_time_min = task.grid.final_time_min;
  pb.final_time_max = task.grid.final_time_max;
  pb.time_weight = task.grid.time_weight;
  const double inf = std::numeric_limits<double>::infinity();
  pb.x_lower = Eigen::VectorXd::Constant(nx, -inf);
  pb.x_upper = Eigen::VectorXd::Constant(nx, inf);
  pb.x_lower.head(n) = task.joint_angle_lower;
  pb.x_upper.head(n) = task.joint_angle_upper;
  pb.x_lower.segment(nq, n) = -task.joint_velocity_max;
  pb.x_upper.segment(nq, n) = task.joint_velocity_max;
  pb.u_lower = Eigen::VectorXd::Constant(nu, -inf);
  pb.u_upper = Eigen::VectorXd::Constant(nu, inf);
  pb.u_lower.head(n) = -task.torque_max;
  pb.u_upper.head(n) = task.torque_max;
  for (int j = 0; j < k; ++j) {  // the box implied by the disc, helps the interior point
    pb.u_lower.segment(n + 2 * j, 2).setConstant(-task.thrust_max(j));
    pb.u_upper.segment(n + 2 * j, 2).setConstant(task.thrust_max(j));
  }
  pb.x_initial.resize(nx);
  pb.x_initial << tt.initial.q, Eigen::VectorXd::Zero(nq);
  pb.x_final = Eigen::VectorXd::Constant(nx, std::numeric_limits<double>::quiet_NaN());
  pb.x_final.tail(nq).setZero();  // at rest, zero modal velocities
  pb.smoothness.resize(nu);
  for (int i = 0; i < n; ++i) pb.smoothness(i) = task.weights.smoothness / (task.torque_max(i) * task.torque_max(i));
  for (int j = 0; j < k; ++j)
    pb.smoothness.segment(n + 2 * j, 2).setConstant(task.weights.smoothness / (task.thrust_max(j) * task.thrust_max(j)));

  // Names for diagnoses (ConstraintViolation).
  for (int i = 0; i < n; ++i) pb.state_names.push_back("theta_" + std::to_string(i + 1));
  for (int i = 0; i < m; ++i) pb.state_names.push_back("delta_" + std::to_string(i + 1));
  for (int i = 0; i < n; ++i) pb.state_names.push_back("thetadot_" + std::to_string(i + 1));
  for (int i = 0; i < m; ++i) pb.state_names.push_back("deltadot_" + std::to_string(i + 1));
  for (int i = 0; i < n; ++i) pb.control_names.push_back("tau_" + std::to_string(i + 1));
  for (int j = 0; j < k; ++j) {
    pb.control_names.push_back("fx_" + std::to_string(j + 1));
    pb.control_names.push_back("fy_" + std::to_string(j + 1));
  }

  const int P = pb.points(), last = P - 1;
  auto equal = [&](int point, int output, double v, std::string name) {
    pb.point_constraints.push_back({point, output, v, v, std::move(name), 1.0});
  };
  // u_0 at the static feedforward: the system was holding still before t = 0
  // (a fixed variable, which Ipopt removes; no constraint row).
  pb.u_initial = tt.initial.u;
  // Final rest with zero residual vibration: qddot(x_N, u_N) = 0.
  for (int r = 0; r < nq; ++r)
    equal(last, nq + r, 0.0, "terminal rest condition qddot_" + std::to_string(r + 1) + " (" +
                                 pb.state_names[nq + r] + " rate)");
  equal(last, out.tip_x, task.target_tip(0), "target tip x");
  equal(last, out.tip_y, task.target_tip(1), "target tip y");
  int angle_row = -1;  // its value is set modulo 2 pi once the guess is known
  if (task.target_tip_angle) {
    angle_row = static_cast<int>(pb.point_constraints.size());
    equal(last, out.load_angle, *task.target_tip_angle, "target load angle");
  }
  // A rigid load's w(L) is identically 0 (check_task_against_sizes refused another value):
  // no constraint row, which would be a row of zeros.
  if (task.target_tip_deflection && m > 0)
    equal(last, out.tip_deflection, *task.target_tip_deflection, "target tip deflection");
  for (size_t i = 0; i < task.waypoints.size(); ++i) {
    const TipWaypoint& wp = task.waypoints[i];
    const int p = static_cast<int>(std::lround(wp.time / task.grid.final_time * (P - 1)));
    equal(p, out.tip_x, wp.position(0), "waypoint " + std::to_string(i + 1) + " tip x");
    equal(p, out.tip_y, wp.position(1), "waypoint " + std::to_string(i + 1) + " tip y");
  }
  for (int p = 0; p < P; ++p)
    for (int j = 0; j < k; ++j)
      pb.point_constraints.push_back({p, out.thrust_sq0 + j, task.thrust_min(j) * task.thrust_min(j),
                                      task.thrust_max(j) * task.thrust_max(j),
                                      "thrust bound of robot " + std::to_string(j + 1), 2.0 * task.thrust_max(j)});
  if (task.min_height) {
    for (int p = 1; p < P; ++p)  // point 0 is the fixed start pose, checked above
      for (int c = 0; c < out.heights; ++c)
        pb.point_constraints.push_back(
            {p, out.height0 + c, *task.min_height, inf, "min height of the " + hpts[c].name, 1.0});
  }

  tt.guess = plan_initial_guess(model, task, theta0, P);
  const CollocationGuess& g = tt.guess;
  // The target load angle counts modulo 2 pi: the sum of the joint angles is
  // unbounded, and the joint bounds (with the wrapping above) decide which turn
  // is reachable. The representative nearest the guess's final pose (the wrapped
  // inverse kinematics of the target itself when it is reachable).
  if (angle_row >= 0) {
    const double a_guess = g.states.col(P - 1).head(n).sum() + model.clamp_angle();
    const double a = a_guess + wrap_angle(*task.target_tip_angle - a_guess);
    pb.point_constraints[angle_row].lower = pb.point_constraints[angle_row].upper = a;
  }
  return tt;
}

}  // namespace magmas::ocp
