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
