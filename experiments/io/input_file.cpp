#include "magmas/io/input_file.hpp"

#include <fstream>
#include <sstream>

#include "magmas/core/error.hpp"

namespace magmas::io {

std::string read_input_file(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open " + what);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string line_place(const std::string& file, int line) {
  return line > 0 ? file + ":" + std::to_string(line) : file;
}

std::string key_place(const std::string& file, int line, const std::string& key_path) {
  const std::string place = line_place(file, line);
  return key_path.empty() ? place : place + ": key `" + key_path + "`";
}

std::string column_place(const std::string& file, int line, int column, const std::string& name) {
  return line_place(file, line) + ": column " + std::to_string(column) + " ('" + name + "')";
}

void fail_at(const std::string& place, const std::string& message) { throw InputError(place + ": " + message); }

}  // namespace magmas::io
