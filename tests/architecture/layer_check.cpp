#include "architecture/layer_check.hpp"

#include <algorithm>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>

namespace magmas::test {
namespace fs = std::filesystem;

namespace {

std::vector<std::string> split_words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

bool is_source(const fs::path& p) {
  const auto ext = p.extension().string();
  return ext == ".hpp" || ext == ".hxx" || ext == ".cpp" || ext == ".h";
}

bool starts_with(const std::string& s, const std::string& prefix) { return s.compare(0, prefix.size(), prefix) == 0; }

bool ends_with_component(const std::string& path, const std::string& tail) {
  return path.size() > tail.size() && path.compare(path.size() - tail.size(), tail.size(), tail) == 0 &&
         path[path.size() - tail.size() - 1] == '/';
}

/// True for a line `  #  include "path"` (spaces allowed around '#'), with the path in `inc`.
/// (Hand-parsed: std::regex trips GCC 12's -Wmaybe-uninitialized in the sanitizer build.)
bool quoted_include(const std::string& line, std::string& inc) {
  std::size_t i = line.find_first_not_of(" \t");
  if (i == std::string::npos || line[i] != '#') return false;
  i = line.find_first_not_of(" \t", i + 1);
  if (i == std::string::npos || line.compare(i, 7, "include") != 0) return false;
  i = line.find_first_not_of(" \t", i + 7);
  if (i == std::string::npos || line[i] != '"') return false;
  const std::size_t end = line.find('"', i + 1);
  if (end == std::string::npos) return false;
  inc = line.substr(i + 1, end - i - 1);
  return true;
}

}  // namespace

LayerGraph LayerGraph::parse(const std::string& markdown) {
  LayerGraph g;
  std::istringstream in(markdown);
  std::string line;
  int number = 0;
  bool inside = false, found = false;
  while (std::getline(in, line)) {
    ++number;
    if (!inside) {
      if (starts_with(line, "```layers")) inside = found = true;
      continue;
    }
    if (starts_with(line, "```")) break;
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    const auto colon = line.find(':'), bar = line.find('|');
    if (colon == std::string::npos || bar == std::string::npos || bar < colon)
      throw std::runtime_error("layers block line " + std::to_string(number) +
                               ": expected 'name: deps | path prefixes', got '" + line + "'");
    Layer layer;
    const auto name = split_words(line.substr(0, colon));
    if (name.size() != 1)
      throw std::runtime_error("layers block line " + std::to_string(number) + ": one layer name before ':'");
    layer.name = name[0];
    layer.deps = split_words(line.substr(colon + 1, bar - colon - 1));
    layer.prefixes = split_words(line.substr(bar + 1));
    if (layer.prefixes.empty())
      throw std::runtime_error("layers block line " + std::to_string(number) + ": layer '" + layer.name +
                               "' names no path prefix");
    g.layers.push_back(layer);
  }
  if (!found) throw std::runtime_error("no ```layers block");
  std::map<std::string, const Layer*> by_name;
  for (const auto& l : g.layers) {
    if (!by_name.emplace(l.name, &l).second) throw std::runtime_error("layer '" + l.name + "' declared twice");
  }
  for (const auto& l : g.layers)
    for (const auto& d : l.deps)
      if (!by_name.count(d)) throw std::runtime_error("layer '" + l.name + "' depends on unknown layer '" + d + "'");
  // Transitive closure by depth-first search; a layer reached again while on the stack is a cycle.
  std::set<std::string> on_stack;
  std::function<const std::set<std::string>&(const Layer&)> closure = [&](const Layer& l) -> const std::set<std::string>& {
    auto it = g.allowed.find(l.name);
    if (it != g.allowed.end()) return it->second;
    if (!on_stack.insert(l.name).second) throw std::runtime_error("the layer graph has a cycle through '" + l.name + "'");
    std::set<std::string> all{l.name};
    for (const auto& d : l.deps) {
      const auto& sub = closure(*by_name.at(d));
      all.insert(sub.begin(), sub.end());
    }
    on_stack.erase(l.name);
    return g.allowed[l.name] = all;
  };
  for (const auto& l : g.layers) closure(l);
  return g;
}

std::string LayerGraph::layer_of(const std::string& path) const {
  std::string best;
  std::size_t best_len = 0;
  for (const auto& l : layers)
    for (const auto& p : l.prefixes)
      if (starts_with(path, p) && p.size() > best_len) {
        best = l.name;
        best_len = p.size();
      }
  return best;
}

std::vector<LayerViolation> check_layers(const fs::path& root, const LayerGraph& graph,
                                         const std::vector<std::string>& scanned) {
  std::vector<std::string> files;  // repo-relative, '/'-separated
  for (const auto& dir : scanned) {
    if (!fs::exists(root / dir)) continue;
    for (const auto& e : fs::recursive_directory_iterator(root / dir))
      if (e.is_regular_file() && is_source(e.path()))
        files.push_back(fs::relative(e.path(), root).generic_string());
  }
  std::sort(files.begin(), files.end());
  const std::set<std::string> known(files.begin(), files.end());

  std::vector<LayerViolation> out;
  for (const auto& file : files) {
    const std::string layer = graph.layer_of(file);
    if (layer.empty()) {
      out.push_back({file, 0, "", "belongs to no layer of docs/architecture.md"});
      continue;
    }
    std::ifstream in(root / file);
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      std::string inc;
      if (!quoted_include(line, inc)) continue;
      // 1. relative to the including file's folder
      std::string target = (fs::path(file).parent_path() / inc).lexically_normal().generic_string();
      if (!known.count(target)) {
        // 2. a file of the tree whose path ends in /<inc>; prefer one below an include/ folder
        std::vector<std::string> hits;
        for (const auto& f : files)
          if (ends_with_component(f, inc)) hits.push_back(f);
        std::vector<std::string> under_include;
        for (const auto& h : hits)
          if (h.size() >= inc.size() + 9 && h.compare(h.size() - inc.size() - 9, 9, "/include/") == 0)
            under_include.push_back(h);
        if (!under_include.empty()) hits = under_include;
        if (hits.empty()) {
          out.push_back({file, number, inc, "resolves to no file of the tree"});
          continue;
        }
        if (hits.size() > 1) {
          out.push_back({file, number, inc, "is ambiguous: " + hits[0] + " or " + hits[1]});
          continue;
        }
        target = hits[0];
      }
      const std::string to = graph.layer_of(target);
      if (to.empty()) {
        out.push_back({file, number, inc, target + " belongs to no layer"});
        continue;
      }
      if (!graph.allowed.at(layer).count(to))
        out.push_back({file, number, inc, layer + " -> " + to + " is not an arrow of the layer graph"});
    }
  }
  return out;
}

}  // namespace magmas::test
