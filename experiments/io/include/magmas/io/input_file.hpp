#pragma once
/// \file input_file.hpp
/// An input file of the toolkit (system YAML, plan-task YAML, vibration-record CSV): its
/// text, and the one way every reader names a place in it. Every error of every reader is a
/// magmas::InputError whose message is "PLACE: MESSAGE", PLACE being
///   FILE                      the file as a whole (e.g. "empty file"),
///   FILE:LINE                 a line (1-based, comments and blank lines counted),
///   FILE:LINE: key `a.b[2]`   a YAML key path (yaml_reader.hpp),
///   FILE:LINE: column C ('x') a CSV cell (record_file.hpp, C 1-based, 'x' its header),
/// and MESSAGE naming the value found and what was expected. FILE is the path as the user
/// gave it, or the label of an in-memory text.
#include <string>

namespace magmas::io {

/// The whole text of the file `path`; throws InputError "PATH: cannot open WHAT" when it
/// cannot be opened (missing or unreadable).
std::string read_input_file(const std::string& path, const std::string& what);

/// "FILE:LINE", or "FILE" when line <= 0 (unknown).
std::string line_place(const std::string& file, int line);
/// "FILE:LINE: key `PATH`", without the key part for the root (PATH empty).
std::string key_place(const std::string& file, int line, const std::string& key_path);
/// "FILE:LINE: column C ('NAME')".
std::string column_place(const std::string& file, int line, int column, const std::string& name);

/// Throws InputError(place + ": " + message).
[[noreturn]] void fail_at(const std::string& place, const std::string& message);

}  // namespace magmas::io
