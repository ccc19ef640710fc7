// `magmas paper`: the paper's simulation study (Sec. V, Fig. 5 and 6), the toolkit's main job.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "cli/common.hpp"
#include "cli/verbs.hpp"
#include "magmas/config/yaml_config.hpp"
#include "studies/paper_study.hpp"

namespace magmas::cli {

namespace {

struct PaperOptions {
  std::string config;
  std::string out = "results/paper";
  double duration = 30.0;
  bool no_figures = false;
  bool json = false;
};

std::string opt_time(const std::optional<double>& v) {
  if (!v) return "not settled";
  char b[32];
  std::snprintf(b, sizeof b, "%.2f s", *v);
  return b;
}

void run_paper(const PaperOptions& o) {
  const std::string path = o.config.empty() ? default_config_path() : o.config;
  const SystemConfig config = config::load_system(path);
  studies::PaperStudyOptions so;
  so.out_dir = o.out;
  so.duration = o.duration;
  so.figures = !o.no_figures;
  so.progress = [](const std::string& m) { progress("paper", m); };
  const auto r = studies::run_paper_study(config, so);
  if (o.json) {
    std::cout << studies::metrics_json(config, so, r);
    return;
  }
  std::printf("The paper's study (Sec. V) on %s, %g s per run, %zu runs in %.2f s\n\n", path.c_str(), o.duration,
              r.runs.size(), r.wall_time);
  std::printf("%-3s %-45s %10s %10s %10s %12s %12s %9s\n", "sc.", "controller", "RMS w(mm)", "peak w(mm)",
              "RMS e_ee(mm)", "settle #1", "settle #2", "max thrust");
  for (const auto& m : r.runs) {
    std::printf("%-3d %-45s %10.3f %10.3f %12.3f %12s %12s %8.2fN%s\n", m.scenario, control::to_string(m.controller),
                1e3 * m.rms_tip_deflection, 1e3 * m.peak_tip_deflection, 1e3 * m.rms_ee_position_error,
                m.settling_time.size() > 0 ? opt_time(m.settling_time[0]).c_str() : "-",
                m.settling_time.size() > 1 ? opt_time(m.settling_time[1]).c_str() : "-", m.peak_thrust,
                m.status == "success" ? "" : ("  [" + m.status + ": " + m.message + "]").c_str());
  }
  std::printf("\nWrote %zu files to %s (summary.md explains every column).\n", r.files.size(), o.out.c_str());
}

}  // namespace

void add_paper_verb(CLI::App& app) {
  auto o = std::make_shared<PaperOptions>();
  CLI::App* cmd = app.add_subcommand(
      "paper", "Reproduce the paper's simulation study (Sec. V, Fig. 5 and 6): 2 scenarios x 3 controllers");
  cmd->add_option("--config", o->config, "System file (default: experiments/configs/paper.yaml)");
  cmd->add_option("--out", o->out, "Output directory (default: results/paper)");
  cmd->add_option("--duration", o->duration, "Simulated time per run, s (default 30)")->check(CLI::Range(1.0, 3600.0));
  cmd->add_flag("--no-figures", o->no_figures, "Do not draw the PNG figures (no gnuplot needed)");
  cmd->add_flag("--json", o->json, "Print metrics.json to stdout instead of a table");
  cmd->callback([o]() { run_paper(*o); });
}

}  // namespace magmas::cli
