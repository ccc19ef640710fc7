#pragma once
/// \file vibration_record.hpp
/// A vibration record of a load: uniformly sampled signals (tip deflection, strain,
/// acceleration at several points, in any units) against time, as measured in the
/// paper's Sec. V ("vibration excitation and FFT analysis").
///
/// CSV format (read_vibration_csv):
///   - optional comment lines starting with '#', and blank lines, anywhere;
///   - one header line: the column names, the first being the time column (s);
///   - data lines: time, then one value per signal column, comma separated.
/// Every cell must be a finite number; time must increase with a constant step
/// (relative jitter up to `max_step_jitter`, which absorbs the rounding of printed
/// time stamps). Units: time in s; signals in their own units (each channel is
/// normalised by its RMS before channels are combined, see spectrum.hpp).
#include <Eigen/Core>
#include <string>
#include <vector>

namespace magmas::identification {

struct VibrationRecord {
  std::string source;                      ///< file name (or a label), used in messages
  std::vector<std::string> channel_names;  ///< signal column names, size C
  double start_time = 0.0;                 ///< time of the first sample, s
  double sample_interval = 0.0;            ///< dt, s (> 0)
  /// Samples, N x C (row n at time start_time + n dt).
  Eigen::MatrixXd signals;

  int samples() const { return static_cast<int>(signals.rows()); }
  int channels() const { return static_cast<int>(signals.cols()); }
  double duration() const { return sample_interval * samples(); }  ///< N dt, s
};

/// Reads a record from CSV (format above). Throws InputError naming the file, the
/// line and the column for: a missing/empty file, a header without data, a
/// non-numeric, NaN or infinite cell, a wrong number of cells, decreasing or
/// repeated time stamps, non-uniform sampling, fewer than 2 columns or 16 samples.
VibrationRecord read_vibration_csv(const std::string& path, double max_step_jitter = 1e-2);

/// Parses CSV text as read_vibration_csv does; `source` names it in messages.
VibrationRecord parse_vibration_csv(const std::string& text, const std::string& source,
                                    double max_step_jitter = 1e-2);

/// Writes a record as CSV (header "time,<names>"), atomically (magmas::AtomicFile),
/// with `significant_digits` (1..17) significant digits; each line of `comment`
/// (may be empty) is written first as a '#' comment line.
void write_vibration_csv(const VibrationRecord& record, const std::string& path, int significant_digits = 10,
                         const std::string& comment = "");

}  // namespace magmas::identification
