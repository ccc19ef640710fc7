#include "magmas/io/table_file.hpp"

#include <cstdlib>
#include <sstream>

#include "magmas/io/input_file.hpp"

namespace magmas::io {

int NumericTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return static_cast<int>(i);
  return -1;
}

NumericTable parse_numeric_csv(const std::string& text, const std::string& source) {
  NumericTable t;
  t.source = source;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!have_header) {
      if (line.empty()) continue;
      if (line[0] == '#') {
        t.comments.push_back(line.substr(1));
        continue;
      }
      std::stringstream ss(line);
      std::string name;
      while (std::getline(ss, name, ',')) t.header.push_back(name);
      have_header = true;
      continue;
    }
    if (line.empty()) continue;
    std::vector<double> row;
    row.reserve(t.header.size());
    std::size_t start = 0;
    while (start <= line.size()) {
      const std::size_t end = std::min(line.find(',', start), line.size());
      const std::string cell = line.substr(start, end - start);
      const int c = static_cast<int>(row.size());
      char* stop = nullptr;
      const double v = std::strtod(cell.c_str(), &stop);
      if (cell.empty() || stop != cell.c_str() + cell.size())
        fail_at(column_place(source, number, c + 1, c < static_cast<int>(t.header.size()) ? t.header[static_cast<std::size_t>(c)] : "?"),
                "'" + cell + "' is not a number");
      row.push_back(v);
      start = end + 1;
    }
    if (row.size() != t.header.size())
      fail_at(line_place(source, number), std::to_string(row.size()) + " cells, expected " +
                                              std::to_string(t.header.size()) + " (one per header column)");
    t.rows.push_back(std::move(row));
  }
  if (!have_header) fail_at(source, "no header line (an empty table)");
  return t;
}

NumericTable read_numeric_csv(const std::string& path) {
  return parse_numeric_csv(read_input_file(path, "table"), path);
}

}  // namespace magmas::io
