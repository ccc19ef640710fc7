#pragma once
/// \file common.hpp
/// Helpers shared by the `magmas` verbs: flag parsing with clear errors,
/// Eigen <-> JSON, human tables, progress on stderr.
#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <algorithm>
#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "magmas/io/system_file.hpp"
#include "magmas/model/magmas_model.hpp"
#include "studies/number_list.hpp"
#include "studies/report.hpp"

namespace magmas::cli {

using json = nlohmann::json;

/// "v1,v2,..." -> numbers; throws InputError naming the flag and the bad item. parse_vector also
/// refuses an empty item anywhere (a trailing or doubled comma) and checks the count.
using studies::parse_number_list;
Eigen::VectorXd parse_vector(const std::string& flag, const std::string& text, int expected_size);

// ---- Validated flags: the one check of every number flag of the verbs (README "Errors").
// A flag's value is checked as typed, before it is converted: a finite number (never nan or
// inf), within the range, whole for counts; a list flag has no empty item. A flag that is
// given is always used: there is no "0 or empty means default" value (a default is had by
// leaving the flag out). The checks become CLI11 validation errors, which main() reports as
// one line `magmas: error: --flag: ...` with exit code 2.

/// A range for a number flag: [lo, hi], or (lo, hi] with lo_open; whole numbers with integer.
struct NumberRange {
  double lo = -1e300, hi = 1e300;
  bool lo_open = false;
  bool integer = false;
  std::string unit;  ///< shown in messages ("s", "Hz", ...)
};
/// The check of `range` on a number flag (CLI::Option::check).
CLI::Validator number_in(const NumberRange& range);
/// Shorthands: a finite number; > 0; >= 0; a whole number in [lo, hi].
CLI::Validator finite_number(const std::string& unit = "");
CLI::Validator positive_number(const std::string& unit = "", double hi = 1e300);
CLI::Validator non_negative_number(const std::string& unit = "", double hi = 1e300);
CLI::Validator whole_number(long lo, long hi);
/// The check of a list flag "a,b,c": not empty, no empty item (a trailing or doubled comma).
CLI::Validator non_empty_list();
/// The check of a file flag: not empty (an empty --config is not the default config).
CLI::Validator non_empty_value();
/// "a,b,c" -> items (already checked by non_empty_list()).
std::vector<std::string> split_list(const std::string& text);

// ---- Bounded work: every size a user gives is checked before the work starts.

/// The documented limits of one run (README "Limits"): an estimate above any of them is refused
/// unless --force is given. Counts above kMaxCount (a step, tick or row count that no run can
/// reach) are refused even with --force.
inline constexpr double kMaxSeconds = 3600.0;       ///< estimated wall time, s
inline constexpr double kMaxMemoryBytes = 4e9;      ///< estimated memory, bytes
inline constexpr double kMaxDiskBytes = 4e9;        ///< estimated output written, bytes
inline constexpr double kMaxCount = 1e12;           ///< steps, ticks, rows, points
/// Estimated runs above this many seconds report progress on stderr.
inline constexpr double kProgressSeconds = 3.0;

/// What a run is about to do, estimated before it starts.
struct WorkEstimate {
  std::string flags;   ///< the flags or keys that set the size, e.g. "--duration/--dt"
  std::string what;    ///< the work in words, e.g. "2e+08 RK4 steps"
  double count = 0.0;  ///< the count of `what` (checked against kMaxCount)
  double seconds = 0.0, memory_bytes = 0.0, disk_bytes = 0.0;
};
/// Throws InputError (exit 2) naming the flags, the estimate and the limit when `e` exceeds a
/// limit (and --force was not given, or the count exceeds kMaxCount); with --force over a limit,
/// says on stderr that it runs anyway.
void require_within_limits(const std::string& verb, const WorkEstimate& e, bool force);
/// The sizes of `runs` simulations of `duration` s each (RK4 or adaptive), for simulation_work.
struct SimulationSize {
  double runs = 1.0, duration = 0.0, dt = 1e-3, control_rate = 1000.0, log_rate = 100.0;
  bool rk4 = true;
  double max_step_omega = 0.5;  ///< the simulator's substepping threshold (sim::SimulationOptions)
  double tick_evaluations = 0.0;  ///< the controller's cost per tick, in evaluations of the dynamics
  bool keeps_logs = false;  ///< the study keeps each run's log in memory (paper, bench), else streamed
};
/// The work of simulations of `model`: RK4 steps (dt, shortened by the ticks, substepped for the
/// stiffest mode as the simulator does) or adaptive steps (at least one per tick), of 4 (RK4) or
/// 6 (Dormand-Prince) evaluations of the equation of motion each, timed here on `model`; ticks of
/// tick_evaluations; log rows of ~20 bytes per column. Flags named: --duration/--dt/--rate/--log-rate.
WorkEstimate simulation_work(const MagmasModel& model, const SimulationSize& size);
/// "1.6 TB", "12 MB"; "3.2 h", "45 s".
std::string bytes_text(double bytes);
std::string seconds_text(double seconds);
/// Wall time of one call of `f`, s: the median of a few calls (at least 3, at most ~20 ms).
double time_call(const std::function<void()>& f);

/// A column vector (compile-time one column) -> list; any other matrix -> list of rows.
template <typename Derived>
json to_json(const Eigen::MatrixBase<Derived>& m) {
  json j = json::array();
  if constexpr (Derived::ColsAtCompileTime == 1) {
    for (Eigen::Index i = 0; i < m.size(); ++i) j.push_back(static_cast<double>(m(i)));
  } else {
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      json row = json::array();
      for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(static_cast<double>(m(r, c)));
      j.push_back(row);
    }
  }
  return j;
}

/// Pretty-print JSON to stdout (with a final newline).
void print_json(const json& j);

/// The default config: experiments/configs/paper.yaml of the source tree, or
/// of the installed share directory.
std::string default_config_path();

/// `--config FILE` and `--load FILE`, the system of every verb that reads one: added by
/// add_system_options, read by read(), reported by load_note() (human) and annotate() (JSON).
struct SystemInput {
  std::string config;  ///< --config; empty: default_config_path()
  std::string load;    ///< --load; empty: the config's own load
  bool force = false;  ///< --force: run although the estimated work exceeds the limits

  /// The largest system the verbs take without --force (README "Limits").
  static constexpr int kMaxLinks = 50;
  static constexpr int kMaxRobots = 24;

  std::string config_path() const;
  /// io::load_system_file(config_path(), load): the config with the load file applied, its
  /// size (links, robots) checked against the limits (InputError, exit 2, with the estimate).
  io::SystemFile read() const;
  /// One line for the human summary saying what --load replaced and what the config kept;
  /// empty without --load.
  std::string load_note(const SystemConfig& system) const;
  /// j["load_file"]: the --load file, or null.
  void annotate(json& j) const;
};

/// Adds --config (with `config_help`), --load and --force to `cmd`, bound to `input`.
void add_system_options(CLI::App* cmd, SystemInput& input,
                        const std::string& config_help = "System file (YAML); default experiments/configs/paper.yaml");

/// Prints input.load_note(system) and a blank line when --load was given.
void print_load_note(const SystemInput& input, const SystemConfig& system);

/// Records the command line as typed (main() calls it), for report_inputs.
void set_command_line(int argc, const char* const* argv);

/// A report's inputs section (studies/report.hpp): the command line, the texts of the system
/// file and of the --load file, then of each `extra` {title, path} (e.g. the task file).
studies::ReportInputs report_inputs(const SystemInput& input,
                                    const std::vector<std::pair<std::string, std::string>>& extra = {});

/// Progress line on stderr ("magmas paper: [3/6] scenario 2, controller 1").
void progress(const std::string& verb, const std::string& message);

/// The end of a study's human summary: `failed_warning` if any run of `runs` did not succeed
/// (each run has `status` and `simulator_note`), each distinct simulator note once (what the
/// simulator chose for the user, e.g. RK4 substeps on a stiff load), and where the files went.
template <typename Runs>
void print_study_footer(const Runs& runs, const std::string& failed_warning, const std::string& out_dir,
                        std::size_t files) {
  bool failed = false;
  std::vector<std::string> notes;
  for (const auto& m : runs) {
    failed = failed || m.status != "success";
    if (!m.simulator_note.empty() && std::find(notes.begin(), notes.end(), m.simulator_note) == notes.end())
      notes.push_back(m.simulator_note);
  }
  if (failed) std::printf("\n%s\n", failed_warning.c_str());
  for (const auto& note : notes) std::printf("note: %s\n", note.c_str());
  if (!out_dir.empty())
    std::printf("\nWrote %zu files to %s (summary.md explains every column).\n", files, out_dir.c_str());
}

}  // namespace magmas::cli
