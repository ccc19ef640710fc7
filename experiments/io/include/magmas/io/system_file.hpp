#pragma once
/// \file system_file.hpp
/// Reading and writing a system file: the description of a MAGMaS (magmas::SystemConfig,
/// paper Sec. II, V) and the gains of the paper's controllers
/// (control::ControlGains, Sec. IV; the file's optional `control:` block, absent:
/// the defaults). The schema and every default are documented in README.md
/// ("Configuration", "Control gains").
#include <string>

#include "magmas/io/yaml_reader.hpp"
#include "magmas/control/control_gains.hpp"
#include "magmas/model/system_config.hpp"

namespace magmas::io {

/// What a system file holds: the system (validated) and the controller gains.
struct SystemFile {
  SystemConfig system;
  control::ControlGains gains;
};

/// An aerial robot of `mass` with the system file's default thrust limits (thrust_min 0,
/// thrust_max 3 mass 9.81: thrust-to-weight 3), at position 0 (to be set).
AerialRobotConfig default_robot(double mass);

/// The YAML file `path` parsed (Node::load_file), for the readers of system and task files:
/// a directory is refused as such ("PATH: is a directory, expected WHAT"), not read as an
/// empty document.
Node load_yaml_file(const std::string& path, const std::string& what);
[[noreturn]] void throw_yaml_error(const std::string& source, const YAML::Exception& e);
/// Runs `read()` (a reader of Nodes); a YAML conversion error that escapes it (a list or a map
/// used as a key, which no accessor can name) becomes an InputError naming `source`, the line
/// and the column.
template <typename Read>
auto with_yaml_places(const std::string& source, Read&& read) -> decltype(read()) {
  try {
    return read();
  } catch (const YAML::Exception& e) {
    throw_yaml_error(source, e);
  }
}

/// Reads and validates a system file. Throws magmas::InputError naming the file,
/// line, key path, value and the expectation at the first problem.
SystemFile load_system_file(const std::string& path);
/// The same from YAML text (`source` names it in messages).
SystemFile parse_system_file(const std::string& text, const std::string& source = "<string>");
/// The same from an already parsed node (e.g. a section of a larger file).
SystemFile read_system_file(const Node& root);

/// The system alone, for callers that do not run the paper's controllers:
/// load_system_file(path).system (the `control:` block is still checked).
SystemConfig load_system(const std::string& path);
/// parse_system_file(text, source).system.
SystemConfig parse_system(const std::string& text, const std::string& source = "<string>");

/// The system file `config_path` with, when `load_path` is not empty, the load file
/// `load_path` applied (load_file.hpp, apply_load_file: its length, EI, rhoA and damping
/// ratios replace the config's). The one way the CLI's `--config` / `--load` are read.
SystemFile load_system_file(const std::string& config_path, const std::string& load_path);
/// load_system_file(config_path, load_path).system.
SystemConfig load_system(const std::string& config_path, const std::string& load_path);

/// A system file's text: every key of the schema written explicitly (links' com and inertia,
/// robots' thrust limits, every gain of the `control:` block), every number in its shortest
/// form that reads back exactly, so that parse_system_file(system_file_text(f)) gives f again.
/// Each line of `comment` (may be empty) is written first as a '#' line; `description` (may
/// be empty) as the file's `description:` key.
std::string system_file_text(const SystemFile& file, const std::string& comment = "",
                             const std::string& description = "");
/// Writes system_file_text(...) to `path` atomically (temporary file, then rename).
void write_system_file(const std::string& path, const SystemFile& file, const std::string& comment = "",
                       const std::string& description = "");

}  // namespace magmas::io
