#pragma once
/// \file record_file.hpp
/// A vibration record (identification::VibrationRecord) as a CSV file, the format of the
/// tap tests of the paper's Sec. V (experiments/data/*.csv):
///   - optional comment lines starting with '#', and blank lines, anywhere;
///   - one header line: the column names, the first being the time column (s);
///   - data lines: time, then one value per signal column, comma separated.
/// Every cell must be a finite number; time must increase with a constant step
/// (relative jitter up to `max_step_jitter`, which absorbs the rounding of printed
/// time stamps): the record's start_time is the first time stamp and its
/// sample_interval dt = (t_last - t_first) / (N - 1).
#include <string>

#include "magmas/identification/vibration_record.hpp"

namespace magmas::io {

/// Reads a record from CSV (format above). Throws InputError naming the file, the line
/// and the column (input_file.hpp) for: a missing/empty file, a header without data, a
/// non-numeric, NaN or infinite cell, a wrong number of cells, decreasing or repeated
/// time stamps, non-uniform sampling, fewer than 2 columns or 16 samples.
identification::VibrationRecord read_vibration_csv(const std::string& path, double max_step_jitter = 1e-2);

/// Parses CSV text as read_vibration_csv does; `source` names it in messages.
identification::VibrationRecord parse_vibration_csv(const std::string& text, const std::string& source,
                                                    double max_step_jitter = 1e-2);

/// Writes a record as CSV (header "time,<names>"), atomically (magmas::AtomicFile),
/// with `significant_digits` (1..17) significant digits; each line of `comment`
/// (may be empty) is written first as a '#' comment line.
void write_vibration_csv(const identification::VibrationRecord& record, const std::string& path,
                         int significant_digits = 10, const std::string& comment = "");

}  // namespace magmas::io
