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

}  // namespace magmas::studies
