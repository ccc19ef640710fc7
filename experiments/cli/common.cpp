#include "cli/common.hpp"

#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "magmas/core/error.hpp"

namespace magmas::cli {

std::vector<double> parse_number_list(const std::string& flag, const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  int index = 0;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    double v = 0.0;
    const auto b = item.find_first_not_of(" \t"), e = item.find_last_not_of(" \t");
    const std::string t = b == std::string::npos ? "" : item.substr(b, e - b + 1);
    try {
      v = std::stod(t, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (t.empty() || used != t.size() || !std::isfinite(v))
      throw InputError(flag + ": item " + std::to_string(index + 1) + " is '" + t +
                       "', expected a finite number (list: v1,v2,...)");
    out.push_back(v);
    ++index;
  }
  if (out.empty()) throw InputError(flag + ": expected a comma-separated list of numbers, found '" + text + "'");
  return out;
}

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
