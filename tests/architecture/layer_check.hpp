#pragma once
/// \file layer_check.hpp
/// The include check of docs/architecture.md: every project `#include "..."` in a source or
/// header must point into the same layer or into a layer below it.
///
/// The layer graph is read from the fenced block of docs/architecture.md that starts with
/// "```layers", one line per layer:
///
///     name: dep1 dep2 ... | path/prefix/one path/prefix/two
///
/// (a line starting with '#' is a comment). A file belongs to the layer with the longest path
/// prefix that matches its repo-relative path; a layer may include itself and, transitively,
/// what its listed dependencies may include. Every .hpp/.hxx/.cpp file below one of the
/// `scanned` roots must belong to some layer (a new file cannot slip past the check).
///
/// An include is resolved as the compiler would for this project: first relative to the
/// including file's folder, then as `<root>/include/<path>` or `<root>/<path>` for any file
/// of the tree whose repo path ends in "/<path>" after an `include/` folder or a scanned root.
/// An include that resolves to no file of the tree is reported (a project header that does not
/// exist, or a system header written with quotes).
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace magmas::test {

struct Layer {
  std::string name;
  std::vector<std::string> deps;      ///< as written (direct)
  std::vector<std::string> prefixes;  ///< repo-relative path prefixes of its files
};

/// The parsed graph; throws std::runtime_error naming the line on a malformed block, an
/// unknown dependency, or a cycle.
struct LayerGraph {
  std::vector<Layer> layers;
  std::map<std::string, std::set<std::string>> allowed;  ///< layer -> itself + transitive deps

  static LayerGraph parse(const std::string& markdown);
  /// The layer of a repo-relative path (longest prefix), or "" when none matches.
  std::string layer_of(const std::string& path) const;
};

struct LayerViolation {
  std::string file;     ///< repo-relative path of the including file
  int line = 0;         ///< 1-based line of the #include
  std::string include;  ///< the include as written
  std::string what;     ///< e.g. "core -> model is not an arrow of the graph"
};

/// Checks every file below `scanned` (repo-relative folders) of the tree at `root`.
std::vector<LayerViolation> check_layers(const std::filesystem::path& root, const LayerGraph& graph,
                                         const std::vector<std::string>& scanned);

}  // namespace magmas::test
