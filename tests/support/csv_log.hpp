#pragma once
/// \file csv_log.hpp
/// Reads a simulator CSV log (magmas/sim/simulator.hpp: leading '#' summary lines, a header
/// line, numeric rows) for tests that check a run against its own log.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace magmas::test {

struct Csv {
  std::vector<std::string> comments;  ///< the leading '#' lines
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  /// Index of column `name`; a test failure (and 0) if there is none.
  int col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  double max(const std::string& name) const {
    double v = -INFINITY;
    for (const auto& r : rows) v = std::max(v, r[static_cast<std::size_t>(col(name))]);
    return v;
  }
  double min(const std::string& name) const {
    double v = INFINITY;
    for (const auto& r : rows) v = std::min(v, r[static_cast<std::size_t>(col(name))]);
    return v;
  }
};

/// The log at `path`; every row must have as many values as the header has names.
inline Csv read_csv(const std::string& path) {
  Csv c;
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  std::string line;
  while (std::getline(in, line) && !line.empty() && line[0] == '#') c.comments.push_back(line);
  if (!line.empty()) {
    std::stringstream ss(line);
    std::string item;
    while (std::getline(ss, item, ',')) c.header.push_back(item);
  }
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ss(line);
    std::string item;
    while (std::getline(ss, item, ',')) row.push_back(std::stod(item));
    EXPECT_EQ(row.size(), c.header.size()) << path << ": row " << c.rows.size();
    c.rows.push_back(row);
  }
  return c;
}

}  // namespace magmas::test
