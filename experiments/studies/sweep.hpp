#pragma once
/// \file sweep.hpp
/// Robustness campaigns: Monte Carlo (or grid) sweeps of the closed-loop benchmark
/// (lqr_vs_mpc.hpp) over the uncertainty a real load has, resumable, with confidence
/// intervals. `magmas sweep --spec SPEC.yaml --out D`, serially or under `mpirun`
/// (sweep_mpi.hpp).
///
/// A spec (experiments/sweeps/*.yaml; schema in README.md, "Robustness sweeps") names the
/// system, the benchmark's scenarios, the controllers, the number of cases (or a grid), each
/// uncertain parameter with its distribution and a master seed. A *task* is one (case,
/// scenario, controller) run; its record is one JSON line.
///
/// Contracts:
///  - **Reproducible.** Case i's parameters and its noise seed are a function of the master
///    seed and i only (a counter-based generator, not a stream; one stream per parameter, keyed
///    by the hash of its name, so adding a parameter changes no other draw), so records are identical
///    for any number of ranks and any order of execution. A record holds no rank, host or
///    time: wall and solve times go to timings.jsonl, beside it.
///  - **Nothing lost.** Each record is appended to D/records.jsonl with one write() and
///    fsync'd before the next task is handed out; a rerun with the same spec skips the
///    completed (case, scenario, controller) keys, so `kill -9` loses at most the tasks in
///    flight. A torn last line (killed mid-write) is dropped on resume. A failed or diverged
///    run is a record with its status, never a lost task.
///  - **One spec per folder.** The spec's hash (of its canonical form and of the system it
///    names) is in D/spec.json and in every record; a rerun with another spec into D
///    refuses (InputError), and a second sweep running into D at the same time refuses (a
///    lock on D/.lock). The hash covers the spec and the system, not the code: records
///    resumed with another build of magmas whose numerics changed would mix two versions
///    (start a new folder after such a change).
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "magmas/io/system_file.hpp"
#include "studies/lqr_vs_mpc.hpp"
#include "studies/output_folder.hpp"
#include "studies/report.hpp"
#include "studies/statistics.hpp"

namespace magmas::studies {

/// One uncertain parameter of a sweep (RunPerturbation's fields, by name).
struct SweepParameter {
  /// A normal distribution is always truncated to [min, max]: every parameter has a bounded range.
  enum class Kind { kFixed, kUniform, kTruncatedNormal, kList };
  std::string name;  ///< ei_scale, rhoa_scale, damping_scale, robot_mass_scale, ...
  Kind kind = Kind::kFixed;
  double value = 0.0;             ///< kFixed
  double min = 0.0, max = 0.0;    ///< kUniform, kTruncatedNormal: the support
  double mean = 0.0, std = 0.0;   ///< kTruncatedNormal (std > 0)
  std::vector<double> values;     ///< kList: Monte Carlo draws one uniformly, a grid takes each
};

/// A controller of the sweep, run on the first `cases` cases only (all: -1), e.g. the
/// expensive nmpc on a subset.
struct SweepController {
  std::string name;  ///< lqr, dlqr, mpc, rti, nmpc
  long cases = -1;
};

struct SweepSpec {
  std::string source;       ///< the spec file (messages)
  std::string system_source;  ///< the system file it names, or "<spec>:system" when inline
  io::SystemFile system;    ///< the nominal system and the controller gains
  std::vector<std::string> scenarios;       ///< of lqr_vs_mpc_scenarios(); every case runs on each
  std::vector<SweepController> controllers;
  long cases = 0;           ///< Monte Carlo cases, or the grid's size
  bool grid = false;        ///< every parameter a list (or fixed): all combinations
  std::uint64_t seed = 1;   ///< master seed
  LqrVsMpcOptions options;  ///< duration, rates, horizons (the `options:` block); figures, out_dir unused
  std::vector<SweepParameter> parameters;  ///< in sweep_parameter_names() order, those the spec gives
  std::string canonical;    ///< the canonical JSON the hash is taken of
  std::string hash;         ///< 16 hex digits (FNV-1a 64 of `canonical`)
};

/// The parameters a spec may name, in their canonical order, with a one-line description.
const std::vector<std::pair<std::string, std::string>>& sweep_parameter_names();

/// Reads and validates a spec (schema: README.md, "Robustness sweeps"). Throws InputError
/// naming file, line, key, value and the expectation; a relative `system:` path is relative
/// to the spec's folder. Limits: cases in 1..1e6; a grid of at most 1e6 cases.
SweepSpec load_sweep_spec(const std::string& path);
/// The same from text; `base_dir` resolves a relative system path.
SweepSpec parse_sweep_spec(const std::string& yaml, const std::string& source, const std::string& base_dir);

/// Case i's perturbation (i in [0, cases)): a function of (spec.seed, i) only. `values`
/// (optional) receives each named parameter's value.
RunPerturbation sweep_case(const SweepSpec& spec, long i, std::map<std::string, double>* values = nullptr);

/// One run of a sweep.
struct SweepTask {
  long case_index = 0;
  int scenario = 0;    ///< index into spec.scenarios
  int controller = 0;  ///< index into spec.controllers
};

/// Every task of the spec, the most expensive controllers first (nmpc, rti, mpc, dlqr, lqr),
/// then by case and scenario: dynamic scheduling then ends with short tasks.
std::vector<SweepTask> sweep_tasks(const SweepSpec& spec);

/// What a task produces: its record (deterministic) and its timing (wall time, solve times,
/// rank), one JSON line each without the newline.
struct SweepOutput {
  std::string record, timing;
};

/// Runs one task (never throws for what goes wrong in the run: that is the record's status;
/// throws only on a task index outside the spec). `rank` goes into the timing line.
SweepOutput run_sweep_task(const SweepSpec& spec, const SweepTask& task, int rank = 0);

/// The key of a record: (case, scenario, controller).
using SweepKey = std::tuple<long, std::string, std::string>;

/// The output folder of a sweep, on the process that writes (serial, or MPI rank 0).
class SweepStore {
 public:
  /// Creates D if missing, takes D.lock (the lock of every --out folder, output_folder.hpp;
  /// unlike the other verbs a sweep appends to D in place: it resumes), refuses a folder that
  /// another verb published (D/.magmas-output), writes D/spec.json (the canonical spec) or checks
  /// that the one there has this spec's hash, reads D/records.jsonl (checking every record's
  /// hash; a torn last line is cut off and counted in dropped_torn()). Throws InputError on
  /// another spec's folder, a locked folder, or a record that is not JSON (file:line).
  SweepStore(const std::string& dir, const SweepSpec& spec);
  ~SweepStore();
  SweepStore(const SweepStore&) = delete;
  SweepStore& operator=(const SweepStore&) = delete;

  const std::set<SweepKey>& done() const { return done_; }
  int dropped_torn() const { return dropped_torn_; }
  /// Appends the record and its timing line (one write() each), fsync'd.
  void append(const SweepOutput& out);
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
  std::unique_ptr<FolderLock> lock_;
  int records_fd_ = -1, timings_fd_ = -1;
  std::set<SweepKey> done_;
  int dropped_torn_ = 0;
};

/// The tasks of `spec` whose keys are not in `done`, in sweep_tasks() order.
std::vector<SweepTask> remaining_tasks(const SweepSpec& spec, const std::set<SweepKey>& done);

/// A sample statistic with its bootstrap 95 % interval.
struct Estimate {
  double value = 0.0;
  Interval ci;
};

/// One metric of one (scenario, controller) over the cases that succeeded.
struct MetricSummary {
  Estimate median, p90, mean;
  double worst = 0.0;    ///< the sample maximum (no interval: an extreme of the sample)
  long worst_case = -1;  ///< the case it came from
};

/// Per (scenario, controller): its runs, failures and metrics.
struct SweepGroup {
  std::string scenario, controller;
  long runs = 0, failures = 0;   ///< failures: status other than "success" (listed in failed_cases)
  Estimate failure_rate;         ///< Wilson 95 % interval
  std::map<std::string, MetricSummary> metrics;  ///< by metric name (sweep_metric_names())
  std::vector<long> failed_cases;
  std::map<std::string, long> statuses;          ///< count per status
};

/// Controller a minus controller b on the same cases of a scenario (both succeeded).
struct SweepPair {
  std::string scenario, a, b, metric;
  long cases = 0;
  Estimate median_difference, mean_difference;  ///< a - b, the metric's units
  Estimate a_better;                             ///< fraction of cases with a < b (Wilson interval)
};

struct SweepSummary {
  std::string hash;
  long records = 0, expected = 0;  ///< records found, tasks of the spec
  std::vector<SweepGroup> groups;  ///< spec order of scenarios, then controllers
  std::vector<SweepPair> pairs;
};

/// The metrics summarised, with units: rms_tip_deflection (m), peak_tip_deflection (m),
/// bound_violation_time (s, summed over the robots), rms_effort (N).
const std::vector<std::pair<std::string, std::string>>& sweep_metric_names();

/// Reads D/records.jsonl (the last record of a key counts; records of another spec are an
/// error) and summarises it: bootstrap with 2000 resamples seeded from spec.seed, so the
/// summary is a function of the records.
SweepSummary summarize_sweep(const SweepSpec& spec, const std::vector<std::string>& record_lines);
/// The record lines of D/records.jsonl (complete lines only).
std::vector<std::string> read_sweep_records(const std::string& dir);

std::string sweep_summary_json(const SweepSpec& spec, const SweepSummary& s);
std::string sweep_summary_markdown(const SweepSpec& spec, const SweepSummary& s);

struct SweepRunOptions {
  std::string out_dir = "results/sweep";
  bool figures = true;  ///< boxplot.png (gnuplot)
  /// report.html (study_reports.hpp, sweep_report_spec): its inputs section (the spec and
  /// system texts are added); report.enabled = false: no report.
  ReportInputs report;
  /// Called with "done/total ..." lines on the writing process; null: silent.
  std::function<void(const std::string&)> progress;
};

/// What a sweep did and wrote.
struct SweepReport {
  SweepSummary summary;
  long tasks = 0, skipped = 0, ran = 0;  ///< of the spec; already in D; run now
  int dropped_torn = 0;
  int ranks = 1;
  double wall_time = 0.0;  ///< s
  std::vector<std::string> files;
};

/// Runs the remaining tasks serially in this process, then writes summary.json,
/// summary.md and (figures) boxplot.png in out_dir.
SweepReport run_sweep(const SweepSpec& spec, const SweepRunOptions& options);

/// Writes the summary files of the records in `dir` (the last step of run_sweep and of the MPI
/// driver): summary.json, summary.md, with `figures` boxplot.png, and unless
/// report.enabled is false report.html, for which the hardest case of the first controller
/// (its largest RMS w(L) in the first scenario) is run again by every controller that ran
/// it, with logs (report_case<i>_<controller>.csv), to be animated side by side. Returns
/// the files written.
std::vector<std::string> write_sweep_summary(const SweepSpec& spec, const std::string& dir, bool figures,
                                             const ReportInputs& report, SweepSummary& summary);

/// A progress line: "done/total tasks (F failed), elapsed, ETA".
std::string sweep_progress_line(long done, long total, long failed, double elapsed_s);

}  // namespace magmas::studies
