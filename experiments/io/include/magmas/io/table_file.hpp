#pragma once
/// \file table_file.hpp
/// A numeric CSV table the toolkit itself writes and reads back for a report
/// (studies/report.hpp): the simulator's CSV log (magmas/sim/simulator.hpp: leading '#'
/// summary lines, a header line, numeric rows) and `magmas plan`'s trajectory.csv (a header
/// line, numeric rows). Format: optional leading comment lines starting with '#', one header
/// line of comma-separated column names, then rows of as many comma-separated numbers.
#include <string>
#include <vector>

namespace magmas::io {

struct NumericTable {
  std::string source;                   ///< the path as given (names it in messages)
  std::vector<std::string> comments;    ///< the leading '#' lines, without the '#'
  std::vector<std::string> header;      ///< column names
  std::vector<std::vector<double>> rows;  ///< each of header.size() values
  /// Index of column `name`, -1 if there is none.
  [[nodiscard]] int column(const std::string& name) const;
};

/// Reads a table (format above). Throws InputError naming the file, the line and the
/// column (input_file.hpp) for: a missing file, no header, a cell that is not a number
/// (NaN and infinities are accepted: a failed run's log may end on one), a row with a wrong
/// number of cells.
NumericTable read_numeric_csv(const std::string& path);

/// Parses CSV text as read_numeric_csv does; `source` names it in messages.
NumericTable parse_numeric_csv(const std::string& text, const std::string& source);

}  // namespace magmas::io
