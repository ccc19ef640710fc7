#pragma once
/// \file paper_study.hpp
/// The paper's simulation study (Sec. V, Fig. 5 and 6; docs/paper-corrections.md C16-C17) as a
/// reproducible program.
///
///  1. System: a validated SystemConfig (default experiments/configs/paper.yaml).
///  2. Reference: the eight-shaped end-effector trajectory
///     xi_d = nominal + (0.1 sin t, 0.1 cos 0.5t, 0.2 sin 0.5t) (control.nominal_pose).
///  3. Initial state: the arm on the reference at t = 0 (inverse kinematics:
///     closed form for n = 3, for n > 3 the DLS IK toward control::arm_posture;
///     theta' = J^-1 xi_d'(0), for n > 3 J^+ xi_d'(0)), the load at the feedforward equilibrium delta_e
///     (zero tip deflection), at rest in its modes, robots aligned with the load.
///  4. Scenarios: 1) tracking; 2) tracking with tip force pulses (5, 15) N for
///     0.05 s at t = 8 s and 16 s.
///  5. Controllers: 1) proposed (12)+(19); 2) (12)+(15); 3) PD of [18]+(15),
///     all with the same D_e, K_e.
///  6. Outputs in `out_dir`: scenario<S>_<controller>.csv (simulator logs),
///     metrics.json, summary.md, fig6_tip_deflection.png, fig5_snapshots.png,
///     thrust.png (each robot's applied thrust in scenario 2, one panel per robot),
///     report.html (study_reports.hpp: the six runs animated, the figures, the tables).
///
/// Settling time after a pulse: with dw(t) = w_tip(t) of scenario 2 minus
/// w_tip(t) of scenario 1 (same controller, same times), so that only the
/// pulse's response remains, and A = max |dw| in the pulse's window, from the
/// pulse to the next pulse or the end of the run, whichever comes first, the
/// settling time is the last time |dw| exceeds 5 % of A, measured from the
/// pulse's start. If |dw| still exceeds it in the last second of the window
/// (or the window is shorter than a second) the response has not settled
/// (reported as null). A pulse that starts at or after the end of the run was
/// never applied: null, and reported as "not applied".
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "magmas/control/magmas_controllers.hpp"
#include "magmas/core/error.hpp"
#include "magmas/model/system_config.hpp"
#include "magmas/sim/simulator.hpp"
#include "studies/report.hpp"

namespace magmas::studies {

struct PaperStudyOptions {
  control::ControlGains gains;            ///< of the three controllers (a system file's `control:` block)
  std::string out_dir = "results/paper";  ///< created if missing; empty: write nothing
  double duration = 30.0;                 ///< s per run
  double dt = sim::SimulationOptions{}.dt;                      ///< integration step, s
  /// kRk4 (the default, 4 dynamics evaluations a step) or kSemiImplicit (2 a step: the study
  /// in ~0.7x the time, second order against fourth: its metrics within 5e-3 relative of RK4's on
  /// the paper's system, 2.5e-2 on a 100x stiffer load;
  /// README "The paper's study"). kAdaptive is not offered: the controller ticks fix the steps.
  sim::IntegratorKind integrator = sim::IntegratorKind::kRk4;
  double control_rate = sim::SimulationOptions{}.control_rate;  ///< Hz
  double log_rate = sim::SimulationOptions{}.log_rate;          ///< CSV rows per second, Hz
  bool figures = true;                    ///< draw the PNG figures (needs gnuplot)
  std::vector<double> pulse_times{8.0, 16.0};   ///< s, scenario 2
  double pulse_duration = 0.05;                 ///< s
  Eigen::Vector2d pulse_force{5.0, 15.0};       ///< N, world frame, at the load tip
  double settling_band = 0.05;                  ///< fraction of the pulse response's peak
  std::function<void(const std::string&)> progress;  ///< progress lines (stderr in the CLI)
  ReportInputs report;  ///< report.html's inputs section; report.enabled = false: no report

  /// duration in (0, 3600] s, dt, control_rate and log_rate > 0, settling_band in (0, 1),
  /// integrator kRk4 or kSemiImplicit.
  [[nodiscard]] ValidationError validate() const;
};

struct RunMetrics {
  control::PaperController controller = control::PaperController::kProposed;
  int scenario = 1;
  std::string status;                 ///< simulator status ("success", ...; "inaccurate": energy balance off)
  std::string message;
  std::string log_file;               ///< CSV path ("" if not written)
  double rms_tip_deflection = 0.0;    ///< m, RMS of w(L) over the run
  double peak_tip_deflection = 0.0;   ///< m, max |w(L)|
  double rms_ee_position_error = 0.0; ///< m, RMS of |p_e - p_e^d|
  double rms_ee_angle_error = 0.0;    ///< rad, RMS of theta_e - theta_e^d
  double rms_tip_position_error = 0.0;  ///< m, RMS of |p_tip - p_tip^d| (p_tip^d: rigid load on xi_d)
  std::vector<std::optional<double>> settling_time;  ///< s per pulse (scenario 2); nullopt: not settled or not applied
  std::vector<bool> pulse_applied;                   ///< per pulse (scenario 2): false if it starts after the run's end
  std::vector<double> pulse_peak_response;           ///< m per pulse, max |dw|
  std::vector<double> peak_thrust;    ///< N per robot (dim k), max applied thrust of robot j
  std::vector<double> min_thrust;     ///< N per robot (dim k), min applied thrust of robot j
  std::vector<double> peak_torque;    ///< N m per joint (dim n), max |tau_i| applied
  std::vector<double> thrust_saturation_time;  ///< s per robot (dim k): time its command was clamped
  std::vector<double> torque_saturation_time;  ///< s per joint (dim n): time its command was clamped
  double energy_residual = 0.0;       ///< J, the simulator's energy-balance residual (sim/simulator.hpp)
  double relative_energy_residual = 0.0;  ///< of the run's energy scale
  std::string simulator_note;         ///< e.g. RK4 substepped for a stiff load; empty if none
  double wall_time = 0.0;             ///< s
};

struct PaperStudyResult {
  std::vector<RunMetrics> runs;  ///< scenario-major: (1, c1), (1, c2), (1, c3), (2, c1), ...
  double wall_time = 0.0;        ///< s, whole study
  std::vector<std::string> files;  ///< everything written
  const RunMetrics& get(int scenario, control::PaperController c) const;
};

/// Runs the study. Throws InputError on a config the controllers cannot use
/// (n < 3, m = 0, k = 0, unreachable nominal pose) or an unwritable out_dir.
/// Any n >= 3 (redundant arms with the null-space damping of magmas_controllers.hpp),
/// m >= 1, k >= 1.
PaperStudyResult run_paper_study(const SystemConfig& config, const PaperStudyOptions& options);

/// Initial state on the reference at t = 0 (step 3 above): the arm on ref0 by
/// control::arm_inverse_kinematics (`elbow` branch; for n > 3 the DLS IK toward
/// control::arm_posture), theta' = J^-1 xi_d' (n > 3: J^+ xi_d'), the load at the
/// feedforward equilibrium delta_e (15), at rest in its modes, robots aligned.
sim::SimState paper_initial_state(const MagmasModel& model, const control::PoseReference& ref0, int elbow);

/// Settling times after each pulse as defined above, from the tip deflection of
/// the run with pulses (w_pulse) and of its twin without (w_base) on the same
/// times t (s; m), pulses starting at pulse_times (s, increasing), a run of
/// `duration` s; nullopt: not settled, not applied (start >= duration) or
/// !run_ok. `peaks` (optional) receives max |dw| per pulse (m), `applied`
/// (optional) whether each pulse started before the end of the run.
std::vector<std::optional<double>> settling_times(const std::vector<double>& t, const std::vector<double>& w_pulse,
                                                  const std::vector<double>& w_base,
                                                  const std::vector<double>& pulse_times, double duration, double band,
                                                  bool run_ok, std::vector<double>* peaks = nullptr,
                                                  std::vector<bool>* applied = nullptr);

/// How a settling time reads in a summary: "1.14 s", "not settled" or "not applied".
/// `precision`: significant digits of the time.
std::string settling_text(const std::optional<double>& time, bool applied, int precision = 3);

double rms(const std::vector<double>& v);      ///< root mean square (0 for empty)
double max_abs(const std::vector<double>& v);  ///< max |v_i| (0 for empty)

/// The warning a summary prints when `failed` of `total` runs did not succeed
/// (simulator status not "success"): "" when failed == 0.
std::string failed_runs_warning(std::size_t failed, std::size_t total);

/// metrics.json content for a result.
std::string metrics_json(const SystemConfig& config, const PaperStudyOptions& options, const PaperStudyResult& r);

}  // namespace magmas::studies
