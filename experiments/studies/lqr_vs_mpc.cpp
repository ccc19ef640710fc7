#include "studies/lqr_vs_mpc.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "magmas/control/magmas_controllers.hpp"
#include "magmas/core/atomic_file.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/qp/sampled_vibration_law.hpp"
#include "magmas/ocp/nonlinear_mpc.hpp"
#include "magmas/sim/simulator.hpp"
#include "studies/gnuplot.hpp"
#include "studies/paper_study.hpp"
#include "studies/study_reports.hpp"

namespace magmas::studies {

namespace {

struct Scenario {
  std::string name, description;
  bool pulses = true, bounded = true, noise = false, delay = false;
  double ei_scale = 1.0, rhoa_scale = 1.0;
  int extra_modes = 0;
  bool rate_limited = false, tip_bounded = false;  ///< options.rate_limit / options.tip_deflection_max apply
};

const std::vector<Scenario>& all_scenarios() {
  static const std::vector<Scenario> s = {
      {.name = "tracking",
       .description = "paper scenario 1: eight-shaped tracking, nominal thrust bounds",
       .pulses = false,
       .bounded = false},
      {.name = "pulse",
       .description = "paper scenario 2: tracking + tip pulses, nominal thrust bounds",
       .pulses = true,
       .bounded = false},
      {.name = "pulse-bounded", .description = "scenario 2 with thrust bounds that bind", .pulses = true, .bounded = true},
      {.name = "ei+20", .description = "pulse-bounded, plant EI +20 %", .ei_scale = 1.2},
      {.name = "ei-20", .description = "pulse-bounded, plant EI -20 %", .ei_scale = 0.8},
      {.name = "ei-20-wide",
       .description = "pulse, nominal (non-binding) thrust bounds, plant EI -20 %",
       .bounded = false,
       .ei_scale = 0.8},
      {.name = "rhoa+10", .description = "pulse-bounded, plant rhoA +10 %", .rhoa_scale = 1.1},
      {.name = "rhoa-10", .description = "pulse-bounded, plant rhoA -10 %", .rhoa_scale = 0.9},
      {.name = "mode3", .description = "pulse-bounded, plant with an unmodelled 3rd mode", .extra_modes = 1},
      {.name = "noise", .description = "pulse-bounded, noise on the measured deflections", .noise = true},
      {.name = "delay", .description = "pulse-bounded, one step of delay of the vibration law", .delay = true},
      {.name = "rate-limited",
       .description = "pulse, nominal thrust bounds, thrust rate limit (every law's command is rate-limited; mpc "
                      "plans with it)",
       .bounded = false,
       .rate_limited = true},
      {.name = "tip-bound",
       .description = "pulse, nominal thrust bounds, soft bound on |w(L)| (mpc plans with it; the metric is the time "
                      "above it)",
       .bounded = false,
       .tip_bounded = true},
  };
  return s;
}

const std::vector<std::string>& all_controllers() {
  static const std::vector<std::string> c = {"lqr", "dlqr", "mpc", "rti", "nmpc"};
  return c;
}

/// The controllers run when none is named: all but the converged nmpc (slow).
const std::vector<std::string>& default_controllers() {
  static const std::vector<std::string> c = {"lqr", "dlqr", "mpc", "rti"};
  return c;
}

std::string describe_controller(const std::string& c, const LqrVsMpcOptions& o) {
  if (c == "lqr") return "LQR (19) at " + format_number(o.control_rate, 4) + " Hz, saturated";
  if (c == "dlqr") return "discrete LQR at " + format_number(o.mpc.rate, 4) + " Hz, saturated";
  if (c == "rti")
    return "real-time iteration MPC of the full model at " + format_number(o.rti.rate, 4) + " Hz, horizon " +
           format_number(o.rti.horizon, 4) + " s, " + std::to_string(o.rti.intervals) +
           " trapezoidal intervals, one QP per tick (arm and thrust)";
  if (c == "nmpc")
    return "nonlinear MPC of the full model at " + format_number(o.nmpc.rate, 4) + " Hz, horizon " +
           format_number(o.nmpc.horizon, 4) + " s, " + std::to_string(o.nmpc.intervals) +
           " Hermite-Simpson intervals (arm and thrust)";
  return "linear MPC at " + format_number(o.mpc.rate, 4) + " Hz, N = " + std::to_string(o.mpc.horizon);
}

/// Per-tick samples of one run: thrust[j] robot j's applied thrust (N),
/// effort[j] its deviation from lambda_ff (N).
struct Trace {
  std::vector<double> t, w_tip;
  std::vector<std::vector<double>> thrust, effort;
};

/// The law under test as it runs on the plant: it measures the plant's state
/// through the first m modes of the controller's model (model mismatch), plus
/// noise on delta and delta' (fixed seed), runs the paper controller `inner`
/// with its vibration law (or, with `nmpc` or `rti`, that MPC instead: `inner` then
/// does not run) and, in the rate-limited scenario, limits the thrust
/// command's rate of change (an actuator property the simulator does not
/// model). Keeps the thrust and modal references of the last tick for the
/// metrics: the paper's lambda_ff and delta_e, or with the NMPC those of the
/// static equilibrium (15) at its reference pose (NonlinearMpc::reference_at):
/// its thrust direction is free, so the paper's feedforward at the measured
/// attitude is not its reference (and may not exist).
class MeasuredRateLimitedLaw final : public sim::Controller {
 public:
  MeasuredRateLimitedLaw(const MagmasModel& plant, const MagmasModel& ctrl_model,
                         control::PaperMagmasController& inner, const Scenario& sc, const LqrVsMpcOptions& o,
                         const RunPerturbation& p, sim::Controller* full = nullptr,
                         const ocp::MpcTrackingProblem* tracking = nullptr)
      : plant_(plant), inner_(inner), full_(full), tracking_(tracking),
        noise_deflection_(std::hypot(sc.noise ? o.noise_deflection : 0.0, p.noise_deflection)),
        noise_rate_(std::hypot(sc.noise ? o.noise_rate : 0.0, p.noise_rate)),
        noise_(noise_deflection_ > 0.0 || noise_rate_ > 0.0), o_(o), rng_(p.noise_seed),
        meas_(sim::SimState::zero(ctrl_model)) {
    xr_.resize(2 * ctrl_model.nq());
    ur_.resize(ctrl_model.n() + 2 * ctrl_model.k());
    lambda_ref_.resize(ctrl_model.k());
    delta_ref_.resize(ctrl_model.m());
    if (sc.rate_limited) rate_step_ = o.rate_limit / o.control_rate;
  }
  void compute(double t, const sim::SimState& s, sim::Command& u) override {
    const int n = plant_.n(), mc = static_cast<int>(meas_.q.size()) - n;
    meas_.t = t;
    meas_.q.head(n) = s.q.head(n);
    meas_.qdot.head(n) = s.qdot.head(n);
    meas_.q.tail(mc) = s.q.segment(n, mc);
    meas_.qdot.tail(mc) = s.qdot.segment(n, mc);
    meas_.theta_ar = s.theta_ar;
    if (noise_)
      for (int i = 0; i < mc; ++i) {
        meas_.q(n + i) += noise_deflection_ * normal_(rng_);
        meas_.qdot(n + i) += noise_rate_ * normal_(rng_);
      }
    if (full_) {
      full_->compute(t, meas_, u);
      tracking_->reference_at(t, xr_, ur_);
      for (Eigen::Index j = 0; j < u.thrust.size(); ++j) lambda_ref_(j) = ur_.segment(n + 2 * j, 2).norm();
      delta_ref_ = xr_.segment(n, mc);
    } else {
      inner_.compute(t, meas_, u);
      lambda_ref_ = inner_.diagnostics().lambda_ff;
      delta_ref_ = inner_.diagnostics().delta_e;
    }
    if (rate_step_ < std::numeric_limits<double>::infinity()) {
      // The actuator's rate limit, for every law: the command moves at most
      // rate_limit / control_rate per tick from the last applied one.
      if (!started_) prev_thrust_ = u.thrust;
      for (Eigen::Index j = 0; j < u.thrust.size(); ++j) {
        const double c = std::clamp(u.thrust(j), prev_thrust_(j) - rate_step_, prev_thrust_(j) + rate_step_);
        if (c != u.thrust(j)) rate_clipped_ += 1.0 / o_.control_rate;
        u.thrust(j) = c;
      }
      prev_thrust_ = u.thrust;
    }
    started_ = true;
  }
  const Eigen::VectorXd& lambda_ref() const { return lambda_ref_; }  ///< N, dim k, of the last tick
  const Eigen::VectorXd& delta_ref() const { return delta_ref_; }    ///< modal, dim m, of the last tick
  double rate_clipped_time() const { return rate_clipped_; }

 private:
  const MagmasModel& plant_;
  control::PaperMagmasController& inner_;
  sim::Controller* full_;                     ///< nmpc or rti: replaces `inner_`
  const ocp::MpcTrackingProblem* tracking_;  ///< its reference
  Eigen::VectorXd xr_, ur_, lambda_ref_, delta_ref_;
  double noise_deflection_, noise_rate_;  ///< stds: the scenario's and the perturbation's in quadrature
  bool noise_;
  const LqrVsMpcOptions& o_;
  std::mt19937 rng_;
  std::normal_distribution<double> normal_;
  sim::SimState meas_;
  double rate_step_ = std::numeric_limits<double>::infinity();  ///< N per control tick
  bool started_ = false;
  Eigen::VectorXd prev_thrust_;
  double rate_clipped_ = 0.0;
};

/// The benchmark's metrics at every controller tick, from the plant's state,
/// the applied thrust and the law's references (MeasuredRateLimitedLaw): the
/// trace, the LQR cost of (16) on the deviation from the references, the peak
/// commanded torque, the time |w(L)| spends above the tip bound.
class MetricsObserver final : public sim::Observer {
 public:
  MetricsObserver(const MagmasModel& plant, const MagmasModel& ctrl_model, const MeasuredRateLimitedLaw& law,
                  const control::ControlGains& gains, const Scenario& sc, const LqrVsMpcOptions& o, Trace& trace)
      : plant_(plant), law_(law), trace_(trace), o_(o), problem_(control::vibration_lqr_problem(ctrl_model, gains)) {
    x_.resize(problem_.Q.rows());
    du_.resize(problem_.R.rows());
    if (sc.tip_bounded) tip_max_ = o.tip_deflection_max;
    const std::size_t n = static_cast<std::size_t>(o.duration * o.control_rate) + 8;
    for (auto* v : {&trace.t, &trace.w_tip}) v->reserve(n);
    for (auto* v : {&trace.thrust, &trace.effort}) {
      v->assign(static_cast<std::size_t>(ctrl_model.k()), {});
      for (auto& w : *v) w.reserve(n);
    }
  }
  void on_tick(double t, const sim::SimState& s, const sim::Command& u, const sim::Command& applied) override {
    const int n = plant_.n(), mc = static_cast<int>(law_.delta_ref().size());
    for (Eigen::Index j = 0; j < applied.thrust.size(); ++j) {
      du_(j) = applied.thrust(j) - law_.lambda_ref()(j);
      trace_.thrust[static_cast<std::size_t>(j)].push_back(applied.thrust(j));
      trace_.effort[static_cast<std::size_t>(j)].push_back(du_(j));
    }
    x_.head(mc) = s.qdot.segment(n, mc);
    x_.tail(mc) = s.q.segment(n, mc) - law_.delta_ref();
    cost_ += (x_.dot(problem_.Q * x_) + du_.dot(problem_.R * du_)) / o_.control_rate;
    trace_.t.push_back(t);
    trace_.w_tip.push_back(tip_deflection(plant_, s.q));
    if (std::abs(trace_.w_tip.back()) > tip_max_) above_tip_ += 1.0 / o_.control_rate;
    peak_torque_ = std::max(peak_torque_, u.tau.cwiseAbs().maxCoeff());
  }
  double cost() const { return cost_; }
  double peak_torque() const { return peak_torque_; }
  double time_above_tip_bound() const { return above_tip_; }

 private:
  const MagmasModel& plant_;
  const MeasuredRateLimitedLaw& law_;
  Trace& trace_;
  const LqrVsMpcOptions& o_;
  control::VibrationLqrProblem problem_;
  Eigen::VectorXd x_, du_;
  double cost_ = 0.0;
  double peak_torque_ = 0.0;
  double tip_max_ = std::numeric_limits<double>::infinity();  ///< m
  double above_tip_ = 0.0;
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
  return v[std::min(i, v.size() - 1)];
}

/// `c` with robot j's thrust limits set to [lo[j], hi[j]] (N, dim k each).
SystemConfig with_bounds(SystemConfig c, const std::vector<double>& lo, const std::vector<double>& hi) {
  for (std::size_t j = 0; j < c.aerial_robots.size(); ++j)
    c.aerial_robots[j].thrust_min = lo[j], c.aerial_robots[j].thrust_max = hi[j];
  return c;
}

struct RunOut {
  LqrVsMpcRun run;
  Trace trace;
};

/// The plant of a run: the controller's config with the scenario's and the perturbation's
/// changes (EI, rhoA, unmodelled modes, damping, robot masses and positions).
SystemConfig plant_config(const SystemConfig& ctrl_cfg, const Scenario& sc, const RunPerturbation& p) {
  SystemConfig plant_cfg = ctrl_cfg;
  plant_cfg.load.EI *= sc.ei_scale * p.ei_scale;
  plant_cfg.load.rhoA *= sc.rhoa_scale * p.rhoa_scale;
  for (int e = 0; e < sc.extra_modes; ++e) {
    plant_cfg.load.modes += 1;
    plant_cfg.load.damping_ratio.push_back(plant_cfg.load.damping_ratio.empty() ? 0.0
                                                                                : plant_cfg.load.damping_ratio.back());
  }
  for (double& zeta : plant_cfg.load.damping_ratio) zeta = (p.damping_ratio >= 0.0 ? p.damping_ratio : zeta) * p.damping_scale;
  for (auto& robot : plant_cfg.aerial_robots) {
    robot.mass *= p.robot_mass_scale;
    robot.position += p.robot_position_shift;
  }
  return plant_cfg;
}

RunOut run_one(const SystemConfig& nominal, const Scenario& sc, const std::string& controller, bool pulses,
               const LqrVsMpcOptions& o, const std::vector<double>& lo, const std::vector<double>& hi,
               const std::string& log_path, const RunPerturbation& p = {}) {
  const auto w0 = std::chrono::steady_clock::now();
  const SystemConfig ctrl_cfg = sc.bounded ? with_bounds(nominal, lo, hi) : nominal;
  const MagmasModel plant = MagmasModel::build(plant_config(ctrl_cfg, sc, p));
  const MagmasModel ctrl_model = MagmasModel::build(ctrl_cfg);
  const control::EightShapedTrajectory reference(o.gains.nominal_pose);
  control::PaperMagmasController ctrl(ctrl_model, o.gains, control::PaperController::kProposed, reference);
  ocp::SampledLawSettings ls = o.mpc;
  ls.kind = controller == "lqr"    ? ocp::SampledLawSettings::Kind::kLqr
            : controller == "dlqr" ? ocp::SampledLawSettings::Kind::kDiscreteLqr
                                   : ocp::SampledLawSettings::Kind::kMpc;
  ls.rate = controller == "lqr" ? o.control_rate : o.mpc.rate;
  const int delay = std::max(sc.delay ? 1 : 0, p.delay_steps);  // the laws take 0 or 1
  ls.delay_steps = delay;
  if (sc.rate_limited) ls.rate_limit = o.rate_limit;
  if (sc.tip_bounded) ls.tip_deflection_max = o.tip_deflection_max;
  ocp::SampledVibrationLaw law(ctrl_model, o.gains, ls);
  std::unique_ptr<ocp::NonlinearMpc> nmpc;
  std::unique_ptr<ocp::RtiMpc> rti;
  if (controller == "nmpc") {
    ocp::NmpcSettings ns = o.nmpc;
    ns.control_rate = o.control_rate;
    ns.elbow = o.gains.elbow;
    ns.delay_ticks = delay;
    nmpc = std::make_unique<ocp::NonlinearMpc>(ctrl_model, o.gains, reference, ns);
  } else if (controller == "rti") {
    ocp::RtiSettings rs = o.rti;
    rs.control_rate = o.control_rate;
    rs.elbow = o.gains.elbow;
    rs.delay_ticks = delay;
    if (sc.tip_bounded) rs.tip_deflection_max = o.tip_deflection_max;
    if (sc.rate_limited) rs.rate_limit = o.rate_limit;
    rti = std::make_unique<ocp::RtiMpc>(ctrl_model, o.gains, reference, rs);
  } else {
    ctrl.set_vibration_law(law.as_law());
  }

  RunOut out;
  bool controller_error = false;
  sim::Controller* full = nmpc ? static_cast<sim::Controller*>(nmpc.get()) : rti.get();
  const ocp::MpcTrackingProblem* tracking = nmpc ? &nmpc->tracking() : rti ? &rti->tracking() : nullptr;
  MeasuredRateLimitedLaw law_on_plant(plant, ctrl_model, ctrl, sc, o, p, full, tracking);
  MetricsObserver metrics(plant, ctrl_model, law_on_plant, o.gains, sc, o, out.trace);
  sim::SimulationOptions so;
  so.duration = o.duration;
  so.dt = o.dt;
  so.control_rate = o.control_rate;
  if (!log_path.empty()) {
    so.log_path = log_path;
    so.log_rate = o.control_rate;
  }
  if (pulses)
    for (double tp : o.pulse_times)
      so.pulses.push_back({plant.load_length(), p.pulse_scale * Eigen::Vector2d(o.pulse_force_x, o.pulse_force_y),
                           tp + p.pulse_time_shift, o.pulse_duration});
  sim::Simulator simulator(plant, so);
  const sim::SimState x0 = paper_initial_state(plant, reference(0.0), o.gains.elbow);
  // A controller that throws (e.g. the arm control (12) at a singular pose, an NMPC
  // whose plant diverged) ends this run, not the benchmark: its metrics cover the
  // time simulated so far and its status says why.
  sim::SimulationResult sr;
  try {
    sr = simulator.run(x0, law_on_plant, &metrics);
  } catch (const std::exception& e) {
    sr.message = e.what();
    controller_error = true;
  }

  LqrVsMpcRun& r = out.run;
  r.scenario = sc.name;
  r.controller = controller;
  r.status = controller_error ? "controller error" : sim::to_string(sr.status);
  r.message = sr.message;
  r.energy_residual = sr.energy_residual;
  r.relative_energy_residual = sr.relative_energy_residual();
  r.simulator_note = sr.note;
  r.rms_tip_deflection = rms(out.trace.w_tip);
  r.peak_tip_deflection = max_abs(out.trace.w_tip);
  // The simulator's statistics are empty when the controller threw before the run started.
  const std::size_t k = out.trace.thrust.size();
  r.bound_violation_time.assign(k, 0.0);
  r.bound_violation_ticks.assign(k, 0);
  for (std::size_t j = 0; j < std::min(k, sr.saturation.thrust_time.size()); ++j) {
    r.bound_violation_time[j] = sr.saturation.thrust_time[j];
    r.bound_violation_ticks[j] = sr.saturation.thrust_ticks[j];
  }
  double effort2 = 0.0;
  for (std::size_t j = 0; j < k; ++j) {
    const auto& lambda = out.trace.thrust[j];
    r.thrust_min.push_back(lambda.empty() ? 0.0 : *std::min_element(lambda.begin(), lambda.end()));
    r.thrust_max.push_back(lambda.empty() ? 0.0 : *std::max_element(lambda.begin(), lambda.end()));
    r.rms_effort.push_back(rms(out.trace.effort[j]));
    effort2 += r.rms_effort.back() * r.rms_effort.back();
  }
  r.rms_effort_total = std::sqrt(effort2);
  r.peak_torque = metrics.peak_torque();
  r.rate_clipped_time = law_on_plant.rate_clipped_time();
  r.time_above_tip_bound = metrics.time_above_tip_bound();
  r.lqr_cost = metrics.cost();
  // Solve time per tick: the law's; nmpc's Ipopt solves; rti's preparation + feedback
  // (its start-up tick, an SQP to convergence, excluded).
  std::vector<double> st, prep, feed;
  long iterations = law.qp_iterations();
  r.max_slack = law.max_slack();
  r.law_rate = ls.rate;
  r.qp_failures = law.failures();
  if (nmpc) {
    st = nmpc->solve_seconds();
    iterations = 0;
    for (const auto& tick : nmpc->ticks()) iterations += tick.iterations;
    r.max_slack = 0.0;
    r.law_rate = o.nmpc.rate;
    r.qp_failures = nmpc->failures();
  } else if (rti) {
    iterations = 0;
    r.max_slack = 0.0;
    for (std::size_t i = 1; i < rti->ticks().size(); ++i) {
      const ocp::RtiTick& tick = rti->ticks()[i];
      prep.push_back(tick.preparation_seconds);
      feed.push_back(tick.feedback_seconds);
      st.push_back(tick.preparation_seconds + tick.feedback_seconds);
      iterations += tick.qp_iterations;
      r.max_slack = std::max(r.max_slack, tick.max_slack);
    }
    r.law_rate = rti->settings().rate;
    r.qp_failures = rti->failures();
    r.preparation_median = quantile(prep, 0.5);
    r.preparation_p99 = quantile(prep, 0.99);
    r.feedback_median = quantile(feed, 0.5);
    r.feedback_p99 = quantile(feed, 0.99);
  } else {
    st = law.solve_seconds();
  }
  r.solves = static_cast<long>(st.size());
  r.solve_median = quantile(st, 0.5);
  r.solve_p99 = quantile(st, 0.99);
  r.solve_max = st.empty() ? 0.0 : *std::max_element(st.begin(), st.end());
  r.missed_deadlines = std::count_if(st.begin(), st.end(), [&](double s) { return s > 1.0 / r.law_rate; });
  r.qp_iterations_mean = st.empty() ? 0.0 : static_cast<double>(iterations) / static_cast<double>(st.size());
  r.real_time_factor = r.solve_median * r.law_rate;
  r.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  return out;
}

std::string fmt_settle(const LqrVsMpcRun& m) {
  if (m.settling_time.empty()) return "-";
  std::string out;
  for (std::size_t i = 0; i < m.settling_time.size(); ++i) {
    if (i) out += " / ";
    out += settling_text(m.settling_time[i], m.pulse_applied[i]);
  }
  return out;
}

/// Trace files (t, w_tip, one thrust column per robot) and, per shown scenario, a
/// figure: tip deflection, then one panel per robot with its applied thrust and,
/// in bounded scenarios, its own band [lo_j, hi_j] (N) dashed.
void write_figures(const std::string& dir, const std::vector<std::string>& controllers,
                   const std::vector<std::pair<std::string, std::vector<const Trace*>>>& shown,
                   const std::vector<double>& lo, const std::vector<double>& hi, std::vector<std::string>& files) {
  static const char* colours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728"};
  std::size_t k = 0;
  for (const auto& [scenario, traces] : shown)
    for (std::size_t c = 0; c < controllers.size(); ++c) {
      const Trace& tr = *traces[c];
      k = tr.thrust.size();
      std::ostringstream os;
      os << "# t (s)  w_tip (mm)";
      for (std::size_t j = 0; j < k; ++j) os << "  thrust" << j + 1 << " (N)";
      os << '\n';
      for (std::size_t i = 0; i < tr.t.size(); i += 5) {
        os << tr.t[i] << ' ' << 1e3 * tr.w_tip[i];
        for (std::size_t j = 0; j < k; ++j) os << ' ' << tr.thrust[j][i];
        os << '\n';
      }
      const std::string path = dir + "/trace_" + scenario + "_" + controllers[c] + ".dat";
      write_file_atomic(path, os.str());
      files.push_back(path);
    }
  auto plot = [&](const std::string& scenario, std::size_t column) {
    std::ostringstream gp;
    gp << "plot ";
    for (std::size_t c = 0; c < controllers.size(); ++c)
      gp << (c ? ", \\\n     " : "") << "'" << dir << "/trace_" << scenario << "_" << controllers[c] << ".dat' u 1:"
         << column << " w l lw 1.5 lc rgb '" << colours[c % 4] << "' t '" << controllers[c] << "'";
    return gp.str();
  };
  for (const auto& [scenario, traces] : shown) {
    (void)traces;
    const bool bounded = scenario != "pulse" && lo.size() == k;
    std::ostringstream gp;
    gp << "set terminal pngcairo size 1200," << 400 * (k + 1) << " font 'Sans,11'\nset output '@OUT@'\n"
       << "set multiplot layout " << k + 1 << ",1 title 'Scenario " << scenario << ": LQR vs MPC on the full model'\n"
       << "set grid\nset xlabel 't (s)'\nset key top right\nset ylabel 'w(L) (mm)'\n"
       << "set title 'tip deflection'\n" << plot(scenario, 2) << "\n"
       << "set ylabel 'thrust (N)'\n";
    for (std::size_t j = 0; j < k; ++j) {
      gp << "set title 'applied thrust of robot " << j + 1 << (bounded ? " (dashed: its bounds)" : "") << "'\n";
      gp << plot(scenario, 3 + j);
      if (bounded)
        gp << ", \\\n     " << lo[j] << " w l dt 2 lc rgb 'gray' t 'bounds', " << hi[j]
           << " w l dt 2 lc rgb 'gray' notitle";
      gp << "\n";
    }
    gp << "unset multiplot\n";
    const std::string png = dir + "/" + scenario + ".png";
    render_png(png, gp.str());
    files.push_back(png);
  }
}

std::string summary_markdown(const SystemConfig& c, const LqrVsMpcOptions& o, const LqrVsMpcResult& r,
                             const std::vector<std::string>& controllers) {
  std::ostringstream md;
  md << "# LQR vs MPC: vibration suppression on the full MAGMaS model\n\n"
     << "System `" << c.source << "`; every run is the paper's controller 1 (workspace control (12) at "
     << o.control_rate << " Hz, eight-shaped reference, RK4 at dt = " << o.dt << " s, " << o.duration
     << " s) with only its vibration law replaced, except nmpc and rti, which replace the whole controller. "
        "Controllers:\n\n";
  for (const auto& k : controllers) md << "- `" << k << "`: " << describe_controller(k, o) << "\n";
  md << "\n";
  if (!r.thrust_lo.empty()) {
    md << "Binding thrust bounds (all scenarios but tracking, pulse, ei-20-wide, rate-limited and tip-bound), per "
          "robot: its own lambda_ff(0) -+ "
       << o.bound_margin << " N within its thrust limits:";
    for (std::size_t j = 0; j < r.thrust_lo.size(); ++j)
      md << (j ? "," : "") << " robot " << j + 1 << " [" << format_number(r.thrust_lo[j], 4) << ", " << format_number(r.thrust_hi[j], 4)
         << "] N (lambda_ff(0) = " << format_number(r.lambda_ff0[j], 4) << " N)";
    md << ". ";
  }
  md << "Pulses (" << o.pulse_force_x << ", " << o.pulse_force_y << ") N for " << o.pulse_duration << " s at t =";
  for (double t : o.pulse_times) md << " " << t;
  md << " s. Noise: std " << o.noise_deflection << " on delta_i, " << o.noise_rate << " /s on delta'_i (seed " << o.seed
     << "). Delay: the move of a tick is applied at the next tick of the law.\n\n"
     << "Columns: RMS/peak of the plant's tip deflection w(L); settling after each pulse (last time the difference "
        "to a twin run without pulses exceeds "
     << 100 * o.settling_band
     << " % of its peak, until the next pulse or the end of the run; \"not applied\": the pulse starts after the end "
        "of the run); per robot r: violation r = time its commanded thrust lay outside its bounds (the simulator "
        "clamps it), thrust r = min...max of its applied thrust, effort r = RMS of its applied thrust - lambda_ff "
        "(nmpc, rti: - the thrust of the static equilibrium (15) at its reference pose); peak torque = max |tau_i| of the arm; cost (19) = int x^T Q x + u^T R u dt on the plant (what "
        "MPC minimises); solve = time of the law per tick (median / p99 / max); "
        "missed = ticks slower than the law's period; RTF = real-time factor, median solve time x rate (> 1: "
        "slower than real time, the loop is simulated as if the solve were instantaneous); it./tick = QP "
        "active-set changes (mpc, rti) or Ipopt iterations (nmpc) per tick; rti's solve = its preparation + "
        "feedback phases (the start-up tick, an SQP to convergence, excluded).\n\n";
  const std::size_t k = static_cast<std::size_t>(c.k());
  md << "| scenario | controller | status | RMS w (mm) | peak w (mm) | settling |";
  for (std::size_t j = 0; j < k; ++j) md << " violation " << j + 1 << " (s) |";
  for (std::size_t j = 0; j < k; ++j) md << " thrust " << j + 1 << " (N) |";
  for (std::size_t j = 0; j < k; ++j) md << " effort " << j + 1 << " (N) |";
  md << " peak torque (N m) | cost (19) | solve median / p99 / max (us) | missed | RTF | it./tick |\n|";
  for (std::size_t i = 0; i < 12 + 3 * k; ++i) md << "---|";
  md << "\n";
  std::size_t failed = 0;
  for (const auto& m : r.runs) {
    failed += m.status == "success" ? 0 : 1;
    md << "| " << m.scenario << " | " << m.controller << " | "
       << (m.status == "success" ? m.status : "**" + m.status + "**: " + m.message) << " | "
       << format_number(1e3 * m.rms_tip_deflection, 4) << " | " << format_number(1e3 * m.peak_tip_deflection, 4) << " | " << fmt_settle(m)
       << " | ";
    for (std::size_t j = 0; j < k; ++j) md << format_number(m.bound_violation_time[j], 3) << " | ";
    for (std::size_t j = 0; j < k; ++j) md << format_number(m.thrust_min[j], 4) << "..." << format_number(m.thrust_max[j], 4) << " | ";
    for (std::size_t j = 0; j < k; ++j) md << format_number(m.rms_effort[j], 3) << " | ";
    md << format_number(m.peak_torque, 4) << " | " << format_number(m.lqr_cost, 4) << " | " << format_number(1e6 * m.solve_median, 3) << " / "
       << format_number(1e6 * m.solve_p99, 3) << " / " << format_number(1e6 * m.solve_max, 3) << " | " << m.missed_deadlines << " / "
       << m.solves << " | " << format_number(m.real_time_factor, 3) << " | " << format_number(m.qp_iterations_mean, 3) << " |\n";
  }
  if (failed > 0) md << "\n**" << failed_runs_warning(failed, r.runs.size()) << "**\n";
  if (std::any_of(r.runs.begin(), r.runs.end(), [](const LqrVsMpcRun& m) { return m.controller == "rti"; })) {
    md << "\nReal-time iteration (rti) per tick: preparation (shift, linearise, condense, factor; before the "
          "measurement) and feedback (measurement to updated plan).\n\n"
       << "| scenario | preparation median / p99 (us) | feedback median / p99 (us) | QP it./tick | RTF | failed QPs |\n"
       << "|---|---|---|---|---|---|\n";
    for (const auto& m : r.runs)
      if (m.controller == "rti")
        md << "| " << m.scenario << " | " << format_number(1e6 * m.preparation_median, 3) << " / "
           << format_number(1e6 * m.preparation_p99, 3) << " | " << format_number(1e6 * m.feedback_median, 3) << " / "
           << format_number(1e6 * m.feedback_p99, 3) << " | " << format_number(m.qp_iterations_mean, 3) << " | "
           << format_number(m.real_time_factor, 3) << " | " << m.qp_failures << " |\n";
  }
  bool extra = false;
  for (const auto& m : r.runs) extra = extra || m.scenario == "rate-limited" || m.scenario == "tip-bound";
  if (extra) {
    md << "\nRate limit " << o.rate_limit << " N/s (rate-limited) and soft tip bound " << 1e3 * o.tip_deflection_max
       << " mm (tip-bound): rate-clipped = time the harness had to rate-limit the law's command (as the "
          "actuator would); above bound = time with |w(L)| over the bound; slack = the largest slack of mpc's (rti's) soft bound.\n\n"
       << "| scenario | controller | rate-clipped (s) | above bound (s) | slack (mm) |\n|---|---|---|---|---|\n";
    for (const auto& m : r.runs)
      if (m.scenario == "rate-limited" || m.scenario == "tip-bound")
        md << "| " << m.scenario << " | " << m.controller << " | " << format_number(m.rate_clipped_time, 3) << " | "
           << format_number(m.time_above_tip_bound, 3) << " | " << format_number(1e3 * m.max_slack, 3) << " |\n";
  }
  md << "\nFigures: `<scenario>.png` (tip deflection and each robot's applied thrust) for pulse and pulse-bounded. Numbers: "
        "`results.json`. Whole benchmark: "
     << format_number(r.wall_time, 3) << " s wall time.\n";
  return md.str();
}

template <typename T>
std::vector<T> select(const std::vector<T>& all, const std::vector<std::string>& wanted,
                      const std::function<std::string(const T&)>& name, const std::string& what) {
  if (wanted.empty()) return all;
  std::vector<T> out;
  for (const auto& w : wanted) {
    auto it = std::find_if(all.begin(), all.end(), [&](const T& x) { return name(x) == w; });
    if (it == all.end()) {
      std::string valid;
      for (const auto& x : all) {
        if (!valid.empty()) valid += ", ";
        valid += name(x);
      }
      throw InputError("lqr-vs-mpc: unknown " + what + " '" + w + "', expected one of " + valid);
    }
    out.push_back(*it);
  }
  return out;
}

/// The binding bounds: robot j's band is its own feedforward (15) at t = 0 -+ margin,
/// within its own thrust limits (lo, hi empty unless `bounded`). Throws InputError when
/// a bounded scenario runs and a robot's feedforward lies outside its limits.
void binding_bounds(const SystemConfig& config, const MagmasModel& model, const LqrVsMpcOptions& o, bool bounded,
                    std::vector<double>& lambda_ff0, std::vector<double>& lo, std::vector<double>& hi) {
  {
    const control::EightShapedTrajectory reference(o.gains.nominal_pose);
    control::PaperMagmasController probe(model, o.gains, control::PaperController::kProposed, reference);
    sim::Command u = sim::Command::zero(model);
    probe.compute(0.0, paper_initial_state(model, reference(0.0), o.gains.elbow), u);
    const Eigen::VectorXd& ff = probe.diagnostics().lambda_ff;
    lambda_ff0.assign(ff.data(), ff.data() + ff.size());
  }
  lo.clear();
  hi.clear();
  if (bounded)
    for (std::size_t j = 0; j < config.aerial_robots.size(); ++j) {
      const auto& robot = config.aerial_robots[j];
      const double ff = lambda_ff0[j];
      const std::string key = config.source + ": aerial_robots[" + std::to_string(j) + "]";
      if (!(ff >= robot.thrust_min && ff <= robot.thrust_max))
        throw InputError(key + " needs the feedforward thrust lambda_ff = " + format_number(ff, 5) +
                         " N at t = 0, outside its limits [thrust_min, thrust_max] = [" +
                         format_number(robot.thrust_min) + ", " + format_number(robot.thrust_max) +
                         "] N: the bounded scenarios need lambda_ff inside them");
      lo.push_back(std::max(ff - o.bound_margin, robot.thrust_min));
      hi.push_back(std::min(ff + o.bound_margin, robot.thrust_max));
    }
}

/// The benchmark's size conditions on a system.
MagmasModel benchmark_model(const SystemConfig& config) {
  MagmasModel model = MagmasModel::build(config);
  if (model.n() < 3 || model.m() < 1 || model.k() < 1)
    throw InputError(config.source + ": the benchmark needs an arm of n >= 3 links (a planar end-effector pose has "
                     "three degrees of freedom), load.modes >= 1 and an aerial robot");
  return model;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> lqr_vs_mpc_scenarios() {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& s : all_scenarios()) out.emplace_back(s.name, s.description);
  return out;
}

const LqrVsMpcRun& LqrVsMpcResult::get(const std::string& scenario, const std::string& controller) const {
  for (const auto& r : runs)
    if (r.scenario == scenario && r.controller == controller) return r;
  throw InputError("lqr-vs-mpc: no run for scenario " + scenario + ", controller " + controller);
}

ValidationError LqrVsMpcOptions::validate() const {
  const LqrVsMpcOptions& o = *this;
  const auto fail = [](const std::string& what) { return ValidationError("lqr-vs-mpc: " + what); };
  if (!(std::isfinite(o.duration) && o.duration > 0.0 && o.duration <= 3600.0))
    return fail("duration = " + format_number(o.duration) + " s, expected in (0, 3600]");
  if (!(std::isfinite(o.mpc.rate) && o.mpc.rate > 0.0 && o.mpc.rate <= o.control_rate))
    return fail("mpc rate = " + format_number(o.mpc.rate) + " Hz, expected in (0, control rate = " +
                format_number(o.control_rate) + "]");
  if (!(o.mpc.horizon >= 1 && o.mpc.horizon <= 1000))
    return fail("horizon = " + std::to_string(o.mpc.horizon) + ", expected 1..1000");
  if (!(std::isfinite(o.nmpc.rate) && o.nmpc.rate > 0.0 && o.nmpc.rate <= o.control_rate))
    return fail("nmpc rate = " + format_number(o.nmpc.rate) + " Hz, expected in (0, control rate = " +
                format_number(o.control_rate) + "]");
  if (!(std::isfinite(o.nmpc.horizon) && o.nmpc.horizon > 0.0 && o.nmpc.horizon <= 20.0))
    return fail("nmpc horizon = " + format_number(o.nmpc.horizon) + " s, expected in (0, 20]");
  if (!(o.nmpc.intervals >= 2 && o.nmpc.intervals <= 500))
    return fail("nmpc intervals = " + std::to_string(o.nmpc.intervals) + ", expected 2..500");
  if (!(std::isfinite(o.rti.rate) && o.rti.rate > 0.0 && o.rti.rate <= o.control_rate))
    return fail("rti rate = " + format_number(o.rti.rate) + " Hz, expected in (0, control rate = " +
                format_number(o.control_rate) + "]");
  if (!(std::isfinite(o.rti.horizon) && o.rti.horizon > 0.0 && o.rti.horizon <= 20.0))
    return fail("rti horizon = " + format_number(o.rti.horizon) + " s, expected in (0, 20]");
  if (!(o.rti.intervals >= 2 && o.rti.intervals <= 500))
    return fail("rti intervals = " + std::to_string(o.rti.intervals) + ", expected 2..500");
  if (!(std::isfinite(o.bound_margin) && o.bound_margin > 0.0 && o.bound_margin <= 1e3))
    return fail("bound margin = " + format_number(o.bound_margin) + " N, expected in (0, 1000]");
  if (!(o.noise_deflection >= 0.0 && o.noise_rate >= 0.0)) return fail("noise levels must be >= 0");
  if (!(std::isfinite(o.rate_limit) && o.rate_limit > 0.0 && o.rate_limit <= 1e6))
    return fail("rate limit = " + format_number(o.rate_limit) + " N/s, expected in (0, 1e+06]");
  if (!(std::isfinite(o.tip_deflection_max) && o.tip_deflection_max > 0.0 && o.tip_deflection_max <= 10.0))
    return fail("tip deflection bound = " + format_number(o.tip_deflection_max) + " m, expected in (0, 10]");
  return std::nullopt;
}

LqrVsMpcResult run_lqr_vs_mpc(const SystemConfig& config, const LqrVsMpcOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  require_valid(o.validate());
  const auto scenarios =
      select<Scenario>(all_scenarios(), o.scenarios, [](const Scenario& s) { return s.name; }, "scenario");
  const auto controllers = o.controllers.empty() ? default_controllers()
                                                 : select<std::string>(all_controllers(), o.controllers,
                                                                       [](const std::string& s) { return s; },
                                                                       "controller");
  const MagmasModel model = benchmark_model(config);
  const bool write = !o.out_dir.empty();
  if (write) make_directories(o.out_dir);

  LqrVsMpcResult result;
  const bool any_bounded = std::any_of(scenarios.begin(), scenarios.end(), [](const Scenario& s) { return s.bounded; });
  binding_bounds(config, model, o, any_bounded, result.lambda_ff0, result.thrust_lo, result.thrust_hi);
  std::vector<std::pair<std::string, std::vector<const Trace*>>> shown;
  std::vector<std::unique_ptr<Trace>> kept;
  const std::size_t total = scenarios.size() * controllers.size();
  std::size_t done = 0;
  // report.html (study_reports.hpp) animates one scenario from its runs' logs: they are written.
  std::vector<std::string> scenario_names;
  for (const auto& sc : scenarios) scenario_names.push_back(sc.name);
  const std::string report_scenario = write && o.report.enabled ? bench_report_scenario(scenario_names) : "";
  for (const auto& sc : scenarios) {
    std::vector<const Trace*> traces;
    for (const auto& c : controllers) {
      if (o.progress) {
        // Appended piecewise: "literal" + std::string trips gcc 12's -Wrestrict false positive here.
        std::string m = "[";
        m.append(std::to_string(++done)).append("/").append(std::to_string(total)).append("] ");
        m.append(sc.name).append(", ").append(c);
        if (c == "nmpc") m.append(" (slow: one Ipopt solve per tick)");
        o.progress(m);
      }
      const std::string log =
          write && (o.logs || sc.name == report_scenario) ? o.out_dir + "/log_" + sc.name + "_" + c + ".csv" : "";
      RunOut run = run_one(config, sc, c, sc.pulses, o, result.thrust_lo, result.thrust_hi, log);
      run.run.log_file = log;
      if (!log.empty()) result.files.push_back(log);
      if (sc.pulses) {
        const RunOut twin = run_one(config, sc, c, false, o, result.thrust_lo, result.thrust_hi, "");
        run.run.settling_time =
            settling_times(run.trace.t, run.trace.w_tip, twin.trace.w_tip, o.pulse_times, o.duration, o.settling_band,
                           run.run.status == "success", nullptr, &run.run.pulse_applied);
      }
      result.runs.push_back(run.run);
      if (sc.name == "pulse" || sc.name == "pulse-bounded") {
        kept.push_back(std::make_unique<Trace>(std::move(run.trace)));
        traces.push_back(kept.back().get());
      }
    }
    if (!traces.empty()) shown.emplace_back(sc.name, traces);
  }
  result.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (write) {
    if (o.figures && !shown.empty()) {
      if (o.progress) o.progress("figures");
      write_figures(o.out_dir, controllers, shown, result.thrust_lo, result.thrust_hi, result.files);
    }
    const std::string js = o.out_dir + "/results.json", md = o.out_dir + "/summary.md";
    write_file_atomic(js, lqr_vs_mpc_json(config, o, result));
    write_file_atomic(md, summary_markdown(config, o, result, controllers));
    result.files.push_back(js);
    result.files.push_back(md);
    if (o.report.enabled) {
      const std::string html = o.out_dir + "/report.html";
      const std::string summary = summary_markdown(config, o, result, controllers);
      write_report(html, model, bench_report_spec(config, o, result, summary, lqr_vs_mpc_json(config, o, result)));
      result.files.push_back(html);
    }
  }
  return result;
}

void check_benchmark_system(const SystemConfig& config, const LqrVsMpcOptions& o,
                            const std::vector<std::string>& scenarios) {
  const auto selected =
      select<Scenario>(all_scenarios(), scenarios, [](const Scenario& s) { return s.name; }, "scenario");
  const MagmasModel model = benchmark_model(config);
  std::vector<double> ff0, lo, hi;
  binding_bounds(config, model, o, std::any_of(selected.begin(), selected.end(), [](const Scenario& s) { return s.bounded; }),
                 ff0, lo, hi);
}

SystemConfig perturbed_plant(const SystemConfig& nominal, const std::string& scenario, const RunPerturbation& p) {
  const Scenario sc =
      select<Scenario>(all_scenarios(), {scenario}, [](const Scenario& s) { return s.name; }, "scenario").front();
  return plant_config(nominal, sc, p);
}

LqrVsMpcRun run_perturbed(const SystemConfig& nominal, const std::string& scenario, const std::string& controller,
                          const LqrVsMpcOptions& o, const RunPerturbation& p, const std::string& log_path) {
  require_valid(o.validate());
  const Scenario sc =
      select<Scenario>(all_scenarios(), {scenario}, [](const Scenario& s) { return s.name; }, "scenario").front();
  select<std::string>(all_controllers(), {controller}, [](const std::string& s) { return s; }, "controller");
  const MagmasModel model = benchmark_model(nominal);
  std::vector<double> ff0, lo, hi;
  binding_bounds(nominal, model, o, sc.bounded, ff0, lo, hi);
  LqrVsMpcRun failed;
  failed.scenario = scenario;
  failed.controller = controller;
  try {
    LqrVsMpcRun run = run_one(nominal, sc, controller, sc.pulses, o, lo, hi, log_path, p).run;
    run.log_file = log_path;
    return run;
  } catch (const InputError& e) {
    // The perturbed plant is not a valid system (e.g. a robot shifted off the load).
    failed.status = "invalid case";
    failed.message = e.what();
  } catch (const std::exception& e) {
    failed.status = "error";
    failed.message = e.what();
  }
  return failed;
}

std::string lqr_vs_mpc_json(const SystemConfig& config, const LqrVsMpcOptions& o, const LqrVsMpcResult& r) {
  using nlohmann::json;
  json j;
  j["config"] = config.source;
  j["duration_s"] = o.duration;
  j["dt_s"] = o.dt;
  j["control_rate_hz"] = o.control_rate;
  j["mpc_rate_hz"] = o.mpc.rate;
  j["horizon"] = o.mpc.horizon;
  j["rate_limit_n_per_s"] = o.rate_limit;
  j["tip_deflection_max_m"] = o.tip_deflection_max;
  j["nmpc"] = {{"rate_hz", o.nmpc.rate}, {"horizon_s", o.nmpc.horizon}, {"intervals", o.nmpc.intervals}};
  j["rti"] = {{"rate_hz", o.rti.rate}, {"horizon_s", o.rti.horizon}, {"intervals", o.rti.intervals}};
  j["lambda_ff0_n"] = r.lambda_ff0;
  // Per robot [lo, hi]; empty when no bounded scenario ran.
  j["binding_thrust_bounds_n"] = json::array();
  for (std::size_t i = 0; i < r.thrust_lo.size(); ++i) j["binding_thrust_bounds_n"].push_back({r.thrust_lo[i], r.thrust_hi[i]});
  j["noise"] = {{"deflection", o.noise_deflection}, {"rate", o.noise_rate}, {"seed", o.seed}};
  j["settling_band"] = o.settling_band;
  j["scenarios"] = json::object();
  for (const auto& [name, d] : lqr_vs_mpc_scenarios()) j["scenarios"][name] = d;
  j["runs"] = json::array();
  for (const auto& m : r.runs) {
    json s = json::array();
    for (const auto& v : m.settling_time) s.push_back(v ? json(*v) : json(nullptr));
    j["runs"].push_back({{"scenario", m.scenario},
                         {"controller", m.controller},
                         {"controller_description", describe_controller(m.controller, o)},
                         {"status", m.status},
                         {"energy_residual_j", m.energy_residual},
                         {"relative_energy_residual", m.relative_energy_residual},
                         {"simulator_note", m.simulator_note},
                         {"message", m.message},
                         {"rms_tip_deflection_m", m.rms_tip_deflection},
                         {"peak_tip_deflection_m", m.peak_tip_deflection},
                         {"settling_time_s", s},
                         {"pulse_applied", m.pulse_applied},
                         {"bound_violation_time_s", m.bound_violation_time},
                         {"bound_violation_ticks", m.bound_violation_ticks},
                         {"thrust_min_n", m.thrust_min},
                         {"thrust_max_n", m.thrust_max},
                         {"rms_effort_n", m.rms_effort},
                         {"rms_effort_total_n", m.rms_effort_total},
                         {"log", m.log_file},
                         {"peak_torque_nm", m.peak_torque},
                         {"rate_clipped_time_s", m.rate_clipped_time},
                         {"time_above_tip_bound_s", m.time_above_tip_bound},
                         {"max_tip_bound_slack_m", m.max_slack},
                         {"lqr_cost", m.lqr_cost},
                         {"law_rate_hz", m.law_rate},
                         {"solves", m.solves},
                         {"solve_time_median_s", m.solve_median},
                         {"solve_time_p99_s", m.solve_p99},
                         {"solve_time_max_s", m.solve_max},
                         {"missed_deadlines", m.missed_deadlines},
                         {"qp_iterations_mean", m.qp_iterations_mean},
                         {"qp_failures", m.qp_failures},
                         {"preparation_time_median_s", m.preparation_median},
                         {"preparation_time_p99_s", m.preparation_p99},
                         {"feedback_time_median_s", m.feedback_median},
                         {"feedback_time_p99_s", m.feedback_p99},
                         {"real_time_factor", m.real_time_factor},
                         {"wall_time_s", m.wall_time}});
  }
  j["wall_time_s"] = r.wall_time;
  return j.dump(2) + "\n";
}

}  // namespace magmas::studies
