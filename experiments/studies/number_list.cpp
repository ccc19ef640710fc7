#include "studies/number_list.hpp"

#include <cmath>
#include <sstream>

#include "magmas/core/error.hpp"

namespace magmas::studies {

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

}  // namespace magmas::studies
