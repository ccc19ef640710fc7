#pragma once
/// \file simulator.hpp
/// Time simulation of the planar MAGMaS (paper Sec. III eq. (10), Sec. V).
///
/// State (SimState): t (s); q = [theta (n), rad; delta (m), modal units] and
/// qdot (dim n+m) as in magmas/model/magmas_model.hpp; theta_ar (dim k), the
/// absolute attitudes of the aerial robots (rad, from the world x axis). The
/// robots are angular-rate controlled (paper Sec. IV-C): theta_ar is not part
/// of eq. (10) (passive joint at the robot CoM) and is integrated from the
/// commanded attitude rate, d theta_ar / dt = Command::attitude_rate.
///
/// Inputs (Command): joint torques tau (n, N m), thrusts lambda (k, N),
/// attitude rates (k, rad/s). A Controller is evaluated at its own rate
/// (SimulationOptions::control_rate, Hz) on the grid t_j = t0 + j / rate and
/// its command is held constant until the next tick (zero-order hold).
/// Before being applied, tau_i is clamped to [-torque_limit_i, torque_limit_i]
/// (MagmasModel::torque_limit(), +infinity: no limit) and lambda_j to
/// [thrust_min_j, thrust_max_j] (MagmasModel::thrust_min/max()), by
/// magmas::saturate_input (magmas/model/actuator_limits.hpp); each clamp is
/// counted (ticks, and the held time) per actuator in SaturationStats.
///
/// Observer: run() may be given a sim::Observer, called once at every
/// controller tick t_j, after the controller's compute() and the saturation and
/// before the integration over [t_j, t_{j+1}) during which that applied command
/// is held, with the state the controller saw (at t_j), the controller's
/// command and the applied (saturated) command. It sees every tick the
/// controller sees, and no other: none at the final time (see "ticks" below),
/// none for a command the simulator rejects (wrong size, not finite). Ticks:
/// t_j = t0 + j / control_rate for every j with t_j < t0 + duration, i.e.
/// ceil(duration * control_rate) of them up to rounding of t_j.
///
/// External force pulses (ForcePulse): a world-frame force F (N) on the load
/// point at `position` (m from the clamp, in [0, L]), active on
/// [start, start + duration). It enters eq. (10) as tau_ext = J_f(x)^T F,
/// J_f(x) = d p_f(x) / dq (paper eq. (9) at x).
///
/// No integrator step straddles a discontinuity: every step ends on the next
/// break point = min(next controller tick, next pulse edge, next log time,
/// end). Within a segment between break points the inputs and the set of active
/// pulses are constant, decided once at the segment's start.
///
/// Work bookkeeping: the simulator also integrates the work done by the
/// applied inputs and pulses, W_in = int (B u + tau_ext)^T qdot dt, and the
/// energy dissipated by modal damping, W_d = int qdot^T D qdot dt, so that
/// E(t) - E(t0) = W_in - W_d (E = kinetic + gravity + elastic) is an invariant
/// of the exact solution that tests and users can check.
///
/// RK4 and stiff loads: RK4 is stable for h |lambda| <= 2.83 on the imaginary axis and
/// accurate only well below. Before an RK4 run the simulator computes omega_max, the
/// largest |lambda| of the linearised free dynamics at the initial state
/// (highest_frequency(): eigenvalues of [0, I; -M^-1 K, -M^-1 D], gravity's stiffness
/// neglected; the highest coupled frequency lies above the highest clamped modal one). If
/// dt * omega_max > max_step_omega (default 0.5: there RK4's numerical damping of that mode is
/// ~0.14 % of its amplitude per period, a tenth of the decay of a 0.2 % damped mode; at 1 it is
/// 3.8 % per period and a 2 %-damped 10-mode load already fails the energy check), stiff_step = kSubstep (default) integrates with
/// dt / ceil(dt * omega_max / max_step_omega) and says so in SimulationResult::note;
/// kRefuse throws InputError naming dt, omega_max and the step needed. Controller ticks,
/// log rows and pulse edges are unchanged.
///
/// Semi-implicit integrator (kSemiImplicit), for stiff loads: the modal stiffness K and
/// damping D are linear with constant coefficients, so they are integrated by the
/// trapezoidal rule (A-stable; it conserves the energy of an undamped linear oscillator
/// exactly and dissipates exactly h vbar^T D vbar), and the rest (Coriolis, gravity,
/// inputs, pulses: the soft force f) explicitly at a predicted midpoint. A step of size h
/// from (q0, v0):
///   predictor (half step h/2, same scheme with f at the start): (q_mid, v_mid);
///   Mt = M(q_mid) + blkdiag(0, h/2 D + h^2/4 K)   (only the modal block changes: the
///        structured solve of dynamics.hpp applies with the constant ModalBlock of h);
///   v1 = v0 + h Mt^-1 [ f(q_mid, v_mid) - K (delta0 + h/2 deltadot0) - D deltadot0 ],
///   q1 = q0 + h (v0 + v1) / 2,
/// which is the trapezoidal rule on M(q_mid) v' = f - K q - D v with f frozen at the
/// midpoint: second order, and the step follows the arm and the soft force rather than
/// the highest mode (no omega_max substepping: a mode with h omega >> 1 is integrated
/// stably with a phase error, its energy kept; the accuracy report below still decides
/// whether the run is `success`). W_in and W_d advance with the midpoint input power at
/// vbar = (v0 + v1) / 2 and h vbar^T D vbar. Two dynamics evaluations a step, against
/// RK4's four.
///
/// Accuracy report: every run computes the energy-balance residual
/// r = E(t_end) - E(t0) - (W_in - W_d) (J), zero for the exact solution, and its scale
/// S = max over the logged times of (kinetic + elastic + |gravity - gravity(t0)| + |W_in| + W_d)
/// (independent of the zero of the gravity potential). A run with |r| > energy_tolerance * S
/// (and |r| > 1e-9 J) ends with status kInaccurate: the trajectory may be wrong, and the
/// message gives r, S and the step to try. The residual is in SimulationResult and on the
/// first lines of the CSV log.
///
/// Failure (SimulationStatus, never an exception): a non-finite state
/// (kNonFinite), |q_i| or |qdot_i| above SimulationOptions::max_abs_state, or
/// |E| above max_abs_energy (kBlowUp), or the adaptive integrator failing
/// (kIntegratorFailure). The message names the time and the coordinate; the
/// log written so far is flushed and renamed onto its final name (AtomicFile).
/// Misuse (wrong sizes of the initial state or of a controller's command, bad
/// options) throws magmas::InputError naming the field, the value and what was
/// expected.
///
/// CSV log (SimulationOptions::log_path, at log_rate Hz, plus the final time): first
/// comment lines starting with '#' (integrator, step, omega_max, energy residual, status;
/// filled in when the run ends), then a header line and the rows, with the
/// columns, in this order, with these header names (i = 1..n+m, j = 1..n,
/// r = 1..k):
///   t, q<i>, qd<i>, theta_ar<r>, tau_cmd<j>, thrust_cmd<r>, rate_cmd<r>,
///   tau<j>, thrust<r>, w_tip, pe_x, pe_y, theta_e, tip_x, tip_y, theta_tip,
///   kinetic, gravity, elastic, total, work_in, work_damping
/// tau/thrust are the applied (saturated) inputs; w_tip = w(L) = Phi(L) delta
/// (m); (pe_x, pe_y, theta_e) the end-effector pose; (tip_x, tip_y,
/// theta_tip) the load-tip pose p_f(L), theta_bar_l + atan w'(L); energies in
/// J (magmas/model/dynamics.hpp: kinetic_energy, potential_gravity,
/// potential_elastic); work_in, work_damping as above, J. Numbers with 12
/// significant digits. A failed run keeps the rows up to its last good break
/// point (the failure itself is in SimulationResult::message).
///
/// Hot path: run() allocates only at its start (workspaces, log buffer);
/// integrator steps, dynamics evaluations and controller ticks do not
/// (as long as the Controller does not). SI units and radians throughout.
#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "magmas/model/magmas_model.hpp"
#include "magmas/sim/integrators.hpp"

namespace magmas::sim {

/// The simulated state at time t. Sizes: q, qdot n+m; theta_ar k.
struct SimState {
  double t = 0.0;            ///< s
  Eigen::VectorXd q;         ///< [theta (rad); delta], dim n+m
  Eigen::VectorXd qdot;      ///< dim n+m
  Eigen::VectorXd theta_ar;  ///< absolute attitude of each aerial robot, rad, dim k

  /// Zero state of the right sizes for `model` (t = 0).
  static SimState zero(const MagmasModel& model);
};

/// Inputs requested by a controller. Sizes: tau n; thrust k; attitude_rate k.
struct Command {
  Eigen::VectorXd tau;            ///< joint torques, N m
  Eigen::VectorXd thrust;         ///< thrust magnitudes lambda_j, N, along each robot's body y axis
  Eigen::VectorXd attitude_rate;  ///< d theta_ar / dt, rad/s

  static Command zero(const MagmasModel& model);
};

/// A feedback law evaluated at the controller rate. `u` arrives sized (n, k, k)
/// holding the previous command; compute() overwrites it and must keep the sizes.
class Controller {
 public:
  virtual ~Controller() = default;
  virtual void compute(double t, const SimState& state, Command& u) = 0;
  /// Optional: the model's terms the controller computed in its last compute() at exactly that
  /// call's state, for the simulator's first right-hand side at the same state (RK4's first
  /// stage), which then does not compute them again: forward_kinematics(q, qdot), the arm block
  /// of M (upper triangle of mass_matrix's top-left n x n), C qdot (coriolis), g (gravity) and
  /// B(q, theta_ar) (input_matrix), computed with the same kin:: functions (so the same numbers).
  /// nullptr (the default): none, or `model` is not the controller's model.
  virtual const MagmasData<double>* state_terms(const MagmasModel& model) const {
    (void)model;
    return nullptr;
  }
};

/// Sees what the simulator applies, at every controller tick (file comment,
/// "Observer"). `applied` has the sizes of a Command: tau and thrust saturated,
/// attitude_rate as commanded. The references are valid during the call only.
class Observer {
 public:
  virtual ~Observer() = default;
  virtual void on_tick(double t, const SimState& state, const Command& commanded, const Command& applied) = 0;
};

/// Constant inputs (free response when all zero).
class ConstantInput final : public Controller {
 public:
  explicit ConstantInput(Command u) : u_(std::move(u)) {}
  void compute(double, const SimState&, Command& u) override { u = u_; }

 private:
  Command u_;
};

/// A world-frame force on the load, see the file comment.
struct ForcePulse {
  double position = 0.0;            ///< m from the clamp, in [0, L]
  Eigen::Vector2d force = Eigen::Vector2d::Zero();  ///< N, world frame
  double start = 0.0;               ///< s
  double duration = 0.0;            ///< s, > 0
};

/// kRk4: classical RK4 at dt (substepped against omega_max, see "RK4 and stiff loads").
/// kAdaptive: Dormand-Prince 5(4). kSemiImplicit: the linearly implicit midpoint scheme of
/// "Semi-implicit integrator" (2 dynamics evaluations a step, no substepping for stiff
/// modes; second order). The default stays kRk4: at the same dt it is 4th order, and on a
/// non-stiff system (dt * omega_max <= max_step_omega) it is the more accurate one.
enum class IntegratorKind { kRk4, kAdaptive, kSemiImplicit };
const char* to_string(IntegratorKind k);

/// What an RK4 run does when dt is too long for the highest frequency (file comment).
enum class StiffStepPolicy { kSubstep, kRefuse };

struct SimulationOptions {
  double duration = 10.0;          ///< s, > 0; the run covers [t0, t0 + duration]
  IntegratorKind integrator = IntegratorKind::kRk4;
  double dt = 1e-3;                ///< RK4 / semi-implicit step, s, > 0 (shortened to land on break points)
  AdaptiveOptions adaptive;        ///< used with kAdaptive
  double control_rate = 1000.0;    ///< controller ticks per second, Hz, > 0
  double log_rate = 100.0;         ///< CSV rows per second, Hz, > 0 (used only with log_path)
  std::string log_path;            ///< CSV file; empty: no log
  std::vector<ForcePulse> pulses;  ///< scheduled external forces on the load
  /// Blow-up bounds: a run stops with kBlowUp when |q_i| or |qdot_i| exceeds
  /// max_abs_state or |E| exceeds max_abs_energy (checked at every break point).
  /// Defaults: 1e4 rad (or rad/s, or modal units) is ~1600 turns, and 1e8 J is
  /// orders of magnitude above anything a 15 kg laboratory system can hold:
  /// both only trigger on a diverged integration.
  double max_abs_state = 1e4;
  double max_abs_energy = 1e8;
  StiffStepPolicy stiff_step = StiffStepPolicy::kSubstep;
  /// Largest dt * omega_max an RK4 run accepts before substepping (file comment), > 0.
  double max_step_omega = 0.5;
  /// Relative energy-balance residual above which a run is kInaccurate (file comment), > 0.
  double energy_tolerance = 1e-4;
  /// Called at most every `progress_interval` s of simulated time with the
  /// current time (e.g. for a progress line on stderr); may be empty.
  std::function<void(double t)> progress;
  double progress_interval = 1.0;

  /// Empty when valid against `model` (pulse positions within the load), else
  /// the message naming the field (and, for pulses, the index), its value and
  /// what is expected.
  [[nodiscard]] ValidationError validate(const MagmasModel& model) const;
};

/// kInaccurate: the run ended, but its energy-balance residual says the trajectory is not
/// to be trusted (file comment).
enum class SimulationStatus { kSuccess, kNonFinite, kBlowUp, kIntegratorFailure, kInaccurate };
const char* to_string(SimulationStatus s);

/// Saturation per actuator: number of controller ticks whose command was
/// clamped, and the total time the clamped command was held (s).
struct SaturationStats {
  std::vector<long> torque_ticks, thrust_ticks;     ///< dim n, k
  std::vector<double> torque_time, thrust_time;     ///< s, dim n, k
  long total_ticks() const;
};

/// Energies of eq. (10)'s Lagrangian at one state, J.
struct Energies {
  double kinetic = 0.0, gravity = 0.0, elastic = 0.0;
  double total() const { return kinetic + gravity + elastic; }
};

struct SimulationResult {
  SimulationStatus status = SimulationStatus::kSuccess;
  std::string message;           ///< empty on success; else names time and coordinate
  SimState final_state;          ///< last valid state (on failure: the last good break point)
  Energies initial_energy, final_energy;
  double work_in = 0.0;          ///< J, work of applied inputs and pulses over the run
  double work_damping = 0.0;     ///< J, energy dissipated by modal damping
  SaturationStats saturation;
  std::vector<double> pulse_time;  ///< per pulse, the simulated time it was applied, s
  /// omega_max of the file comment at the initial state, rad/s (RK4 and semi-implicit runs; 0 for adaptive).
  double omega_max = 0.0;
  double step = 0.0;             ///< RK4 or semi-implicit step used, s (dt, or dt / substeps); 0 for adaptive
  int substeps = 1;              ///< RK4 steps per dt (> 1: substepped for omega_max)
  double max_step_taken = 0.0;   ///< longest RK4 / semi-implicit step taken, s (break points shorten steps); 0 for adaptive
  double energy_residual = 0.0;  ///< r = E(t_end) - E(t0) - (W_in - W_d), J
  double energy_scale = 0.0;     ///< S of the file comment, J
  double relative_energy_residual() const { return energy_scale > 0.0 ? std::abs(energy_residual) / energy_scale : 0.0; }
  std::string note;              ///< what the simulator chose for the user (substepping), or empty
  long steps = 0;                ///< accepted integrator steps
  long rejected_steps = 0;       ///< adaptive only
  long evaluations = 0;          ///< dynamics evaluations
  long controller_ticks = 0;
  long log_rows = 0;
  double wall_time = 0.0;        ///< s
  bool ok() const { return status == SimulationStatus::kSuccess; }
};

/// Energies (kinetic, gravity, elastic) of `model` at (q, qdot), J. Allocates
/// its own data; for reports and tests (the simulator uses its workspace).
Energies compute_energies(const MagmasModel& model, const Eigen::VectorXd& q, const Eigen::VectorXd& qdot);

/// omega_max of the file comment: max |lambda| of [0, I; -M(q)^-1 K, -M(q)^-1 D] at q (dim n+m),
/// rad/s (0 for a model without modes and without stiffness). Allocates (once per run).
double highest_frequency(const MagmasModel& model, const Eigen::VectorXd& q);

/// Simulator of one model. Holds the workspaces (sized once); not thread-safe:
/// use one Simulator per thread.
class Simulator {
 public:
  /// Keeps a reference to `model`, which must outlive the simulator.
  /// Throws InputError when `options` are invalid for the model.
  Simulator(const MagmasModel& model, SimulationOptions options);
  ~Simulator();
  Simulator(Simulator&&) noexcept;
  Simulator& operator=(Simulator&&) = delete;
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  const SimulationOptions& options() const;

  /// Simulates from `initial` over options().duration, calling `observer` (if
  /// not null) at every controller tick. Throws InputError on wrong sizes of
  /// `initial` or of the controller's command, or on a log file that cannot be
  /// created; every numerical failure is in the result.
  SimulationResult run(const SimState& initial, Controller& controller, Observer* observer = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace magmas::sim
