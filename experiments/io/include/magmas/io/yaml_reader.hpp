#pragma once
/// \file yaml_reader.hpp
/// A YAML node that knows its key path, for configuration and task files.
///
/// Every accessor checks the type and the range and throws magmas::InputError
/// with the file, the line, the key path (`load.EI`), the value found and what
/// was expected (the places of input_file.hpp). `reject_unknown()` turns any key
/// that was not read into an error with a "did you mean" suggestion. The same
/// reader serves system files (system_file.hpp) and task files (task_file.hpp).
#include <yaml-cpp/yaml.h>

#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace magmas::io {

class Node {
 public:
  /// Parses a file; throws InputError if it cannot be read, is not YAML, or gives a key twice
  /// in one mapping ("FILE:9: key `gravity`: given twice, at lines 3 and 9").
  static Node load_file(const std::string& path);
  /// Parses a string (`source` names it in messages).
  static Node load_string(const std::string& text, const std::string& source = "<string>");

  const std::string& path() const { return path_; }  ///< key path, "" for the root
  bool is_map() const { return node_.IsMap(); }
  bool is_sequence() const { return node_.IsSequence(); }
  bool is_scalar() const { return node_.IsScalar(); }
  bool has(const std::string& key) const;

  /// Child of a map; throws if missing.
  Node operator[](const std::string& key) const;
  /// Child of a map, or nullopt if absent.
  std::optional<Node> optional(const std::string& key) const;
  /// Elements of a sequence; throws if this is not a sequence.
  std::vector<Node> elements() const;

  /// Scalars; a wrong type throws naming the key and the value.
  double as_double() const;
  int as_int() const;
  bool as_bool() const;
  std::string as_string() const;
  /// A scalar or a sequence of scalars, as doubles.
  std::vector<double> as_double_list() const;

  /// Range-checked helpers: "positive", ">= 0", within [lo, hi], etc.
  double positive() const;
  double non_negative() const;
  double in_range(double lo, double hi) const;  ///< closed interval
  int int_in_range(int lo, int hi) const;

  double get_positive(const std::string& key) const { return (*this)[key].positive(); }
  double get_double(const std::string& key) const { return (*this)[key].as_double(); }
  double get_double_or(const std::string& key, double fallback) const;

  /// Throws InputError for the first key of this map not in `known`,
  /// with the closest known key as a suggestion.
  void reject_unknown(const std::vector<std::string>& known) const;

  /// An error at this node: "FILE:LINE: key `PATH`: MESSAGE".
  [[noreturn]] void fail(const std::string& message) const;
  /// "FILE:LINE: key `PATH`" for composing messages.
  std::string where() const;
  std::string value_text() const;  ///< the node as written (for messages)

 private:
  Node(YAML::Node node, std::string path, std::shared_ptr<const std::string> source)
      : node_(std::move(node)), path_(std::move(path)), source_(std::move(source)) {}
  Node child(const YAML::Node& n, const std::string& key) const;
  YAML::Node node_;
  std::string path_;
  std::shared_ptr<const std::string> source_;
};

/// The known key closest to `key` by edit distance, or "" if none is close.
std::string closest_key(const std::string& key, const std::vector<std::string>& known);

}  // namespace magmas::io
