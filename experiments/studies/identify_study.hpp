#pragma once
/// \file identify_study.hpp
/// Identification of the load's EI and rhoA from vibration records or measured natural
/// frequencies (paper Sec. V "vibration excitation and FFT analysis"; docs/paper-corrections.md C8, C10), by
/// magmas::identification (FFTW spectra, Ceres fit against lib's ModalBeam); what
/// `magmas identify` runs.
///
/// Steps: 1. test configurations: each record file is read as a log
/// (magmas/io/record_file.hpp, read_vibration_log: time column and unit, chosen columns,
/// inactive columns skipped with a note, short time gaps bridged by resampling with a
/// warning, long ones splitting it into segments, with a warning); in each segment the taps
/// are found (spectrum.hpp, free_decay_windows, with the lowest mode of a first analysis of
/// the whole segment) and each free decay is one configuration (same tip mass), analysed
/// (spectrum.hpp: exponential window, peaks, sub-bin refinement, damping) for its first
/// `modes` modes; a window that cannot be analysed is skipped with a warning (the input's
/// first error is thrown when none can); each frequency set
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
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "magmas/core/error.hpp"
#include "magmas/identification/beam_fit.hpp"
#include "magmas/identification/decay_fit.hpp"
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
  /// Refine each free decay's peaks by the time-domain fit of damped sinusoids (decay_fit.hpp):
  /// "auto" on free decays shorter than kTimeFitAutoBelowS, "on" on all, "off" on none; a fit
  /// that is not accepted keeps the spectrum's values (said per record in identify.json).
  std::string time_fit = "auto";
  double min_frequency = 0.0;            ///< Hz, lowest searched (0: 3 bins)
  double max_frequency = 0.0;            ///< Hz, highest searched (0: 0.8 Nyquist)
  // How record files are read (magmas/io/record_file.hpp, read_vibration_log):
  std::string time_column;               ///< header name or 1-based index (empty: the first column)
  std::string time_unit = "s";           ///< s, ms, us, ns or seconds per unit
  std::string columns;                   ///< "a,b,...": signal columns, names or 1-based indices (empty: all)
  double max_gap = 0.0;                  ///< s, longest time step bridged by resampling (0: 25 steps)
  std::string out_dir;                   ///< identify.json, load.yaml, spectrum.png; empty: write nothing
  bool figures = true;                   ///< with out_dir: spectrum.png (needs gnuplot)
  std::function<void(const std::string&)> progress;  ///< progress lines (stderr in the CLI)

  /// The checks that need no file: the length, one tip mass per configuration (each >= 0),
  /// the tip position in (0, L], the sigmas, beam mass or rhoA (not both), modes in 1..30,
  /// bootstrap in 0..1000, the static test's load and deflection together. Messages name the
  /// CLI's flags.
  [[nodiscard]] ValidationError validate() const;
};

/// With time_fit "auto", free decays shorter than this (s) get the time-domain fit. Why: there it
/// helps most (the spectrum's resolution is 1 / T; 2.5x smaller error at 4 s in the tests), and on
/// the shipped 25 s records its smaller (white-noise) sigma put EI and rhoA 1.6 and 2.0 sigma off
/// (one draw; README, Identify): the spectrum's bootstrap sigma is kept where it is already small.
inline constexpr double kTimeFitAutoBelowS = 10.0;

/// At most this many signal columns per record (after the inactive ones are skipped;
/// spectrum.hpp, kMaxSpectrumChannels); more are refused before any work, naming the count,
/// the estimate (spectrum_cost) and --columns.
inline constexpr int kMaxRecordChannels = identification::kMaxSpectrumChannels;

/// One free decay of a record input (a segment's window, see free_decay_windows).
struct IdentifyWindow {
  int segment = 0;                        ///< the input's segment (split at long time gaps)
  identification::FreeDecayWindow window;
  int configuration = -1;                 ///< its configuration (IdentifyResult::configurations), -1: none
  std::string note;                       ///< why it was not analysed (empty when it was)
};

/// A record input (a --data file or an in-memory record) as read: what the reader and the
/// free-decay detection did with it.
struct IdentifyInput {
  std::string source;
  double tip_mass = 0.0;
  std::string time_column;                    ///< files only
  double time_scale = 1.0;                    ///< s per unit of the time column
  std::vector<std::string> columns;           ///< the signal columns analysed
  std::vector<std::string> skipped_columns;   ///< "name: why"
  int rows = 0;                               ///< samples (lines) read
  double sample_interval = 0.0;               ///< s
  int irregular_steps = 0, missing_samples = 0;
  double largest_bridged_step = 0.0;          ///< s
  std::vector<std::pair<double, double>> segments;  ///< [from, to] s, split at the long gaps
  std::vector<double> excitation_times_s;     ///< the taps found (record time, s)
  std::vector<IdentifyWindow> windows;
  std::vector<std::string> notes;             ///< what was done, in words (not warnings)
  /// The first signal column over time, decimated for the figure: rows (t, min, max) of
  /// the column, mean removed, divided by its largest magnitude (per segment).
  Eigen::MatrixXd trace;
};

/// One test configuration (a free decay of a record, or a frequency set): its source, its
/// spectrum (records only), the fit's view of it.
struct IdentifyConfiguration {
  std::string source;
  bool is_record = false;
  int input = -1;                         ///< records: index into IdentifyResult::inputs
  double tip_mass = 0.0;
  identification::VibrationRecord record;
  identification::SpectrumResult spectrum;  ///< its peaks: the time fit's values where accepted
  std::vector<identification::ModalPeak> spectrum_peaks;  ///< the spectrum's own peaks (before the time fit)
  bool time_fit_run = false;                    ///< the time fit was tried (time_fit on)
  identification::DecayFitResult time_fit;      ///< its result
  identification::FitConfiguration fit;
};

struct IdentifyResult {
  std::vector<IdentifyInput> inputs;      ///< the record inputs, in order
  std::vector<IdentifyConfiguration> configurations;
  identification::BeamFitProblem problem;
  identification::BeamFitResult fit;
  double tip_position = 0.0;          ///< m, where the tip masses are
  std::vector<std::string> warnings;  ///< the records' and the fit's checks
  std::vector<std::string> notes;     ///< what the reading did (columns skipped, windows), not warnings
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

/// The example robot log (experiments/data/robot_log.csv, see experiments/data/README.md):
/// the simulated strip and the taps.
struct RobotLogExample {
  BeamProperties beam;           ///< L = 0.52 m steel strip 20 x 1 mm
  std::vector<double> damping{0.01, 0.015, 0.02};  ///< modes 1..3
  std::vector<double> taps_s{1.5, 5.5, 21.6};      ///< tap times, s from the counter's start
  std::vector<double> tap_moment{0.25, 0.18, 0.3}; ///< peak clamp moment of each tap, N m
  std::uint64_t seed = 21;
};
RobotLogExample robot_log_example();

/// Writes the example robot log to `path` (atomically): a 1234567-based millisecond counter
/// `time_ms` with 29 runs of 1-4 dropped samples and an 11.6 s dropout, 40 columns (q, dq,
/// tau_J, tau_ext of a 7-joint arm, a flange wrench, a constant mode, a status flag, a sequence
/// counter, a temperature, a repeated `tau_J[3]`; headers with spaces after the commas), three
/// taps, sensor noise (fixed seed). With `clean_path`: also the first free decay cleaned by
/// hand (uniform 1 kHz from the first tap to the second, no dropped sample, time in s, the
/// three torques that carry the vibration), the reference of the tests.
void write_robot_log_example(const std::string& path, const std::string& clean_path = "");

/// Writes the example records of experiments/data/ into `dir` (simulated tap tests of the
/// paper's load, see experiments/data/README.md); `progress` gets a line per file.
void write_identify_examples(const std::string& dir, const std::function<void(const std::string&)>& progress);

}  // namespace magmas::studies
