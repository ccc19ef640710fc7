#include "studies/paper_study.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "magmas/core/atomic_file.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/sim/simulator.hpp"
#include "studies/gnuplot.hpp"
#include "studies/study_reports.hpp"

namespace magmas::studies {

using control::PaperController;

namespace {

constexpr PaperController kControllers[] = {PaperController::kProposed, PaperController::kFeedforwardOnly,
                                            PaperController::kPdBaseline};

/// Running sum of squares and max |x| of a per-tick signal: its RMS and peak as rms() and
/// max_abs() of the stored samples compute them (same operations in the same order), without
/// the samples.
struct RunningStats {
  double sum_sq = 0.0, peak_abs = 0.0;
  std::size_t count = 0;
  void add(double x) {
    sum_sq += x * x;
    peak_abs = std::max(peak_abs, std::abs(x));
    ++count;
  }
  double rms() const { return count == 0 ? 0.0 : std::sqrt(sum_sq / static_cast<double>(count)); }
};

/// Per-tick record of one run: t and w_tip at every tick (the settling times, Fig. 6), the
/// metrics' running statistics, the applied thrusts at every tick only when the thrust
/// figure is drawn (keep_thrust), the Fig. 5 snapshots.
struct Trace {
  std::vector<double> t, w_tip;
  RunningStats w_tip_stats, ee_pos_err, ee_ang_err, tip_err;
  std::vector<RunningStats> tau;           ///< per joint: applied torque (N m), dim n
  std::vector<double> thrust_min, thrust_max;  ///< per robot: applied thrust (N), dim k
  bool keep_thrust = false;
  std::vector<std::vector<double>> thrust;  ///< thrust[j]: robot j's applied thrust (N) per tick (keep_thrust)
  std::vector<double> snapshot_t;
  std::vector<Eigen::VectorXd> snapshot_q;
};

/// Records what the metrics need at every controller tick: the state, the
/// controller's reference and error (its diagnostics), the applied inputs. The load's
/// kinematics are the controller's (PaperMagmasController::kinematics(): it has just
/// computed them at this tick's state), not computed again.
class TraceObserver final : public sim::Observer {
 public:
  TraceObserver(const MagmasModel& model, const control::PaperMagmasController& controller, Trace& trace,
                double duration, double rate, double snapshot_period, bool keep_thrust)
      : model_(model), controller_(controller), trace_(trace), snapshot_period_(snapshot_period) {
    const std::size_t n = static_cast<std::size_t>(duration * rate) + 8;
    trace.t.reserve(n);
    trace.w_tip.reserve(n);
    trace.tau.assign(static_cast<std::size_t>(model.n()), {});
    trace.thrust_min.assign(static_cast<std::size_t>(model.k()), 0.0);
    trace.thrust_max.assign(static_cast<std::size_t>(model.k()), 0.0);
    trace.keep_thrust = keep_thrust;
    if (keep_thrust) {
      trace.thrust.assign(static_cast<std::size_t>(model.k()), {});
      for (auto& v : trace.thrust) v.reserve(n);
    }
  }
  void on_tick(double t, const sim::SimState& s, const sim::Command&, const sim::Command& applied) override {
    const auto& d = controller_.diagnostics();
    const MagmasData<double>& data = controller_.kinematics();  // forward_kinematics at s.q
    // p_f(L) = p_e + R(theta_bar_l) [L; w(L)], w(L) = Phi(L) delta (as load_point_position, without
    // evaluating the mode shapes again: Phi(L) is the model's phi_tip).
    const double w_l = tip_deflection(model_, s.q), L = model_.load_length();
    const Eigen::Vector2d tip(data.joint_position(0, model_.n()) + data.cos_l * L - data.sin_l * w_l,
                              data.joint_position(1, model_.n()) + data.sin_l * L + data.cos_l * w_l);
    const Eigen::Vector3d tip_d = control::rigid_tip_from_end_effector(model_, d.xi_d);
    const bool first = trace_.t.empty();
    trace_.t.push_back(t);
    trace_.w_tip.push_back(w_l);
    trace_.w_tip_stats.add(w_l);
    trace_.ee_pos_err.add(d.error.head<2>().norm());
    trace_.ee_ang_err.add(d.error.z());
    trace_.tip_err.add((tip - tip_d.head<2>()).norm());
    for (int j = 0; j < model_.k(); ++j) {
      const std::size_t r = static_cast<std::size_t>(j);
      const double lambda = applied.thrust(j);
      trace_.thrust_min[r] = first ? lambda : std::min(trace_.thrust_min[r], lambda);
      trace_.thrust_max[r] = first ? lambda : std::max(trace_.thrust_max[r], lambda);
      if (trace_.keep_thrust) trace_.thrust[r].push_back(lambda);
    }
    for (int i = 0; i < model_.n(); ++i) trace_.tau[static_cast<std::size_t>(i)].add(applied.tau(i));
    if (t >= next_snapshot_ - 1e-9) {
      trace_.snapshot_t.push_back(t);
      trace_.snapshot_q.push_back(s.q);
      next_snapshot_ += snapshot_period_;
    }
  }

 private:
  const MagmasModel& model_;
  const control::PaperMagmasController& controller_;
  Trace& trace_;
  double snapshot_period_, next_snapshot_ = 0.0;
};

void write_fig6(const std::string& dir, const std::vector<std::vector<Trace>>& traces, const PaperStudyOptions& o,
                std::vector<std::string>& files) {
  // One data file per (scenario, controller), decimated to 100 Hz.
  for (int s = 0; s < 2; ++s)
    for (int c = 0; c < 3; ++c) {
      const Trace& tr = traces[s][c];
      std::ostringstream os;
      os << "# t (s)  w_tip (mm)\n";
      for (std::size_t i = 0; i < tr.t.size(); i += 10) os << tr.t[i] << ' ' << 1e3 * tr.w_tip[i] << '\n';
      const std::string path = dir + "/fig6_s" + std::to_string(s + 1) + "_" + control::short_name(kControllers[c]) + ".dat";
      write_file_atomic(path, os.str());
      files.push_back(path);
    }
  std::ostringstream gp;
  gp << "set terminal pngcairo size 1200,800 font 'Sans,11'\nset output '@OUT@'\n"
     << "set multiplot layout 2,1 title 'Load-tip deflection w(l_f) (cf. paper Fig. 6)'\n"
     << "set grid\nset xlabel 't (s)'\nset ylabel 'w(l_f) (mm)'\nset key top right\n"
     << "set title 'Scenario 1: eight-shaped tracking'\n"
     << "plot '" << dir << "/fig6_s1_feedforward.dat' w l lw 1.5 lc rgb '#d62728' t '2) (12) + feedforward (15)', \\\n"
     << "     '" << dir << "/fig6_s1_pd.dat' w l lw 1.5 lc rgb '#1f77b4' t '3) PD [18] + (15)', \\\n"
     << "     '" << dir << "/fig6_s1_proposed.dat' w l lw 2 lc rgb '#2ca02c' t '1) proposed (12) + LQR (19)'\n"
     << "set title sprintf('Scenario 2: tracking with tip pulses (%g, %g) N for %g s at ";
  for (std::size_t i = 0; i < o.pulse_times.size(); ++i) gp << (i ? ", " : "") << o.pulse_times[i];
  gp << " s (controller 2 omitted, as in the paper)', " << o.pulse_force.x() << ", " << o.pulse_force.y() << ", "
     << o.pulse_duration << ")\n";
  for (double tp : o.pulse_times) gp << "set arrow from " << tp << ", graph 0 to " << tp << ", graph 1 nohead dt 2 lc rgb 'gray'\n";
  gp << "plot '" << dir << "/fig6_s2_pd.dat' w l lw 1.5 lc rgb '#1f77b4' t '3) PD [18] + (15)', \\\n"
     << "     '" << dir << "/fig6_s2_proposed.dat' w l lw 2 lc rgb '#2ca02c' t '1) proposed (12) + LQR (19)'\n"
     << "unset multiplot\n";
  const std::string png = dir + "/fig6_tip_deflection.png";
  render_png(png, gp.str());
  files.push_back(png);
}

/// Applied thrust of every robot in scenario 2 (the pulses), one panel per robot
/// (N), the three controllers, the robot's limits in the panel's title; data decimated to 100 Hz.
void write_thrust_figure(const std::string& dir, const MagmasModel& model, const std::vector<Trace>& scenario2,
                         std::vector<std::string>& files) {
  const std::size_t k = static_cast<std::size_t>(model.k());
  static const char* colours[] = {"#2ca02c", "#d62728", "#1f77b4"};
  for (int c = 0; c < 3; ++c) {
    const Trace& tr = scenario2[static_cast<std::size_t>(c)];
    std::ostringstream os;
    os << "# t (s)";
    for (std::size_t j = 0; j < k; ++j) os << "  thrust" << j + 1 << " (N)";
    os << '\n';
    for (std::size_t i = 0; i < tr.t.size(); i += 10) {
      os << tr.t[i];
      for (std::size_t j = 0; j < k; ++j) os << ' ' << tr.thrust[j][i];
      os << '\n';
    }
    const std::string path = dir + "/thrust_s2_" + control::short_name(kControllers[c]) + ".dat";
    write_file_atomic(path, os.str());
    files.push_back(path);
  }
  std::ostringstream gp;
  gp << "set terminal pngcairo size 1200," << 300 * k + 100 << " font 'Sans,11'\nset output '@OUT@'\n"
     << "set multiplot layout " << k << ",1 title 'Scenario 2: applied thrust of each aerial robot'\n"
     << "set grid\nset xlabel 't (s)'\nset ylabel 'thrust (N)'\nset key top right\n";
  for (std::size_t j = 0; j < k; ++j) {
    const Eigen::Index r = static_cast<Eigen::Index>(j);
    gp << "set title 'robot " << j + 1 << " at " << model.robot_position()(r) << " m (limits [" << model.thrust_min()(r)
       << ", " << model.thrust_max()(r) << "] N)'\nplot ";
    for (int c = 0; c < 3; ++c)
      gp << (c ? ", \\\n     " : "") << "'" << dir << "/thrust_s2_" << control::short_name(kControllers[c])
         << ".dat' u 1:" << j + 2 << " w l lw 1.5 lc rgb '" << colours[c] << "' t '" << control::to_string(kControllers[c])
         << "'";
    gp << "\n";
  }
  gp << "unset multiplot\n";
  const std::string png = dir + "/thrust.png";
  render_png(png, gp.str());
  files.push_back(png);
}

void write_fig5(const std::string& dir, const MagmasModel& model, const Trace& tr, std::vector<std::string>& files) {
  // Arm polylines and load points coloured by deflection w(x), at each snapshot.
  MagmasData<double> data(model);
  std::ostringstream arm, load;
  const int n = model.n();
  const int points = 41;
  double wmax = 0.0;
  for (std::size_t s = 0; s < tr.snapshot_q.size(); ++s) {
    const Eigen::VectorXd& q = tr.snapshot_q[s];
    forward_kinematics(model, data, q);
    for (int j = 0; j <= n; ++j) arm << data.joint_position(0, j) << ' ' << data.joint_position(1, j) << '\n';
    arm << "\n\n";
    for (int i = 0; i < points; ++i) {
      const double x = model.load_length() * i / (points - 1);
      const Eigen::Vector2d p = load_point_position(model, data, q, x);
      const double w = model.beam().shape_row(x).dot(q.tail(model.m()));
      wmax = std::max(wmax, std::abs(w));
      load << p.x() << ' ' << p.y() << ' ' << 1e3 * w << '\n';
    }
    load << "\n\n";
  }
  const std::string arm_path = dir + "/fig5_arm.dat", load_path = dir + "/fig5_load.dat";
  write_file_atomic(arm_path, arm.str());
  write_file_atomic(load_path, load.str());
  files.push_back(arm_path);
  files.push_back(load_path);
  const double cb = std::max(1.0, std::ceil(1e3 * wmax));
  std::ostringstream gp;
  gp << "set terminal pngcairo size 1200,700 font 'Sans,11'\nset output '@OUT@'\n"
     << "set title 'Eight-shaped tracking with the proposed controller: snapshots every "
     << format_number(tr.snapshot_t.size() > 1 ? tr.snapshot_t[1] - tr.snapshot_t[0] : 0.0, 3)
     << " s (cf. paper Fig. 5); colour: load deflection w(x) relative to the rigid load'\n"
     << "set size ratio -1\nset grid\nset xlabel 'x (m)'\nset ylabel 'y (m)'\n"
     << "set palette defined (-1 '#2166ac', 0 '#f7f7f7', 1 '#b2182b')\nset cbrange [" << -cb << ":" << cb << "]\n"
     << "set cblabel 'w(x) (mm)'\n"
     << "plot '" << arm_path << "' w lp lw 2 pt 7 ps 0.6 lc rgb '#555555' t 'arm', \\\n"
     << "     '" << load_path << "' u 1:2:3 w l lw 3 lc palette t 'load'\n";
  const std::string png = dir + "/fig5_snapshots.png";
  render_png(png, gp.str());
  files.push_back(png);
}

std::string summary_markdown(const SystemConfig& c, const PaperStudyOptions& o, const PaperStudyResult& r) {
  std::ostringstream md;
  md << "# The paper's simulation study (Sec. V, Fig. 5 and 6)\n\n"
     << "System: `" << c.source << "`: " << c.n() << " links, load L = " << c.load.length << " m, EI = " << c.load.EI
     << " N m^2, rhoA = " << c.load.rhoA << " kg/m, " << c.m() << " modes, " << c.k()
     << " aerial robot(s); the modes include the robot's mass (the loaded configuration of docs/paper-corrections.md C8).\n\n"
     << "Reference: xi_d = (" << o.gains.nominal_pose.transpose() << ") + (0.1 sin t, 0.1 cos 0.5t, 0.2 sin 0.5t). "
     << "Run length " << o.duration << " s, "
     << (o.integrator == sim::IntegratorKind::kRk4 ? "RK4" : "the semi-implicit integrator (second order)") << " at dt = "
     << o.dt << " s, controllers at " << o.control_rate
     << " Hz (zero-order hold).\n\n"
     << "Controllers (docs/paper-corrections.md C17): 1) proposed: workspace control (12) + LQR (19); 2) workspace control (12) + "
        "gravity-deflection feedforward (15) only; 3) PD control of [18] + feedforward (15). **All three use the "
        "same manipulator gains** K_e = ("
     << o.gains.Ke.transpose() << "), D_e = (" << o.gains.De.transpose()
     << "), so the comparison is fair: they differ only in what the paper says they differ in.\n\n";
  if (c.n() > 3)
    md << "Redundant arm (n = " << c.n() << " > 3): (12) maps the task acceleration through J^+ = J^T (J J^T)^-1 and "
       << "damps the self-motion with -M_bar N d_N theta', N = I - J^+ J, d_N = " << o.gains.null_space_damping
       << " 1/s (control.null_space_damping); the initial arm pose is the damped-least-squares IK toward the arc "
          "posture (control::arm_posture).\n\n";
  md << "Scenario 2 adds tip forces (" << o.pulse_force.transpose() << ") N for " << o.pulse_duration << " s at t =";
  for (double t : o.pulse_times) md << " " << t;
  md << " s.\n\n"
     << "**Settling time** after a pulse: dw(t) = w_tip of scenario 2 minus w_tip of scenario 1 (same controller), "
        "so only the pulse response remains; A = max |dw| until the next pulse or the end of the run, whichever "
        "comes first; the settling time is the last time |dw| > "
     << 100 * o.settling_band
     << " % of A, counted from the pulse start. \"not settled\" means |dw| still exceeds the band in the last second "
        "of that window (or the window is shorter than a second: the run ended first); \"not applied\" means the "
        "pulse starts after the end of the run.\n\n"
     << "Per robot r (1.." << c.k() << "): thrust r = min..max of its applied thrust; thrust sat. r = time its "
        "thrust command was clamped to [thrust_min, thrust_max]. torque sat. = time summed over the joints.\n\n";
  const std::size_t k = static_cast<std::size_t>(c.k());
  md << "| scenario | controller | status | RMS w_tip (mm) | peak w_tip (mm) | RMS e_ee (mm) | RMS e_theta (mrad) | "
        "RMS e_tip (mm) | settling (pulse 1) | settling (pulse 2) |";
  for (std::size_t j = 0; j < k; ++j) md << " thrust " << j + 1 << " (N) |";
  md << " peak |tau| (N m) |";
  for (std::size_t j = 0; j < k; ++j) md << " thrust sat. " << j + 1 << " (s) |";
  md << " torque sat. (s) |\n|";
  for (std::size_t i = 0; i < 12 + 2 * k; ++i) md << "---|";
  md << "\n";
  for (const auto& m : r.runs) {
    md << "| " << m.scenario << " | " << control::to_string(m.controller) << " | "
       << (m.status == "success" ? m.status : "**" + m.status + "**: " + m.message) << " | "
       << format_number(1e3 * m.rms_tip_deflection, 4) << " | " << format_number(1e3 * m.peak_tip_deflection, 4) << " | "
       << format_number(1e3 * m.rms_ee_position_error, 4) << " | " << format_number(1e3 * m.rms_ee_angle_error, 4) << " | "
       << format_number(1e3 * m.rms_tip_position_error, 4) << " | ";
    for (std::size_t p = 0; p < 2; ++p)
      md << (p < m.settling_time.size() ? settling_text(m.settling_time[p], m.pulse_applied[p]) : std::string("-"))
         << " | ";
    for (std::size_t j = 0; j < k; ++j) md << format_number(m.min_thrust[j], 3) << "..." << format_number(m.peak_thrust[j], 3) << " | ";
    md << format_number(*std::max_element(m.peak_torque.begin(), m.peak_torque.end()), 3) << " | ";
    double torque_sat = 0.0;
    for (double v : m.torque_saturation_time) torque_sat += v;
    for (std::size_t j = 0; j < k; ++j) md << format_number(m.thrust_saturation_time[j], 3) << " | ";
    md << format_number(torque_sat, 3) << " |\n";
  }
  std::size_t failed = 0;
  for (const auto& m : r.runs) failed += m.status == "success" ? 0 : 1;
  if (failed > 0) md << "\n**" << failed_runs_warning(failed, r.runs.size()) << "**\n";
  md << "\nFigures: `fig6_tip_deflection.png` (tip deflection, both scenarios), `fig5_snapshots.png` (deformed "
        "system along the trajectory, proposed controller, scenario 1), `thrust.png` (each robot's applied thrust, "
        "scenario 2). Logs: `scenario<S>_<controller>.csv`. "
        "Numbers: `metrics.json`. Whole study: "
     << format_number(r.wall_time, 3) << " s wall time.\n";
  return md.str();
}

}  // namespace

double rms(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x * x;
  return v.empty() ? 0.0 : std::sqrt(s / static_cast<double>(v.size()));
}

double max_abs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

sim::SimState paper_initial_state(const MagmasModel& model, const control::PoseReference& ref0, int elbow) {
  sim::SimState s = sim::SimState::zero(model);
  const int n = model.n(), m = model.m(), k = model.k();
  s.q.head(n) = control::arm_inverse_kinematics(model, ref0.pose, elbow);
  MagmasData<double> data(model);
  Eigen::MatrixXd J(3, n);
  end_effector_jacobian(model, data, s.q, J);
  // n = 3: J^-1 xi_d'; n > 3: the minimum-norm J^+ xi_d' (no self-motion at t = 0).
  s.qdot.head(n) = n == 3 ? Eigen::VectorXd(J.fullPivLu().solve(ref0.velocity))
                          : control::minimum_norm_joint_rates(J, ref0.velocity);
  s.theta_ar.setConstant(ref0.pose.z() + model.clamp_angle());
  compute_gravity(model, data, s.q);
  compute_input_matrix(model, data, s.q, s.theta_ar);
  Eigen::VectorXd lambda(k), delta_e(m);
  control::gravity_deflection_feedforward(model, data.gravity.tail(m), data.input_matrix.bottomRightCorner(m, k),
                                          lambda, delta_e);
  s.q.tail(m) = delta_e;
  return s;
}

std::vector<std::optional<double>> settling_times(const std::vector<double>& t, const std::vector<double>& w_pulse,
                                                  const std::vector<double>& w_base,
                                                  const std::vector<double>& pulse_times, double duration, double band,
                                                  bool run_ok, std::vector<double>* peaks,
                                                  std::vector<bool>* applied) {
  std::vector<std::optional<double>> out;
  const std::size_t N = std::min({t.size(), w_pulse.size(), w_base.size()});
  for (std::size_t p = 0; p < pulse_times.size(); ++p) {
    const double start = pulse_times[p];
    // The window ends at the next pulse or at the end of the run, whichever is first:
    // a response still ringing when the run stops has not settled.
    const double end = std::min(p + 1 < pulse_times.size() ? pulse_times[p + 1] : duration, duration);
    const bool was_applied = start < duration;
    if (applied) applied->push_back(was_applied);
    double peak = 0.0;
    for (std::size_t i = 0; i < N; ++i)
      if (t[i] >= start && t[i] < end) peak = std::max(peak, std::abs(w_pulse[i] - w_base[i]));
    double last = start;
    for (std::size_t i = 0; i < N; ++i)
      if (t[i] >= start && t[i] < end && std::abs(w_pulse[i] - w_base[i]) > band * peak) last = t[i];
    if (peaks) peaks->push_back(peak);
    const bool settled = was_applied && peak > 0.0 && last < end - 1.0 && run_ok;
    out.push_back(settled ? std::optional<double>(last - start) : std::nullopt);
  }
  return out;
}

std::string failed_runs_warning(std::size_t failed, std::size_t total) {
  if (failed == 0) return "";
  return "Warning: " + std::to_string(failed) + " of " + std::to_string(total) +
         " runs did not succeed (see their status): their metrics cover only the time simulated before the failure "
         "and are not trustworthy.";
}

std::string settling_text(const std::optional<double>& time, bool applied, int precision) {
  if (!applied) return "not applied";
  return time ? format_number(*time, precision) + " s" : "not settled";
}

const RunMetrics& PaperStudyResult::get(int scenario, PaperController c) const {
  for (const auto& m : runs)
    if (m.scenario == scenario && m.controller == c) return m;
  throw InputError("paper study: no run for scenario " + std::to_string(scenario));
}

ValidationError PaperStudyOptions::validate() const {
  if (!(std::isfinite(duration) && duration > 0.0 && duration <= 3600.0))
    return "--duration: " + format_number(duration) + " s, expected in (0, 3600]";
  if (!(dt > 0.0) || !(control_rate > 0.0) || !(log_rate > 0.0))
    return "paper study: dt, control_rate and log_rate must be > 0 (got " + format_number(dt) + " s, " +
           format_number(control_rate) + " Hz, " + format_number(log_rate) + " Hz)";
  if (!(settling_band > 0.0 && settling_band < 1.0))
    return "paper study: settling_band = " + format_number(settling_band) + ", expected in (0, 1)";
  if (integrator != sim::IntegratorKind::kRk4 && integrator != sim::IntegratorKind::kSemiImplicit)
    return std::string("--integrator: ") + sim::to_string(integrator) + ", expected rk4 or semi-implicit";
  return std::nullopt;
}

PaperStudyResult run_paper_study(const SystemConfig& config, const PaperStudyOptions& o) {
  require_valid(o.validate());
  const auto t0 = std::chrono::steady_clock::now();
  const MagmasModel model = MagmasModel::build(config);
  if (model.n() < 3 || model.m() < 1 || model.k() < 1)
    throw InputError(config.source + ": the paper study needs an arm of n >= 3 links (a planar end-effector pose has "
                     "three degrees of freedom), load.modes >= 1 and an aerial robot");
  const bool write = !o.out_dir.empty();
  if (write) make_directories(o.out_dir);
  const control::EightShapedTrajectory reference(o.gains.nominal_pose);
  const sim::SimState x0 = paper_initial_state(model, reference(0.0), o.gains.elbow);

  PaperStudyResult result;
  std::vector<std::vector<Trace>> traces(2, std::vector<Trace>(3));
  for (int s = 0; s < 2; ++s) {
    for (int c = 0; c < 3; ++c) {
      const PaperController which = kControllers[c];
      const auto r0 = std::chrono::steady_clock::now();
      if (o.progress)
        o.progress("[" + std::to_string(3 * s + c + 1) + "/6] scenario " + std::to_string(s + 1) + ", controller " +
                   control::to_string(which));
      control::PaperMagmasController ctrl(model, o.gains, which, reference);
      TraceObserver observer(model, ctrl, traces[s][c], o.duration, o.control_rate, 12.566370614359172 / 8.0,
                             write && o.figures);
      sim::SimulationOptions so;
      so.duration = o.duration;
      so.dt = o.dt;
      // RK4 by default, not the semi-implicit scheme: on this non-stiff system the latter
      // is within 2e-5 rad (joints) and 1e-3 of the peak (tip deflection) of RK4 at dt/10
      // (tests/sim/test_simulator_accuracy.cpp) at half the dynamics evaluations, but it moves
      // the study's metrics by up to 4.1e-3 relative (the 1e-5 rad RMS angle error; the tip
      // deflections by 4e-4; 2nd against 4th order): not as accurate. It is the option for
      // speed (PaperStudyOptions::integrator).
      so.integrator = o.integrator;
      so.control_rate = o.control_rate;
      so.log_rate = o.log_rate;
      RunMetrics m;
      m.controller = which;
      m.scenario = s + 1;
      if (write) {
        so.log_path = o.out_dir + "/scenario" + std::to_string(s + 1) + "_" + control::short_name(which) + ".csv";
        m.log_file = so.log_path;
      }
      if (s == 1)
        for (double tp : o.pulse_times) so.pulses.push_back({model.load_length(), o.pulse_force, tp, o.pulse_duration});
      sim::Simulator simulator(model, so);
      const sim::SimulationResult sr = simulator.run(x0, ctrl, &observer);
      m.status = sim::to_string(sr.status);
      m.message = sr.message;
      m.energy_residual = sr.energy_residual;
      m.relative_energy_residual = sr.relative_energy_residual();
      m.simulator_note = sr.note;
      const Trace& tr = traces[s][c];
      m.rms_tip_deflection = tr.w_tip_stats.rms();
      m.peak_tip_deflection = tr.w_tip_stats.peak_abs;
      m.rms_ee_position_error = tr.ee_pos_err.rms();
      m.rms_ee_angle_error = tr.ee_ang_err.rms();
      m.rms_tip_position_error = tr.tip_err.rms();
      m.peak_thrust = tr.thrust_max;
      m.min_thrust = tr.thrust_min;
      for (const auto& tau : tr.tau) m.peak_torque.push_back(tau.peak_abs);
      m.thrust_saturation_time = sr.saturation.thrust_time;
      m.torque_saturation_time = sr.saturation.torque_time;
      m.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
      if (write) result.files.push_back(so.log_path);
      result.runs.push_back(m);
    }
  }
  // Settling times (scenario 2 against scenario 1, same controller, same tick times).
  for (int c = 0; c < 3; ++c) {
    const Trace &base = traces[0][c], &pert = traces[1][c];
    RunMetrics& m = result.runs[3 + c];
    m.settling_time = settling_times(pert.t, pert.w_tip, base.w_tip, o.pulse_times, o.duration, o.settling_band,
                                     m.status == "success", &m.pulse_peak_response, &m.pulse_applied);
  }
  result.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (write) {
    if (o.figures) {
      if (o.progress) o.progress("figures");
      write_fig6(o.out_dir, traces, o, result.files);
      write_fig5(o.out_dir, model, traces[0][0], result.files);
      write_thrust_figure(o.out_dir, model, traces[1], result.files);
    }
    const std::string mj = o.out_dir + "/metrics.json", md = o.out_dir + "/summary.md";
    result.files.push_back(mj);
    result.files.push_back(md);
    const std::string metrics = metrics_json(config, o, result), summary = summary_markdown(config, o, result);
    write_file_atomic(mj, metrics);
    write_file_atomic(md, summary);
    if (o.report.enabled) {
      const std::string html = o.out_dir + "/report.html";
      write_report(html, model, paper_report_spec(config, o, result, summary, metrics));
      result.files.push_back(html);
    }
  }
  return result;
}

std::string metrics_json(const SystemConfig& config, const PaperStudyOptions& o, const PaperStudyResult& r) {
  using nlohmann::json;
  json j;
  j["config"] = config.source;
  j["duration_s"] = o.duration;
  j["dt_s"] = o.dt;
  j["integrator"] = sim::to_string(o.integrator);
  j["control_rate_hz"] = o.control_rate;
  j["settling_definition"] =
      "last time |w_tip(scenario 2) - w_tip(scenario 1)| exceeds settling_band * its peak after the pulse, until the "
      "next pulse or the end of the run, from the pulse start; null = not settled (or not applied: pulse_applied)";
  j["settling_band"] = o.settling_band;
  j["gains"] = {{"Ke", {o.gains.Ke.x(), o.gains.Ke.y(), o.gains.Ke.z()}},
                {"De", {o.gains.De.x(), o.gains.De.y(), o.gains.De.z()}},
                {"attitude_gain", o.gains.attitude_gain},
                {"lqr_q_velocity", o.gains.lqr_q_velocity},
                {"lqr_q_deflection", o.gains.lqr_q_deflection},
                {"lqr_r_thrust", o.gains.lqr_r_thrust}};
  // Only a redundant arm has a null space (the paper's n = 3 output is unchanged).
  if (config.n() > 3) j["gains"]["null_space_damping"] = o.gains.null_space_damping;
  j["runs"] = json::array();
  for (const auto& m : r.runs) {
    json s;
    for (const auto& v : m.settling_time) s.push_back(v ? json(*v) : json(nullptr));
    j["runs"].push_back({{"scenario", m.scenario},
                         {"controller", control::short_name(m.controller)},
                         {"controller_description", control::to_string(m.controller)},
                         {"status", m.status},
                         {"energy_residual_j", m.energy_residual},
                         {"relative_energy_residual", m.relative_energy_residual},
                         {"simulator_note", m.simulator_note},
                         {"message", m.message},
                         {"log", m.log_file},
                         {"rms_tip_deflection_m", m.rms_tip_deflection},
                         {"peak_tip_deflection_m", m.peak_tip_deflection},
                         {"rms_ee_position_error_m", m.rms_ee_position_error},
                         {"rms_ee_angle_error_rad", m.rms_ee_angle_error},
                         {"rms_tip_position_error_m", m.rms_tip_position_error},
                         {"settling_time_s", s.is_null() ? json::array() : s},
                         {"pulse_applied", m.pulse_applied},
                         {"pulse_peak_response_m", m.pulse_peak_response},
                         {"peak_thrust_n", m.peak_thrust},
                         {"min_thrust_n", m.min_thrust},
                         {"peak_torque_nm", m.peak_torque},
                         {"thrust_saturation_time_s", m.thrust_saturation_time},
                         {"torque_saturation_time_s", m.torque_saturation_time},
                         {"wall_time_s", m.wall_time}});
  }
  j["wall_time_s"] = r.wall_time;
  return j.dump(2) + "\n";
}

}  // namespace magmas::studies
