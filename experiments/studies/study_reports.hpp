#pragma once
/// \file study_reports.hpp
/// What each study's report.html (report.hpp) shows: the specs of `magmas paper`,
/// `magmas bench lqr-vs-mpc` and `magmas plan`, built from the study's result and the logs
/// it wrote. Times in s, deflections plotted in mm, thrusts in N, torques in N m.
#include <optional>
#include <string>
#include <vector>

#include "magmas/ocp/plan_task.hpp"
#include "studies/lqr_vs_mpc.hpp"
#include "studies/paper_study.hpp"
#include "studies/plan_compare.hpp"
#include "studies/report.hpp"
#include "studies/sweep.hpp"

namespace magmas::studies {

/// The paper study: all six runs (their CSV logs, RunMetrics::log_file) animated by
/// scenario, the three controllers side by side, over the eight-shaped end-effector
/// reference; plots of w(L) per scenario and of each robot's thrust in scenario 2; the
/// summary table (`summary`, summary.md) and metrics.json (`metrics`).
ReportSpec paper_report_spec(const SystemConfig& config, const PaperStudyOptions& options,
                             const PaperStudyResult& result, const std::string& summary, const std::string& metrics);

/// The scenario the benchmark's report animates, of the scenarios run (in run order):
/// "pulse" if it ran, else the first one.
std::string bench_report_scenario(const std::vector<std::string>& scenarios);

/// The benchmark: the runs of bench_report_scenario (their logs, LqrVsMpcRun::log_file)
/// animated side by side, their w(L) and thrusts plotted; the summary and results.json.
/// Without input files in options.report, the text of config.source is shown (if readable).
ReportSpec bench_report_spec(const SystemConfig& config, const LqrVsMpcOptions& options, const LqrVsMpcResult& result,
                             const std::string& summary, const std::string& results);

/// A plan: `trajectory_csv` (magmas plan's trajectory.csv) animated toward the target tip;
/// w(L), thrusts and torques plotted; with `compare`, the three approaches' w(L) and the
/// comparison table; solution.json (`solution`) as a table.
ReportSpec plan_report_spec(const ocp::PlanTask& task, const std::string& trajectory_csv, const std::string& solution,
                            const std::optional<PlanCompareResult>& compare, const PlanCompareOptions& compare_options);

/// A robustness sweep (sweep.hpp): the hardest case of its first controller (`hardest`, its
/// largest RMS w(L) in the first scenario; -1: none) run again by every controller that ran it
/// (`runs`, with their logs), animated side by side over the eight-shaped reference; per
/// scenario the quantile curves of the RMS and peak w(L) of each controller over its
/// successful runs (sorted values, mm, against the fraction of cases: where one curve lies
/// below another, that law is better at that quantile); the summary and summary.json.
ReportSpec sweep_report_spec(const SweepSpec& spec, const std::vector<std::string>& records, long hardest,
                             const std::vector<LqrVsMpcRun>& runs, const ReportInputs& inputs,
                             const std::string& summary, const std::string& summary_json);

}  // namespace magmas::studies
