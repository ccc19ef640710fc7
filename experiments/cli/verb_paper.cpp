// `magmas paper`: the paper's simulation study (Sec. V, Fig. 5 and 6), the toolkit's main job.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli/common.hpp"
#include "cli/verbs.hpp"
#include "magmas/io/system_file.hpp"
#include "magmas/core/error.hpp"
#include "studies/output_folder.hpp"
#include "studies/paper_study.hpp"

namespace magmas::cli {

namespace {

void run_paper(studies::PaperStudyOptions so, const SystemInput& input, bool json) {
  const std::string path = input.config_path();
  const io::SystemFile file = input.read();
  const SystemConfig& config = file.system;
  so.gains = file.gains;
  if (so.report.enabled) so.report = report_inputs(input);
  require_valid(so.validate());
  // 2 scenarios x 3 controllers; a tick of (12) + (19) costs about 20 evaluations of the dynamics.
  WorkEstimate work = simulation_work(MagmasModel::build(config),
                                      {6.0, so.duration, so.dt, so.control_rate, so.log_rate, true, 0.5, 20.0, true});
  work.flags = "--duration";
  require_within_limits("paper", work, input.force);
  so.progress = [](const std::string& m) { progress("paper", m); };
  studies::OutputFolder folder(so.out_dir, "paper");  // all or nothing (studies/output_folder.hpp)
  so.out_dir = folder.staging();
  auto r = studies::run_paper_study(config, so);
  studies::publish_study(folder, r, so.out_dir);
  if (json) {
    nlohmann::json j = nlohmann::json::parse(studies::metrics_json(config, so, r));
    input.annotate(j);
    print_json(j);
    return;
  }
  print_load_note(input, config);
  std::printf("The paper's study (Sec. V) on %s, %g s per run (%s), %zu runs in %.2f s\n\n", path.c_str(), so.duration,
              sim::to_string(so.integrator), r.runs.size(), r.wall_time);
  // One "max thrust" column per aerial robot.
  std::printf("%-3s %-45s %10s %10s %10s %12s %12s", "sc.", "controller", "RMS w(mm)", "peak w(mm)", "RMS e_ee(mm)",
              "settle #1", "settle #2");
  for (int j = 0; j < config.k(); ++j) {
    const std::string head = "max thrust " + std::to_string(j + 1);
    std::printf(" %13s", head.c_str());
  }
  std::printf("\n");
  auto settle = [](const studies::RunMetrics& m, std::size_t p) -> std::string {
    return p < m.settling_time.size() ? studies::settling_text(m.settling_time[p], m.pulse_applied[p]) : "-";
  };
  int failed = 0;
  for (const auto& m : r.runs) {
    std::printf("%-3d %-45s %10.3f %10.3f %12.3f %12s %12s", m.scenario, control::to_string(m.controller),
                1e3 * m.rms_tip_deflection, 1e3 * m.peak_tip_deflection, 1e3 * m.rms_ee_position_error,
                settle(m, 0).c_str(), settle(m, 1).c_str());
    for (double peak : m.peak_thrust) std::printf(" %12.2fN", peak);
    if (m.status != "success") ++failed;
    std::printf("%s\n", m.status == "success" ? "" : ("  [" + m.status + ": " + m.message + "]").c_str());
  }
  print_study_footer(r.runs, studies::failed_runs_warning(static_cast<std::size_t>(failed), r.runs.size()), so.out_dir,
                     r.files.size());
}

}  // namespace

void add_paper_verb(CLI::App& app) {
  auto o = std::make_shared<studies::PaperStudyOptions>();
  auto input = std::make_shared<SystemInput>();
  auto json_flag = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand(
      "paper", "Reproduce the paper's simulation study (Sec. V, Fig. 5 and 6): 2 scenarios x 3 controllers");
  add_system_options(cmd, *input);
  cmd->add_option("--out", o->out_dir, "Output directory")->capture_default_str();
  cmd->add_option("--duration", o->duration, "Simulated time per run, s")->capture_default_str()
      ->check(positive_number("s"));
  auto integrator = std::make_shared<std::string>("rk4");
  cmd->add_option("--integrator", *integrator,
                  "rk4 (4 dynamics evaluations a step) or semi-implicit (2: ~0.7x the time, second order: metrics within 5e-3 of rk4's on the paper's system, 2.5e-2 on a 100x stiffer load)")
      ->capture_default_str()
      ->check(CLI::IsMember({"rk4", "semi-implicit"}));
  cmd->add_flag_callback("--no-figures", [o]() { o->figures = false; }, "Do not draw the PNG figures (no gnuplot needed)");
  cmd->add_flag_callback("--no-report", [o]() { o->report.enabled = false; }, "Do not write report.html");
  cmd->add_flag("--json", *json_flag, "Print metrics.json to stdout instead of a table");
  cmd->callback([o, input, json_flag, integrator]() {
    o->integrator = *integrator == "rk4" ? sim::IntegratorKind::kRk4 : sim::IntegratorKind::kSemiImplicit;
    run_paper(*o, *input, *json_flag);
  });
}

}  // namespace magmas::cli
