#pragma once
// Internal to magmas_identification: numbers in error messages, 6 significant digits.
#include "magmas/core/format.hpp"
#include <sstream>
#include <string>

namespace magmas::identification::detail {

inline std::string num(double v) { return magmas::format_number(v, 6); }

}  // namespace magmas::identification::detail
