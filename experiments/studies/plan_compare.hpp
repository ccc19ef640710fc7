#pragma once
/// \file plan_compare.hpp
/// Comparison study of planning against the paper's reference: one rest-to-rest manoeuvre of the load
/// tip (a planning task, e.g. experiments/tasks/rest_to_rest.yaml) done two ways,
/// both closed loop through lib's simulator with THE SAME controllers, the
/// paper's proposed pair: workspace control (12) of the arm + LQR vibration
/// suppression (19) around the gravity-deflection feedforward (15)
/// (control::PaperMagmasController, kProposed, PlanCompareOptions::gains).
///
///  1. "paper": the paper's way. Reference = the rigid-load minimum-jerk tip
///     path (control::MinimumJerkTrajectory from the initial rigid tip to the
///     target, over the task's T) mapped to the end effector by
///     control::end_effector_from_rigid_tip; held after T.
///  2. "plan-reference": the optimal plan of ocp::plan (flexible dynamics, zero
///     residual vibration by construction), reference only. Reference = the
///     plan's end-effector trajectory: xi(t) from the transcription's state
///     interpolation (ocp::interpolate_state), xi' = J(q) q', xi'' = J q'' + J' q'
///     with q'' = f(x(t), u(t)) of the plan; held after T. Thrust: the
///     controller's own (15) + (19).
///  3. "plan": the same reference and the plan's thrust fed forward, with the
///     LQR gain of (19) on the deviation of the modal state from the plan's:
///     lambda = |f_plan| - K_lqr [delta' - delta'_plan; delta - delta_plan]. A
///     wrapper replaces the controller's thrust after compute() and corrects its
///     arm torque for the applied thrust (plan_compare.cpp, PlanThrustFeedforward);
///     the controller is unchanged.
///     Why both 2 and 3: the plan's zero residual vibration needs its thrust
///     profile too; tracking its arm motion alone is not enough (the table
///     shows it).
/// Both start from the task's initial static equilibrium (eq. 15, at rest,
/// robots along their hold thrust) and run for T + settle_time.
///
/// Metrics per approach (ticks of the controller, zero-order hold):
///   residual vibration: RMS and peak of the tip deflection w(L) over
///   [T, T + settle_time] (the static value under (15) is w(L) = 0); the peak
///   |w(L)| over the motion [0, T]; peak thrust; effort int tau^T tau dt and
///   int lambda^2 dt over the whole run; the tip's distance to the target at
///   the end of the run.
/// Outputs in out_dir (if not empty): summary.md (the table), compare.json,
/// compare_<approach>.dat (t, w(L), tip x, tip y) and compare.png (tip
/// deflection over time, tip paths; needs gnuplot, else skipped with a note).
#include <functional>
#include <string>
#include <vector>

#include "magmas/core/error.hpp"
#include "magmas/control/control_gains.hpp"
#include "magmas/model/system_config.hpp"
#include "magmas/ocp/magmas_plan.hpp"
#include "magmas/sim/simulator.hpp"

namespace magmas::studies {

struct PlanCompareOptions {
  control::ControlGains gains;  ///< of the paper's controllers (a system file's `control:` block)
  std::string out_dir;              ///< created if missing; empty: write nothing
  double settle_time = 2.0;         ///< s simulated after T (residual-vibration window)
  double dt = sim::SimulationOptions{}.dt;                      ///< RK4 step, s
  double control_rate = sim::SimulationOptions{}.control_rate;  ///< Hz
  bool figures = true;              ///< compare.png (needs gnuplot)
  std::function<void(const std::string&)> progress;  ///< progress lines (stderr in the CLI)

  /// settle_time, dt and control_rate > 0.
  [[nodiscard]] ValidationError validate() const;
};

struct ApproachRun {
  std::string name;                   ///< "paper" or "plan"
  std::string status;                 ///< simulator status, "success" when ok
  double residual_rms_tip_deflection = 0.0;   ///< m, RMS w(L) over [T, T + settle]
  double residual_peak_tip_deflection = 0.0;  ///< m, max |w(L)| over [T, T + settle]
  double motion_peak_tip_deflection = 0.0;    ///< m, max |w(L)| over [0, T]
  double peak_thrust = 0.0;           ///< N, max commanded lambda (clamped to the robot's limits)
  std::vector<double> peak_thrust_per_robot;  ///< N, max applied lambda_j of each robot (dim k)
  double torque_effort = 0.0;         ///< N^2 m^2 s, int |tau|^2 dt
  double thrust_effort = 0.0;         ///< N^2 s, int lambda^2 dt
  double final_tip_error = 0.0;       ///< m, |p_tip(T + settle) - target|
  // Per-tick traces (s, m).
  std::vector<double> t, w_tip, tip_x, tip_y;
};

struct PlanCompareResult {
  ocp::PlanReport plan;          ///< the solve (and its replays)
  ApproachRun paper;             ///< 1) minimum-jerk rigid reference, (12) + (15) + (19)
  ApproachRun reference_only;    ///< 2) the plan's end-effector reference, (12) + (15) + (19)
  ApproachRun optimal;           ///< 3) the plan's reference and thrust, (12) + (19) on the deviation
  double final_time = 0.0;       ///< s, T of the task
  std::vector<std::string> files;  ///< everything written
  std::string figure_note;       ///< why compare.png is missing, if it is
};

/// Empty when the paper's controllers can track a plan of this system, else why not
/// (named in the message): the workspace control (12) tracks the 3-D end-effector pose
/// (x, y, angle), so n >= 3 joints; the vibration suppression (19) and the feedforward
/// (15) need load modes (m >= 1) and aerial robots (k >= 1). Any k >= 1 robots: the
/// thrust feedforward and the LQR of (19) are per robot. Any n >= 3: (12) tracks the
/// pose with a redundant arm too (control::PaperMagmasController); whatever else the
/// paper's controllers do not support they refuse themselves (InputError).
ValidationError plan_compare_support(const MagmasModel& model);

/// Runs the study on `task` (planning errors as in ocp::plan). Throws
/// InputError if the plan fails (the diagnosis in the message), on a system
/// the paper's controllers cannot use (plan_compare_support, checked before any
/// solve), or on an unwritable out_dir.
/// `solved` (optional): the plan of this task already solved by ocp::plan
/// (e.g. by `magmas plan`), reused instead of solving again.
PlanCompareResult run_plan_compare(const SystemConfig& config, const ocp::PlanTask& task,
                                   const PlanCompareOptions& options, const ocp::PlanReport* solved = nullptr);

/// summary.md content (the table).
std::string plan_compare_markdown(const PlanCompareResult& r, const PlanCompareOptions& o);
/// compare.json content.
std::string plan_compare_json(const PlanCompareResult& r, const PlanCompareOptions& o);

}  // namespace magmas::studies
