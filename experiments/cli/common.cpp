#include "cli/common.hpp"

#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "magmas/core/error.hpp"

namespace magmas::cli {

Eigen::VectorXd parse_vector(const std::string& flag, const std::string& text, int expected_size) {
  const auto v = parse_number_list(flag, text);
  if (static_cast<int>(v.size()) != expected_size)
    throw InputError(flag + ": expected " + std::to_string(expected_size) + " values, found " +
                     std::to_string(v.size()) + " ('" + text + "')");
  return Eigen::Map<const Eigen::VectorXd>(v.data(), expected_size);
}

void print_json(const json& j) { std::cout << j.dump(2) << "\n"; }

std::string default_config_path() {
  namespace fs = std::filesystem;
  const fs::path src = fs::path(MAGMAS_SOURCE_DIR) / "experiments" / "configs" / "paper.yaml";
  if (fs::exists(src)) return src.string();
  return "experiments/configs/paper.yaml";
}

void progress(const std::string& verb, const std::string& message) {
  std::cerr << "magmas " << verb << ": " << message << std::endl;
}

}  // namespace magmas::cli
