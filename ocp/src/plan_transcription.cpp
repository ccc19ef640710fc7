#include "magmas/ocp/plan_transcription.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include "magmas/control/magmas_controllers.hpp"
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
using detail::wrap_into;

TranscribedTask transcribe(const MagmasModel& model, const PlanTask& task) {
  const int n = model.n(), m = model.m(), k = model.k(), nq = n + m, nx = 2 * nq, nu = n + 2 * k;
  const std::string& src = task.source;
  check_plan_sizes(model, "task " + src);
  if (task.torque_max.size() != n || task.joint_angle_lower.size() != n || task.joint_angle_upper.size() != n ||
      task.joint_velocity_max.size() != n || task.thrust_max.size() != k || task.thrust_min.size() != k)
    throw InputError("task " + src + ": bounds do not match the system (n = " + std::to_string(n) +
                     " joints, k = " + std::to_string(k) + " aerial robots)");
  if (n != 3)
    throw InputError("task " + src + ": planning needs the paper's 3-link arm (rigid inverse kinematics of the "
                     "guess); the system has n = " + std::to_string(n));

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
  Eigen::VectorXd theta0;
  if (task.initial_joint_angles) {
    theta0 = *task.initial_joint_angles;
  } else {
    try {
      theta0 = rigid_tip_inverse_kinematics(model, task.initial_tip, task.elbow);
    } catch (const InputError& e) {
      throw InputError("task " + src + ": key `initial.tip`: " + e.what());
    }
  }
  for (int i = 0; i < n; ++i)
    theta0(i) = wrap_into(theta0(i), theta0(i), task.joint_angle_lower(i), task.joint_angle_upper(i));
  for (int i = 0; i < n; ++i)
    if (theta0(i) < task.joint_angle_lower(i) || theta0(i) > task.joint_angle_upper(i))
      throw InputError("task " + src + ": the initial joint angle " + std::to_string(i + 1) + " = " +
                       format_number(theta0(i), 6) + " rad is outside bounds.joint_angle [" +
                       format_number(task.joint_angle_lower(i), 6) + ", " +
                       format_number(task.joint_angle_upper(i), 6) + "]");
  tt.initial = static_equilibrium(model, theta0);
  for (int j = 0; j < k; ++j) {
    const double hold = tt.initial.u.segment(n + 2 * j, 2).norm();
    if (hold > task.thrust_max(j))
      throw InputError("task " + src + ": key `bounds.thrust_max`: aerial robot " + std::to_string(j + 1) +
                       " needs " + format_number(hold, 5) + " N to hold the load at rest in the initial pose "
                       "(static equilibrium, eq. (15)), but thrust_max = " + format_number(task.thrust_max(j), 5) +
                       " N: the thrust cannot hold the load");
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
  if (task.target_tip_deflection) equal(last, out.tip_deflection, *task.target_tip_deflection, "target tip deflection");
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

  // Initial guess: rigid-load IK of a minimum-jerk tip path, joint rates
  // J_xi^-1 xi_dot, static-equilibrium deflection and feedforward at every point.
  CollocationGuess& g = tt.guess;
  g.states = Eigen::MatrixXd::Zero(nx, P);
  g.controls = Eigen::MatrixXd::Zero(nu, P);
  g.final_time = task.grid.final_time;
  MagmasData<double> d(model);
  // The rigid path starts from the rigid tip of the initial arm pose (the
  // static deflection is zero at the tip, eq. (15), so both agree in position).
  const Eigen::Vector3d rigid0 = control::rigid_tip_from_end_effector(
      model, end_effector_pose(model, d, ConstVectorRef<double>(tt.initial.q)));
  const Eigen::Vector3d tip1(task.target_tip(0), task.target_tip(1),
                             task.target_tip_angle ? *task.target_tip_angle : rigid0(2));
  const control::MinimumJerkTrajectory path(rigid0, tip1, task.grid.final_time);
  Eigen::VectorXd theta_prev = theta0;
  Eigen::Matrix3d J;
  Eigen::MatrixXd Jx(3, n);
  for (int p = 0; p < P; ++p) {
    const double t = task.grid.final_time * p / (P - 1);
    const control::PoseReference ee = control::end_effector_from_rigid_tip(model, path(t));
    Eigen::VectorXd theta = theta_prev, thetadot = Eigen::VectorXd::Zero(n);
    try {
      theta = control::inverse_kinematics_3link(model, ee.pose, task.elbow);
      // Continuous along the path, and inside the joint bounds where a whole turn allows.
      for (int i = 0; i < n; ++i)
        theta(i) = wrap_into(theta(i), theta_prev(i), task.joint_angle_lower(i), task.joint_angle_upper(i));
      Eigen::VectorXd qq = tt.initial.q;
      qq.head(n) = theta;
      end_effector_jacobian(model, d, ConstVectorRef<double>(qq), Jx);
      J = Jx;
      const Eigen::FullPivLU<Eigen::Matrix3d> lu(J);
      if (lu.isInvertible()) thetadot = lu.solve(ee.velocity);
    } catch (const InputError&) {
      // An unreachable intermediate rigid pose (the straight tip path leaves the
      // workspace): hold the last reachable pose and let the solver find the way.
    }
    theta_prev = theta;
    const StaticEquilibrium eq = static_equilibrium(model, theta);
    g.states.col(p).head(nq) = eq.q;
    g.states.col(p).segment(nq, n) = thetadot;
    g.controls.col(p) = eq.u;
  }
  g.states.col(0).head(nq) = tt.initial.q;
  g.states.col(0).tail(nq).setZero();
  g.states.col(P - 1).tail(nq).setZero();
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
