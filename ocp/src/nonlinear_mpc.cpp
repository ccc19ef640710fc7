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
  if (auto e = validate_receding_horizon("nmpc", rate, control_rate, horizon, intervals, delay_ticks)) return e;
  if (auto e = check_setting(max_iterations >= 1, "max_iterations", max_iterations, ">= 1")) return e;
  if (auto e = check_setting(std::isfinite(tolerance) && tolerance > 0.0, "tolerance", tolerance, "> 0")) return e;
  return weights.validate("nmpc");
}

namespace {

const NmpcSettings& validated(const NmpcSettings& s) {
  require_valid(s.validate());
  return s;
}

}  // namespace

NonlinearMpc::NonlinearMpc(const MagmasModel& model, const control::ControlGains& gains, Reference reference,
                           const NmpcSettings& s)
    : model_(model), settings_(validated(s)),
      track_(model, gains, std::move(reference), s.weights, s.transcription, s.intervals, s.horizon, s.elbow, "nmpc") {
  const int P = track_.problem().points();
  guess_.states.resize(2 * model.nq(), P);
  guess_.controls.resize(model.n() + 2 * model.k(), P);
}

void NonlinearMpc::reference_at(double t, Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> u) const {
  track_.reference_at(t, x, u);
}

void NonlinearMpc::solve(double t, const sim::SimState& state) {
  CollocationProblem& pb = track_.problem();
  const int P = pb.points();
  const double h = pb.final_time / (P - 1);
  track_.set_tick(t, state.q, state.qdot);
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
  CollocationResult r = solve_collocation(pb, track_.point_function(), guess_, o);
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
      for (Eigen::Index j = 0; j < track_.thrust_max().size(); ++j) {
        const double f = std::sqrt(std::max(0.0, r.outputs(out.thrust_sq0 + j, p)));
        tick.thrust_bound_violation =
            std::max({tick.thrust_bound_violation, f - track_.thrust_max()(j), track_.thrust_min()(j) - f});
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
  for (Eigen::Index j = 0; j < u.thrust.size(); ++j) u.thrust(j) = std::clamp(u.thrust(j), track_.thrust_min()(j), track_.thrust_max()(j));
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
