#include "magmas/ocp/nonlinear_mpc.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/ocp/collocation_interpolation.hpp"

namespace magmas::ocp {

namespace {

ValidationError check_setting(bool ok, const std::string& name, double value, const std::string& expected) {
  if (!ok) return "nmpc: " + name + " = " + format_number(value) + ", expected " + expected;
  return std::nullopt;
}

}  // namespace

ValidationError NmpcSettings::validate() const {
  if (auto e = check_setting(std::isfinite(rate) && rate > 0.0, "rate", rate, "> 0 Hz")) return e;
  if (auto e = check_setting(std::isfinite(control_rate) && control_rate >= rate, "control_rate", control_rate,
                             ">= rate = " + format_number(rate) + " Hz")) return e;
  if (auto e = check_setting(std::isfinite(horizon) && horizon > 0.0, "horizon", horizon, "> 0 s")) return e;
  if (auto e = check_setting(intervals >= 2, "intervals", intervals, ">= 2")) return e;
  if (auto e = check_setting(max_iterations >= 1, "max_iterations", max_iterations, ">= 1")) return e;
  if (auto e = check_setting(std::isfinite(tolerance) && tolerance > 0.0, "tolerance", tolerance, "> 0")) return e;
  if (auto e = check_setting(delay_ticks == 0 || delay_ticks == 1, "delay_ticks", delay_ticks, "0 or 1")) return e;
  const NmpcWeights& w = weights;
  for (auto [name, v] : {std::pair<const char*, double>{"weights.joint_angle", w.joint_angle},
                         {"weights.joint_rate", w.joint_rate}, {"weights.torque", w.torque},
                         {"weights.terminal_factor", w.terminal_factor},
                         {"weights.vibration_scale", w.vibration_scale}})
    if (auto e = check_setting(std::isfinite(v) && v >= 0.0, name, v, ">= 0")) return e;
  return std::nullopt;
}

NonlinearMpc::NonlinearMpc(const MagmasModel& model, const control::ControlGains& gains, Reference reference,
                           const NmpcSettings& s)
    : model_(model), reference_(std::move(reference)), settings_(s), ref_data_(model), ref_J_(3, model.n()) {
  require_valid(s.validate());
  const NmpcWeights& w = s.weights;
  if (!reference_) throw InputError("nmpc: no reference");
  const int n = model.n(), m = model.m(), k = model.k(), nq = model.nq(), nx = 2 * nq, nu = n + 2 * k;
  if (n < 3 || m < 1 || k < 1)
    throw InputError("nmpc: needs an arm of n >= 3 links (the reference is an end-effector pose, three degrees of "
                     "freedom), m >= 1 modes and k >= 1 aerial robots; the system has n = " + std::to_string(n) +
                     ", m = " + std::to_string(m) + ", k = " + std::to_string(k));
  thrust_min_ = model.thrust_min();
  thrust_max_ = model.thrust_max();
  const bool torque_limited = model.has_torque_limit();
  Eigen::VectorXd torque_scale = Eigen::VectorXd::Constant(n, 200.0);
  if (torque_limited) torque_scale = model.torque_limit();
  // The point function with no running cost of its own: the whole cost is the
  // tracking term (f_static only scales a term whose weight is zero).
  PlanWeights pw;
  pw.effort = pw.thrust_deviation = pw.vibration = pw.smoothness = 0.0;
  fn_ = make_magmas_point_function(model, pw, torque_scale, thrust_max_, Eigen::VectorXd::Zero(2 * k));

  CollocationProblem& pb = problem_;
  pb.transcription = s.transcription;
  pb.intervals = s.intervals;
  pb.final_time = s.horizon;
  pb.x_initial = Eigen::VectorXd::Zero(nx);
  if (torque_limited) {
    pb.u_lower = Eigen::VectorXd::Constant(nu, -std::numeric_limits<double>::infinity());
    pb.u_upper = Eigen::VectorXd::Constant(nu, std::numeric_limits<double>::infinity());
    pb.u_lower.head(n) = -torque_scale;
    pb.u_upper.head(n) = torque_scale;
  }
  const MagmasOutputs out(model);
  const int P = pb.points();
  for (int p = 0; p < P; ++p)
    for (int j = 0; j < k; ++j)
      pb.point_constraints.push_back(
          {p, out.thrust_sq0 + j, thrust_min_(j) * thrust_min_(j), thrust_max_(j) * thrust_max_(j)});
  TrackingCost& tc = pb.tracking;
  tc.state_weight.resize(nx);
  tc.state_weight.segment(0, n).setConstant(w.joint_angle);
  tc.state_weight.segment(n, m) = w.vibration_scale * gains.lqr_q_deflection * model.stiffness_diag();  // q_d Kbar (19)
  tc.state_weight.segment(nq, n).setConstant(w.joint_rate);
  tc.state_weight.segment(nq + n, m).setConstant(w.vibration_scale * gains.lqr_q_velocity);
  tc.control_weight.resize(nu);
  tc.control_weight.head(n).setConstant(w.torque);
  tc.control_weight.tail(2 * k).setConstant(gains.lqr_r_thrust);
  tc.terminal_weight = w.terminal_factor * tc.state_weight;
  tc.state_reference.setZero(nx, P);  // filled at every tick; zero, not garbage, for validate()
  tc.control_reference.setZero(nu, P);
  guess_.states.resize(nx, P);
  guess_.controls.resize(nu, P);
  require_valid(validate(pb, *fn_));
}

void NonlinearMpc::reference_at(double t, Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> u) const {
  const int n = model_.n(), nq = model_.nq();
  const control::PoseReference ref = reference_(t);
  // n = 3: the closed-form IK and J^-1 xi_d'; n > 3: the DLS IK seeded by the last
  // reference solution (continuous along the reference) and the minimum-norm J^+ xi_d'.
  ref_theta_ = control::arm_inverse_kinematics(model_, ref.pose, settings_.elbow, ref_theta_);
  const StaticEquilibrium eq = static_equilibrium(model_, ref_theta_);
  end_effector_jacobian(model_, ref_data_, ConstVectorRef<double>(eq.q), ref_J_);
  x.head(nq) = eq.q;
  x.tail(nq).setZero();
  if (n == 3)
    x.segment(nq, n) = ref_J_.partialPivLu().solve(ref.velocity);
  else
    x.segment(nq, n) = control::minimum_norm_joint_rates(ref_J_, ref.velocity);
  u = eq.u;
}

void NonlinearMpc::solve(double t, const sim::SimState& state) {
  const int nq = model_.nq(), P = problem_.points();
  CollocationProblem& pb = problem_;
  const double h = pb.final_time / (P - 1);
  for (int p = 0; p < P; ++p) {
    reference_at(t + p * h, pb.tracking.state_reference.col(p), pb.tracking.control_reference.col(p));
    if (!pb.tracking.state_reference.col(p).allFinite() || !pb.tracking.control_reference.col(p).allFinite()) {
      std::ostringstream os;
      os << "nmpc: the reference at t = " << format_number(t + p * h) << " s is not finite: x_ref = ["
         << pb.tracking.state_reference.col(p).transpose() << "], u_ref = ["
         << pb.tracking.control_reference.col(p).transpose() << "]";
      throw NumericalError(os.str());
    }
  }
  if (!state.q.allFinite() || !state.qdot.allFinite())
    throw NumericalError("nmpc: the measured state at t = " + format_number(t) + " s is not finite");
  pb.x_initial.head(nq) = state.q;
  pb.x_initial.tail(nq) = state.qdot;
  // Guess: the previous plan shifted to this tick (its last point held), or the reference.
  if (have_plan_) {
    const double shift = t - latest_origin_;
    for (int p = 0; p < P; ++p) {
      interpolate_state(latest_, shift + p * h, guess_.states.col(p));
      interpolate_control(latest_, shift + p * h, guess_.controls.col(p));
    }
    // Ipopt warm start with the old (unshifted) multipliers: a rough start, but
    // measured on the pulse scenario it cuts the iterations from 8-12 to 3.4
    // per tick at the same closed-loop result.
    if (settings_.warm_duals) {
      guess_.lambda = latest_.lambda;
      guess_.z_lower = latest_.z_lower;
      guess_.z_upper = latest_.z_upper;
    }
  } else {
    guess_.states = pb.tracking.state_reference;
    guess_.controls = pb.tracking.control_reference;
  }
  guess_.states.col(0) = pb.x_initial;
  SolverOptions o;
  o.max_iterations = have_plan_ ? settings_.max_iterations : 10 * settings_.max_iterations;
  o.tolerance = settings_.tolerance;
  o.constraint_tolerance = 1e-7;
  o.warm_start = settings_.warm_duals && have_plan_;
  const auto w0 = std::chrono::steady_clock::now();
  CollocationResult r = solve_collocation(pb, *fn_, guess_, o);
  NmpcTick tick;
  tick.time = t;
  tick.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  tick.ipopt_seconds = r.solve_time_s;
  tick.iterations = r.iterations;
  tick.status = r.status;
  // An iterate stopped by the iteration cap is still a usable plan if it is
  // feasible (the usual real-time compromise); anything else keeps the old plan.
  tick.success = r.success || (std::isfinite(r.constraint_violation) && r.constraint_violation < 1e-6 &&
                               r.states.allFinite() && r.controls.allFinite());
  if (tick.success) {
    const MagmasOutputs out(model_);
    for (int p = 0; p < P; ++p)
      for (Eigen::Index j = 0; j < thrust_max_.size(); ++j) {
        const double f = std::sqrt(std::max(0.0, r.outputs(out.thrust_sq0 + j, p)));
        tick.thrust_bound_violation =
            std::max({tick.thrust_bound_violation, f - thrust_max_(j), thrust_min_(j) - f});
      }
    latest_ = std::move(r);
    latest_origin_ = t;
    if (!have_plan_ || settings_.delay_ticks == 0) activate(latest_, t);  // the first plan at once
    else pending_ = true;
    have_plan_ = true;
  } else {
    ++failures_;
  }
  ticks_.push_back(std::move(tick));
}

void NonlinearMpc::activate(const CollocationResult& plan, double origin) {
  plan_ = plan;
  plan_origin_ = origin;
  if (!apply_) {
    apply_ = std::make_unique<PlannedControls>(model_, plan_, settings_.control_rate, settings_.inner);
    apply_->set_recording(false);
  }
  apply_->set_time_origin(origin);
}

void NonlinearMpc::compute(double t, const sim::SimState& state, sim::Command& u) {
  if (!started_) {
    started_ = true;
    first_tick_ = t;
  }
  const double next = first_tick_ + static_cast<double>(tick_count_) / settings_.rate;
  if (t >= next - 1e-9) {
    ++tick_count_;
    if (pending_) {  // delay_ticks = 1: the previous tick's plan starts now
      activate(latest_, latest_origin_);
      pending_ = false;
    }
    solve(t, state);
  }
  if (!have_plan_)
    throw NumericalError("nmpc: the first solve at t = " + format_number(t) + " s failed: " + ticks_.back().status);
  apply_->compute(t, state, u);
  for (Eigen::Index j = 0; j < u.thrust.size(); ++j) u.thrust(j) = std::clamp(u.thrust(j), thrust_min_(j), thrust_max_(j));
}

std::vector<double> NonlinearMpc::solve_seconds() const {
  std::vector<double> s;
  s.reserve(ticks_.size());
  for (const NmpcTick& t : ticks_) s.push_back(t.solve_seconds);
  return s;
}

double NonlinearMpc::real_time_factor() const {
  std::vector<double> s = solve_seconds();
  if (s.empty()) return 0.0;
  std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(s.size() / 2), s.end());
  return s[s.size() / 2] * settings_.rate;
}

}  // namespace magmas::ocp
