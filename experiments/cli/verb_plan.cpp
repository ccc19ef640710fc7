// `magmas plan`: optimal load-tip trajectory of a MAGMaS by direct collocation
// of the flexible dynamics, solved by Ipopt (ocp/include/magmas/ocp/magmas_plan.hpp).
//
// Steps: 1. read the system (--config) and the task (--task, YAML; schema in
// magmas_plan.hpp and README.md "Plan"); flags --intervals, --transcription and
// --hessian override the task; 2. transcribe and solve (progress on stderr);
// 3. replay the plan through the simulator (with the stabilising joint PD on the
// deviation, and purely open loop); 4. write DIR/trajectory.csv (t, q, qdot,
// torques, thrust forces, thrust magnitudes and attitudes, tip pose, tip
// deflection), DIR/solution.json and DIR/plan.png (tip path, tip deflection,
// inputs); print a summary (human, or the solution.json object with --json).
// 5. with --compare: the comparison study (experiments/studies/plan_compare.hpp):
// the same manoeuvre the paper's way (minimum-jerk rigid reference + (12) + (19))
// against the plan tracked by the same controllers, into DIR/compare/ (summary.md,
// compare.json, compare.png) and a `compare` object in solution.json; 6. DIR/report.html
// (studies/study_reports.hpp: the plan animated, its figures and tables, the inputs).
// A failed solve prints its diagnosis (the largest constraint violations, named),
// keeps solution.json and exits with code 1. A converged plan with warnings
// (grid resolution, free final time on its bound, large final deflection) has
// outcome "success_with_warnings" in solution.json, prints them on stderr and exits 0.
// Any n >= 1 joints, m = 0..10 modes, k = 0..4 aerial robots (others are refused, exit 2,
// naming the sizes); solution.json has peak_thrust_per_robot (N, one per robot). --compare
// needs what the paper's controllers track (studies::plan_compare_support: n >= 3, m >= 1,
// k >= 1) and is refused before the solve otherwise (exit 2, with the reason).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "cli/common.hpp"
#include "cli/verbs.hpp"
#include "magmas/core/atomic_file.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/io/system_file.hpp"
#include "magmas/io/task_file.hpp"
#include "magmas/model/magmas_model.hpp"
#include "magmas/ocp/magmas_plan.hpp"
#include "studies/gnuplot.hpp"
#include "studies/output_folder.hpp"
#include "studies/plan_compare.hpp"
#include "studies/study_reports.hpp"

namespace magmas::cli {

namespace {

/// Wall time of the shipped task's solve (experiments/tasks/rest_to_rest.yaml, N = 50), s.
constexpr double kPlanSeconds50 = 1.0;

struct PlanOptions {
  SystemInput input;
  std::string task;
  std::string out = "results/plan";
  int intervals = 0;
  std::string transcription;
  std::string hessian;
  bool no_figure = false;
  bool json = false;
  bool compare = false;
  bool no_report = false;
};

void write_trajectory_csv(const std::string& path, const MagmasModel& model, const ocp::CollocationResult& s) {
  const int n = model.n(), m = model.m(), k = model.k(), nq = model.nq();
  const ocp::MagmasOutputs out(model);
  AtomicFile f(path);
  f << "t";
  for (int i = 0; i < n; ++i) f << ",theta" << i + 1;
  for (int i = 0; i < m; ++i) f << ",delta" << i + 1;
  for (int i = 0; i < n; ++i) f << ",thetadot" << i + 1;
  for (int i = 0; i < m; ++i) f << ",deltadot" << i + 1;
  for (int i = 0; i < n; ++i) f << ",tau" << i + 1;
  for (int j = 0; j < k; ++j) f << ",fx" << j + 1 << ",fy" << j + 1 << ",thrust" << j + 1 << ",attitude" << j + 1;
  f << ",tip_x,tip_y,tip_angle,w_tip,load_angle\n";
  for (Eigen::Index p = 0; p < s.time.size(); ++p) {
    f << format_number(s.time(p), 12);
    for (int r = 0; r < 2 * nq; ++r) f << "," << format_number(s.states(r, p), 12);
    for (int i = 0; i < n; ++i) f << "," << format_number(s.controls(i, p), 12);
    for (int j = 0; j < k; ++j) {
      const double fx = s.controls(n + 2 * j, p), fy = s.controls(n + 2 * j + 1, p);
      f << "," << format_number(fx, 12) << "," << format_number(fy, 12) << "," << format_number(std::hypot(fx, fy), 12)
        << "," << format_number(std::atan2(-fx, fy), 12);
    }
    f << "," << format_number(s.outputs(out.tip_x, p), 12) << "," << format_number(s.outputs(out.tip_y, p), 12) << ","
      << format_number(s.outputs(out.tip_angle, p), 12) << "," << format_number(s.outputs(out.tip_deflection, p), 12)
      << "," << format_number(s.outputs(out.load_angle, p), 12) << "\n";
  }
  f.commit();
}

void draw_figure(const std::string& png, const std::string& csv, const MagmasModel& model) {
  const int n = model.n(), m = model.m(), k = model.k();
  // Column numbers (1-based) of trajectory.csv.
  const int c_tau = 2 + 2 * (n + m), c_thrust = c_tau + n + 2;
  const int c_tip = c_tau + n + 4 * k, c_w = c_tip + 3;
  std::string s;
  s += "set terminal pngcairo size 1400,450 font ',10'\nset output '@OUT@'\nset datafile separator ','\n";
  s += "set key autotitle columnhead\nset grid\nset multiplot layout 1,3\n";
  s += "set title 'load-tip path'\nset xlabel 'x (m)'\nset ylabel 'y (m)'\nset size ratio -1\n";
  s += "plot '" + csv + "' using " + std::to_string(c_tip) + ":" + std::to_string(c_tip + 1) +
       " with linespoints pt 7 ps 0.4 title 'tip'\n";
  s += "set size noratio\nset title 'tip deflection w(L)'\nset xlabel 't (s)'\nset ylabel 'w (mm)'\n";
  s += "plot '" + csv + "' using 1:($" + std::to_string(c_w) + "*1000) with lines lw 2 title 'w(L)'\n";
  s += "set title 'inputs'\nset ylabel 'N m, N'\nplot ";
  for (int i = 0; i < n; ++i) s += "'" + csv + "' using 1:" + std::to_string(c_tau + i) + " with lines, ";
  for (int j = 0; j < k; ++j) {
    s += "'" + csv + "' using 1:" + std::to_string(c_thrust + 4 * j) + " with lines lw 2";
    s += j + 1 < k ? ", " : "";
  }
  s += "\nunset multiplot\n";
  studies::render_png(png, s);
}

json solution_json(const PlanOptions& o, const std::string& config_path, const MagmasModel& model,
                   const ocp::PlanTask& task, const ocp::PlanReport& r) {
  const ocp::CollocationResult& s = r.solution;
  json j;
  j["config"] = config_path;
  o.input.annotate(j);
  j["task"] = o.task;
  j["transcription"] = ocp::to_string(task.grid.transcription);
  j["intervals"] = task.grid.intervals;
  j["hessian"] = task.solver.exact_hessian ? "exact" : "limited-memory";
  j["success"] = s.success;
  j["outcome"] = r.outcome;
  j["status"] = s.status;
  j["diagnosis"] = r.diagnosis;
  json warnings = json::array();
  for (const ocp::PlanWarning& w : r.warnings) warnings.push_back({{"code", w.code}, {"message", w.message}});
  j["warnings"] = warnings;
  json violations = json::array();
  for (const ocp::ConstraintViolation& v : s.largest_violations)
    violations.push_back({{"kind", v.kind}, {"name", v.name}, {"time_begin", v.time_begin}, {"time_end", v.time_end},
                          {"value", v.value}, {"lower", v.lower}, {"upper", v.upper}, {"amount", v.amount},
                          {"scaled", v.scaled}, {"text", v.describe()}});
  j["largest_violations"] = violations;
  j["objective"] = s.objective;
  j["iterations"] = s.iterations;
  j["solve_time_s"] = s.solve_time_s;
  j["constraint_violation"] = s.constraint_violation;
  j["max_defect"] = s.max_defect;
  j["final_time"] = s.final_time;
  {
    ocp::PlanTask solved = task;
    solved.grid.final_time = s.final_time > 0.0 ? s.final_time : task.grid.final_time;
    j["grid_omega_h"] = ocp::grid_omega_h(model, solved);
  }
  j["min_height"] = task.min_height ? json(*task.min_height) : json(nullptr);
  j["max_tip_deflection"] = r.max_tip_deflection;
  j["peak_thrust"] = r.peak_thrust;
  j["peak_thrust_per_robot"] = std::vector<double>(r.peak_thrust_per_robot.data(),
                                                   r.peak_thrust_per_robot.data() + r.peak_thrust_per_robot.size());
  j["peak_torque"] = r.peak_torque;
  if (r.replayed) {
    j["replay_final_error"] = r.replay.final_state_error;
    j["replay_max_tip_deflection_difference"] = r.replay.max_tip_deflection_difference;
    j["replay_feedback"] = {{"kp", ocp::ReplayFeedback::stabilising().kp}, {"kd", ocp::ReplayFeedback::stabilising().kd}};
    j["open_loop_final_error"] = r.open_loop.final_state_error;
    j["replay_status"] = sim::to_string(r.replay.simulation.status);
  } else {
    j["replay_final_error"] = nullptr;
  }
  return j;
}

/// The solve's work before it starts, from the shipped task measured (N = 50, Hermite-Simpson, n = 3,
/// m = 2, k = 1, exact Hessian: 0.55 s of CPU, 2.4 s wall on a loaded 2-core machine; taken as
/// kPlanSeconds50): Ipopt's iterations grow about as sqrt(N) and each
/// costs about N (the sparse KKT factorisation of the banded collocation) times the square of the
/// variables per interval.
WorkEstimate plan_work(const MagmasModel& model, const ocp::PlanTask& task) {
  const double N = task.grid.intervals;
  const double per_interval = (2.0 * model.nq() + model.nu()) *
                              (task.grid.transcription == ocp::Transcription::kHermiteSimpson ? 2.0 : 1.0);
  const double shipped = (2.0 * 5 + 4) * 2.0;
  WorkEstimate e;
  e.flags = "--intervals (or the task's `intervals`)";
  e.what = "a collocation of " + std::to_string(task.grid.intervals) + " intervals (" +
           format_number(N * per_interval, 3) + " variables)";
  e.count = N;
  e.seconds = kPlanSeconds50 * std::pow(N / 50.0, 1.5) * std::pow(per_interval / shipped, 2.0);
  // The KKT matrix (a band of about 3 intervals' variables) and its factor, doubles.
  e.memory_bytes = 2.0 * N * per_interval * 3.0 * per_interval * 8.0 * 4.0;
  return e;
}

void run_plan(const PlanOptions& o) {
  const std::string config_path = o.input.config_path();
  const io::SystemFile file = o.input.read();
  const SystemConfig& cfg = file.system;
  const MagmasModel model = MagmasModel::build(cfg);
  ocp::PlanTask task = io::load_task(o.task, cfg);
  if (o.intervals != 0) {
    task.grid.intervals = o.intervals;
    if (auto e = task.grid.validate()) throw InputError("--intervals: " + *e);
  }
  if (!o.transcription.empty()) {
    if (o.transcription == "hermite-simpson") task.grid.transcription = ocp::Transcription::kHermiteSimpson;
    else if (o.transcription == "trapezoidal") task.grid.transcription = ocp::Transcription::kTrapezoidal;
    else throw InputError("--transcription: expected hermite-simpson or trapezoidal, found '" + o.transcription + "'");
  }
  if (!o.hessian.empty()) {
    if (o.hessian == "exact") task.solver.exact_hessian = true;
    else if (o.hessian == "limited-memory") task.solver.exact_hessian = false;
    else throw InputError("--hessian: expected exact or limited-memory, found '" + o.hessian + "'");
  }
  if (o.compare) require_valid(studies::plan_compare_support(model));  // before the solve
  (void)ocp::transcribe(model, task);  // task errors (reach, thrust, bounds) before the progress line
  require_within_limits("plan", plan_work(model, task), o.input.force);
  studies::OutputFolder folder(o.out, "plan");  // all or nothing (studies/output_folder.hpp)
  const std::string out = folder.staging();
  progress("plan", "solving " + std::string(ocp::to_string(task.grid.transcription)) + ", N = " +
                       std::to_string(task.grid.intervals) + ", T = " + format_number(task.grid.final_time) + " s (Ipopt, " +
                       (task.solver.exact_hessian ? "exact" : "limited-memory") + " Hessian)");
  // Ipopt's iterations on stderr, one line every kProgressSeconds (a long solve is not silent).
  task.solver.on_iteration = [start = std::chrono::steady_clock::now(), last = 0.0](
                                 int iteration, double objective, double infeasibility) mutable {
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (t - last < kProgressSeconds) return;
    last = t;
    progress("plan", std::string("iteration ") + std::to_string(iteration) + ", objective " + format_number(objective, 6) +
                         ", constraint violation " + format_number(infeasibility, 2) + " (" +
                         format_number(t, 3) + " s)");
  };
  const ocp::PlanReport r = ocp::plan(model, task);
  const ocp::CollocationResult& s = r.solution;
  for (const ocp::PlanWarning& w : r.warnings) std::fprintf(stderr, "plan: warning (%s): %s\n", w.code.c_str(), w.message.c_str());
  json j = solution_json(o, config_path, model, task, r);
  std::optional<studies::PlanCompareResult> cmp;
  studies::PlanCompareOptions co;
  if (o.compare && s.success) {
    co.gains = file.gains;
    co.out_dir = out + "/compare";
    co.figures = !o.no_figure;
    co.progress = [](const std::string& line) { progress("plan", line); };
    cmp = studies::run_plan_compare(cfg, task, co, &r);
    j["compare"] = json::parse(studies::plan_compare_json(*cmp, co));
  }
  write_file_atomic(out + "/solution.json", j.dump(2) + "\n");
  std::string csv = out + "/trajectory.csv";
  write_trajectory_csv(csv, model, s);
  std::string figure;
  if (!o.no_figure) {
    figure = out + "/plan.png";
    draw_figure(figure, csv, model);
  }
  // report.html (studies/report.hpp): the plan animated, its figures and tables, the inputs.
  std::string report = o.no_report ? "" : out + "/report.html";
  if (!o.no_report) {
    studies::ReportSpec spec = studies::plan_report_spec(task, csv, j.dump(2), cmp, co);
    spec.inputs = report_inputs(o.input, {{"task file", o.task}});
    studies::write_report(report, model, spec);
  }
  folder.publish();
  for (std::string* p : {&csv, &figure, &report}) *p = folder.final_path(*p);
  j = json::parse(folder.relocated(j.dump()));
  if (o.json) {
    print_json(j);
  } else {
    print_load_note(o.input, cfg);
    std::printf("Plan of %s on %s: %s, N = %d, T = %g s\n", o.task.c_str(), config_path.c_str(),
                ocp::to_string(task.grid.transcription), task.grid.intervals, s.final_time);
    std::printf("outcome     %s\n", r.outcome.c_str());
    std::printf("status      %s\n", s.status.c_str());
    for (const ocp::PlanWarning& w : r.warnings) std::printf("warning     %s: %s\n", w.code.c_str(), w.message.c_str());
    std::printf("iterations  %d, solve time %.3f s\n", s.iterations, s.solve_time_s);
    std::printf("objective   %.8g\n", s.objective);
    std::printf("violation   %.3g (largest defect %.3g)\n", s.constraint_violation, s.max_defect);
    std::printf("peak thrust %.4g N, peak torque %.4g N m, largest tip deflection %.4g mm\n", r.peak_thrust,
                r.peak_torque, 1e3 * r.max_tip_deflection);
    if (r.peak_thrust_per_robot.size() > 1)
      for (Eigen::Index jr = 0; jr < r.peak_thrust_per_robot.size(); ++jr)
        std::printf("  robot %d  peak thrust %.4g N (thrust_max %.4g N)\n", static_cast<int>(jr + 1),
                    r.peak_thrust_per_robot(jr), task.thrust_max(jr));
    if (r.replayed) {
      std::printf("replay      final-state error %.3g, largest tip-deflection difference %.3g mm "
                  "(simulator, planned inputs + joint PD on the deviation)\n",
                  r.replay.final_state_error, 1e3 * r.replay.max_tip_deflection_difference);
      std::printf("open loop   final-state error %.3g (the arm holding the load is open-loop unstable)\n",
                  r.open_loop.final_state_error);
    }
    if (cmp) {
      std::printf("compare     residual vibration over %g s after T (RMS / peak w(L), mm), peak thrust (N), "
                  "int tau^2 dt, int lambda^2 dt:\n", studies::PlanCompareOptions{}.settle_time);
      for (const studies::ApproachRun* a : {&cmp->paper, &cmp->reference_only, &cmp->optimal})
        std::printf("  %-14s %.4g / %.4g mm, %.4g N, %.5g N^2 m^2 s, %.5g N^2 s (%s)\n", a->name.c_str(),
                    1e3 * a->residual_rms_tip_deflection, 1e3 * a->residual_peak_tip_deflection, a->peak_thrust,
                    a->torque_effort, a->thrust_effort, a->status.c_str());
      std::printf("  wrote %s/compare/summary.md\n", o.out.c_str());
      if (!cmp->figure_note.empty()) std::printf("  %s\n", cmp->figure_note.c_str());
    }
    if (!r.diagnosis.empty()) std::printf("diagnosis   %s\n", r.diagnosis.c_str());
    std::printf("wrote %s/solution.json, %s%s%s%s%s\n", o.out.c_str(), csv.c_str(), figure.empty() ? "" : ", ",
                figure.c_str(), report.empty() ? "" : ", ", report.c_str());
  }
  // The diagnosis says "no plan: <status>; ..." itself (ocp::plan).
  if (!s.success)
    throw std::runtime_error(r.diagnosis.rfind("no plan", 0) == 0 ? r.diagnosis : "no plan: " + r.diagnosis);
}

}  // namespace

void add_plan_verb(CLI::App& app) {
  auto o = std::make_shared<PlanOptions>();
  CLI::App* cmd = app.add_subcommand(
      "plan", "Optimal rest-to-rest load-tip trajectory: direct collocation of the flexible dynamics, Ipopt");
  add_system_options(cmd, o->input);
  cmd->add_option("--task", o->task, "Task file (YAML), e.g. experiments/tasks/rest_to_rest.yaml")->required();
  cmd->add_option("--out", o->out, "Output directory (default results/plan)");
  cmd->add_option("--intervals", o->intervals, "Number of collocation intervals N (overrides the task)")
      ->check(whole_number(1, ocp::CollocationGrid::kMaxIntervals));
  cmd->add_option("--transcription", o->transcription, "hermite-simpson or trapezoidal (overrides the task)");
  cmd->add_option("--hessian", o->hessian, "exact or limited-memory (overrides the task)");
  cmd->add_flag("--no-figure", o->no_figure, "Do not draw plan.png (no gnuplot needed)");
  cmd->add_flag("--no-report", o->no_report, "Do not write report.html");
  cmd->add_flag("--json", o->json, "Print solution.json to stdout instead of a summary");
  cmd->add_flag("--compare", o->compare,
                "Also run the comparison study (paper's min-jerk + (12) + (19) vs the plan tracked by them) "
                "into DIR/compare/");
  cmd->callback([o]() { run_plan(*o); });
}

}  // namespace magmas::cli
