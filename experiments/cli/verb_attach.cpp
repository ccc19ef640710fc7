// `magmas attach`: where k aerial robots should hold the load (studies/attach_study.hpp).
// Flags -> studies::AttachOptions; output: text or --json on stdout; with --out DIR the
// report, DIR/system.yaml (the attached system) and the figures in DIR; exit code 2 on bad input.
#include <chrono>
#include <memory>
#include <string>

#include "cli/common.hpp"
#include "cli/verbs.hpp"
#include "magmas/io/system_file.hpp"
#include "magmas/core/error.hpp"
#include "studies/attach_study.hpp"
#include "studies/output_folder.hpp"

namespace magmas::cli {

namespace {

void run_attach(studies::AttachOptions o, const SystemInput& input, bool json) {
  const auto t0 = std::chrono::steady_clock::now();
  const io::SystemFile file = input.read();
  require_valid(o.validate());
  o.load_file = input.load;
  o.progress = [](const std::string& m) { progress("attach", m); };
  studies::OutputFolder folder(o.out_dir, "attach");  // all or nothing (studies/output_folder.hpp)
  o.out_dir = folder.staging();
  studies::AttachResult r = studies::run_attach(file, o);
  studies::publish_report(folder, r, o.out_dir);
  if (json) {
    r.report["total_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    input.annotate(r.report);
    print_json(r.report);
    return;
  }
  print_load_note(input, file.system);
  studies::print_attach_report(r, o, file.system);
}

}  // namespace

void add_attach_verb(CLI::App& app) {
  auto o = std::make_shared<studies::AttachOptions>();
  auto input = std::make_shared<SystemInput>();
  auto json_flag = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand(
      "attach", "Attachment design: where k aerial robots should hold the load (NLopt, Theorem 1's design condition)");
  add_system_options(cmd, *input);
  cmd->add_option("--robots", o->robots, "Number of aerial robots k")->required()->check(whole_number(1, 12));
  cmd->add_option("--masses", o->masses,
                  "Robot masses M1,... in kg from the clamp outwards (one value: all); default: the config's robots")->check(non_empty_list());
  cmd->add_option("--modes", o->modes, "Modes m of the measure (default: the config's load.modes)")->check(whole_number(1, 30));
  cmd->add_option("--x-min", o->x_min, "Lowest allowed position, m from the clamp")
      ->capture_default_str()->check(non_negative_number("m"));
  cmd->add_option("--min-spacing", o->min_spacing, "Minimum distance between robots, m")->capture_default_str()->check(non_negative_number("m"));
  cmd->add_flag("--fix-tip", o->fix_tip, "Fix the last robot at the tip x = L");
  cmd->add_option("--measure", o->measure, "gain (worst mode's input gain) or gramian")->capture_default_str();
  cmd->add_option("--horizon", o->horizon, "Gramian horizon T, s (--measure gramian; default: automatic)")->check(positive_number("s", 1e6));
  cmd->add_option("--global", o->search.global_algorithm, "Global algorithm: DIRECT_L, CRS2 or MLSL")
      ->capture_default_str();
  cmd->add_option("--local", o->search.local_algorithm, "Local polishing: COBYLA, BOBYQA or NONE")
      ->capture_default_str();
  cmd->add_option("--evaluations", o->search.global_evaluations,
                  "Global evaluation budget (default: 200 n^1.5 for n free positions)")
      ->check(whole_number(1, 10000000));
  cmd->add_option("--profile-samples", o->profile_samples, "k = 1 figure: positions")->capture_default_str()->check(whole_number(2, 100000));
  cmd->add_option("--map-samples", o->map_samples, "k = 2 figure: grid points per axis")
      ->capture_default_str()->check(whole_number(2, 2000));
  cmd->add_flag("--json", *json_flag, "Print one JSON object instead of text");
  cmd->add_option("--out", o->out_dir,
                  "Directory for attach.json, system.yaml (the input system with the robots at the optimum: "
                  "--config DIR/system.yaml for the other verbs) and the figures (gnuplot PNG)");
  cmd->add_flag_callback("--no-figures", [o]() { o->figures = false; }, "With --out: no figures (no gnuplot needed)");
  cmd->callback([o, input, json_flag]() { run_attach(*o, *input, *json_flag); });
}

}  // namespace magmas::cli
