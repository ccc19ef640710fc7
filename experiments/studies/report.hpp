#pragma once
/// \file report.hpp
/// report.html: one self-contained HTML file a study writes into its output directory
/// (`magmas paper`, `magmas plan`, `magmas bench lqr-vs-mpc`) that opens from disk with no
/// network: the script, the style and the data are inline (no http:// or https:// src or
/// href). It holds
///  - an animation of the system from the runs' logs: the arm (links and joints), the load
///    drawn from its mode shapes, w(x) = Phi(x) delta, with a deflection exaggeration the
///    reader sets, each aerial robot with its thrust vector, the load tip's trace and the
///    reference; play / pause / speed / time slider; the runs of one group (e.g. the three
///    controllers of a scenario) side by side on one clock;
///  - the study's figures as interactive plots (wheel / drag zoom, double click resets, hover
///    shows the values) and its tables (the study's markdown summary, its JSON results);
///  - the inputs: the config and task texts, the command line, the version.
///
/// Drawing: hand-written canvas JavaScript (experiments/studies/report_assets/report.js and
/// report.css), embedded into the binary at build time (CMake reads them into a generated
/// header, report_assets.hpp), so a report needs no npm, no CDN and no build step beyond CMake.
///
/// Geometry (SI, world frame of magmas/model/dynamics.hpp: base joint at the origin, y up):
/// for each frame the writer computes with the model's own kinematics (forward_kinematics)
/// the joint positions p_0 .. p_n (m), the rigid load angle theta_bar_l (rad) and the modal
/// coordinates delta; the page draws load point x (m from the clamp) at
///   p_f(x) = p_n + x (cos, sin)(theta_bar_l) + e w(x) (-sin, cos)(theta_bar_l),
/// w(x) = Phi(x) delta from the mode shapes sampled at report_load_points points (and at
/// each robot's position), e the exaggeration (e = 1: load_point_position of dynamics.hpp).
/// Robot j sits at p_f(x_j) with attitude theta_ar_j; its thrust lambda_j pushes along
/// (-sin, cos)(theta_ar_j) (the input matrix's direction), drawn at `thrust_scale` m/N.
///
/// Testing hook: the URL fragment `#t=SECONDS&group=G&exaggeration=E` opens the page paused
/// at that time; the page writes its state into <pre id="magmas-state"> (JSON: errors
/// caught by window.onerror / console.error, the time, per panel the frame shown, its time,
/// and the page-pixel positions of the joints and the load tip together with the world to
/// pixel map), which `chromium --headless --dump-dom` prints (tests/studies/report_browser_test.py).
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "magmas/model/magmas_model.hpp"

namespace magmas::studies {

/// Where a report came from (its "Inputs" section).
struct ReportInputs {
  bool enabled = true;        ///< false: write no report
  std::string command_line;   ///< as typed; empty: the process's (set_report_command_line), if recorded
  /// Titled texts shown verbatim, e.g. {"system config (experiments/configs/paper.yaml)", yaml}.
  std::vector<std::pair<std::string, std::string>> files;
};

/// One animated and plotted run: a simulator CSV log (columns q<i>, theta_ar<r>, thrust<r>,
/// ...) or a plan's trajectory.csv (theta<i>, delta<i>, attitude<r>, thrust<r>, ...).
struct ReportRun {
  std::string label;     ///< e.g. "1) proposed (12) + LQR (19)"
  std::string group;     ///< runs of one group are animated side by side, e.g. "scenario 2"
  std::string log_file;  ///< the table to read (io/table_file.hpp)
  bool animate = true;   ///< false: only plotted (also when no logged state is finite)
  /// The reference drawn as a dashed path with a marker at the current time: times (s,
  /// increasing) and world points (m), e.g. the end-effector reference xi_d(t).
  std::vector<double> reference_t;
  std::vector<Eigen::Vector2d> reference_xy;
  std::string reference_label = "reference";
};

/// One line of a plot (x, y as given; the page does not rescale).
struct ReportSeries {
  std::string name;
  std::vector<double> x, y;
};

/// An interactive plot: the column `column` of every run in `runs` (indices into
/// ReportSpec::runs; scaled by `scale`, e.g. 1e3 for m -> mm), plus explicit `series`.
struct ReportPlot {
  std::string title, xlabel = "t (s)", ylabel;
  std::string column;
  double scale = 1.0;
  std::vector<int> runs;
  std::vector<ReportSeries> series;
};

struct ReportSpec {
  std::string title;    ///< the page's title
  std::string study;    ///< "paper", "plan" or "bench"
  std::vector<ReportRun> runs;
  std::vector<ReportPlot> plots;
  /// Titled markdown texts (the study's summary.md): paragraphs and pipe tables are rendered.
  std::vector<std::pair<std::string, std::string>> markdown;
  /// Titled JSON texts (the study's results): top-level scalars as a table, the whole collapsible.
  std::vector<std::pair<std::string, std::string>> json;
  ReportInputs inputs;
  double frame_rate = 30.0;  ///< animation frames per simulated second (decimation of the logs), Hz
  double plot_rate = 100.0;  ///< plot samples per simulated second, Hz
};

/// Load points at which the mode shapes are sampled for drawing.
inline constexpr int report_load_points = 41;

/// Records the process's command line (the `magmas` main() does), shown by a report whose
/// ReportInputs::command_line is empty.
void set_report_command_line(const std::string& line);

/// "magmas <version>" (the project's CMake version).
std::string report_version();

/// The report's HTML text. Reads every run's log_file; throws InputError naming the file on a
/// log that cannot be read or lacks the columns of the model's q (n + m), attitudes and
/// thrusts (k), and when a plot names a run index that does not exist.
std::string report_html(const MagmasModel& model, const ReportSpec& spec);

/// Writes report_html(model, spec) to `path` atomically (core/atomic_file.hpp).
void write_report(const std::string& path, const MagmasModel& model, const ReportSpec& spec);

/// Samples of the eight-shaped end-effector reference of paper_study.hpp (position only, m)
/// at `rate` Hz over [0, duration] s, for ReportRun::reference_t / reference_xy.
void eight_shaped_reference_path(const Eigen::Vector3d& nominal_pose, double duration, double rate,
                                 std::vector<double>& t, std::vector<Eigen::Vector2d>& xy);

}  // namespace magmas::studies
