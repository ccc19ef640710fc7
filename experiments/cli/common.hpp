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

json to_json(const Eigen::Ref<const Eigen::VectorXd>& v);
json to_json(const Eigen::Ref<const Eigen::MatrixXd>& m);  ///< list of rows

/// Pretty-print JSON to stdout (with a final newline).
void print_json(const json& j);

/// The default config: experiments/configs/paper.yaml of the source tree, or
/// of the installed share directory.
std::string default_config_path();

/// Progress line on stderr ("magmas paper: [3/6] scenario 2, controller 1").
void progress(const std::string& verb, const std::string& message);

}  // namespace magmas::cli
