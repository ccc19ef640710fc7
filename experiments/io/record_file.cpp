#include "magmas/io/record_file.hpp"

#include <charconv>
#include <cmath>
#include <sstream>

#include "magmas/core/atomic_file.hpp"
#include "magmas/core/error.hpp"
#include "magmas/io/input_file.hpp"

namespace magmas::io {

using identification::VibrationRecord;

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    cells.push_back(trim(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return cells;
}

}  // namespace

VibrationRecord parse_vibration_csv(const std::string& text, const std::string& source,
                                    double max_step_jitter) {
  if (!(max_step_jitter > 0.0 && max_step_jitter < 0.5))
    throw InputError("max_step_jitter = " + std::to_string(max_step_jitter) + ", expected in (0, 0.5)");
  VibrationRecord rec;
  rec.source = source;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  std::vector<std::string> header;
  int header_line = 0;
  std::vector<double> values;  // row-major N x (1 + C)
  std::vector<int> data_lines;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const auto cells = split(t);
    if (header.empty()) {
      header = cells;
      header_line = line_no;
      if (header.size() < 2)
        fail_at(line_place(source, line_no), "header '" + t + "' has " + std::to_string(header.size()) +
                                                 " column(s), expected a time column and at least one signal column");
      for (std::size_t c = 0; c < header.size(); ++c)
        if (header[c].empty())
          fail_at(line_place(source, line_no), "column " + std::to_string(c + 1) + " of the header has no name");
      continue;
    }
    if (cells.size() != header.size())
      fail_at(line_place(source, line_no), std::to_string(cells.size()) + " cells, expected " +
                                               std::to_string(header.size()) + " (as in the header on line " +
                                               std::to_string(header_line) + ")");
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const std::string& cell = cells[c];
      double v = 0.0;
      const char* first = cell.data();
      const char* last = cell.data() + cell.size();
      if (!cell.empty() && *first == '+') ++first;
      const auto [ptr, ec] = std::from_chars(first, last, v);
      if (cell.empty() || ec != std::errc() || ptr != last)
        fail_at(column_place(source, line_no, static_cast<int>(c + 1), header[c]), "'" + cell + "' is not a number");
      if (!std::isfinite(v))
        fail_at(column_place(source, line_no, static_cast<int>(c + 1), header[c]),
                "'" + cell + "', expected a finite number");
      values.push_back(v);
    }
    data_lines.push_back(line_no);
  }
  if (header.empty()) fail_at(source, "empty file, expected a header line and data lines");
  const int cols = static_cast<int>(header.size());
  const int n = static_cast<int>(data_lines.size());
  if (n == 0)
    fail_at(source, "only a header (line " + std::to_string(header_line) + "), no data lines");
  if (n < 16)
    fail_at(source, std::to_string(n) + " samples, expected at least 16");
  auto time = [&](int i) { return values[static_cast<std::size_t>(i) * cols]; };
  for (int i = 1; i < n; ++i)
    if (!(time(i) > time(i - 1)))
      fail_at(column_place(source, data_lines[i], 1, header[0]),
              "time " + std::to_string(time(i)) + " s does not increase (previous " + std::to_string(time(i - 1)) +
                  " s on line " + std::to_string(data_lines[i - 1]) + ")");
  const double dt = (time(n - 1) - time(0)) / (n - 1);
  for (int i = 1; i < n; ++i) {
    const double step = time(i) - time(i - 1);
    if (std::abs(step - dt) > max_step_jitter * dt) {
      std::ostringstream msg;
      msg << "time step " << step << " s, expected uniform sampling at " << dt << " s (tolerance "
          << max_step_jitter * 100 << " %)";
      fail_at(column_place(source, data_lines[i], 1, header[0]), msg.str());
    }
  }
  rec.start_time = time(0);
  rec.sample_interval = dt;
  rec.channel_names.assign(header.begin() + 1, header.end());
  rec.signals.resize(n, cols - 1);
  for (int i = 0; i < n; ++i)
    for (int c = 1; c < cols; ++c) rec.signals(i, c - 1) = values[static_cast<std::size_t>(i) * cols + c];
  return rec;
}

VibrationRecord read_vibration_csv(const std::string& path, double max_step_jitter) {
  return parse_vibration_csv(read_input_file(path, "the vibration record (missing or unreadable)"), path,
                             max_step_jitter);
}

void write_vibration_csv(const VibrationRecord& record, const std::string& path, int significant_digits,
                         const std::string& comment) {
  if (significant_digits < 1 || significant_digits > 17)
    throw InputError("write_vibration_csv: significant_digits = " + std::to_string(significant_digits) +
                     ", expected 1..17");
  AtomicFile file(path);
  auto& out = file.stream();
  out.precision(significant_digits);
  if (!comment.empty()) {
    std::istringstream lines(comment);
    std::string line;
    while (std::getline(lines, line)) out << "# " << line << '\n';
  }
  out << "time";
  for (const auto& name : record.channel_names) out << ',' << name;
  out << '\n';
  for (int i = 0; i < record.samples(); ++i) {
    out << record.start_time + i * record.sample_interval;
    for (int c = 0; c < record.channels(); ++c) out << ',' << record.signals(i, c);
    out << '\n';
  }
  file.commit();
}

}  // namespace magmas::io
