#pragma once
/// \file nonlinear_mpc.hpp
/// Nonlinear MPC of the whole MAGMaS on the full flexible model (paper eq. (10)),
/// by receding-horizon direct collocation (collocation.hpp, Ipopt, exact
/// derivatives of lib's templated dynamics through make_magmas_point_function).
///
/// Every 1/rate s (a tick), from the measured state x0 = (q, qdot) it solves
///     min  int_0^Th |x - x_ref|^2_Wx + |u - u_ref|^2_Wu dt + |x(Th) - x_ref(Th)|^2_Wf
///     s.t. xdot = f(x, u) (collocated, Hermite-Simpson by default), x(0) = x0,
///          thrust_min_j^2 <= |f_j|^2 <= thrust_max_j^2 at every point,
///          |tau_i| <= torque_limit_i (if the config has torque limits),
/// over the horizon Th with N intervals; x = (theta, delta, thetadot, deltadot),
/// u = (tau, f_1, ..., f_k) with f_j the 2-D thrust force (magmas_plan.hpp).
/// Reference: the end-effector reference xi_d(t) of the paper's controllers,
/// theta_ref = control::arm_inverse_kinematics(xi_d) (n = 3: inverse_kinematics_3link;
/// n > 3: the DLS IK toward control::arm_posture, seeded by the previous reference
/// solution), thetadot_ref = J_xi^-1 xi_d' (n > 3: the minimum-norm J^+ xi_d'), and at
/// each reference pose the static equilibrium of the feedforward (15):
/// x_ref = (theta_ref, delta_e, thetadot_ref, 0), u_ref = (tau_e, f_e)
/// (ocp::static_equilibrium). So the NMPC suppresses the vibration (delta - delta_e,
/// deltadot) and tracks the arm in one problem, with the thrust bounds as
/// constraints, and the thrust direction free (the plant's attitude follows it).
///
/// Weights (NmpcWeights): on delta - delta_e and deltadot the LQR's (19)
/// (q_d Kbar and q_v, control.lqr), on the thrust deviation f - f_e its r;
/// the joint weights are the NMPC's own (the paper's arm loop (12) has none).
///
/// Between ticks the plan is applied as PlannedControls does for a replay: its
/// interpolated controls plus a joint PD on the deviation from the PREDICTED
/// joint trajectory (ReplayFeedback): the arm holding the load is open-loop
/// unstable, and the PD at the controller rate keeps it on the plan between
/// the NMPC's ticks (the plan itself already contains the feedback of the
/// tick). The commanded thrust is clamped to the bounds, like the linear MPC's.
///
/// Warm start: the previous plan shifted by one tick (interpolated, the last
/// point held) as the primal guess; optionally its multipliers (warm_duals).
/// A solve that fails keeps the previous plan (counted in failures()).
/// The solve is assumed instantaneous (no computation delay in the loop); its
/// wall time is recorded per tick, the real-time factor is solve time / period.
/// Sizes: n >= 3, m >= 1, k >= 1, as far as make_magmas_point_function has AD
/// kernels for them (it throws InputError otherwise).
#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "magmas/control/magmas_controllers.hpp"
#include "magmas/control/trajectory.hpp"
#include "magmas/core/error.hpp"
#include "magmas/ocp/collocation.hpp"
#include "magmas/ocp/magmas_plan.hpp"
#include "magmas/ocp/mpc_tracking_problem.hpp"
#include "magmas/sim/simulator.hpp"

namespace magmas::ocp {

struct NmpcSettings {
  double rate = 20.0;                  ///< Hz, solves per second (> 0); measured RTF 0.62 at 20 Hz on a quiet core (bench_collocation)
  double control_rate = 1000.0;        ///< Hz, the rate compute() is called at (>= rate)
  double horizon = 1.0;                ///< s, Th (> 0)
  int intervals = 20;                  ///< N (2..500)
  Transcription transcription = Transcription::kHermiteSimpson;
  int max_iterations = 30;             ///< Ipopt iterations per tick (the first solve: 10x)
  double tolerance = 1e-6;             ///< Ipopt tol
  bool warm_duals = true;              ///< also warm-start the multipliers (measured: 3.4 vs 8-12 iterations)
  ReplayFeedback inner{200.0, 20.0};   ///< joint PD between ticks
  NmpcWeights weights;
  int elbow = 1;                       ///< IK branch of the reference
  /// 0, or 1: the plan solved at tick j is applied from tick j + 1 on (one tick of
  /// computation delay, as the linear MPC's delay_steps; the first plan is applied at once).
  int delay_ticks = 0;
  /// Empty when every field holds, else the message naming the field, its value and
  /// what is expected (the constructor of NonlinearMpc throws it as InputError).
  [[nodiscard]] ValidationError validate() const;
};

/// One NMPC solve, for the statistics.
struct NmpcTick {
  double time = 0.0;         ///< s, simulation time of the tick
  double solve_seconds = 0.0;  ///< wall time of the whole tick's solve (set-up + Ipopt)
  double ipopt_seconds = 0.0;  ///< of which Ipopt's OptimizeTNLP
  int iterations = 0;
  bool success = false;
  double thrust_bound_violation = 0.0;  ///< N, max over the plan's points (0 if within)
  std::string status;        ///< Ipopt's status message
};

class NonlinearMpc final : public sim::Controller {
 public:
  using Reference = std::function<control::PoseReference(double)>;
  /// Keeps a reference to `model`. Throws InputError on a bad setting (naming it
  /// and its value) or a system the AD kernels do not cover.
  NonlinearMpc(const MagmasModel& model, const control::ControlGains& gains, Reference reference,
               const NmpcSettings& settings = {});
  void compute(double t, const sim::SimState& state, sim::Command& u) override;

  const NmpcSettings& settings() const { return settings_; }
  /// The NLP solved at every tick, its point function and reference.
  const MpcTrackingProblem& tracking() const { return track_; }
  const std::vector<NmpcTick>& ticks() const { return ticks_; }
  std::vector<double> solve_seconds() const;
  int failures() const { return failures_; }
  /// Median solve time / period (> 1: slower than real time).
  double real_time_factor() const;
  /// The plan being applied, and the simulation time of its time 0 (its tick).
  const CollocationResult& plan() const { return plan_; }
  double plan_origin() const { return plan_origin_; }
  /// The reference state and control at time t (x dim 2(n+m), u dim n+2k).
  void reference_at(double t, Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> u) const;

 private:
  void solve(double t, const sim::SimState& state);

  const MagmasModel& model_;
  NmpcSettings settings_;
  MpcTrackingProblem track_;  ///< the NLP, its point function and the reference
  CollocationResult plan_;        ///< applied (plan time 0 = plan_origin_)
  CollocationResult latest_;      ///< last successful solve (the warm start; = plan_ without delay)
  double latest_origin_ = 0.0;
  bool pending_ = false;          ///< latest_ waits for the next tick (delay_ticks = 1)
  CollocationGuess guess_;
  std::unique_ptr<PlannedControls> apply_;
  double first_tick_ = 0.0;
  long tick_count_ = 0;
  bool started_ = false, have_plan_ = false;
  double plan_origin_ = 0.0;
  void activate(const CollocationResult& plan, double origin);
  std::vector<NmpcTick> ticks_;
  int failures_ = 0;
};

}  // namespace magmas::ocp
