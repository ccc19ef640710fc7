// `magmas identify`: EI and rhoA of the load from vibration records or measured
// natural frequencies (studies/identify_study.hpp). Flags -> studies::IdentifyOptions;
// output: the report on stdout (human, or one JSON object with --json); exit code 2 on bad
// input, 1 when the fit fails (after the report). The hidden --make-example DIR writes the
// example records of experiments/data/ (simulated tap tests of a known beam, see
// experiments/data/README.md).
#include <cstdio>
#include <memory>
#include <string>

#include "cli/common.hpp"
#include "cli/verbs.hpp"
#include "magmas/core/error.hpp"
#include "studies/identify_study.hpp"
#include "studies/output_folder.hpp"

namespace magmas::cli {

namespace {

void run_identify(studies::IdentifyOptions o, bool json, const std::string& make_example) {
  if (!make_example.empty()) {
    studies::write_identify_examples(make_example, [](const std::string& m) { progress("identify", m); });
    return;
  }
  require_valid(o.validate());
  o.progress = [](const std::string& m) { progress("identify", m); };
  studies::OutputFolder folder(o.out_dir, "identify");  // all or nothing (studies/output_folder.hpp)
  o.out_dir = folder.staging();
  studies::IdentifyResult r = studies::run_identify(o);
  studies::publish_report(folder, r, o.out_dir);
  if (json)
    print_json(r.report);
  else
    studies::print_identify_report(r, o);
  // A failed fit has no estimate: exit 1 (main's std::exception path) after the report.
  if (!r.fit.converged) throw NumericalError("identify: the fit failed: " + r.fit.explanation);
}

}  // namespace

void add_identify_verb(CLI::App& app) {
  auto o = std::make_shared<studies::IdentifyOptions>();
  auto json_flag = std::make_shared<bool>(false);
  auto make_example = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "identify",
      "EI and rhoA of the load from free-decay vibration records (FFT) or measured natural frequencies");
  cmd->add_option("--data", o->data, "Vibration record FILE.csv: time column, then signal columns (repeatable)");
  cmd->add_option("--frequencies", o->frequencies,
                  "Measured natural frequencies F1,F2,... in Hz, modes 1, 2, ... (repeatable)");
  cmd->add_option("--tip-mass", o->tip_mass,
                  "Known tip mass, kg, one per configuration: records first (--data order), then --frequencies "
                  "(default: all bare)")
      ->check(non_negative_number("kg"));
  cmd->add_option("--tip-position", o->tip_position, "Position of the tip masses, m from the clamp (default: --length)")
      ->check(positive_number("m"));
  cmd->add_option("--length", o->length, "Load length L, m (required)")
      ->check(positive_number("m"));
  cmd->add_option("--beam-mass", o->beam_mass, "Measured mass of the beam rhoA L, kg (separates EI from rhoA)")
      ->check(positive_number("kg"));
  cmd->add_option("--beam-mass-sigma", o->beam_mass_sigma, "1-sigma of --beam-mass (or of rhoA L), kg (default 0.1 %)")
      ->check(positive_number("kg"));
  cmd->add_option("--rhoA", o->rhoA, "Known linear density, kg/m (instead of --beam-mass)")
      ->check(positive_number("kg/m"));
  cmd->add_option("--static-load", o->static_load, "Known extra tip load P for a static test, N (with --static-deflection)")
      ->check(finite_number("N"));
  cmd->add_option("--static-deflection", o->static_deflection,
                  "Tip deflection added by --static-load, m: P L^3 / (3 EI) fixes EI")
      ->check(finite_number("m"));
  cmd->add_option("--static-sigma", o->static_sigma, "1-sigma of --static-deflection, m (default 1 %)")
      ->check(positive_number("m"));
  cmd->add_option("--frequency-sigma", o->frequency_sigma, "1-sigma of --frequencies values, Hz")
      ->capture_default_str()
      ->check(positive_number("Hz"));
  cmd->add_option("--modes", o->modes, "Modes to find in each record")
      ->capture_default_str()
      ->check(whole_number(1, 30));
  cmd->add_option("--bootstrap", o->bootstrap,
                  "Bootstrap replicas behind each record's frequency sigmas (0: the local fit's, too small)")
      ->capture_default_str()
      ->check(whole_number(0, 100000));
  cmd->add_option("--time-fit", o->time_fit,
                  "Refine each free decay's frequencies by a time-domain fit of damped sinusoids: auto (free "
                  "decays under 10 s), on, off")
      ->capture_default_str();
  cmd->add_option("--min-frequency", o->min_frequency, "Lowest frequency searched in records, Hz (default: 3 bins)")
      ->check(positive_number("Hz"));
  cmd->add_option("--max-frequency", o->max_frequency, "Highest frequency searched, Hz (default: 0.8 Nyquist)")
      ->check(positive_number("Hz"));
  cmd->add_option("--time-column", o->time_column,
                  "Time column of the --data files: header name or 1-based index (default: the first column)");
  cmd->add_option("--time-unit", o->time_unit, "Unit of the time column: s, ms, us, ns or seconds per unit")
      ->capture_default_str();
  auto* columns = cmd->add_option("--columns", o->columns,
                  "Signal columns of the --data files, A,B,...: header names or 1-based indices (default: all but "
                  "the time; constant and flag-like columns are skipped)");
  cmd->add_option("--max-gap", o->max_gap,
                  "Longest time step bridged by resampling, s; a longer one splits the record (default: 25 sample steps)")
      ->check(positive_number("s"));
  cmd->add_option("--out", o->out_dir,
                  "Write DIR/identify.json, DIR/spectrum.png and, when EI and rhoA are identified, DIR/load.yaml "
                  "(a load: block; --load DIR/load.yaml on any verb with --config uses it)");
  cmd->add_flag_callback("--no-figures", [o]() { o->figures = false; }, "With --out: no spectrum.png (no gnuplot needed)");
  cmd->add_flag("--json", *json_flag, "Print one JSON object instead of the report");
  cmd->add_option("--make-example", *make_example, "Write the example records of experiments/data/ into DIR")
      ->group("");  // hidden: documented in experiments/data/README.md
  cmd->callback([o, json_flag, make_example, columns]() {
    if (columns->count() > 0 && o->columns.find_first_not_of(" \t") == std::string::npos)
      throw InputError(std::string("--columns '") + o->columns +
                       "': empty list, expected header names or 1-based indices A,B,... (omit --columns for all)");
    run_identify(*o, *json_flag, *make_example);
  });
}

}  // namespace magmas::cli
