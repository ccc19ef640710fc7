#pragma once
/// \file system_file.hpp
/// Reading a system description (magmas::SystemConfig) from YAML. The schema
/// and every default are documented in README.md ("Configuration").
#include <string>

#include "magmas/core/system_config.hpp"
#include "magmas/io/yaml_reader.hpp"

namespace magmas::io {

/// Reads and validates a system file. Throws magmas::InputError naming the file,
/// line, key path, value and the expectation at the first problem.
SystemConfig load_system(const std::string& path);
/// The same from YAML text (`source` names it in messages).
SystemConfig parse_system(const std::string& text, const std::string& source = "<string>");
/// The same from an already parsed node (e.g. a section of a larger file).
SystemConfig read_system(const Node& root);

}  // namespace magmas::io
