// `magmas sweep`: a robustness campaign (studies/sweep.hpp), serially or under mpirun / srun
// (studies/sweep_mpi.hpp), resumable.
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "cli/common.hpp"
#include "cli/verbs.hpp"
#include "magmas/core/error.hpp"
#include "studies/sweep.hpp"
#include "studies/sweep_mpi.hpp"

namespace magmas::cli {

namespace {

struct SweepFlags {
  std::string spec;
  bool json = false;
};

std::string mm(const studies::Estimate& e) {
  char b[64];
  std::snprintf(b, sizeof b, "%.2f [%.2f, %.2f]", 1e3 * e.value, 1e3 * e.ci.lo, 1e3 * e.ci.hi);
  return b;
}

void run(studies::SweepRunOptions o, const SweepFlags& f) {
  o.progress = [](const std::string& m) { progress("sweep", m); };
  std::optional<studies::SweepReport> rep;
  std::optional<studies::SweepSpec> spec;
  if (studies::launched_by_mpi()) {
    rep = studies::run_sweep_mpi(f.spec, o);
    if (!rep) return;  // not rank 0: rank 0 reports
    spec = studies::load_sweep_spec(f.spec);
  } else {
    spec = studies::load_sweep_spec(f.spec);
    rep = studies::run_sweep(*spec, o);
  }
  const auto& s = rep->summary;
  if (f.json) {
    json j = json::parse(studies::sweep_summary_json(*spec, s));
    j["run"] = {{"tasks", rep->tasks},       {"skipped", rep->skipped}, {"ran", rep->ran},
                {"ranks", rep->ranks},       {"wall_time", rep->wall_time},
                {"dropped_torn_records", rep->dropped_torn}, {"files", rep->files}};
    print_json(j);
    return;
  }
  std::printf("Sweep %s (%s): %ld cases, %ld tasks: %ld run now on %d rank%s, %ld already in %s, %.1f s\n",
              spec->hash.c_str(), f.spec.c_str(), spec->cases, rep->tasks, rep->ran, rep->ranks,
              rep->ranks == 1 ? "" : "s", rep->skipped, o.out_dir.c_str(), rep->wall_time);
  if (rep->dropped_torn)
    std::printf("note: dropped a torn last record (a task in flight when the last run was killed); it ran again\n");
  std::printf("\nMedians and p90 with bootstrap 95 %% intervals, over the runs that succeeded (mm):\n");
  std::printf("%-14s %-5s %5s %22s %24s %24s %10s %24s\n", "scenario", "ctrl", "runs", "failure rate (%)",
              "RMS w(L) median", "RMS w(L) p90", "RMS worst", "peak |w(L)| median");
  for (const auto& g : s.groups) {
    char rate[64];
    std::snprintf(rate, sizeof rate, "%.1f [%.1f, %.1f]", 100 * g.failure_rate.value, 100 * g.failure_rate.ci.lo,
                  100 * g.failure_rate.ci.hi);
    const auto& rms = g.metrics.at("rms_tip_deflection");
    std::printf("%-14s %-5s %5ld %22s %24s %24s %10.2f %24s\n", g.scenario.c_str(), g.controller.c_str(), g.runs, rate,
                mm(rms.median).c_str(), mm(rms.p90).c_str(), 1e3 * rms.worst,
                mm(g.metrics.at("peak_tip_deflection").median).c_str());
  }
  std::printf("\nPaired on the same cases (RMS w(L), a - b):\n");
  for (const auto& p : s.pairs) {
    if (p.metric != "rms_tip_deflection" || p.cases == 0) continue;
    std::printf("  %-14s %-5s - %-5s median %s mm, a lower in %.1f %% [%.1f, %.1f] of %ld cases\n", p.scenario.c_str(),
                p.a.c_str(), p.b.c_str(), mm(p.median_difference).c_str(), 100 * p.a_better.value,
                100 * p.a_better.ci.lo, 100 * p.a_better.ci.hi, p.cases);
  }
  if (s.records != s.expected)
    std::printf("\nwarning: %ld of %ld records: the sweep is incomplete; rerun the same command to finish it\n",
                s.records, s.expected);
  std::printf("\n%zu files in %s (summary.md, summary.json, report.html, records.jsonl)\n", rep->files.size(),
              o.out_dir.c_str());
}

}  // namespace

void add_sweep_verb(CLI::App& app) {
  auto o = std::make_shared<studies::SweepRunOptions>();
  auto f = std::make_shared<SweepFlags>();
  CLI::App* cmd = app.add_subcommand(
      "sweep",
      "Robustness campaign: Monte Carlo or grid cases of the closed-loop benchmark (scenarios of bench lqr-vs-mpc) "
      "over uncertain EI, rhoA, damping, robot mass and position, noise, delay and pulses, per a spec file; records "
      "one JSON line per (case, scenario, controller), resumable (rerun the same command), summary with bootstrap "
      "95 % intervals and paired differences. Serial, or under `mpirun -np K magmas sweep ...` / `srun` with "
      "dynamic scheduling");
  cmd->add_option("--spec", f->spec, "Sweep spec (YAML), e.g. experiments/sweeps/robustness.yaml")->required();
  cmd->add_option("--out", o->out_dir,
                  "Output directory: records.jsonl, timings.jsonl, spec.json, summary.json, summary.md, boxplot.png; a "
                  "rerun with the same spec resumes, with another refuses")
      ->capture_default_str();
  cmd->add_flag_callback("--no-figures", [o]() { o->figures = false; }, "Do not draw boxplot.png (no gnuplot needed)");
  cmd->add_flag_callback("--no-report", [o]() { o->report.enabled = false; },
                         "Do not write report.html (nor run the hardest case again with logs for it)");
  cmd->add_flag("--json", f->json, "Print summary.json (and the run's counts) to stdout instead of tables");
  cmd->callback([o, f]() { run(*o, *f); });
}

}  // namespace magmas::cli
