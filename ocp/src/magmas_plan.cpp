// MAGMaS planning (magmas_plan.hpp): point function, static equilibrium, rigid IK,
// transcription, simulator replay. The task file reader is in plan_task.cpp.
#include "magmas/ocp/magmas_plan.hpp"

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

namespace magmas::ocp {

namespace {

/// Per-scalar workspace of the MAGMaS point function.
template <class S>
struct MagmasWork {
  explicit MagmasWork(const MagmasModel& m)
      : d(m), q(m.nq()), qd(m.nq()), u(m.nu()), theta_ar(m.k()), tau_ext(m.nq()) {
    u.setConstant(S(0.0));
    theta_ar.setConstant(S(0.0));
  }
  MagmasData<S> d;
  Eigen::Matrix<S, Eigen::Dynamic, 1> q, qd, u, theta_ar, tau_ext;
};

/// f(x, u) and the outputs of magmas_plan.hpp for one point, on any scalar.
/// The dynamics are lib's forward_dynamics with the thrusts entering as the
/// external generalised force sum_j J_f(x_j)^T f_j (their lambda inputs stay 0).
template <int NZ, int NF>
struct MagmasFunctor {
  // The AD types of AdPointFunction<MagmasFunctor, NZ, NF> (spelled out: naming
  // them through AdPointFunction here would need this type to be complete).
  using AD1 = Eigen::AutoDiffScalar<Eigen::Matrix<double, NZ, 1>>;
  using AD2 = Eigen::AutoDiffScalar<Eigen::Matrix<AD1, NZ, 1>>;

  std::shared_ptr<const MagmasModel> model;
  PlanWeights w;
  Eigen::VectorXd inv_tau_sq, inv_thrust_sq, f_static;
  // Load points of the height outputs (height_points after the n joints): x (m)
  // and the mode-shape rows Phi(x) (m x count), constants of the point function.
  Eigen::VectorXd height_x;
  Eigen::MatrixXd height_phi;
  std::tuple<MagmasWork<double>, MagmasWork<AD1>, MagmasWork<AD2>, MagmasWork<AdjointScalar>> work;

  MagmasFunctor(std::shared_ptr<const MagmasModel> m, const PlanWeights& weights, const Eigen::VectorXd& tau_max,
                const Eigen::VectorXd& thrust_max, const Eigen::VectorXd& fs)
      : model(m), w(weights), f_static(fs),
        work(MagmasWork<double>(*m), MagmasWork<AD1>(*m), MagmasWork<AD2>(*m), MagmasWork<AdjointScalar>(*m)) {
    inv_tau_sq = tau_max.array().square().inverse();
    inv_thrust_sq = thrust_max.array().square().inverse();
    const std::vector<HeightPoint> hp = height_points(*m);
    const int nload = static_cast<int>(hp.size()) - m->n();
    height_x.resize(nload);
    height_phi.resize(m->m(), nload);
    for (int i = 0; i < nload; ++i) {
      height_x(i) = hp[m->n() + i].x;
      height_phi.col(i) = m->beam().shape_row(height_x(i));
    }
  }

  template <class S>
  void operator()(const Eigen::Matrix<S, NZ, 1>& z, Eigen::Matrix<S, NF, 1>& F) {
    using std::atan2;
    const MagmasModel& mo = *model;
    const int n = mo.n(), m = mo.m(), k = mo.k(), nq = mo.nq(), nx = 2 * nq;
    MagmasWork<S>& wk = std::get<MagmasWork<S>>(work);
    MagmasData<S>& d = wk.d;
    for (int r = 0; r < nq; ++r) {
      wk.q(r) = z(r);
      wk.qd(r) = z(nq + r);
      wk.tau_ext(r) = S(0.0);
    }
    for (int i = 0; i < n; ++i) wk.u(i) = z(nx + i);
    forward_kinematics(mo, d, ConstVectorRef<S>(wk.q));
    for (int j = 0; j < k; ++j)
      kin::add_load_point_force_from_kinematics(mo, d, mo.robot_position()(j), z(nx + n + 2 * j),
                                                z(nx + n + 2 * j + 1), wk.tau_ext);
    forward_dynamics(mo, d, ConstVectorRef<S>(wk.q), ConstVectorRef<S>(wk.qd), ConstVectorRef<S>(wk.u),
                     ConstVectorRef<S>(wk.theta_ar), ConstVectorRef<S>(wk.tau_ext));
    for (int r = 0; r < nq; ++r) {
      F(r) = z(nq + r);
      F(nq + r) = d.qddot(r);
    }
    // Running cost.
    S l(0.0);
    for (int i = 0; i < n; ++i) l = l + S(w.effort * inv_tau_sq(i)) * z(nx + i) * z(nx + i);
    for (int j = 0; j < k; ++j) {
      const S ex = z(nx + n + 2 * j) - S(f_static(2 * j)), ey = z(nx + n + 2 * j + 1) - S(f_static(2 * j + 1));
      l = l + S(w.thrust_deviation * inv_thrust_sq(j)) * (ex * ex + ey * ey);
    }
    for (int i = 0; i < m; ++i) l = l + S(0.5 * w.vibration) * z(nq + n + i) * z(nq + n + i);
    F(nx) = l;
    // Load-tip pose from the kinematics already in d (load_tip_pose, without re-running them).
    S wl(0.0), slope(0.0);
    for (int i = 0; i < m; ++i) {
      wl = wl + S(mo.phi_tip()(i)) * z(n + i);
      slope = slope + S(mo.dphi_tip()(i)) * z(n + i);
    }
    const S L(mo.load_length());
    F(nx + 1) = d.joint_position(0, n) + d.cos_l * L - d.sin_l * wl;
    F(nx + 2) = d.joint_position(1, n) + d.sin_l * L + d.cos_l * wl;
    F(nx + 3) = d.theta_bar_l + atan2(slope, S(1.0));
    for (int j = 0; j < k; ++j) {
      const S fx = z(nx + n + 2 * j), fy = z(nx + n + 2 * j + 1);
      F(nx + 4 + j) = fx * fx + fy * fy;
    }
    F(nx + 4 + k) = wl;
    F(nx + 5 + k) = d.theta_bar_l;
    // Heights (height_points): the arm joints, then the deflected load points.
    const int h0 = nx + 6 + k;
    for (int i = 1; i <= n; ++i) F(h0 + i - 1) = d.joint_position(1, i);
    for (Eigen::Index c = 0; c < height_x.size(); ++c) {
      S wx(0.0);
      for (int i = 0; i < m; ++i) wx = wx + S(height_phi(i, c)) * z(n + i);
      F(h0 + n + c) = d.joint_position(1, n) + d.sin_l * S(height_x(c)) + d.cos_l * wx;
    }
  }
};

template <int NZ, int NF>
std::unique_ptr<PointFunction> make_fixed(std::shared_ptr<const MagmasModel> m, const PlanWeights& w,
                                          const Eigen::VectorXd& tau_max, const Eigen::VectorXd& thrust_max,
                                          const Eigen::VectorXd& fs, HessianMethod method) {
  const int nx = 2 * m->nq();
  if (MagmasOutputs(*m).size() != NF)
    throw InputError("make_magmas_point_function: the kernel has " + std::to_string(NF) + " outputs, the layout " +
                     std::to_string(MagmasOutputs(*m).size()));
  return std::make_unique<AdPointFunction<MagmasFunctor<NZ, NF>, NZ, NF>>(
      MagmasFunctor<NZ, NF>(std::move(m), w, tau_max, thrust_max, fs), nx, method);
}

double wrap_angle(double a) { return std::remainder(a, 2.0 * M_PI); }

/// The representative of angle a (mod 2 pi) closest to ref, moved by whole turns
/// into [lo, hi] if one fits there (rad). Otherwise the one closest to ref.
double wrap_into(double a, double ref, double lo, double hi) {
  const double turn = 2.0 * M_PI;
  double c = ref + wrap_angle(a - ref);
  if (c < lo) {
    const double up = c + turn * std::ceil((lo - c) / turn);
    if (up <= hi) c = up;
  } else if (c > hi) {
    const double down = c - turn * std::ceil((c - hi) / turn);
    if (down >= lo) c = down;
  }
  return c;
}

void check_plan_sizes(const MagmasModel& model, const std::string& what) {
  const int n = model.n(), m = model.m(), k = model.k();
  if (n == 3 && k == 1 && (m == 1 || m == 2)) return;
  throw InputError(what + ": the planner supports n = 3 joints, k = 1 aerial robot and m = 1 or 2 modes "
                   "(its AD kernels and the 3-link inverse kinematics of its guess); this system has n = " +
                   std::to_string(n) + ", k = " + std::to_string(k) + ", m = " + std::to_string(m));
}

}  // namespace

std::unique_ptr<PointFunction> make_magmas_point_function(const MagmasModel& model, const PlanWeights& w,
                                                          const Eigen::VectorXd& torque_max,
                                                          const Eigen::VectorXd& thrust_max,
                                                          const Eigen::VectorXd& f_static,
                                                          HessianMethod method) {
  const int n = model.n(), m = model.m(), k = model.k();
  if (torque_max.size() != n || thrust_max.size() != k || f_static.size() != 2 * k)
    throw InputError("make_magmas_point_function: torque_max has size " + std::to_string(torque_max.size()) +
                     ", thrust_max " + std::to_string(thrust_max.size()) + ", f_static " +
                     std::to_string(f_static.size()) + "; expected n = " + std::to_string(n) + ", k = " +
                     std::to_string(k) + ", 2k");
  check_plan_sizes(model, "make_magmas_point_function");
  auto shared = std::make_shared<const MagmasModel>(model);
  if (n == 3 && k == 1 && m == 2) return make_fixed<15, 25>(shared, w, torque_max, thrust_max, f_static, method);
  if (n == 3 && k == 1 && m == 1) return make_fixed<13, 23>(shared, w, torque_max, thrust_max, f_static, method);
  throw InputError("planning: the AD kernels are compiled for n = 3 joints, k = 1 aerial robot, m = 1 or 2 modes; "
                   "this system has n = " + std::to_string(n) + ", m = " + std::to_string(m) + ", k = " +
                   std::to_string(k) + " (add a make_fixed<NZ, NF> line in ocp/src/magmas_plan.cpp)");
}

std::vector<HeightPoint> height_points(const MagmasModel& model) {
  static const char* const kJoint[] = {"elbow", "wrist"};
  std::vector<HeightPoint> hp;
  const int n = model.n();
  for (int i = 1; i <= n; ++i)
    hp.push_back({i == n ? std::string("end effector (clamp)")
                         : n == 3 ? std::string(kJoint[i - 1]) : "joint " + std::to_string(i + 1),
                  i, 0.0});
  const double L = model.load_length();
  for (int q = 1; q <= 4; ++q)
    hp.push_back({q == 4 ? std::string("load tip") : "load at x = " + format_number(q * L / 4.0, 4) + " m", -1,
                  q * L / 4.0});
  for (int j = 0; j < model.k(); ++j)
    hp.push_back({"robot " + std::to_string(j + 1) + " attachment (x = " + format_number(model.robot_position()(j), 4) +
                      " m)",
                  -1, model.robot_position()(j)});
  return hp;
}

double grid_omega_h(const MagmasModel& model, const PlanTask& task) {
  if (model.m() == 0) return 0.0;
  const double spacing = task.transcription == Transcription::kTrapezoidal ? task.final_time / task.intervals
                                                                          : task.final_time / (2.0 * task.intervals);
  return spacing * model.omega().maxCoeff();
}

std::vector<PlanWarning> plan_warnings(const MagmasModel& model, const PlanTask& task, const CollocationResult& s) {
  std::vector<PlanWarning> w;
  // The grid of the solved horizon (a free T changes it).
  PlanTask solved = task;
  if (s.final_time > 0.0) solved.final_time = s.final_time;
  const double oh = grid_omega_h(model, solved);
  if (oh > 2.0) {
    const int need = static_cast<int>(std::ceil(
        solved.final_time * model.omega().maxCoeff() / (task.transcription == Transcription::kTrapezoidal ? 2.0 : 4.0)));
    w.push_back({"grid_resolution",
                 "the grid cannot resolve mode " + std::to_string(model.m()) + " (omega = " +
                     format_number(model.omega().maxCoeff(), 4) + " rad/s): h omega = " + format_number(oh, 3) +
                     " > 2 with h = " + format_number(oh / model.omega().maxCoeff(), 4) +
                     " s between collocation points; intervals >= " + std::to_string(need) + " resolve it"});
  }
  if (task.free_final_time && s.final_time > 0.0) {
    const double tol = 1e-5 * std::max(1.0, s.final_time);
    for (auto [bound, key] : {std::pair<double, const char*>{task.final_time_min, "horizon.min"},
                              std::pair<double, const char*>{task.final_time_max, "horizon.max"}})
      if (std::abs(s.final_time - bound) <= tol)
        w.push_back({"final_time_on_bound", "the free final time ended on its bound " + std::string(key) + " = " +
                                                format_number(bound, 6) + " s: the optimum may lie beyond it"});
  }
  const MagmasOutputs out(model);
  if (!task.target_tip_deflection && s.outputs.rows() == out.size() && s.outputs.cols() > 0) {
    const double wT = s.outputs(out.tip_deflection, s.outputs.cols() - 1), lim = 0.05 * model.load_length();
    if (!(std::abs(wT) <= lim))
      w.push_back({"large_final_deflection",
                   "the plan ends with a tip deflection w(L) = " + format_number(1e3 * wT, 4) + " mm, above 0.05 L = " +
                       format_number(1e3 * lim, 4) + " mm, where the small-deflection beam model is no longer "
                       "accurate; set target.tip_deflection (e.g. 0) to fix it"});
  }
  return w;
}

StaticEquilibrium static_equilibrium(const MagmasModel& model, const Eigen::VectorXd& theta) {
  const int n = model.n(), m = model.m(), k = model.k();
  if (theta.size() != n)
    throw InputError("static_equilibrium: theta has size " + std::to_string(theta.size()) + ", expected n = " +
                     std::to_string(n));
  if (m < 1 || k < 1)
    throw InputError("static_equilibrium: needs a flexible load (m >= 1) and an aerial robot (k >= 1); the "
                     "system has m = " + std::to_string(m) + ", k = " + std::to_string(k));
  StaticEquilibrium eq;
  eq.q = Eigen::VectorXd::Zero(n + m);
  eq.q.head(n) = theta;
  MagmasData<double> d(model);
  // g_delta = g cos(theta_l) a does not depend on delta: evaluate at delta = 0.
  compute_gravity(model, d, ConstVectorRef<double>(eq.q));
  const double th_l = d.theta_bar_l;
  // Thrust perpendicular to the load (theta_ar = theta_bar_l): B_delta = Phi_r (eq. 14).
  Eigen::VectorXd lambda(k), delta(m);
  control::gravity_deflection_feedforward(model, d.gravity.tail(m), model.phi_robot(), lambda, delta);
  eq.q.tail(m) = delta;
  compute_gravity(model, d, ConstVectorRef<double>(eq.q));
  const Eigen::VectorXd gq = d.gravity;
  Eigen::VectorXd tauf = Eigen::VectorXd::Zero(n + m);
  eq.u.resize(n + 2 * k);
  for (int j = 0; j < k; ++j) {
    const double fx = -lambda(j) * std::sin(th_l), fy = lambda(j) * std::cos(th_l);
    eq.u(n + 2 * j) = fx;
    eq.u(n + 2 * j + 1) = fy;
    add_load_point_force(model, d, ConstVectorRef<double>(eq.q), model.robot_position()(j), fx, fy, tauf);
  }
  eq.u.head(n) = gq.head(n) - tauf.head(n);
  return eq;
}

Eigen::Vector3d rigid_tip_inverse_kinematics(const MagmasModel& model, const Eigen::Vector3d& tip, int elbow) {
  control::PoseReference r;
  r.pose = tip;
  return control::inverse_kinematics_3link(model, control::end_effector_from_rigid_tip(model, r).pose, elbow);
}

// ---------------------------------------------------------------------------
// Transcription
// ---------------------------------------------------------------------------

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
  pb.transcription = task.transcription;
  pb.intervals = task.intervals;
  pb.final_time = task.final_time;
  pb.free_final_time = task.free_final_time;
  pb.final_time_min = task.final_time_min;
  pb.final_time_max = task.final_time_max;
  pb.time_weight = task.time_weight;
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
    const int p = static_cast<int>(std::lround(wp.time / task.final_time * (P - 1)));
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
  g.final_time = task.final_time;
  MagmasData<double> d(model);
  // The rigid path starts from the rigid tip of the initial arm pose (the
  // static deflection is zero at the tip, eq. (15), so both agree in position).
  const Eigen::Vector3d rigid0 = control::rigid_tip_from_end_effector(
      model, end_effector_pose(model, d, ConstVectorRef<double>(tt.initial.q)));
  const Eigen::Vector3d tip1(task.target_tip(0), task.target_tip(1),
                             task.target_tip_angle ? *task.target_tip_angle : rigid0(2));
  const control::MinimumJerkTrajectory path(rigid0, tip1, task.final_time);
  Eigen::VectorXd theta_prev = theta0;
  Eigen::Matrix3d J;
  Eigen::MatrixXd Jx(3, n);
  for (int p = 0; p < P; ++p) {
    const double t = task.final_time * p / (P - 1);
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

// ---------------------------------------------------------------------------
// Replay through the simulator
// ---------------------------------------------------------------------------

PlannedControls::PlannedControls(const MagmasModel& model, const CollocationResult& plan, double control_rate,
                                 ReplayFeedback feedback)
    : model_(model), plan_(plan), h_(1.0 / control_rate), fb_(feedback) {
  if (!(control_rate > 0.0)) throw InputError("PlannedControls: control_rate must be > 0 Hz");
  const int nu = model.n() + 2 * model.k();
  if (plan.controls.rows() != nu || plan.time.size() < 2)
    throw InputError("PlannedControls: the plan has " + std::to_string(plan.controls.rows()) +
                     " controls, expected n + 2k = " + std::to_string(nu));
  u_.resize(nu);
  u_next_.resize(nu);
  x_.resize(plan.states.rows());
}

double PlannedControls::planned_attitude(double t, int j) {
  interpolate_control(plan_, t, u_next_);
  const int n = model_.n();
  return std::atan2(-u_next_(n + 2 * j), u_next_(n + 2 * j + 1));
}

void PlannedControls::compute(double t_sim, const sim::SimState& s, sim::Command& u) {
  const int n = model_.n(), k = model_.k();
  if (record_) {
    tick_t_.push_back(t_sim);
    tick_w_.push_back(tip_deflection(model_, s.q));
  }
  const double t = t_sim - t0_;  // plan time
  interpolate_control(plan_, t + 0.5 * h_, u_);
  u.tau = u_.head(n);
  if (fb_.kp != 0.0 || fb_.kd != 0.0) {
    interpolate_state(plan_, t, x_);
    const int nq = model_.nq();
    u.tau += fb_.kp * (x_.head(n) - s.q.head(n)) + fb_.kd * (x_.segment(nq, n) - s.qdot.head(n));
  }
  for (int j = 0; j < k; ++j) {
    u.thrust(j) = u_.segment(n + 2 * j, 2).norm();
    // Deadbeat on the attitude: reach the planned direction at the next tick.
    u.attitude_rate(j) = wrap_angle(planned_attitude(t + h_, j) - s.theta_ar(j)) / h_;
  }
}

SimulatorReplay replay_in_simulator(const MagmasModel& model, const CollocationResult& plan, double control_rate,
                                    ReplayFeedback feedback) {
  const int n = model.n(), nq = model.nq(), k = model.k();
  if (plan.states.rows() != 2 * nq || plan.time.size() < 2)
    throw InputError("replay_in_simulator: the plan has " + std::to_string(plan.states.rows()) +
                     " states, expected 2 (n + m) = " + std::to_string(2 * nq));
  sim::SimulationOptions so;
  so.duration = plan.final_time;
  so.dt = 1.0 / control_rate;
  so.control_rate = control_rate;
  sim::Simulator simulator(model, so);
  sim::SimState s0 = sim::SimState::zero(model);
  s0.q = plan.states.col(0).head(nq);
  s0.qdot = plan.states.col(0).tail(nq);
  for (int j = 0; j < k; ++j)
    s0.theta_ar(j) = std::atan2(-plan.controls(n + 2 * j, 0), plan.controls(n + 2 * j + 1, 0));
  PlannedControls controls(model, plan, control_rate, feedback);
  SimulatorReplay r;
  r.simulation = simulator.run(s0, controls);
  const int P = static_cast<int>(plan.time.size());
  if (!r.simulation.ok()) {
    r.final_state_error = r.max_tip_deflection_difference = std::numeric_limits<double>::infinity();
    return r;
  }
  Eigen::VectorXd xs(2 * nq);
  xs << r.simulation.final_state.q, r.simulation.final_state.qdot;
  r.final_state_error = (xs - plan.states.col(P - 1)).cwiseAbs().maxCoeff();
  // Tip deflection at the plan's points, linear in the 1/rate tick records.
  const std::vector<double>& tt = controls.tick_time();
  const std::vector<double>& tw = controls.tick_tip_deflection();
  for (int p = 0; p < P; ++p) {
    Eigen::VectorXd q = plan.states.col(p).head(nq);
    const double wp = tip_deflection(model, q);
    double ws = 0.0;
    if (p == P - 1) {
      ws = tip_deflection(model, r.simulation.final_state.q);
    } else {
      const auto it = std::upper_bound(tt.begin(), tt.end(), plan.time(p));
      const size_t i1 = std::min(static_cast<size_t>(it - tt.begin()), tt.size() - 1), i0 = i1 > 0 ? i1 - 1 : 0;
      const double a = tt[i1] > tt[i0] ? std::clamp((plan.time(p) - tt[i0]) / (tt[i1] - tt[i0]), 0.0, 1.0) : 0.0;
      ws = (1.0 - a) * tw[i0] + a * tw[i1];
    }
    r.max_tip_deflection_difference = std::max(r.max_tip_deflection_difference, std::abs(ws - wp));
  }
  return r;
}

// ---------------------------------------------------------------------------
// Plan
// ---------------------------------------------------------------------------

PlanReport plan(const MagmasModel& model, const PlanTask& task, const CollocationResult* warm,
                double replay_control_rate) {
  TranscribedTask tt = transcribe(model, task);
  CollocationGuess guess = tt.guess;
  SolverOptions opt = task.solver;
  if (warm != nullptr && warm->states.cols() == guess.states.cols() && warm->states.rows() == guess.states.rows()) {
    guess = warm->as_guess();
    opt.warm_start = true;
  }
  PlanReport rep;
  rep.solution = solve_collocation(tt.problem, *tt.point_function, guess, opt);
  const MagmasOutputs out(model);
  const CollocationResult& s = rep.solution;
  rep.max_tip_deflection = s.outputs.row(out.tip_deflection).cwiseAbs().maxCoeff();
  for (int j = 0; j < model.k(); ++j)
    rep.peak_thrust = std::max(rep.peak_thrust, std::sqrt(s.outputs.row(out.thrust_sq0 + j).maxCoeff()));
  rep.peak_torque = s.controls.topRows(model.n()).cwiseAbs().maxCoeff();
  if (!s.success) {
    rep.outcome = "failure";
    rep.diagnosis = "no plan: " + s.status + "; constraint violation " + format_number(s.constraint_violation, 3) +
                    ", largest defect " + format_number(s.max_defect, 3);
    if (s.largest_violations.empty()) {
      rep.diagnosis += "; the returned point satisfies every constraint (to " +
                       format_number(task.solver.constraint_tolerance, 2) + "): the solver stopped before optimality";
    } else {
      rep.diagnosis += "; largest violations: ";
      for (size_t i = 0; i < s.largest_violations.size(); ++i)
        rep.diagnosis += (i ? "; " : "") + s.largest_violations[i].describe();
    }
    const double tip_err = std::hypot(s.outputs(out.tip_x, s.time.size() - 1) - task.target_tip(0),
                                      s.outputs(out.tip_y, s.time.size() - 1) - task.target_tip(1));
    if (tip_err > 1e-3) rep.diagnosis += "; the final tip misses the target by " + format_number(tip_err, 3) + " m";
    for (int j = 0; j < model.k(); ++j)
      if (std::sqrt(s.outputs.row(out.thrust_sq0 + j).maxCoeff()) > task.thrust_max(j) * (1.0 + 1e-6))
        rep.diagnosis += "; aerial robot " + std::to_string(j + 1) + " would need more than thrust_max = " +
                         format_number(task.thrust_max(j), 5) + " N";
    return rep;
  }
  rep.replay = replay_in_simulator(model, s, replay_control_rate, ReplayFeedback::stabilising());
  rep.open_loop = replay_in_simulator(model, s, replay_control_rate);
  rep.replayed = true;
  rep.warnings = plan_warnings(model, task, s);
  // The replay is the plan's independent check: a replay that did not run cleanly
  // (blow-up, or an energy balance the simulator does not trust) checks nothing.
  if (!rep.replay.simulation.ok())
    rep.warnings.push_back({"replay_failed", "the simulator replay (with the joint PD) ended with status " +
                                                 std::string(sim::to_string(rep.replay.simulation.status)) + ": " +
                                                 rep.replay.simulation.message +
                                                 "; the plan is not confirmed by simulation"});
  rep.outcome = rep.warnings.empty() ? "success" : "success_with_warnings";
  return rep;
}

}  // namespace magmas::ocp
