#include "studies/study_reports.hpp"

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>

#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/io/input_file.hpp"

namespace magmas::studies {

namespace {

/// One plot per robot of column thrust<r> for `runs`.
void add_thrust_plots(ReportSpec& spec, int k, const std::vector<int>& runs, const std::string& what) {
  for (int r = 0; r < k; ++r)
    spec.plots.push_back({"Applied thrust of robot " + std::to_string(r + 1) + what, "t (s)", "thrust (N)",
                          "thrust" + std::to_string(r + 1), 1.0, runs, {}});
}

}  // namespace

ReportSpec paper_report_spec(const SystemConfig& config, const PaperStudyOptions& o, const PaperStudyResult& r,
                             const std::string& summary, const std::string& metrics) {
  ReportSpec spec;
  spec.title = "The paper's simulation study (Sec. V): " + config.source;
  spec.study = "paper";
  spec.inputs = o.report;
  std::vector<double> ref_t;
  std::vector<Eigen::Vector2d> ref_xy;
  eight_shaped_reference_path(o.gains.nominal_pose, o.duration, spec.frame_rate, ref_t, ref_xy);
  std::vector<int> s1, s2;
  for (const RunMetrics& m : r.runs) {
    if (m.log_file.empty()) continue;
    ReportRun run;
    run.label = control::to_string(m.controller);
    run.group = m.scenario == 1 ? "scenario 1: eight-shaped tracking" : "scenario 2: tracking with tip pulses";
    run.log_file = m.log_file;
    run.reference_t = ref_t;
    run.reference_xy = ref_xy;
    run.reference_label = "end-effector reference xi_d";
    (m.scenario == 1 ? s1 : s2).push_back(static_cast<int>(spec.runs.size()));
    spec.runs.push_back(std::move(run));
  }
  spec.plots.push_back({"Load-tip deflection w(L), scenario 1 (cf. paper Fig. 6)", "t (s)", "w(L) (mm)", "w_tip", 1e3, s1, {}});
  spec.plots.push_back({"Load-tip deflection w(L), scenario 2: tip pulses (cf. paper Fig. 6)", "t (s)", "w(L) (mm)",
                        "w_tip", 1e3, s2, {}});
  add_thrust_plots(spec, config.k(), s2, ", scenario 2");
  spec.markdown.emplace_back("summary.md", summary);
  spec.json.emplace_back("metrics.json", metrics);
  return spec;
}

std::string bench_report_scenario(const std::vector<std::string>& scenarios) {
  if (std::find(scenarios.begin(), scenarios.end(), "pulse") != scenarios.end()) return "pulse";
  return scenarios.empty() ? "" : scenarios.front();
}

ReportSpec bench_report_spec(const SystemConfig& config, const LqrVsMpcOptions& o, const LqrVsMpcResult& r, const std::string& summary,
                             const std::string& results) {
  ReportSpec spec;
  spec.title = "Benchmark: LQR vs MPC as the vibration law";
  spec.study = "bench";
  spec.inputs = o.report;
  if (spec.inputs.files.empty() && !config.source.empty()) {
    try {
      spec.inputs.files.emplace_back("system file " + config.source, io::read_input_file(config.source, "system file"));
    } catch (const InputError&) {
      // an in-memory config (source is a label, not a path): nothing to show
    }
  }
  std::vector<std::string> names;
  for (const LqrVsMpcRun& m : r.runs)
    if (std::find(names.begin(), names.end(), m.scenario) == names.end()) names.push_back(m.scenario);
  const std::string animated = bench_report_scenario(names);
  std::vector<double> ref_t;
  std::vector<Eigen::Vector2d> ref_xy;
  eight_shaped_reference_path(o.gains.nominal_pose, o.duration, spec.frame_rate, ref_t, ref_xy);
  std::vector<int> runs;
  int k = 0;
  for (const LqrVsMpcRun& m : r.runs) {
    if (m.scenario != animated || m.log_file.empty()) continue;
    k = static_cast<int>(m.thrust_max.size());
    runs.push_back(static_cast<int>(spec.runs.size()));
    spec.runs.push_back({m.controller, "scenario " + m.scenario, m.log_file, true, ref_t, ref_xy,
                         "end-effector reference xi_d"});
  }
  spec.plots.push_back({"Load-tip deflection w(L), scenario " + animated, "t (s)", "w(L) (mm)", "w_tip", 1e3, runs, {}});
  add_thrust_plots(spec, k, runs, ", scenario " + animated);
  spec.markdown.emplace_back("summary.md", summary);
  spec.json.emplace_back("results.json", results);
  return spec;
}

ReportSpec plan_report_spec(const ocp::PlanTask& task, const std::string& trajectory_csv, const std::string& solution,
                            const std::optional<PlanCompareResult>& compare, const PlanCompareOptions& co) {
  ReportSpec spec;
  spec.title = "Optimal rest-to-rest plan of the load tip";
  spec.study = "plan";
  ReportRun run;
  run.label = "plan (collocation, N = " + std::to_string(task.grid.intervals) + ", T = " +
              format_number(task.grid.final_time) + " s)";
  run.group = "plan";
  run.log_file = trajectory_csv;
  run.reference_t = {0.0, task.grid.final_time};
  run.reference_xy = {task.target_tip, task.target_tip};
  run.reference_label = "target tip";
  spec.runs.push_back(std::move(run));
  const int n = static_cast<int>(task.torque_max.size());
  const int k = static_cast<int>(task.thrust_max.size());
  spec.plots.push_back({"Planned load-tip deflection w(L)", "t (s)", "w(L) (mm)", "w_tip", 1e3, {0}, {}});
  add_thrust_plots(spec, k, {0}, " (the plan)");
  for (int i = 0; i < n; ++i) spec.plots.push_back({"Planned torque of joint " + std::to_string(i + 1), "t (s)",
                                                    "tau (N m)", "tau" + std::to_string(i + 1), 1.0, {0}, {}});
  if (compare) {
    ReportPlot p{"Comparison (closed loop, the paper's controllers): load-tip deflection w(L)", "t (s)", "w(L) (mm)",
                 "", 1.0, {}, {}};
    for (const ApproachRun* a : {&compare->paper, &compare->reference_only, &compare->optimal}) {
      ReportSeries s{a->name, a->t, a->w_tip};
      for (double& w : s.y) w *= 1e3;
      p.series.push_back(std::move(s));
    }
    spec.plots.push_back(std::move(p));
    spec.markdown.emplace_back("compare/summary.md", plan_compare_markdown(*compare, co));
  }
  spec.json.emplace_back("solution.json", solution);
  return spec;
}

ReportSpec sweep_report_spec(const SweepSpec& spec, const std::vector<std::string>& records, long hardest,
                             const std::vector<LqrVsMpcRun>& runs, const ReportInputs& inputs,
                             const std::string& summary, const std::string& summary_json) {
  ReportSpec r;
  r.title = "Robustness sweep " + spec.hash + ": " + std::to_string(spec.cases) + " cases";
  r.study = "sweep";
  r.inputs = inputs;
  std::vector<double> ref_t;
  std::vector<Eigen::Vector2d> ref_xy;
  eight_shaped_reference_path(spec.options.gains.nominal_pose, spec.options.duration, r.frame_rate, ref_t, ref_xy);
  std::vector<int> animated;
  int k = 0;
  for (const LqrVsMpcRun& m : runs) {
    if (m.log_file.empty()) continue;
    k = static_cast<int>(m.thrust_max.size());
    animated.push_back(static_cast<int>(r.runs.size()));
    r.runs.push_back({m.controller + " (" + m.status + ")", "case " + std::to_string(hardest), m.log_file, true, ref_t,
                      ref_xy, "end-effector reference xi_d"});
  }
  // Quantile curves of the successful runs, per scenario and metric.
  std::map<std::pair<std::string, std::string>, std::map<std::string, std::vector<double>>> values;
  for (const auto& line : records) {
    const auto j = nlohmann::json::parse(line);
    if (j.value("status", "") != "success") continue;
    for (const char* m : {"rms_tip_deflection", "peak_tip_deflection"}) {
      const auto it = j.find(m);
      if (it != j.end() && it->is_number())
        values[{j.value("scenario", ""), m}][j.value("controller", "")].push_back(1e3 * it->get<double>());
    }
  }
  for (const auto& sc : spec.scenarios)
    for (const auto& [metric, title] : {std::pair<std::string, std::string>{"rms_tip_deflection", "RMS"},
                                        std::pair<std::string, std::string>{"peak_tip_deflection", "peak"}}) {
      ReportPlot p{title + " tip deflection over the cases, " + sc + " (sorted: the fraction of cases at or below)",
                   "fraction of cases", title + " w(L) (mm)", "", 1.0, {}, {}};
      for (const auto& c : spec.controllers) {
        std::vector<double> v = values[{sc, metric}][c.name];
        if (v.empty()) continue;
        std::sort(v.begin(), v.end());
        ReportSeries series{c.name + " (" + std::to_string(v.size()) + " runs)", {}, v};
        for (std::size_t i = 0; i < v.size(); ++i)
          series.x.push_back((static_cast<double>(i) + 0.5) / static_cast<double>(v.size()));
        p.series.push_back(std::move(series));
      }
      r.plots.push_back(std::move(p));
    }
  if (!animated.empty()) {
    r.plots.push_back({"Load-tip deflection w(L), the hardest case (" + std::to_string(hardest) + ") of " +
                           spec.controllers.front().name + ", every controller on it",
                       "t (s)", "w(L) (mm)", "w_tip", 1e3, animated, {}});
    add_thrust_plots(r, k, animated, ", case " + std::to_string(hardest));
  }
  r.markdown.emplace_back("summary.md", summary);
  r.json.emplace_back("summary.json", summary_json);
  return r;
}

}  // namespace magmas::studies
