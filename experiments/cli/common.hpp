#pragma once
/// \file common.hpp
/// Helpers shared by the `magmas` verbs: flag parsing with clear errors,
/// Eigen <-> JSON, human tables, progress on stderr.
#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace magmas::cli {

using json = nlohmann::json;

/// "v1,v2,..." -> numbers; throws InputError naming the flag and the bad item.
std::vector<double> parse_number_list(const std::string& flag, const std::string& text);
Eigen::VectorXd parse_vector(const std::string& flag, const std::string& text, int expected_size);

/// A column vector (compile-time one column) -> list; any other matrix -> list of rows.
template <typename Derived>
json to_json(const Eigen::MatrixBase<Derived>& m) {
  json j = json::array();
  if constexpr (Derived::ColsAtCompileTime == 1) {
    for (Eigen::Index i = 0; i < m.size(); ++i) j.push_back(static_cast<double>(m(i)));
  } else {
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      json row = json::array();
      for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(static_cast<double>(m(r, c)));
      j.push_back(row);
    }
  }
  return j;
}

/// Pretty-print JSON to stdout (with a final newline).
void print_json(const json& j);

/// The default config: experiments/configs/paper.yaml of the source tree, or
/// of the installed share directory.
std::string default_config_path();

/// Progress line on stderr ("magmas paper: [3/6] scenario 2, controller 1").
void progress(const std::string& verb, const std::string& message);

}  // namespace magmas::cli
