#include "magmas/io/yaml_reader.hpp"

#include <yaml-cpp/eventhandler.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "magmas/core/error.hpp"
#include "magmas/io/input_file.hpp"

namespace magmas::io {

namespace {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string join_path(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

/// Refuses a key given twice in one mapping (yaml-cpp keeps both and node[key] returns the
/// first, so the second would be silently ignored). It works on the parser's events, where an
/// alias is one event, not its expansion: linear in the text, whatever the anchors.
class DuplicateKeyCheck : public YAML::EventHandler {
 public:
  explicit DuplicateKeyCheck(const std::string& source) : source_(source) {}

  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { node(mark, true, "~"); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override { node(mark, false, ""); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t, const std::string& value) override {
    node(mark, true, value);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    frames_.push_back({false, node(mark, false, ""), {}, ""});
  }
  void OnSequenceEnd() override { frames_.pop_back(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    frames_.push_back({true, node(mark, false, ""), {}, ""});
  }
  void OnMapEnd() override { frames_.pop_back(); }

 private:
  struct Frame {
    bool map;
    std::string path;
    std::map<std::string, int> key_lines;  // a map's scalar keys -> line (1-based)
    std::string key;                       // a map: the key whose value comes next
    bool expect_key = true;
    std::size_t index = 0;  // a sequence: the next element's index
  };

  /// A node begins at `mark` (a scalar with `text` when `scalar`); returns its key path.
  std::string node(const YAML::Mark& mark, bool scalar, const std::string& text) {
    if (frames_.empty()) return "";
    Frame& f = frames_.back();
    if (!f.map) return f.path + "[" + std::to_string(f.index++) + "]";
    if (!f.expect_key) {
      f.expect_key = true;
      return join_path(f.path, f.key);
    }
    f.expect_key = false;
    f.key = scalar ? text : "?";
    if (scalar) {
      const int line = mark.line + 1;
      const auto [it, fresh] = f.key_lines.emplace(text, line);
      if (!fresh)
        fail_at(key_place(source_, line, join_path(f.path, text)),
                "given twice, at lines " + std::to_string(it->second) + " and " + std::to_string(line) +
                    " (a mapping takes each key once: remove one)");
    }
    return "";
  }

  const std::string& source_;
  std::vector<Frame> frames_;
};

}  // namespace

std::string closest_key(const std::string& key, const std::vector<std::string>& known) {
  std::string best;
  std::size_t best_d = std::string::npos;
  for (const auto& k : known) {
    std::string lk = k, lkey = key;
    std::transform(lk.begin(), lk.end(), lk.begin(), ::tolower);
    std::transform(lkey.begin(), lkey.end(), lkey.begin(), ::tolower);
    const std::size_t d = edit_distance(lkey, lk);
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  // Close enough to be a typo: at most a third of the longer word.
  if (best.empty() || best_d > std::max<std::size_t>(2, std::max(best.size(), key.size()) / 3)) return "";
  return best;
}

Node Node::load_file(const std::string& path) {
  return load_string(read_input_file(path, "the file for reading"), path);
}

Node Node::load_string(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(source + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  {
    std::istringstream in(text);
    YAML::Parser parser(in);
    DuplicateKeyCheck check(source);
    try {
      parser.HandleNextDocument(check);
    } catch (const YAML::Exception& e) {
      throw InputError(source + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
    }
  }
  if (!root.IsMap())
    throw InputError(source + ": expected a YAML mapping of keys at the top level, found " +
                     (root.IsNull() ? std::string("an empty document") : std::string("something else")));
  return Node(root, "", std::make_shared<const std::string>(source));
}

std::string Node::where() const {
  const auto mark = node_.Mark();
  return key_place(*source_, mark.is_null() ? 0 : mark.line + 1, path_);
}

std::string Node::value_text() const {
  if (!node_.IsDefined() || node_.IsNull()) return "(empty)";
  if (node_.IsScalar()) return "'" + node_.Scalar() + "'";
  YAML::Emitter out;
  out << YAML::Flow << node_;
  return out.c_str();
}

void Node::fail(const std::string& message) const { fail_at(where(), message); }

bool Node::has(const std::string& key) const { return node_.IsMap() && node_[key].IsDefined(); }

Node Node::child(const YAML::Node& n, const std::string& key) const {
  return Node(n, join_path(path_, key), source_);
}

Node Node::operator[](const std::string& key) const {
  if (!node_.IsMap()) fail("expected a mapping of keys, found " + value_text());
  const YAML::Node c = node_[key];
  if (!c.IsDefined()) fail("missing required key `" + key + "`");
  return child(c, key);
}

std::optional<Node> Node::optional(const std::string& key) const {
  if (!node_.IsMap()) fail("expected a mapping of keys, found " + value_text());
  const YAML::Node c = node_[key];
  if (!c.IsDefined() || c.IsNull()) return std::nullopt;
  return child(c, key);
}

std::vector<Node> Node::elements() const {
  if (!node_.IsSequence()) fail("expected a list, found " + value_text());
  std::vector<Node> out;
  for (std::size_t i = 0; i < node_.size(); ++i)
    out.push_back(Node(node_[i], path_ + "[" + std::to_string(i) + "]", source_));
  return out;
}

double Node::as_double() const {
  if (!node_.IsScalar()) fail("expected a number, found " + value_text());
  const std::string& s = node_.Scalar();
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != s.size()) fail("expected a number, found " + value_text());
  if (!std::isfinite(v)) fail("expected a finite number, found " + value_text());
  return v;
}

int Node::as_int() const {
  const double v = as_double();
  if (v != std::floor(v) || std::abs(v) > 1e9) fail("expected a whole number, found " + value_text());
  return static_cast<int>(v);
}

bool Node::as_bool() const {
  if (!node_.IsScalar()) fail("expected true or false, found " + value_text());
  const std::string& s = node_.Scalar();
  if (s == "true" || s == "yes" || s == "on") return true;
  if (s == "false" || s == "no" || s == "off") return false;
  fail("expected true or false, found " + value_text());
}

std::string Node::as_string() const {
  if (!node_.IsScalar()) fail("expected a text value, found " + value_text());
  return node_.Scalar();
}

std::vector<double> Node::as_double_list() const {
  if (node_.IsScalar()) return {as_double()};
  std::vector<double> out;
  for (const auto& e : elements()) out.push_back(e.as_double());
  return out;
}

double Node::positive() const {
  const double v = as_double();
  if (!(v > 0.0)) fail("expected a positive number, found " + value_text());
  return v;
}

double Node::non_negative() const {
  const double v = as_double();
  if (!(v >= 0.0)) fail("expected a number >= 0, found " + value_text());
  return v;
}

double Node::in_range(double lo, double hi) const {
  const double v = as_double();
  if (!(v >= lo && v <= hi)) {
    std::ostringstream os;
    os << "expected a number in [" << lo << ", " << hi << "], found " << value_text();
    fail(os.str());
  }
  return v;
}

int Node::int_in_range(int lo, int hi) const {
  const int v = as_int();
  if (v < lo || v > hi)
    fail("expected a whole number in " + std::to_string(lo) + ".." + std::to_string(hi) + ", found " +
         value_text());
  return v;
}

double Node::get_double_or(const std::string& key, double fallback) const {
  const auto c = optional(key);
  return c ? c->as_double() : fallback;
}

void Node::reject_unknown(const std::vector<std::string>& known) const {
  if (!node_.IsMap()) return;
  for (const auto& kv : node_) {
    if (!kv.first.IsScalar())  // `? [a, b]: 1` or `? {k: v}: 1` (found by fuzz_sweep_spec)
      Node(kv.first, path_, source_)
          .fail("a list or a map is used as a key: expected `name: value` with a plain name as the key");
    const std::string key = kv.first.as<std::string>();
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    const Node c(kv.first, join_path(path_, key), source_);
    std::string msg = "unknown key `" + key + "`";
    const std::string hint = closest_key(key, known);
    if (!hint.empty()) msg += " (did you mean `" + hint + "`?)";
    std::string list;
    for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
    msg += "; known keys here: " + list;
    c.fail(msg);
  }
}

}  // namespace magmas::io
