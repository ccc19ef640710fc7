#include "magmas/ocp/plan_replay.hpp"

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
#include "magmas/ocp/collocation_interpolation.hpp"
#include "magmas/ocp/magmas_point_function.hpp"
#include "plan_detail.hpp"

namespace magmas::ocp {

using detail::wrap_angle;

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

}  // namespace magmas::ocp
