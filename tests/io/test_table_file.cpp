// io/table_file.hpp: the numeric CSV tables a report reads back (simulator logs, plan trajectories).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "io/io_test_support.hpp"
#include "magmas/io/table_file.hpp"

namespace {

using magmas::io::parse_numeric_csv;
using magmas::test::input_error_of;

TEST(TableFile, ReadsCommentsHeaderAndRows) {
  const auto t = parse_numeric_csv("# log\n# status: success\nt,q1,w_tip\n0,0.5,-1e-3\n0.01,0.25,nan\n", "log.csv");
  EXPECT_EQ(t.comments.size(), 2u);
  ASSERT_EQ(t.header.size(), 3u);
  EXPECT_EQ(t.column("q1"), 1);
  EXPECT_EQ(t.column("absent"), -1);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_DOUBLE_EQ(t.rows[0][2], -1e-3);
  EXPECT_DOUBLE_EQ(t.rows[1][0], 0.01);
  EXPECT_TRUE(std::isnan(t.rows[1][2]));  // a failed run's last row may hold a NaN
}

TEST(TableFile, NamesTheFileLineAndColumnOfABadCell) {
  const std::string e = input_error_of([] { (void)parse_numeric_csv("t,q1\n0,1\n0.1,x1\n", "log.csv"); }, "bad cell");
  EXPECT_NE(e.find("log.csv:3: column 2 ('q1')"), std::string::npos) << e;
  EXPECT_NE(e.find("'x1'"), std::string::npos) << e;
}

TEST(TableFile, RefusesARowOfTheWrongLengthAndAnEmptyText) {
  const std::string e = input_error_of([] { (void)parse_numeric_csv("t,q1\n0,1,2\n", "log.csv"); }, "long row");
  EXPECT_NE(e.find("log.csv:2"), std::string::npos) << e;
  EXPECT_NE(e.find("3 cells, expected 2"), std::string::npos) << e;
  const std::string empty = input_error_of([] { (void)parse_numeric_csv("# only a comment\n", "e.csv"); }, "empty");
  EXPECT_NE(empty.find("e.csv: no header"), std::string::npos) << empty;
  const std::string missing =
      input_error_of([] { (void)magmas::io::read_numeric_csv("/nonexistent/log.csv"); }, "missing file");
  EXPECT_NE(missing.find("/nonexistent/log.csv"), std::string::npos) << missing;
}

}  // namespace
