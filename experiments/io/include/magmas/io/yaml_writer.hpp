#pragma once
/// \file yaml_writer.hpp
/// Values of the files the toolkit writes for its own readers (system_file.hpp,
/// load_file.hpp): numbers that read back exactly, flow lists, quoted text, comments.
#include <charconv>
#include <string>
#include <vector>

namespace magmas::io {

/// The shortest text of `v` that reads back as exactly `v` ("51.3", "0.0533", "4", "1e-12").
inline std::string yaml_number(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

/// "[a, b, c]" of yaml_number's.
template <typename Range>
std::string yaml_list(const Range& values) {
  std::string s = "[";
  bool first = true;
  for (const double v : values) {
    s += (first ? "" : ", ") + yaml_number(v);
    first = false;
  }
  return s + "]";
}

/// `text` as a double-quoted YAML scalar (backslash and quote escaped).
inline std::string yaml_quoted(const std::string& text) {
  std::string s = "\"";
  for (const char ch : text) {
    if (ch == '"' || ch == '\\') s += '\\';
    s += ch == '\n' ? ' ' : ch;
  }
  return s + "\"";
}

/// Each line of `text` as a "# " comment line (nothing for empty text).
inline std::string yaml_comment(const std::string& text) {
  if (text.empty()) return "";
  std::string s = "# ";
  for (const char ch : text) s += ch == '\n' ? std::string("\n# ") : std::string(1, ch);
  return s + "\n";
}

}  // namespace magmas::io
