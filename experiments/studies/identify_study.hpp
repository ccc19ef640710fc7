#pragma once
/// \file identify_study.hpp
/// Identification of the load's EI and rhoA from vibration records or measured natural
/// frequencies (paper Sec. V "vibration excitation and FFT analysis"; docs/paper-corrections.md C8, C10), by
/// magmas::identification (FFTW spectra, Ceres fit against lib's ModalBeam); what
/// `magmas identify` runs.
///
/// Steps: 1. test configurations: each record file (a free-decay record, see
/// identification/vibration_record.hpp) is analysed (spectrum.hpp: exponential window,
/// peaks, sub-bin refinement, damping) for its first `modes` modes; each frequency set
/// "F1,F2,..." is a set of measured frequencies (1-sigma `frequency_sigma`). The i-th
/// tip mass belongs to the i-th configuration, records first (in `data` order), then
/// frequency sets (in `frequencies` order); no tip mass: all bare.
/// 2. the fit of (EI, rhoA), with the beam mass or rhoA as extra information (a record
/// whose spectrum discarded a peak as a harmonic where the fitted model predicts a mode is
/// analysed again with the model's frequencies, and the fit repeated once);
/// 3. the report: one JSON object (identify_json's keys); with out_dir:
/// out_dir/identify.json, out_dir/load.yaml (magmas/io/load_file.hpp: the identified `load:`
/// block, length, EI, rhoA, damping ratios, that `--load` reads back exactly, with the sources
/// and the 1-sigma in its `identification:` block; written atomically and only when the fit
/// converged and separated EI from rhoA, an earlier run's load.yaml removed otherwise) and
/// out_dir/spectrum.png (the records' spectra with the detected peaks).
/// Units: SI (m, kg, N, Hz); tip masses at `tip_position` m from the clamp.
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "magmas/core/error.hpp"
#include "magmas/identification/beam_fit.hpp"
#include "magmas/identification/spectrum.hpp"
#include "magmas/identification/vibration_record.hpp"

namespace magmas::studies {

struct IdentifyOptions {
  /// Records already in memory (from Python, from a simulation), analysed before the files of
  /// `data`; each record's `source` names it in messages. Tip masses: these first.
  std::vector<identification::VibrationRecord> records;
  std::vector<std::string> data;         ///< vibration record files (CSV)
  std::vector<std::string> frequencies;  ///< measured frequency sets "F1,F2,..." (Hz, modes 1, 2, ...)
  std::vector<double> tip_mass;          ///< kg, one per configuration (records first), or none
  double tip_position = 0.0;             ///< m from the clamp; 0: the load's length
  double frequency_sigma = 0.01;         ///< Hz, 1-sigma of the frequency sets' values
  double length = 0.0;                   ///< L, m (required, > 0)
  double beam_mass = 0.0;                ///< measured rhoA L, kg (0: unknown)
  double beam_mass_sigma = 0.0;          ///< kg, 1-sigma of the beam mass (0: the fit's default)
  double rhoA = 0.0;                     ///< known rhoA, kg/m (0: unknown; instead of beam_mass)
  double static_load = 0.0;              ///< N, extra tip load of a static test (0: none)
  double static_deflection = 0.0;        ///< m, tip deflection added by static_load
  double static_sigma = 0.0;             ///< m, its 1-sigma (0: 1 % of the deflection)
  int modes = 2;                         ///< modes to find in each record
  int bootstrap = 30;                    ///< bootstrap replicas behind each record's frequency sigmas
  double min_frequency = 0.0;            ///< Hz, lowest searched (0: 3 bins)
  double max_frequency = 0.0;            ///< Hz, highest searched (0: 0.8 Nyquist)
  std::string out_dir;                   ///< identify.json, load.yaml, spectrum.png; empty: write nothing
  bool figures = true;                   ///< with out_dir: spectrum.png (needs gnuplot)
  std::function<void(const std::string&)> progress;  ///< progress lines (stderr in the CLI)

  /// The checks that need no file: the length, one tip mass per configuration (each >= 0),
  /// the tip position in (0, L], the sigmas, beam mass or rhoA (not both), modes in 1..30,
  /// bootstrap in 0..1000, the static test's load and deflection together. Messages name the
  /// CLI's flags.
  [[nodiscard]] ValidationError validate() const;
};

/// One test configuration: its source, its spectrum (records only), the fit's view of it.
struct IdentifyConfiguration {
  std::string source;
  bool is_record = false;
  double tip_mass = 0.0;
  identification::VibrationRecord record;
  identification::SpectrumResult spectrum;
  identification::FitConfiguration fit;
};

struct IdentifyResult {
  std::vector<IdentifyConfiguration> configurations;
  identification::BeamFitProblem problem;
  identification::BeamFitResult fit;
  double tip_position = 0.0;          ///< m, where the tip masses are
  std::vector<std::string> warnings;  ///< the records' and the fit's checks
  std::string status;                 ///< "failed", "not_identifiable", "warning" or "ok"
  nlohmann::json report;              ///< identify.json content
  std::vector<std::string> files;     ///< everything written
};

/// Runs the identification. Throws InputError on invalid options (validate()), an
/// unreadable record, a record with fewer modes than asked (with the model's hint why), or
/// an unwritable out_dir. A fit that fails is reported (status "failed"), not thrown.
IdentifyResult run_identify(const IdentifyOptions& options);

/// The human report of a result (stdout).
void print_identify_report(const IdentifyResult& r, const IdentifyOptions& options);

/// Writes the example records of experiments/data/ into `dir` (simulated tap tests of the
/// paper's load, see experiments/data/README.md); `progress` gets a line per file.
void write_identify_examples(const std::string& dir, const std::function<void(const std::string&)>& progress);

}  // namespace magmas::studies
