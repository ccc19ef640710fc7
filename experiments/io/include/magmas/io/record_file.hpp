#pragma once
/// \file record_file.hpp
/// A vibration record (identification::VibrationRecord) as a CSV file, the format of the
/// tap tests of the paper's Sec. V (experiments/data/*.csv) and of the logs a robot
/// controller writes (experiments/data/robot_log.csv):
///   - optional comment lines starting with '#', and blank lines, anywhere;
///   - one header line: the column names (spaces around the commas are trimmed; names may
///     hold spaces and brackets, `tau_J[3]`, and repeat). A first line made of numbers only
///     is refused: a file without a header would lose its first sample to column names;
///   - data lines: one number per column, comma separated (an optional single '+' sign,
///     then what std::from_chars reads: `+-0.001` is not a number).
/// Every selected cell must be a finite number.
///
/// Two readers:
///  - read_vibration_csv (strict): the first column is the time (s), every other column a
///    signal; time must increase with a constant step (relative jitter up to
///    `max_step_jitter`, which absorbs the rounding of printed time stamps): start_time is
///    the first time stamp and sample_interval dt = (t_last - t_first) / (N - 1);
///  - read_vibration_log (logs as they are, RecordReadOptions): the time column and the
///    signal columns chosen by name or 1-based index, a time unit, constant / flag / counter
///    columns skipped (with a note), and non-uniform time stamps: with the nominal step
///    dt = the median step, a step outside dt (1 +- max_step_jitter) is an irregularity; a
///    run of samples whose steps are all at most `max_gap` is resampled by linear
///    interpolation onto the uniform grid t_0 + k dt (a dropped sample or a late time stamp
///    bridged, with a note giving how many and the largest), and a longer step splits the
///    record into segments (each uniformly sampled, with a note). A segment shorter than 16
///    samples is dropped (noted). Only the chosen columns are converted and stored (the
///    file is streamed line by line, never held whole).
#include <cstddef>
#include <string>
#include <vector>

#include "magmas/identification/vibration_record.hpp"

namespace magmas::io {

/// Reads a record from CSV (the strict format above). Throws InputError naming the file, the line
/// and the column (input_file.hpp) for: a missing/empty file, a header without data, a
/// non-numeric, NaN or infinite cell, a wrong number of cells, decreasing or repeated
/// time stamps, non-uniform sampling, fewer than 2 columns or 16 samples.
identification::VibrationRecord read_vibration_csv(const std::string& path, double max_step_jitter = 1e-2);

/// Parses CSV text as read_vibration_csv does; `source` names it in messages.
identification::VibrationRecord parse_vibration_csv(const std::string& text, const std::string& source,
                                                    double max_step_jitter = 1e-2);

/// How read_vibration_log reads a log.
struct RecordReadOptions {
  /// The time column: a header name or a 1-based index ("1", "3"); empty: the first column.
  std::string time_column;
  /// Seconds per unit of the time column (1: s, 1e-3: a millisecond counter, 1e-6: us), > 0.
  double time_scale = 1.0;
  /// The signal columns: header names or 1-based indices; empty: every column but the time.
  /// A name held by several columns must be given by index (the message lists them).
  std::vector<std::string> columns;
  double max_step_jitter = 1e-2;  ///< relative step jitter that is not an irregularity, in (0, 0.5)
  /// Longest step bridged by resampling, s; longer steps split the record (0: 25 nominal steps).
  double max_gap = 0.0;
  /// Skip columns that carry no vibration (constant, flag-like: integers with at most 8
  /// distinct values, counters: monotonic integers), with a note; an explicitly chosen
  /// column too. Refused (InputError) when no column is left.
  bool skip_inactive = true;
  /// The message naming the field out of range; empty when valid.
  [[nodiscard]] std::string validate() const;
};

/// A log read by read_vibration_log.
struct VibrationLog {
  std::vector<identification::VibrationRecord> segments;  ///< >= 1, in time order, uniformly sampled
  std::vector<std::string> notes;            ///< what the reader did (resampling, split, skipped columns), in words
  std::string time_column;                   ///< the time column's header name
  std::vector<std::string> columns;          ///< the signal columns read (header names, as in the records)
  std::vector<std::string> skipped_columns;  ///< chosen (or all) columns skipped as inactive, with why
  int rows = 0;                              ///< data lines read
  double sample_interval = 0.0;              ///< the nominal step dt (median), s
  int irregular_steps = 0;                   ///< steps outside dt (1 +- jitter) that were bridged
  int missing_samples = 0;                   ///< grid points without a sample of their own (interpolated)
  double largest_bridged_step = 0.0;         ///< s (0: none)
  double largest_bridged_step_at = 0.0;      ///< time of the sample after it, s
  struct Gap {
    double from_s = 0.0, to_s = 0.0;         ///< the last sample before, the first after, s
  };
  std::vector<Gap> long_gaps;                ///< steps longer than max_gap (the splits)
};

/// Reads a log (the format above, options `o`): streamed from the file.
/// Throws InputError naming file:line:column for every defect of the strict reader but
/// non-uniform time, and for an unknown or ambiguous column, a time column chosen as a
/// signal, no signal column left, no segment of >= 16 samples.
VibrationLog read_vibration_log(const std::string& path, const RecordReadOptions& o = {});

/// The same from CSV text; `source` names it in messages.
VibrationLog parse_vibration_log(const std::string& text, const std::string& source, const RecordReadOptions& o = {});

/// "ms" -> 1e-3, "s" -> 1, "us" -> 1e-6, or a positive number (seconds per unit); throws
/// InputError naming `flag` otherwise.
double parse_time_unit(const std::string& flag, const std::string& value);

/// Writes a record as CSV (header "time,<names>"), atomically (magmas::AtomicFile),
/// with `significant_digits` (1..17) significant digits; each line of `comment`
/// (may be empty) is written first as a '#' comment line.
void write_vibration_csv(const identification::VibrationRecord& record, const std::string& path,
                         int significant_digits = 10, const std::string& comment = "");

}  // namespace magmas::io
