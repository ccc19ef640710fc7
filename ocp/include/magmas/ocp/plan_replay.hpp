#pragma once
/// \file plan_replay.hpp
/// Replay of a plan through lib's simulator: the planned controls as a
/// sim::Controller, with an optional joint PD on the deviation from the plan.
#include <Eigen/Core>
#include <vector>

#include "magmas/model/magmas_model.hpp"
#include "magmas/ocp/collocation.hpp"
#include "magmas/sim/simulator.hpp"

namespace magmas::ocp {

/// Joint-space PD on the deviation from the plan, added to the planned torques
/// during a replay: tau = tau_plan(t) + kp (theta_plan(t) - theta) + kd (thetadot_plan(t) - thetadot).
/// Zero gains: a pure open-loop replay. Why a feedback at all: the arm holding
/// the load is open-loop unstable (the paper's system linearised at the rest
/// pose of rest_to_rest.yaml has a real eigenvalue of +5.5 1/s: e^16 over 3 s),
/// so any plan error, even 1e-8, grows to O(1) in an open-loop replay. The PD
/// only corrects deviations: it does nothing to an exact plan, and the replay
/// error then measures the plan's own error, which shrinks with N. Gains: a
/// ~5 Hz joint loop; much stiffer ones (kp = 2000) interact with the 2 kHz hold
/// and the load modes and destabilise the replay.
struct ReplayFeedback {
  double kp = 0.0;  ///< N m/rad, every joint
  double kd = 0.0;  ///< N m s/rad, every joint
  static ReplayFeedback stabilising() { return {200.0, 20.0}; }
};

/// Planned controls as a simulator controller: at tick t it applies the
/// transcription's interpolation (interpolate_control) at the middle of the
/// hold, t + h/2 (h = 1/control_rate), which makes the zero-order hold second
/// order; thrust lambda_j = |f_j|, and the attitude rate that brings theta_ar_j
/// onto the planned direction atan2(-fx, fy) at the next tick; plus the
/// ReplayFeedback on the joints (interpolate_state). After T the final controls
/// are held. Records the tip deflection at each tick.
class PlannedControls final : public sim::Controller {
 public:
  PlannedControls(const MagmasModel& model, const CollocationResult& plan, double control_rate,
                  ReplayFeedback feedback = {});
  void compute(double t, const sim::SimState& state, sim::Command& u) override;
  /// Simulation time t0 (s) at which the plan's time 0 starts (default 0): compute(t)
  /// then reads the plan at t - t0 (the receding-horizon plans of the NMPC).
  void set_time_origin(double t0) { t0_ = t0; }
  /// Stop recording tick_time / tick_tip_deflection (long closed-loop runs).
  void set_recording(bool on) { record_ = on; }
  const std::vector<double>& tick_time() const { return tick_t_; }
  const std::vector<double>& tick_tip_deflection() const { return tick_w_; }
  /// Planned attitude of robot j at time t (rad).
  double planned_attitude(double t, int j);

 private:
  const MagmasModel& model_;
  const CollocationResult& plan_;
  double h_;
  ReplayFeedback fb_;
  double t0_ = 0.0;
  bool record_ = true;
  Eigen::VectorXd u_, u_next_, x_;
  std::vector<double> tick_t_, tick_w_;
};

/// Replay of a plan through lib's simulator (RK4, dt = 1/control_rate), from the
/// plan's x_0 with the robots along the planned thrust directions.
struct SimulatorReplay {
  sim::SimulationResult simulation;
  double final_state_error = 0.0;     ///< |(q, qdot)_sim(T) - x_N|_inf
  double max_tip_deflection_difference = 0.0;  ///< m, max over the plan's points of |w_sim - w_plan|
};
SimulatorReplay replay_in_simulator(const MagmasModel& model, const CollocationResult& plan,
                                    double control_rate = 2000.0, ReplayFeedback feedback = {});

}  // namespace magmas::ocp
