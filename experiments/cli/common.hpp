#pragma once
/// \file common.hpp
/// Helpers shared by the `magmas` verbs: flag parsing with clear errors,
/// Eigen <-> JSON, human tables, progress on stderr.
#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "magmas/io/system_file.hpp"
#include "studies/number_list.hpp"
#include "studies/report.hpp"

namespace magmas::cli {

using json = nlohmann::json;

/// "v1,v2,..." -> numbers; throws InputError naming the flag and the bad item.
using studies::parse_number_list;
Eigen::VectorXd parse_vector(const std::string& flag, const std::string& text, int expected_size);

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

  std::string config_path() const;
  /// io::load_system_file(config_path(), load): the config with the load file applied.
  io::SystemFile read() const;
  /// One line for the human summary saying what --load replaced and what the config kept;
  /// empty without --load.
  std::string load_note(const SystemConfig& system) const;
  /// j["load_file"]: the --load file, or null.
  void annotate(json& j) const;
};

/// Adds --config (with `config_help`) and --load to `cmd`, bound to `input`.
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
