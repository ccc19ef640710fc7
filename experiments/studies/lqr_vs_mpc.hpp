#pragma once
/// \file lqr_vs_mpc.hpp
/// Benchmark of the vibration laws of controller 1 (the paper's (12) + (19)) on
/// the full nonlinear model: LQR with saturation against linear MPC
/// (ocp/linear_mpc.hpp), over scenarios where thrust bounds bind, the model is
/// wrong, the measurement is noisy or late.
///
/// Every run is the paper's closed loop (paper_study.hpp: eight-shaped
/// reference, initial state, RK4 at dt, arm control (12) at control_rate) with
/// only the vibration law replaced (PaperMagmasController::set_vibration_law):
///  - lqr:  (19), u = -K x with the continuous LQR gain, at control_rate
///          (exactly the paper's controller 1), saturated by the simulator;
///  - dlqr: the discrete LQR of the MPC's problem at mpc.rate (ZOH), saturated:
///          what MPC reproduces when no bound binds (same rate as MPC);
///  - mpc:  linear MPC at mpc.rate, horizon N = mpc.horizon, thrust bounds;
///  - rti:  real-time iteration MPC (ocp/rti_mpc.hpp) at rti.rate (100 Hz by default) on the
///          nonlinear MPC's NLP (trapezoidal collocation): one QP per tick, split into a
///          preparation and a feedback phase, both timed; it replaces the whole controller
///          like nmpc (in tip-bound it plans with the soft bound, in rate-limited with the
///          rate limit, which the harness also applies to its command as to every law's);
///  - nmpc: nonlinear MPC on the full model (ocp/nonlinear_mpc.hpp) at nmpc.rate,
///          which replaces the whole controller (arm and thrust); the paper's
///          controller still runs beside it, unused, for the metrics' lambda_ff
///          and delta_e. Its solve time is wall time of a non-real-time solve:
///          real_time_factor = median solve time x rate (> 1: slower than real time).
///
/// Scenarios (plant = the simulated system; the controller always uses the
/// nominal config): tracking (paper scenario 1), pulse (scenario 2), and, all
/// with thrust bounds that bind (robot j: [lambda_ff0_j - bound_margin,
/// lambda_ff0_j + bound_margin] within its own [thrust_min, thrust_max],
/// lambda_ff0_j robot j's feedforward (15) at t = 0, in both plant and
/// controller) and the pulses of scenario 2: pulse-bounded; ei+20, ei-20,
/// rhoa+10, rhoa-10 (plant EI or rhoA scaled); mode3 (plant with 3 modes, the
/// controller with 2); noise (Gaussian noise on the measured delta and delta',
/// fixed seed); delay (the move computed at a tick of the law is applied at
/// its next tick); rate-limited (pulse, every command rate-limited to
/// rate_limit, mpc plans with it); tip-bound (pulse, mpc with a soft bound
/// |w(L)| <= tip_deflection_max); and ei-20-wide: the pulses with the nominal (non-binding)
/// bounds and plant EI -20 % (the mismatch alone, without saturation). With
/// model mismatch the controller reads the plant's first m modal coordinates
/// as its own (an ideal modal filter of the nominal model).
///
/// Metrics per (scenario, controller): RMS and peak tip deflection w(L) of the
/// plant; settling time after each pulse (paper_study.hpp's definition, against
/// a twin run without pulses); per robot: thrust bound violations (time the
/// commanded thrust lay outside the bounds, clamped by the simulator), applied
/// thrust range and control effort (RMS of the applied thrust minus
/// lambda_ff); solve time of the law per tick
/// (median, p99, max) and missed deadlines (ticks whose solve took longer than
/// the period 1/rate of the law).
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "magmas/core/error.hpp"
#include "magmas/control/control_gains.hpp"
#include "magmas/model/system_config.hpp"
#include "magmas/qp/linear_mpc.hpp"
#include "magmas/qp/sampled_vibration_law.hpp"
#include "magmas/ocp/nonlinear_mpc.hpp"
#include "magmas/ocp/rti_mpc.hpp"
#include "studies/paper_study.hpp"
#include "studies/report.hpp"

namespace magmas::studies {

struct LqrVsMpcOptions {
  control::ControlGains gains;  ///< of every controller (a system file's `control:` block)
  std::string out_dir = "results/lqr_vs_mpc";  ///< created if missing; empty: write nothing
  double duration = 30.0;                      ///< s per run
  double dt = PaperStudyOptions{}.dt;                      ///< RK4 step, s
  double control_rate = PaperStudyOptions{}.control_rate;  ///< arm control (12) and lqr, Hz
  /// mpc and dlqr: rate (Hz) and horizon (steps) of the sampled law; kind, delay_steps,
  /// rate_limit and tip_deflection_max are set per controller and scenario.
  ocp::SampledLawSettings mpc;
  /// nmpc: rate (Hz), horizon (s), intervals (Hermite-Simpson), ...; control_rate, elbow and
  /// delay_ticks are set from the study and the scenario.
  ocp::NmpcSettings nmpc;
  /// rti: rate (Hz, 100 by default), horizon (s), intervals, ...; control_rate, elbow,
  /// delay_ticks and (tip-bound) tip_deflection_max are set from the study and the scenario.
  ocp::RtiSettings rti;
  double bound_margin = 1.0;                   ///< N, half width of the binding thrust bounds
  double noise_deflection = 5e-4;              ///< std of the noise on each measured delta_i (modal units)
  double noise_rate = 5e-3;                    ///< std on each measured delta'_i (modal units / s)
  /// Thrust rate limit of the rate-limited scenario, N/s (every law's command is
  /// rate-limited by the harness, as an actuator would; mpc also plans with it).
  double rate_limit = 20.0;
  /// Soft bound on |w(L)| of the tip-bound scenario, m (mpc plans with it; the
  /// metric is the time above it). 15 mm: below the 18.7 mm peak of the LQR on `pulse`.
  double tip_deflection_max = 0.015;
  unsigned seed = 7;                           ///< noise seed
  // The pulses of the paper's scenario 2 and the settling band (paper_study.hpp).
  std::vector<double> pulse_times = PaperStudyOptions{}.pulse_times;  ///< s
  double pulse_duration = PaperStudyOptions{}.pulse_duration;        ///< s
  double pulse_force_x = PaperStudyOptions{}.pulse_force.x();        ///< N, world frame, at the tip
  double pulse_force_y = PaperStudyOptions{}.pulse_force.y();        ///< N
  double settling_band = PaperStudyOptions{}.settling_band;          ///< fraction of the pulse response's peak
  std::vector<std::string> scenarios;    ///< subset by name; empty: all
  /// Subset of lqr, dlqr, mpc, rti, nmpc; empty: lqr, dlqr, mpc, rti (the converged nmpc,
  /// one Ipopt solve per tick, takes 10-35 min for all scenarios and is asked for by name).
  std::vector<std::string> controllers;
  bool figures = true;
  /// Write each run's simulator log (sim/simulator.hpp's CSV, one row per control
  /// tick) as out_dir/log_<scenario>_<controller>.csv (not the twins without pulses).
  bool logs = false;
  std::function<void(const std::string&)> progress;
  /// report.html (study_reports.hpp): its inputs section; report.enabled = false: no report.
  /// The report animates one scenario (bench_report_scenario), whose runs are always logged.
  ReportInputs report;

  /// duration in (0, 3600] s; mpc.rate and nmpc.rate in (0, control_rate]; mpc.horizon in
  /// 1..1000; nmpc.horizon in (0, 20] s; nmpc.intervals in 2..500; bound_margin in (0, 1e3] N;
  /// noise levels >= 0; rate_limit in (0, 1e6] N/s; tip_deflection_max in (0, 10] m.
  [[nodiscard]] ValidationError validate() const;
};

struct LqrVsMpcRun {
  double energy_residual = 0.0;           ///< J, the simulator's energy-balance residual (sim/simulator.hpp)
  double relative_energy_residual = 0.0;  ///< of the run's energy scale
  std::string simulator_note;             ///< e.g. RK4 substepped for a stiff load; empty if none
  std::string scenario, controller, status, message;
  double rms_tip_deflection = 0.0;   ///< m
  double peak_tip_deflection = 0.0;  ///< m
  std::vector<std::optional<double>> settling_time;  ///< s per pulse; nullopt: not settled or not applied
  std::vector<bool> pulse_applied;   ///< per pulse: false if it starts after the end of the run
  std::vector<double> bound_violation_time;  ///< s per robot (dim k): its commanded thrust outside its bounds
  std::vector<long> bound_violation_ticks;   ///< per robot (dim k): ticks of the above
  std::vector<double> thrust_min, thrust_max;  ///< N per robot (dim k): its applied thrust's range over the run
  std::vector<double> rms_effort;    ///< N per robot (dim k): RMS of its applied thrust - lambda_ff
  double rms_effort_total = 0.0;     ///< N, RMS over the run of |applied thrust - lambda_ff| (vector norm over robots)
  std::string log_file;              ///< the simulator log ("" unless options.logs)
  double peak_torque = 0.0;          ///< N m, max over the run and the joints of |tau_i| (the arm's effort)
  double rate_clipped_time = 0.0;    ///< s the harness had to rate-limit the command (rate-limited scenario)
  double time_above_tip_bound = 0.0; ///< s with |w(L)| > tip_deflection_max (tip-bound scenario)
  double max_slack = 0.0;            ///< m, largest slack of mpc's soft tip bound
  /// The cost (19) optimises, int (x^T Q x + u^T R u) dt over the run (nominal Q, R; x from the
  /// plant's first m modes, u = applied thrust - lambda_ff), what MPC minimises.
  double lqr_cost = 0.0;
  double law_rate = 0.0;             ///< Hz
  long solves = 0;                   ///< ticks of the law
  double solve_median = 0.0, solve_p99 = 0.0, solve_max = 0.0;  ///< s per tick
  long missed_deadlines = 0;         ///< ticks with a solve longer than 1 / law_rate
  double qp_iterations_mean = 0.0;   ///< active-set changes per tick (mpc, rti), Ipopt iterations per tick (nmpc)
  /// rti only (s per tick, the start-up tick excluded): its preparation phase (linearise,
  /// condense, factor) and feedback phase (measurement to updated plan), median and p99.
  double preparation_median = 0.0, preparation_p99 = 0.0, feedback_median = 0.0, feedback_p99 = 0.0;
  int qp_failures = 0;               ///< ticks where the QP failed (mpc: fell back to saturated LQR; nmpc: kept its last plan)
  double real_time_factor = 0.0;     ///< median solve time x law rate (> 1: slower than real time)
  double wall_time = 0.0;            ///< s
};

struct LqrVsMpcResult {
  std::vector<LqrVsMpcRun> runs;  ///< scenario-major
  /// N per robot (dim k), the binding bounds of the bounded scenarios (empty if none ran).
  std::vector<double> thrust_lo, thrust_hi;
  std::vector<double> lambda_ff0;  ///< N per robot (dim k), the feedforward (15) at t = 0 the bands are centred on
  double wall_time = 0.0;
  std::vector<std::string> files;
  /// Throws InputError if there is no such run.
  const LqrVsMpcRun& get(const std::string& scenario, const std::string& controller) const;
};

/// A perturbed closed-loop run, one case of a robustness sweep (studies/sweep.hpp), applied
/// on top of a named scenario: the plant differs from the nominal config the controller is
/// designed on (and from the scenario's plant), the measurement and the pulses differ from
/// the scenario's. The defaults change nothing (then the run is the scenario's own).
struct RunPerturbation {
  double ei_scale = 1.0;              ///< plant EI / nominal EI (times the scenario's scale), > 0
  double rhoa_scale = 1.0;            ///< plant rhoA / nominal rhoA (times the scenario's), > 0
  /// Plant modal damping ratio of every mode (>= 0), replacing the config's; < 0: the config's.
  double damping_ratio = -1.0;
  double damping_scale = 1.0;         ///< plant modal damping ratios zeta_i / nominal (after damping_ratio), >= 0
  double robot_mass_scale = 1.0;      ///< every plant robot's mass / nominal, > 0
  double robot_position_shift = 0.0;  ///< m added to every plant robot's position along the load
  /// Std of the extra noise on each measured delta_i (modal units) and delta'_i (modal
  /// units / s), independent of the scenario's own (noise scenario): the two add in quadrature.
  double noise_deflection = 0.0, noise_rate = 0.0;
  int delay_steps = 0;                ///< 0 or 1 tick of delay of the law (the delay scenario has 1)
  double pulse_scale = 1.0;           ///< pulse force / the options' pulse force
  double pulse_time_shift = 0.0;      ///< s added to every pulse start time
  unsigned noise_seed = 7;            ///< seed of the measurement noise (replaces options.seed)
};

/// One run of `controller` on `scenario` with the perturbation `p`; no twin run without
/// pulses, so settling_time is empty. What goes wrong in the run is its status, never an
/// exception: "invalid case" when the perturbed plant is not a valid system (message: why,
/// e.g. a robot shifted off the load), "error" for any other failure, the simulator's status
/// or "controller error" otherwise. Throws InputError on an unknown scenario or controller,
/// bad options, or a nominal config the benchmark cannot use (run_lqr_vs_mpc's conditions).
/// `log_path` (may be empty): the run's simulator log (sim/simulator.hpp's CSV, one row per
/// control tick), as bench's --logs writes it.
LqrVsMpcRun run_perturbed(const SystemConfig& nominal, const std::string& scenario, const std::string& controller,
                          const LqrVsMpcOptions& options, const RunPerturbation& p, const std::string& log_path = "");

/// The plant of run_perturbed(nominal, scenario, ..., p) (with the nominal thrust limits): its
/// EI, rhoA, modes, damping, robot masses and positions. Throws InputError on an unknown
/// scenario; the config is not validated (MagmasModel::build does that).
SystemConfig perturbed_plant(const SystemConfig& nominal, const std::string& scenario, const RunPerturbation& p);

/// Throws InputError when `config` cannot run the benchmark's `scenarios` (names; unknown
/// ones are errors too): run_lqr_vs_mpc's conditions (n >= 3, m >= 1, k >= 1; a bounded
/// scenario needs each robot's feedforward at t = 0 inside its thrust limits).
void check_benchmark_system(const SystemConfig& config, const LqrVsMpcOptions& options,
                            const std::vector<std::string>& scenarios);

/// Names and one-line descriptions of the scenarios, in run order.
std::vector<std::pair<std::string, std::string>> lqr_vs_mpc_scenarios();

/// Runs the benchmark. Throws InputError on an unknown scenario/controller name
/// (naming it and listing the valid ones), bad options, a config the paper's
/// controllers cannot use (n < 3, m = 0 or k = 0; any n >= 3, m >= 1, k >= 1 runs, nmpc
/// on the sizes its point function covers), a bounded scenario on a system where a robot's
/// feedforward at t = 0 lies outside its own thrust limits, or an unwritable out_dir.
LqrVsMpcResult run_lqr_vs_mpc(const SystemConfig& config, const LqrVsMpcOptions& options);

/// results.json content.
std::string lqr_vs_mpc_json(const SystemConfig& config, const LqrVsMpcOptions& options, const LqrVsMpcResult& r);

}  // namespace magmas::studies
