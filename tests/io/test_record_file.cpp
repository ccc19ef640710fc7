// CSV reader of vibration records: every bad file gives an InputError naming the file,
// the line and the column (empty file, header only, non-numeric cells, NaN,
// non-uniform or decreasing time stamps).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "magmas/core/error.hpp"
#include "magmas/io/record_file.hpp"

using magmas::InputError;
using magmas::identification::VibrationRecord;
using namespace magmas::io;
using ::testing::HasSubstr;

namespace {

std::string good_csv(int n = 40) {
  std::string s = "# tap test\ntime,tip,strain\n";
  for (int i = 0; i < n; ++i) {
    const double t = 0.002 * i;
    s += std::to_string(t) + "," + std::to_string(std::sin(10 * t)) + "," + std::to_string(std::cos(10 * t)) + "\n";
  }
  return s;
}

std::string error_of(const std::string& text) {
  try {
    parse_vibration_csv(text, "rec.csv");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(VibrationCsv, ReadsChannelsAndSampling) {
  const auto rec = parse_vibration_csv(good_csv(), "rec.csv");
  EXPECT_EQ(rec.samples(), 40);
  EXPECT_EQ(rec.channels(), 2);
  EXPECT_EQ(rec.channel_names[1], "strain");
  EXPECT_NEAR(rec.sample_interval, 0.002, 1e-12);
  EXPECT_NEAR(rec.signals(5, 0), std::sin(10 * 0.01), 1e-6);  // 6 printed digits
  EXPECT_NEAR(rec.signals(5, 1), std::cos(10 * 0.01), 1e-6);
}

TEST(VibrationCsv, WriteReadRoundTrip) {
  VibrationRecord rec;
  rec.source = "x";
  rec.channel_names = {"a"};
  rec.sample_interval = 1e-3;
  rec.start_time = 0.5;
  rec.signals = Eigen::MatrixXd::Random(64, 1);
  const auto path = (std::filesystem::temp_directory_path() / "magmas_ident_roundtrip.csv").string();
  write_vibration_csv(rec, path);
  const auto back = read_vibration_csv(path);
  std::filesystem::remove(path);
  EXPECT_EQ(back.samples(), 64);
  EXPECT_NEAR(back.start_time, 0.5, 1e-12);
  EXPECT_NEAR(back.sample_interval, 1e-3, 1e-12);
  EXPECT_LT((back.signals - rec.signals).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(VibrationCsv, MissingFileNamesThePath) {
  try {
    read_vibration_csv("/nonexistent/dir/rec.csv");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/dir/rec.csv"));
  }
}

TEST(VibrationCsv, EmptyFile) { EXPECT_THAT(error_of(""), HasSubstr("rec.csv: empty file")); }

TEST(VibrationCsv, CommentsOnlyIsEmpty) { EXPECT_THAT(error_of("# nothing\n\n"), HasSubstr("empty file")); }

TEST(VibrationCsv, HeaderOnly) { EXPECT_THAT(error_of("time,tip\n"), HasSubstr("rec.csv: only a header (line 1)")); }

TEST(VibrationCsv, HeaderWithoutSignalColumn) {
  EXPECT_THAT(error_of("time\n0\n"), HasSubstr("rec.csv:1: header 'time' has 1 column(s)"));
}

TEST(VibrationCsv, NonNumericCellNamesLineAndColumn) {
  std::string s = good_csv();
  s.replace(s.find("0.010000,") + 9, 1, "x");  // line 8 (two header lines + row 5), column 2
  EXPECT_THAT(error_of(s), HasSubstr("rec.csv:8: column 2 ('tip')"));
  EXPECT_THAT(error_of(s), HasSubstr("is not a number"));
}

TEST(VibrationCsv, NaNCell) {
  std::string s = good_csv();
  const auto pos = s.find("0.010000,");
  const auto comma2 = s.find(',', pos + 9);
  s.replace(comma2 + 1, s.find('\n', comma2) - comma2 - 1, "nan");
  EXPECT_THAT(error_of(s), HasSubstr("rec.csv:8: column 3 ('strain'): 'nan', expected a finite number"));
}

TEST(VibrationCsv, WrongCellCount) {
  std::string s = good_csv();
  s.insert(s.find("0.010000,"), "1,2\n");
  EXPECT_THAT(error_of(s), HasSubstr("rec.csv:8: 2 cells, expected 3"));
}

TEST(VibrationCsv, DecreasingTime) {
  std::string s = good_csv();
  s.replace(s.find("0.010000,"), 8, "0.001000");
  EXPECT_THAT(error_of(s), HasSubstr("rec.csv:8: column 1 ('time'): time 0.001"));
  EXPECT_THAT(error_of(s), HasSubstr("does not increase"));
}

TEST(VibrationCsv, RepeatedTime) {
  std::string s = good_csv();
  s.replace(s.find("0.010000,"), 8, "0.008000");
  EXPECT_THAT(error_of(s), HasSubstr("does not increase"));
}

TEST(VibrationCsv, NonUniformSampling) {
  std::string s = good_csv();
  s.replace(s.find("0.010000,"), 8, "0.009000");
  EXPECT_THAT(error_of(s), HasSubstr("rec.csv:8: column 1 ('time'): time step 0.001 s, expected uniform sampling"));
}

TEST(VibrationCsv, TooFewSamples) { EXPECT_THAT(error_of(good_csv(5)), HasSubstr("5 samples, expected at least 16")); }

TEST(VibrationCsv, FileErrorsNameThePathLineAndColumn) {
  // Through a real file: the message names the path given by the user, the line in the
  // file (comments and blank lines counted) and the column.
  const auto path = (std::filesystem::temp_directory_path() / "magmas_ident_bad.csv").string();
  auto error_of_file = [&](const std::string& text) -> std::string {
    {
      std::ofstream f(path);
      f << text;
    }
    try {
      read_vibration_csv(path);
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  };
  std::string s = good_csv();
  s.replace(s.find("0.010000,") + 9, 8, "inf");
  EXPECT_THAT(error_of_file(s), HasSubstr(path + ":8: column 2 ('tip'): 'inf', expected a finite number"));
  s = good_csv();
  s.replace(s.find("0.010000,"), 8, "1e400");
  EXPECT_THAT(error_of_file(s), HasSubstr(path + ":8: column 1 ('time')"));
  s = good_csv();
  const auto pos = s.find("0.010000,");
  s.replace(s.find(',', pos + 9) + 1, s.find('\n', pos) - s.find(',', pos + 9) - 1, "-inf");
  EXPECT_THAT(error_of_file(s), HasSubstr(path + ":8: column 3 ('strain'): '-inf', expected a finite number"));
  EXPECT_THAT(error_of_file(""), HasSubstr(path + ": empty file"));
  EXPECT_THAT(error_of_file("# only\ntime,tip\n\n"), HasSubstr(path + ": only a header (line 2)"));
  std::filesystem::remove(path);
}

// ---- Strict numbers and headers (issue: a file without a header, "+-0.001").

TEST(VibrationCsv, FileWithoutHeaderIsRefusedNotReadAsColumnNames) {
  std::string s = "0,1,2\n";
  for (int i = 1; i < 40; ++i) s += std::to_string(0.002 * i) + ",1,2\n";
  EXPECT_THAT(error_of(s), HasSubstr("rec.csv:1: '0,1,2' holds numbers only, expected a header line"));
  RecordReadOptions o;
  EXPECT_THROW(parse_vibration_log(s, "rec.csv", o), InputError);
}

TEST(VibrationCsv, PlusMinusIsNotANumber) {
  std::string s = good_csv();
  s.replace(s.find("0.010000,") + 9, 1, "+-0.001");
  EXPECT_THAT(error_of(s), HasSubstr("rec.csv:8: column 2 ('tip'): '+-0.001"));
  EXPECT_THAT(error_of(s), HasSubstr("is not a number"));
  std::string p = good_csv();
  p.insert(p.find("0.010000,") + 9, "+");  // one '+' is a sign
  EXPECT_EQ(error_of(p), "no error");
}

// ---- Logs as a robot writes them (read_vibration_log).

namespace {

/// A log: ms counter `t_ms` (column 2), a signal 1 + 2 t (s) in 'a b' and 'x[1]', a duplicate
/// name 'x[1]' (3 t), a constant, a 0/1 flag and a counter; rows at the given ms times.
std::string log_csv(const std::vector<int>& ms) {
  std::string s = "# a robot log\nseq, t_ms, a b, x[1], x[1], mode, flag, count\n";
  int k = 0;
  for (int t : ms) {
    const double ts = 1e-3 * t;
    s += std::to_string(k) + ", " + std::to_string(t) + ", " + std::to_string(1.0 + 2.0 * ts) + ", " +
         std::to_string(std::sin(3.0 * ts)) + ", " + std::to_string(3.0 * ts) + ", 7, " + std::to_string((k / 5) % 2) +
         ", " + std::to_string(100 + k) + "\n";
    ++k;
  }
  return s;
}

std::string log_error(const std::string& text, const RecordReadOptions& o) {
  try {
    parse_vibration_log(text, "log.csv", o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(VibrationLog, TimeColumnUnitColumnsByNameAndIndex) {
  std::vector<int> ms;
  for (int t = 0; t < 100; ++t) ms.push_back(1000 + t);
  RecordReadOptions o;
  o.time_column = "t_ms";
  o.time_scale = 1e-3;
  o.columns = {"a b", " 5"};  // a name with a space; the second 'x[1]' by index
  const VibrationLog log = parse_vibration_log(log_csv(ms), "log.csv", o);
  ASSERT_EQ(log.segments.size(), 1u);
  const VibrationRecord& r = log.segments[0];
  EXPECT_EQ(log.time_column, "t_ms");
  EXPECT_NEAR(r.start_time, 1.0, 1e-12);
  EXPECT_NEAR(r.sample_interval, 1e-3, 1e-12);
  ASSERT_EQ(r.channels(), 2);
  EXPECT_EQ(r.channel_names[0], "a b");
  EXPECT_EQ(r.channel_names[1], "x[1] (column 5)");
  EXPECT_NEAR(r.signals(10, 0), 1.0 + 2.0 * 1.010, 1e-6);
  EXPECT_NEAR(r.signals(10, 1), 3.0 * 1.010, 1e-6);
  EXPECT_TRUE(log.notes.empty());
}

TEST(VibrationLog, AmbiguousUnknownAndTimeColumnsAreRefused) {
  std::vector<int> ms;
  for (int t = 0; t < 40; ++t) ms.push_back(t);
  RecordReadOptions o;
  o.time_column = "2";
  o.columns = {"x[1]"};
  EXPECT_THAT(log_error(log_csv(ms), o), HasSubstr("log.csv:2: column 'x[1]': the header has this name in columns 4, 5; choose one by its index"));
  o.columns = {"tau_J[3]"};
  EXPECT_THAT(log_error(log_csv(ms), o), HasSubstr("column 'tau_J[3]': no such column in the header ('seq', 't_ms', 'a b'"));
  o.columns = {"t_ms"};
  EXPECT_THAT(log_error(log_csv(ms), o), HasSubstr("column 't_ms' is the time column"));
  o.columns = {"9"};
  EXPECT_THAT(log_error(log_csv(ms), o), HasSubstr("column '9': column index out of range, expected 1..8"));
  o.columns = {"3", "a b"};
  EXPECT_THAT(log_error(log_csv(ms), o), HasSubstr("is chosen twice"));
  o.columns = {"mode", "flag"};
  EXPECT_THAT(log_error(log_csv(ms), o), HasSubstr("no signal column left"));
}

TEST(VibrationLog, InactiveColumnsAreSkippedWithANote) {
  std::vector<int> ms;
  for (int t = 0; t < 60; ++t) ms.push_back(t);
  RecordReadOptions o;
  o.time_column = "t_ms";
  o.time_scale = 1e-3;
  const VibrationLog log = parse_vibration_log(log_csv(ms), "log.csv", o);
  // seq (a counter), mode (constant), flag (0/1), count (a counter) skipped.
  ASSERT_EQ(log.segments[0].channels(), 3);
  ASSERT_EQ(log.skipped_columns.size(), 4u);
  ASSERT_EQ(log.notes.size(), 1u);
  EXPECT_THAT(log.notes[0], HasSubstr("'mode' constant (7)"));
  EXPECT_THAT(log.notes[0], HasSubstr("'flag' flag-like (integer values 0, 1 only)"));
  EXPECT_THAT(log.notes[0], HasSubstr("'seq' a counter"));
}

TEST(VibrationLog, ShortGapsAreResampledExactlyOnALineAndLongGapsSplit) {
  // 1 ms steps with dropped samples (steps of 2, 3, 5 ms) and one 2 s dropout.
  std::vector<int> ms;
  for (int t = 0; t < 300; ++t)
    if (t != 50 && !(t >= 100 && t < 102) && !(t >= 200 && t < 204)) ms.push_back(t);
  for (int t = 2300; t < 2400; ++t) ms.push_back(t);
  RecordReadOptions o;
  o.time_column = "t_ms";
  o.time_scale = 1e-3;
  o.columns = {"a b", "4"};
  const VibrationLog log = parse_vibration_log(log_csv(ms), "log.csv", o);
  ASSERT_EQ(log.segments.size(), 2u);
  EXPECT_EQ(log.irregular_steps, 3);
  EXPECT_EQ(log.missing_samples, 7);
  EXPECT_NEAR(log.largest_bridged_step, 0.005, 1e-12);
  ASSERT_EQ(log.long_gaps.size(), 1u);
  EXPECT_NEAR(log.long_gaps[0].to_s - log.long_gaps[0].from_s, 2.001, 1e-9);
  const VibrationRecord& a = log.segments[0];
  ASSERT_EQ(a.samples(), 300);  // the uniform grid 0 .. 299 ms
  EXPECT_NEAR(a.sample_interval, 1e-3, 1e-15);
  // Linear interpolation is exact on the line 1 + 2 t (also at the dropped samples).
  for (int k = 0; k < 300; ++k) EXPECT_NEAR(a.signals(k, 0), 1.0 + 2.0 * 1e-3 * k, 2e-6) << k;
  // sin(3 t) across the 5 ms gap: within the linear interpolation bound h^2 / 8 max|f"| = 2.8e-5 x 0.57.
  EXPECT_NEAR(a.signals(202, 1), std::sin(3.0 * 0.202), 1.7e-5);
  EXPECT_EQ(log.segments[1].samples(), 100);
  EXPECT_NEAR(log.segments[1].start_time, 2.3, 1e-12);
  ASSERT_EQ(log.notes.size(), 2u);
  EXPECT_THAT(log.notes[0], HasSubstr("3 irregular time step(s)"));
  EXPECT_THAT(log.notes[0], HasSubstr("the largest 0.005 s"));
  EXPECT_THAT(log.notes[1], HasSubstr("split into 2 segments"));
  // A smaller --max-gap splits at the 5 ms step too.
  o.max_gap = 0.004;
  EXPECT_EQ(parse_vibration_log(log_csv(ms), "log.csv", o).segments.size(), 3u);
}

TEST(VibrationLog, TimeUnits) {
  EXPECT_EQ(parse_time_unit("--time-unit", "ms"), 1e-3);
  EXPECT_EQ(parse_time_unit("--time-unit", "us"), 1e-6);
  EXPECT_EQ(parse_time_unit("--time-unit", "0.5"), 0.5);
  EXPECT_THROW(parse_time_unit("--time-unit", "-1"), InputError);
  EXPECT_THROW(parse_time_unit("--time-unit", "h"), InputError);
  EXPECT_THROW(parse_time_unit("--time-unit", "nan"), InputError);
}
