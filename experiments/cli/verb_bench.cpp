// `magmas bench lqr-vs-mpc`: LQR with saturation against linear MPC as the
// vibration law of the paper's controller 1, and nonlinear MPC of the whole
// system, on the full model (studies/lqr_vs_mpc.hpp).
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli/common.hpp"
#include "cli/verbs.hpp"
#include "magmas/io/system_file.hpp"
#include "magmas/core/error.hpp"
#include "magmas/model/magmas_model.hpp"
#include "studies/lqr_vs_mpc.hpp"
#include "studies/output_folder.hpp"
#include "studies/paper_study.hpp"

namespace magmas::cli {

namespace {

/// The flags that are not study options: the config file and the output form; the name
/// lists, split into the study's vectors.
struct BenchFlags {
  SystemInput input;
  std::string scenarios, controllers;
  bool json = false;
};

/// The names of a list flag (checked by non_empty_list()); not given: none (the study's default).
std::vector<std::string> split_names(const std::string& text) {
  return text.empty() ? std::vector<std::string>{} : split_list(text);
}

/// Settling per pulse: seconds, "n.s." (not settled) or "n.a." (not applied: after the run's end).
std::string settle(const studies::LqrVsMpcRun& m) {
  if (m.settling_time.empty()) return "-";
  std::string out;
  for (std::size_t i = 0; i < m.settling_time.size(); ++i) {
    char b[32];
    if (!m.pulse_applied[i]) std::snprintf(b, sizeof b, "n.a.");
    else if (m.settling_time[i]) std::snprintf(b, sizeof b, "%.2f", *m.settling_time[i]);
    else std::snprintf(b, sizeof b, "n.s.");
    if (i) out += '/';
    out += b;
  }
  return out;
}

/// Per-robot values joined by '/', e.g. "0.120/0.000/1.300".
std::string per_robot(const std::vector<double>& v, const char* format) {
  std::string out;
  for (std::size_t j = 0; j < v.size(); ++j) {
    char b[32];
    std::snprintf(b, sizeof b, format, v[j]);
    if (j) out += '/';
    out += b;
  }
  return out;
}

void run_bench(studies::LqrVsMpcOptions so, const BenchFlags& f) {
  const std::string path = f.input.config_path();
  const io::SystemFile file = f.input.read();
  const SystemConfig& config = file.system;
  so.gains = file.gains;
  so.scenarios = split_names(f.scenarios);
  so.controllers = split_names(f.controllers);
  require_valid(so.validate());
  {
    // A lower bound: the simulation of every (scenario, controller) run and the arm's control
    // (the MPCs' own solves come on top; nmpc takes minutes per run).
    const double scenarios = so.scenarios.empty() ? static_cast<double>(studies::lqr_vs_mpc_scenarios().size())
                                                  : static_cast<double>(so.scenarios.size());
    const double controllers = so.controllers.empty() ? 4.0 : static_cast<double>(so.controllers.size());
    WorkEstimate work = simulation_work(MagmasModel::build(config), {scenarios * controllers, so.duration, so.dt,
                                                                      so.control_rate, 100.0, true, 0.5, 20.0, true});
    work.flags = "--duration/--scenarios/--controllers";
    require_within_limits("bench lqr-vs-mpc", work, f.input.force);
  }
  so.progress = [](const std::string& m) { progress("bench lqr-vs-mpc", m); };
  studies::OutputFolder folder(so.out_dir, "bench lqr-vs-mpc");  // all or nothing (studies/output_folder.hpp)
  so.out_dir = folder.staging();
  auto r = studies::run_lqr_vs_mpc(config, so);
  studies::publish_study(folder, r, so.out_dir);
  if (f.json) {
    json j = json::parse(studies::lqr_vs_mpc_json(config, so, r));
    f.input.annotate(j);
    print_json(j);
    return;
  }
  print_load_note(f.input, config);
  std::printf("LQR vs MPC on %s, %g s per run, %zu runs in %.2f s\n", path.c_str(), so.duration, r.runs.size(),
              r.wall_time);
  for (std::size_t j = 0; j < r.thrust_lo.size(); ++j)
    std::printf("binding bounds of robot %zu: [%.3f, %.3f] N around its lambda_ff(0) = %.3f N\n", j + 1,
                r.thrust_lo[j], r.thrust_hi[j], r.lambda_ff0[j]);
  // Violation and effort: one value per robot, robot 1 first, separated by '/'.
  std::printf("\n%-14s %-5s %9s %10s %13s %12s %12s %22s %11s %6s\n", "scenario", "ctrl", "RMS w(mm)", "peak w(mm)",
              "settle (s)", "viol.(s)", "effort(N)", "solve med/p99/max (us)", "missed", "RTF");
  int failed = 0;
  for (const auto& m : r.runs) {
    char solve[64];
    std::snprintf(solve, sizeof solve, "%.1f/%.1f/%.1f", 1e6 * m.solve_median, 1e6 * m.solve_p99, 1e6 * m.solve_max);
    char missed[32];
    std::snprintf(missed, sizeof missed, "%ld/%ld", m.missed_deadlines, m.solves);
    if (m.status != "success") ++failed;
    std::printf("%-14s %-5s %9.3f %10.3f %13s %12s %12s %22s %11s %6.3f%s\n", m.scenario.c_str(),
                m.controller.c_str(), 1e3 * m.rms_tip_deflection, 1e3 * m.peak_tip_deflection, settle(m).c_str(),
                per_robot(m.bound_violation_time, "%.3f").c_str(), per_robot(m.rms_effort, "%.3f").c_str(), solve,
                missed, m.real_time_factor,
                m.status == "success" ? "" : ("  [" + m.status + ": " + m.message + "]").c_str());
  }
  bool header = false;
  for (const auto& m : r.runs) {
    if (m.controller != "rti") continue;
    if (!header)
      std::printf("\nrti per tick (us): %-14s %22s %22s %10s\n", "scenario", "preparation med/p99", "feedback med/p99",
                  "QP it./tick");
    header = true;
    std::printf("                   %-14s %11.1f/%-10.1f %11.1f/%-10.1f %10.2f\n", m.scenario.c_str(),
                1e6 * m.preparation_median, 1e6 * m.preparation_p99, 1e6 * m.feedback_median, 1e6 * m.feedback_p99,
                m.qp_iterations_mean);
  }
  print_study_footer(r.runs, studies::failed_runs_warning(static_cast<std::size_t>(failed), r.runs.size()), so.out_dir,
                     r.files.size());
}

}  // namespace

void add_bench_verb(CLI::App& app) {
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks of the toolkit's controllers on the full model");
  bench->require_subcommand(1);
  auto o = std::make_shared<studies::LqrVsMpcOptions>();
  auto f = std::make_shared<BenchFlags>();
  std::string names;
  for (const auto& [n, d] : studies::lqr_vs_mpc_scenarios()) {
    if (!names.empty()) names += ", ";
    names += n;
  }
  CLI::App* cmd = bench->add_subcommand(
      "lqr-vs-mpc",
      "LQR with saturation vs linear MPC as the vibration law of controller 1 (12)+(19), and the nonlinear MPCs of "
      "the full model (rti: one real-time iteration per tick; nmpc: a converged Ipopt solve per tick): RMS/peak tip "
      "deflection, settling, bound violations, effort, solve time per step (rti: preparation and feedback phases), "
      "missed deadlines, real-time factor. The default lqr, dlqr, mpc, rti on all scenarios takes a few minutes "
      "(progress on stderr); nmpc, asked for by name, 10-35 min");
  add_system_options(cmd, f->input);
  cmd->add_option("--out", o->out_dir, "Output directory: results.json, summary.md, figures")->capture_default_str();
  cmd->add_option("--duration", o->duration, "Simulated time per run, s")->capture_default_str()->check(positive_number("s"));
  cmd->add_option("--mpc-rate", o->mpc.rate, "Rate of MPC and discrete LQR, Hz")->capture_default_str()->check(positive_number("Hz", 1e5));
  cmd->add_option("--horizon", o->mpc.horizon, "MPC horizon, steps")->capture_default_str()->check(whole_number(1, 10000));
  cmd->add_option("--nmpc-rate", o->nmpc.rate, "Rate of the nonlinear MPC, Hz")->capture_default_str()->check(positive_number("Hz", 1e5));
  cmd->add_option("--nmpc-horizon", o->nmpc.horizon, "Nonlinear MPC horizon, s")->capture_default_str()->check(positive_number("s", 1e3));
  cmd->add_option("--nmpc-intervals", o->nmpc.intervals, "Nonlinear MPC collocation intervals, Hermite-Simpson")
      ->capture_default_str()->check(whole_number(1, 1000));
  cmd->add_option("--rti-rate", o->rti.rate, "Rate of the real-time iteration MPC, Hz (e.g. 100, 200, 500)")
      ->capture_default_str()->check(positive_number("Hz", 1e5));
  cmd->add_option("--rti-horizon", o->rti.horizon, "Real-time iteration MPC horizon, s")->capture_default_str()->check(positive_number("s", 1e3));
  cmd->add_option("--rti-intervals", o->rti.intervals, "Real-time iteration MPC collocation intervals, trapezoidal")
      ->capture_default_str()->check(whole_number(1, 1000));
  cmd->add_option("--bound-margin", o->bound_margin, "Half width of the binding thrust bounds around lambda_ff(0), N")
      ->capture_default_str()->check(positive_number("N"));
  cmd->add_option("--rate-limit", o->rate_limit, "Thrust rate limit of the rate-limited scenario, N/s")
      ->capture_default_str()->check(positive_number("N/s"));
  cmd->add_option("--tip-bound", o->tip_deflection_max, "Soft bound on |w(L)| of the tip-bound scenario, m")
      ->capture_default_str()->check(positive_number("m"));
  cmd->add_option("--scenarios", f->scenarios, "Comma-separated subset of: " + names + " (default all)")
      ->check(non_empty_list());
  cmd->add_option("--controllers", f->controllers, "Comma-separated subset of: lqr, dlqr, mpc, rti, nmpc (default lqr,dlqr,mpc,rti)")
      ->check(non_empty_list());
  cmd->add_flag_callback("--no-figures", [o]() { o->figures = false; }, "Do not draw the PNG figures (no gnuplot needed)");
  cmd->add_flag("--logs", o->logs,
                "Also write each run's simulator log, one row per control tick: log_<scenario>_<controller>.csv");
  cmd->add_flag_callback("--no-report", [o]() { o->report.enabled = false; }, "Do not write report.html");
  cmd->add_flag("--json", f->json, "Print results.json to stdout instead of a table");
  cmd->callback([o, f]() { run_bench(*o, *f); });
}

}  // namespace magmas::cli
