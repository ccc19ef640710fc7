#include "magmas/io/record_file.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <istream>
#include <set>
#include <sstream>

#include "magmas/core/atomic_file.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/identification/large_buffer.hpp"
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

/// A number cell [b, e) (already trimmed): an optional single '+', then std::from_chars.
bool parse_number(const char* b, const char* e, double& v) {
  if (b != e && *b == '+') {
    ++b;
    if (b != e && (*b == '+' || *b == '-')) return false;  // "+-0.001", "++1"
  }
  if (b == e) return false;
  const auto [ptr, ec] = std::from_chars(b, e, v);
  return ec == std::errc() && ptr == e;
}

bool is_number(const std::string& s) {
  double v = 0.0;
  return parse_number(s.data(), s.data() + s.size(), v);
}

/// The file line of every data line, for messages, stored as the runs of consecutive
/// lines (comment or blank lines start a new run): a few entries, not one per sample.
class DataLines {
 public:
  void push_back(int line) {
    if (runs_.empty() || runs_.back().second + (count_ - runs_.back().first) != line) runs_.emplace_back(count_, line);
    ++count_;
  }
  int operator[](std::size_t i) const {  // the line of data line i (0-based)
    const int k = static_cast<int>(i);
    auto it = std::upper_bound(runs_.begin(), runs_.end(), k, [](int v, const std::pair<int, int>& r) { return v < r.first; });
    --it;
    return it->second + (k - it->first);
  }

 private:
  std::vector<std::pair<int, int>> runs_;  // (first data line index, its file line)
  int count_ = 0;
};

/// The columns of a CSV read by either reader: the header, the time column and the
/// selected signal columns, converted column by column (only those).
struct Table {
  std::vector<std::string> header;
  int header_line = 0;
  int time_col = 0;
  std::vector<int> signal_cols;              // header indices (0-based)
  std::vector<double> time;                  // as in the file (unscaled)
  std::vector<std::vector<double>> signals;  // per selected column
  DataLines data_lines;
};

/// A column by name or 1-based index (`what` names the option in messages).
int resolve_column(const std::vector<std::string>& header, const std::string& spec, const std::string& source,
                   int header_line, const std::string& what) {
  const std::string s = trim(spec);
  const int cols = static_cast<int>(header.size());
  if (!s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    const long idx = s.size() > 9 ? -1 : std::stol(s);
    if (idx < 1 || idx > cols)
      fail_at(line_place(source, header_line), what + " '" + s + "': column index out of range, expected 1.." + std::to_string(cols));
    return static_cast<int>(idx - 1);
  }
  std::vector<int> found;
  for (int c = 0; c < cols; ++c)
    if (header[static_cast<std::size_t>(c)] == s) found.push_back(c);
  if (found.size() == 1) return found[0];
  if (found.empty()) {
    std::string names;
    for (int c = 0; c < cols && c < 12; ++c) names += (c ? ", " : "") + std::string("'") + header[static_cast<std::size_t>(c)] + "'";
    if (cols > 12) names += ", ... (" + std::to_string(cols) + " columns)";
    fail_at(line_place(source, header_line), what + " '" + s + "': no such column in the header (" + names +
                                                 "); give a header name or a 1-based index");
  }
  std::string idx;
  for (int c : found) idx += (idx.empty() ? "" : ", ") + std::to_string(c + 1);
  fail_at(line_place(source, header_line),
          what + " '" + s + "': the header has this name in columns " + idx + "; choose one by its index");
}

/// Reads the header and the selected columns (all when `select_all`) from `in`.
/// `bytes`: the size of the input (0: unknown), for the columns' capacity: from the first data
/// line's length, 1.5 x the rows the rest can hold (reserved, not touched: the pages a long
/// record never fills cost no memory; without it each doubling copies the column).
Table read_table(std::istream& in, const std::string& source, const std::string& time_spec,
                 const std::vector<std::string>& column_specs, std::size_t bytes = 0) {
  Table t;
  std::string line;
  int line_no = 0;
  std::size_t consumed = 0;
  std::vector<int> slot;  // header index -> -2: not read, -1: time, >= 0: signal slot
  while (std::getline(in, line)) {
    ++line_no;
    consumed += line.size() + 1;
    if (t.time.empty() && !t.header.empty() && bytes > consumed) {
      const std::size_t rows = (bytes - consumed) / (line.size() + 1) * 3 / 2 + 16;
      t.time.reserve(rows);
      identification::advise_huge_pages(t.time.data(), rows * sizeof(double));
      for (auto& col : t.signals) {
        col.reserve(rows);
        identification::advise_huge_pages(col.data(), rows * sizeof(double));
      }
    }
    const auto b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos || line[b] == '#') continue;
    if (t.header.empty()) {
      const std::string tl = trim(line);
      t.header = split(tl);
      t.header_line = line_no;
      if (std::all_of(t.header.begin(), t.header.end(), [](const std::string& c) { return is_number(c); }))
        fail_at(line_place(source, line_no), "'" + (tl.size() > 60 ? tl.substr(0, 60) + "..." : tl) +
                                                 "' holds numbers only, expected a header line naming the columns "
                                                 "(e.g. 'time,tip'): add one (without it the first sample would be "
                                                 "taken as column names)");
      if (t.header.size() < 2)
        fail_at(line_place(source, line_no), "header '" + tl + "' has " + std::to_string(t.header.size()) +
                                                 " column(s), expected a time column and at least one signal column");
      for (std::size_t c = 0; c < t.header.size(); ++c)
        if (t.header[c].empty())
          fail_at(line_place(source, line_no), "column " + std::to_string(c + 1) + " of the header has no name");
      t.time_col = time_spec.empty() ? 0 : resolve_column(t.header, time_spec, source, line_no, "time column");
      if (column_specs.empty()) {
        for (int c = 0; c < static_cast<int>(t.header.size()); ++c)
          if (c != t.time_col) t.signal_cols.push_back(c);
      } else {
        for (const auto& spec : column_specs) {
          const int c = resolve_column(t.header, spec, source, line_no, "column");
          if (c == t.time_col)
            fail_at(line_place(source, line_no), "column '" + trim(spec) + "' is the time column ('" +
                                                     t.header[static_cast<std::size_t>(c)] + "'), expected a signal column");
          if (std::find(t.signal_cols.begin(), t.signal_cols.end(), c) != t.signal_cols.end())
            fail_at(line_place(source, line_no), "column '" + trim(spec) + "' (column " + std::to_string(c + 1) +
                                                     ") is chosen twice");
          t.signal_cols.push_back(c);
        }
      }
      slot.assign(t.header.size(), -2);
      slot[static_cast<std::size_t>(t.time_col)] = -1;
      for (std::size_t k = 0; k < t.signal_cols.size(); ++k) slot[static_cast<std::size_t>(t.signal_cols[k])] = static_cast<int>(k);
      t.signals.resize(t.signal_cols.size());
      continue;
    }
    // A data line: walk the cells, convert only the selected ones.
    const int cols = static_cast<int>(t.header.size());
    const char* p = line.data();
    const char* end = line.data() + line.size();
    int c = 0;
    double time_value = 0.0;
    while (true) {
      const char* comma = std::find(p, end, ',');
      if (c < cols && slot[static_cast<std::size_t>(c)] != -2) {
        const char* cb = p;
        const char* ce = comma;
        while (cb < ce && (*cb == ' ' || *cb == '\t' || *cb == '\r')) ++cb;
        while (ce > cb && (ce[-1] == ' ' || ce[-1] == '\t' || ce[-1] == '\r')) --ce;
        double v = 0.0;
        const std::string& name = t.header[static_cast<std::size_t>(c)];
        if (!parse_number(cb, ce, v))
          fail_at(column_place(source, line_no, c + 1, name), "'" + std::string(cb, ce) + "' is not a number");
        if (!std::isfinite(v))
          fail_at(column_place(source, line_no, c + 1, name), "'" + std::string(cb, ce) + "', expected a finite number");
        const int s = slot[static_cast<std::size_t>(c)];
        if (s == -1)
          time_value = v;
        else
          t.signals[static_cast<std::size_t>(s)].push_back(v);
      }
      ++c;
      if (comma == end) break;
      p = comma + 1;
    }
    if (c != cols)
      fail_at(line_place(source, line_no), std::to_string(c) + " cells, expected " + std::to_string(cols) +
                                               " (as in the header on line " + std::to_string(t.header_line) + ")");
    t.time.push_back(time_value);
    t.data_lines.push_back(line_no);
  }
  if (t.header.empty()) fail_at(source, "empty file, expected a header line and data lines");
  if (t.time.empty()) fail_at(source, "only a header (line " + std::to_string(t.header_line) + "), no data lines");
  return t;
}

/// Time must increase (scaled by `scale`, s per unit).
void check_increasing(const Table& t, const std::string& source, double scale) {
  for (std::size_t i = 1; i < t.time.size(); ++i)
    if (!(t.time[i] > t.time[i - 1]))
      fail_at(column_place(source, t.data_lines[i], t.time_col + 1, t.header[static_cast<std::size_t>(t.time_col)]),
              "time " + format_number(t.time[i] * scale, 10) + " s does not increase (previous " +
                  format_number(t.time[i - 1] * scale, 10) + " s on line " + std::to_string(t.data_lines[i - 1]) + ")");
}

std::vector<std::string> signal_names(const Table& t) {
  std::vector<std::string> names;
  for (int c : t.signal_cols) {
    const std::string& n = t.header[static_cast<std::size_t>(c)];
    const bool repeated = std::count(t.header.begin(), t.header.end(), n) > 1;
    names.push_back(repeated ? n + " (column " + std::to_string(c + 1) + ")" : n);
  }
  return names;
}

/// Why a column carries no vibration ("" if it may).
std::string inactive_reason(const std::vector<double>& v) {
  if (v.empty()) return "";
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  if (*lo == *hi) return "constant (" + format_number(*lo, 6) + ")";
  constexpr double kExactInteger = 9007199254740992.0;  // 2^53
  bool integers = true, rising = true, falling = true;
  std::set<double> distinct;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!(std::abs(v[i]) < kExactInteger) || v[i] != std::floor(v[i])) {
      integers = false;
      break;
    }
    if (distinct.size() <= 8) distinct.insert(v[i]);
    if (i > 0) {
      rising = rising && v[i] >= v[i - 1];
      falling = falling && v[i] <= v[i - 1];
    }
  }
  if (!integers) return "";
  if (distinct.size() <= 8) {
    std::string vals;
    for (double d : distinct) vals += (vals.empty() ? "" : ", ") + format_number(d, 6);
    return "flag-like (integer values " + vals + " only)";
  }
  if (rising || falling) return "a counter (monotonic integers)";
  return "";
}

double median_step(const std::vector<double>& t) {
  std::vector<double> steps;
  steps.reserve(t.size() - 1);
  identification::advise_huge_pages(steps.data(), (t.size() - 1) * sizeof(double));
  for (std::size_t i = 1; i < t.size(); ++i) steps.push_back(t[i] - t[i - 1]);
  auto mid = steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2);
  std::nth_element(steps.begin(), mid, steps.end());
  return *mid;
}

VibrationLog read_log(std::istream& in, const std::string& source, const RecordReadOptions& o, std::size_t bytes = 0) {
  if (const std::string bad = o.validate(); !bad.empty()) throw InputError(source + ": " + bad);
  Table t = read_table(in, source, o.time_column, o.columns, bytes);
  const int n = static_cast<int>(t.time.size());
  if (n < 16) fail_at(source, std::to_string(n) + " samples, expected at least 16");
  check_increasing(t, source, o.time_scale);
  VibrationLog log;
  log.rows = n;
  log.time_column = t.header[static_cast<std::size_t>(t.time_col)];
  std::vector<std::string> names = signal_names(t);
  // Inactive columns.
  if (o.skip_inactive) {
    std::vector<int> keep;
    std::string skipped;
    for (std::size_t k = 0; k < t.signals.size(); ++k) {
      const std::string why = inactive_reason(t.signals[k]);
      if (why.empty()) {
        keep.push_back(static_cast<int>(k));
        continue;
      }
      log.skipped_columns.push_back(names[k] + ": " + why);
      skipped += (skipped.empty() ? "" : "; ") + std::string("'") + names[k] + "' " + why;
      std::vector<double>().swap(t.signals[k]);
    }
    if (keep.empty())
      fail_at(source, "no signal column left: every one carries no vibration (" + skipped + "); choose others with --columns");
    if (!skipped.empty())
      log.notes.push_back(source + ": skipped " + std::to_string(log.skipped_columns.size()) + " column(s) without vibration: " + skipped);
    std::vector<std::vector<double>> kept;
    std::vector<std::string> kept_names;
    for (int k : keep) {
      kept.push_back(std::move(t.signals[static_cast<std::size_t>(k)]));
      kept_names.push_back(names[static_cast<std::size_t>(k)]);
    }
    t.signals = std::move(kept);
    names = std::move(kept_names);
  }
  log.columns = names;
  for (double& v : t.time) v *= o.time_scale;
  const double dt = median_step(t.time);
  log.sample_interval = dt;
  const double max_gap = o.max_gap > 0.0 ? o.max_gap : 25.0 * dt;
  // Segments: split at steps longer than max_gap.
  std::vector<std::pair<int, int>> ranges;  // [a, b] inclusive
  int a = 0;
  for (int i = 1; i < n; ++i)
    if (t.time[static_cast<std::size_t>(i)] - t.time[static_cast<std::size_t>(i - 1)] > max_gap) {
      log.long_gaps.push_back({t.time[static_cast<std::size_t>(i - 1)], t.time[static_cast<std::size_t>(i)]});
      ranges.emplace_back(a, i - 1);
      a = i;
    }
  ranges.emplace_back(a, n - 1);
  const int channels = static_cast<int>(t.signals.size());
  std::string dropped;
  for (const auto& [from, to] : ranges) {
    const int count = to - from + 1;
    bool uniform = true;
    for (int i = from + 1; i <= to; ++i) {
      const double step = t.time[static_cast<std::size_t>(i)] - t.time[static_cast<std::size_t>(i - 1)];
      if (std::abs(step - dt) > o.max_step_jitter * dt) {
        uniform = false;
        ++log.irregular_steps;
        if (step > log.largest_bridged_step) {
          log.largest_bridged_step = step;
          log.largest_bridged_step_at = t.time[static_cast<std::size_t>(i)];
        }
      }
    }
    const double t0 = t.time[static_cast<std::size_t>(from)], t1 = t.time[static_cast<std::size_t>(to)];
    const int grid = uniform ? count : static_cast<int>(std::floor((t1 - t0) / dt + 1e-9)) + 1;
    if (grid < 16) {
      dropped += (dropped.empty() ? "" : ", ") + format_number(t0, 8) + " .. " + format_number(t1, 8) + " s (" +
                 std::to_string(count) + " samples)";
      continue;
    }
    VibrationRecord rec;
    rec.source = source;
    rec.channel_names = names;
    rec.start_time = t0;
    rec.signals.resize(grid, channels);
    identification::advise_huge_pages(rec.signals.data(), static_cast<std::size_t>(rec.signals.size()) * sizeof(double));
    if (uniform) {
      rec.sample_interval = (t1 - t0) / (count - 1);
      for (int c = 0; c < channels; ++c)
        for (int i = 0; i < count; ++i) rec.signals(i, c) = t.signals[static_cast<std::size_t>(c)][static_cast<std::size_t>(from + i)];
    } else {
      rec.sample_interval = dt;
      log.missing_samples += std::max(0, grid - count);
      int j = from;  // t[j] <= tk < t[j + 1]
      for (int k = 0; k < grid; ++k) {
        const double tk = t0 + k * dt;
        while (j + 1 < to && t.time[static_cast<std::size_t>(j + 1)] <= tk) ++j;
        const double ta = t.time[static_cast<std::size_t>(j)], tb = t.time[static_cast<std::size_t>(j + 1)];
        const double w = std::clamp((tk - ta) / (tb - ta), 0.0, 1.0);
        for (int c = 0; c < channels; ++c) {
          const auto& v = t.signals[static_cast<std::size_t>(c)];
          rec.signals(k, c) = (1.0 - w) * v[static_cast<std::size_t>(j)] + w * v[static_cast<std::size_t>(j + 1)];
        }
      }
    }
    log.segments.push_back(std::move(rec));
  }
  if (log.irregular_steps > 0)
    log.notes.push_back(source + ": " + std::to_string(log.irregular_steps) + " irregular time step(s) (dropped samples or late stamps; " +
                        "the largest " + format_number(log.largest_bridged_step, 6) + " s, before t = " +
                        format_number(log.largest_bridged_step_at, 8) + " s) bridged by linear resampling onto a uniform " +
                        format_number(dt, 6) + " s grid (" + std::to_string(log.missing_samples) + " sample(s) interpolated)");
  if (!log.long_gaps.empty()) {
    std::string gaps;
    for (const auto& g : log.long_gaps)
      gaps += (gaps.empty() ? "" : ", ") + format_number(g.to_s - g.from_s, 6) + " s (t = " + format_number(g.from_s, 8) + " .. " +
              format_number(g.to_s, 8) + " s)";
    log.notes.push_back(source + ": " + std::to_string(log.long_gaps.size()) + " gap(s) longer than the largest step bridged (" +
                        format_number(max_gap, 6) + " s): " + gaps + "; the record is split into " +
                        std::to_string(log.long_gaps.size() + 1) + " segments, each analysed on its own");
  }
  if (!dropped.empty())
    log.notes.push_back(source + ": segment(s) shorter than 16 samples dropped: " + dropped);
  if (log.segments.empty())
    fail_at(source, "no segment of at least 16 samples between the gaps longer than " + format_number(max_gap, 6) + " s");
  return log;
}

}  // namespace

std::string RecordReadOptions::validate() const {
  if (!(time_scale > 0.0) || !std::isfinite(time_scale))
    return "time scale " + format_number(time_scale, 6) + ", expected a finite number of seconds per unit > 0";
  if (!(max_step_jitter > 0.0 && max_step_jitter < 0.5))
    return "max_step_jitter = " + format_number(max_step_jitter, 6) + ", expected in (0, 0.5)";
  if (!(max_gap >= 0.0) || !std::isfinite(max_gap))
    return "max gap " + format_number(max_gap, 6) + " s, expected >= 0 (0: 25 sample steps)";
  return "";
}

double parse_time_unit(const std::string& flag, const std::string& value) {
  const std::string v = trim(value);
  if (v == "s") return 1.0;
  if (v == "ms") return 1e-3;
  if (v == "us") return 1e-6;
  if (v == "ns") return 1e-9;
  double x = 0.0;
  if (parse_number(v.data(), v.data() + v.size(), x) && x > 0.0 && std::isfinite(x)) return x;
  throw InputError(flag + " '" + value + "': expected s, ms, us, ns or a number of seconds per unit > 0");
}

namespace {

VibrationRecord read_strict(std::istream& in, const std::string& source, double max_step_jitter, std::size_t bytes = 0) {
  if (!(max_step_jitter > 0.0 && max_step_jitter < 0.5))
    throw InputError("max_step_jitter = " + std::to_string(max_step_jitter) + ", expected in (0, 0.5)");
  Table t = read_table(in, source, "", {}, bytes);
  const int n = static_cast<int>(t.time.size());
  if (n < 16) fail_at(source, std::to_string(n) + " samples, expected at least 16");
  check_increasing(t, source, 1.0);
  const double dt = (t.time.back() - t.time.front()) / (n - 1);
  for (int i = 1; i < n; ++i) {
    const double step = t.time[static_cast<std::size_t>(i)] - t.time[static_cast<std::size_t>(i - 1)];
    if (std::abs(step - dt) > max_step_jitter * dt) {
      std::ostringstream msg;
      msg << "time step " << step << " s, expected uniform sampling at " << dt << " s (tolerance "
          << max_step_jitter * 100 << " %; `magmas identify` resamples such logs, see --max-gap)";
      fail_at(column_place(source, t.data_lines[static_cast<std::size_t>(i)], 1, t.header[0]), msg.str());
    }
  }
  VibrationRecord rec;
  rec.source = source;
  rec.start_time = t.time.front();
  rec.sample_interval = dt;
  rec.channel_names = signal_names(t);
  rec.signals.resize(n, static_cast<Eigen::Index>(t.signals.size()));
  identification::advise_huge_pages(rec.signals.data(), static_cast<std::size_t>(rec.signals.size()) * sizeof(double));
  for (std::size_t c = 0; c < t.signals.size(); ++c)
    for (int i = 0; i < n; ++i) rec.signals(i, static_cast<Eigen::Index>(c)) = t.signals[c][static_cast<std::size_t>(i)];
  return rec;
}

}  // namespace

namespace {

/// The size of a file in bytes (0 if unknown).
std::size_t file_bytes(const std::string& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  return ec ? 0 : static_cast<std::size_t>(size);
}

}  // namespace

VibrationRecord parse_vibration_csv(const std::string& text, const std::string& source, double max_step_jitter) {
  std::istringstream in(text);
  return read_strict(in, source, max_step_jitter, text.size());
}

VibrationRecord read_vibration_csv(const std::string& path, double max_step_jitter) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the vibration record (missing or unreadable)");
  return read_strict(in, path, max_step_jitter, file_bytes(path));
}

VibrationLog parse_vibration_log(const std::string& text, const std::string& source, const RecordReadOptions& o) {
  std::istringstream in(text);
  return read_log(in, source, o, text.size());
}

VibrationLog read_vibration_log(const std::string& path, const RecordReadOptions& o) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the vibration record (missing or unreadable)");
  return read_log(in, path, o, file_bytes(path));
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
