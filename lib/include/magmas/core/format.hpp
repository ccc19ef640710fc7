#pragma once
/// \file format.hpp
/// Numbers in error messages and human output: shortest round-trip-ish form
/// with a fixed number of significant digits (default 10), locale independent.
#include <charconv>
#include <string>

namespace magmas {

/// `v` with `significant` significant digits in %g style ("51.3", "1e-12", "nan").
inline std::string format_number(double v, int significant = 10) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, significant);
  return std::string(buf, r.ptr);
}

}  // namespace magmas
