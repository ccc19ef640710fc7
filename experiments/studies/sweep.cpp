#include "studies/sweep.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <boost/math/special_functions/erf.hpp>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "magmas/core/atomic_file.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/io/input_file.hpp"
#include "magmas/io/yaml_reader.hpp"
#include "studies/gnuplot.hpp"
#include "studies/study_reports.hpp"

namespace magmas::studies {

using nlohmann::json;

namespace {

constexpr long kMaxCases = 1000000;
constexpr int kResamples = 2000;
const char* const kControllers[] = {"nmpc", "rti", "mpc", "dlqr", "lqr"};  ///< most expensive first

/// splitmix64's finaliser: a bijective 64-bit mix (Steele, Lea, Flood 2014).
std::uint64_t mix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

/// A uniform number in (0, 1) that depends on (seed, case, stream) only: a counter-based
/// generator, so case i is the same whatever ran before it.
double case_uniform(std::uint64_t seed, long i, std::uint64_t stream) {
  const std::uint64_t h = mix64(mix64(mix64(seed) + static_cast<std::uint64_t>(i)) ^ mix64(stream));
  return (static_cast<double>(h >> 11) + 0.5) * 0x1p-53;
}

std::uint64_t fnv1a64(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : s) h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

std::string hex16(std::uint64_t h) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

int cost_rank(const std::string& controller) {
  for (int i = 0; i < 5; ++i)
    if (controller == kControllers[i]) return i;
  return 5;
}

/// The valid range of a parameter's values on `spec`'s system and options.
struct Range {
  double lo, hi;
  bool lo_open;  ///< (lo, hi] instead of [lo, hi]
  std::string text() const {
    return std::string(lo_open ? "(" : "[") + format_number(lo) + ", " + format_number(hi) + "]";
  }
  bool contains(double v) const { return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi; }
};

Range parameter_range(const std::string& name, const SystemConfig& sys, const LqrVsMpcOptions& o) {
  if (name == "ei_scale" || name == "rhoa_scale" || name == "robot_mass_scale") return {0.0, 100.0, true};
  if (name == "damping_scale" || name == "pulse_scale") return {0.0, 100.0, false};
  if (name == "damping_ratio") return {0.0, 1.0, false};
  if (name == "noise_deflection") return {0.0, 1.0, false};
  if (name == "noise_rate") return {0.0, 10.0, false};
  if (name == "delay_steps") return {0.0, 1.0, false};
  if (name == "robot_position_shift") {
    // Every robot stays on the load: position + shift in (0, L].
    double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
    for (const auto& r : sys.aerial_robots) {
      lo = std::max(lo, -r.position);
      hi = std::min(hi, sys.load.length - r.position);
    }
    return {lo, hi, true};
  }
  if (name == "pulse_time_shift") {
    const double first = o.pulse_times.empty() ? 0.0 : *std::min_element(o.pulse_times.begin(), o.pulse_times.end());
    return {-first, o.duration, false};
  }
  throw std::logic_error("sweep: no range for " + name);
}

void set_parameter(RunPerturbation& p, const std::string& name, double v) {
  if (name == "ei_scale") p.ei_scale = v;
  else if (name == "rhoa_scale") p.rhoa_scale = v;
  else if (name == "damping_ratio") p.damping_ratio = v;
  else if (name == "damping_scale") p.damping_scale = v;
  else if (name == "robot_mass_scale") p.robot_mass_scale = v;
  else if (name == "robot_position_shift") p.robot_position_shift = v;
  else if (name == "noise_deflection") p.noise_deflection = v;
  else if (name == "noise_rate") p.noise_rate = v;
  else if (name == "delay_steps") p.delay_steps = static_cast<int>(v);
  else if (name == "pulse_scale") p.pulse_scale = v;
  else if (name == "pulse_time_shift") p.pulse_time_shift = v;
}

std::vector<std::string> names_of(const std::vector<std::pair<std::string, std::string>>& v) {
  std::vector<std::string> out;
  for (const auto& [n, d] : v) out.push_back(n);
  return out;
}

std::string joined(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) {
    if (!out.empty()) out += ", ";
    out += s;
  }
  return out;
}

/// A name of `valid`, or an error at `node` listing them (with a suggestion).
std::string checked_name(const io::Node& node, const std::vector<std::string>& valid, const std::string& what) {
  const std::string s = node.as_string();
  if (std::find(valid.begin(), valid.end(), s) != valid.end()) return s;
  const std::string near = io::closest_key(s, valid);
  node.fail("unknown " + what + " '" + s + "'" + (near.empty() ? "" : " (did you mean " + near + "?)") +
            ", expected one of " + joined(valid));
}

SweepParameter read_parameter(const io::Node& node, const std::string& name, const Range& range) {
  SweepParameter p;
  p.name = name;
  const bool integer = name == "delay_steps";
  auto check = [&](const io::Node& at, double v) {
    if (!range.contains(v) || (integer && v != std::floor(v)))
      at.fail("expected " + std::string(integer ? "0 or 1" : "a value in " + range.text()) + " for " + name +
              ", found " + at.value_text());
    return v;
  };
  if (node.is_scalar()) {
    p.kind = SweepParameter::Kind::kFixed;
    p.value = check(node, node.as_double());
    return p;
  }
  if (!node.is_map())
    node.fail("expected a value, {values: [...]} or {distribution: uniform | normal, ...}, found " +
              node.value_text());
  if (node.has("values")) {
    node.reject_unknown({"values"});
    const io::Node list = node["values"];
    const auto elements = list.elements();
    if (elements.empty() || elements.size() > 10000) list.fail("expected 1 to 10000 values, found " + list.value_text());
    p.kind = SweepParameter::Kind::kList;
    for (const auto& e : elements) p.values.push_back(check(e, e.as_double()));
    return p;
  }
  const io::Node dist = node["distribution"];
  const std::string d = dist.as_string();
  if (integer) dist.fail("delay_steps takes a value or a list of values (0, 1), not a distribution");
  if (d == "uniform") {
    node.reject_unknown({"distribution", "min", "max"});
    p.kind = SweepParameter::Kind::kUniform;
  } else if (d == "normal" || d == "truncated-normal") {
    node.reject_unknown({"distribution", "mean", "std", "min", "max"});
    if (!node.has("min") || !node.has("max"))
      node.fail("a normal distribution needs min and max (it is truncated to them): an unbounded one can leave " +
                range.text() + ", the valid range of " + name);
    p.kind = SweepParameter::Kind::kTruncatedNormal;
    p.mean = node["mean"].as_double();
    p.std = node["std"].positive();
    if (!std::isfinite(p.mean)) node["mean"].fail("expected a finite number, found " + node["mean"].value_text());
  } else {
    dist.fail("expected uniform, normal or truncated-normal, found '" + d + "'");
  }
  p.min = check(node["min"], node["min"].as_double());
  p.max = check(node["max"], node["max"].as_double());
  if (!(p.min < p.max))
    node["max"].fail("expected max > min = " + format_number(p.min) + ", found " + node["max"].value_text());
  if (p.kind == SweepParameter::Kind::kTruncatedNormal) {
    // The truncation must keep a measurable mass, or the inverse CDF loses all precision.
    const double a = (p.min - p.mean) / p.std, b = (p.max - p.mean) / p.std;
    if (a > 8.0 || b < -8.0)
      node.fail("[min, max] lies more than 8 std from the mean: the truncated normal is empty in double precision");
  }
  return p;
}

json parameter_json(const SweepParameter& p) {
  json j{{"name", p.name}};
  switch (p.kind) {
    case SweepParameter::Kind::kFixed: j["value"] = p.value; break;
    case SweepParameter::Kind::kList: j["values"] = p.values; break;
    case SweepParameter::Kind::kUniform:
      j["distribution"] = "uniform";
      j["min"] = p.min;
      j["max"] = p.max;
      break;
    case SweepParameter::Kind::kTruncatedNormal:
      j["distribution"] = "truncated-normal";
      j["mean"] = p.mean;
      j["std"] = p.std;
      j["min"] = p.min;
      j["max"] = p.max;
      break;
  }
  return j;
}

json options_json(const LqrVsMpcOptions& o) {
  return {{"duration", o.duration},       {"mpc_rate", o.mpc.rate},
          {"horizon", o.mpc.horizon},     {"nmpc_rate", o.nmpc.rate},
          {"nmpc_horizon", o.nmpc.horizon}, {"nmpc_intervals", o.nmpc.intervals},
          {"rti_rate", o.rti.rate},       {"rti_horizon", o.rti.horizon},
          {"rti_intervals", o.rti.intervals}, {"bound_margin", o.bound_margin},
          {"rate_limit", o.rate_limit},   {"tip_bound", o.tip_deflection_max},
          {"noise_deflection", o.noise_deflection}, {"noise_rate", o.noise_rate},
          {"dt", o.dt},                   {"control_rate", o.control_rate}};
}

void read_options(const io::Node& node, LqrVsMpcOptions& o) {
  node.reject_unknown({"duration", "mpc_rate", "horizon", "nmpc_rate", "nmpc_horizon", "nmpc_intervals", "rti_rate",
                       "rti_horizon", "rti_intervals", "bound_margin", "rate_limit", "tip_bound", "noise_deflection",
                       "noise_rate"});
  auto num = [&](const char* key, double& v) {
    if (auto n = node.optional(key)) v = n->as_double();
  };
  auto integer = [&](const char* key, int& v) {
    if (auto n = node.optional(key)) v = n->as_int();
  };
  num("duration", o.duration);
  num("mpc_rate", o.mpc.rate);
  integer("horizon", o.mpc.horizon);
  num("nmpc_rate", o.nmpc.rate);
  num("nmpc_horizon", o.nmpc.horizon);
  integer("nmpc_intervals", o.nmpc.intervals);
  num("rti_rate", o.rti.rate);
  num("rti_horizon", o.rti.horizon);
  integer("rti_intervals", o.rti.intervals);
  num("bound_margin", o.bound_margin);
  num("rate_limit", o.rate_limit);
  num("tip_bound", o.tip_deflection_max);
  num("noise_deflection", o.noise_deflection);
  num("noise_rate", o.noise_rate);
  if (!(std::isfinite(o.noise_deflection) && std::isfinite(o.noise_rate)))
    node.fail("noise levels must be finite numbers >= 0");
  if (auto e = o.validate()) node.fail(*e);
}

SweepSpec read_spec(const io::Node& root, const std::string& source, const std::string& base_dir) {
  SweepSpec s;
  s.source = source;
  root.reject_unknown({"system", "scenarios", "controllers", "cases", "grid", "seed", "options", "parameters",
                       "description"});
  const io::Node sys = root["system"];
  if (sys.is_map()) {
    s.system = io::read_system_file(sys);
    s.system_source = source + ":system";
  } else {
    std::string path = sys.as_string();
    if (!path.empty() && path.front() != '/' && !base_dir.empty())
      path = (std::filesystem::path(base_dir) / path).lexically_normal().string();
    std::error_code ec;  // (the throwing overload escaped as filesystem_error on a too-long name: fuzz_sweep_spec)
    if (!std::filesystem::exists(path, ec))
      sys.fail("no such system file '" + path + "'" + (ec ? " (" + ec.message() + ")" : std::string()));
    s.system = io::load_system_file(path);
    s.system_source = path;
  }
  s.options.gains = s.system.gains;
  if (auto o = root.optional("options")) read_options(*o, s.options);

  if (auto sc = root.optional("scenarios")) {
    const auto valid = names_of(lqr_vs_mpc_scenarios());
    const auto elements = sc->elements();
    if (elements.empty()) sc->fail("expected at least one scenario, e.g. [pulse-bounded]");
    for (const auto& e : elements) {
      const std::string name = checked_name(e, valid, "scenario");
      if (std::find(s.scenarios.begin(), s.scenarios.end(), name) != s.scenarios.end())
        e.fail("scenario '" + name + "' is listed twice");
      s.scenarios.push_back(name);
    }
  } else {
    s.scenarios = {"pulse-bounded"};
  }

  const bool grid = root.has("grid") && root["grid"].as_bool();
  s.grid = grid;
  if (grid && root.has("cases"))
    root["cases"].fail("a grid has as many cases as combinations of its lists: remove `cases` (or `grid`)");
  if (!grid) {
    const io::Node c = root["cases"];
    const double v = c.as_double();
    if (!(v >= 1 && v <= static_cast<double>(kMaxCases) && v == std::floor(v)))
      c.fail("expected a whole number of cases in 1..1000000, found " + c.value_text());
    s.cases = static_cast<long>(v);
  }
  if (auto sd = root.optional("seed")) {
    const double v = sd->as_double();
    if (!(v >= 0 && v <= 9007199254740992.0 && v == std::floor(v)))
      sd->fail("expected a whole number in 0..2^53, found " + sd->value_text());
    s.seed = static_cast<std::uint64_t>(v);
  }

  if (auto ps = root.optional("parameters")) {
    if (!ps->is_map()) ps->fail("expected a map of parameter: distribution, found " + ps->value_text());
    const auto names = names_of(sweep_parameter_names());
    ps->reject_unknown(names);
    for (const auto& name : names)
      if (auto n = ps->optional(name)) {
        s.parameters.push_back(read_parameter(*n, name, parameter_range(name, s.system.system, s.options)));
        if (grid && s.parameters.back().kind != SweepParameter::Kind::kFixed &&
            s.parameters.back().kind != SweepParameter::Kind::kList)
          n->fail("a grid takes a value or {values: [...]} for every parameter, found a distribution");
      }
  }
  if (grid) {
    double size = 1.0;
    for (const auto& p : s.parameters)
      if (p.kind == SweepParameter::Kind::kList) size *= static_cast<double>(p.values.size());
    if (size > static_cast<double>(kMaxCases))
      root["grid"].fail("the grid has " + format_number(size, 4) + " cases, more than the limit of 1000000");
    s.cases = static_cast<long>(size);
  }

  const io::Node cs = root["controllers"];
  const std::vector<std::string> valid{"lqr", "dlqr", "mpc", "rti", "nmpc"};
  const auto elements = cs.elements();
  if (elements.empty()) cs.fail("expected at least one controller of " + joined(valid));
  for (const auto& e : elements) {
    SweepController c;
    if (e.is_map()) {
      e.reject_unknown({"name", "cases"});
      c.name = checked_name(e["name"], valid, "controller");
      if (auto n = e.optional("cases")) {
        c.cases = n->int_in_range(1, static_cast<int>(std::min<long>(s.cases, std::numeric_limits<int>::max())));
      }
    } else {
      c.name = checked_name(e, valid, "controller");
    }
    for (const auto& other : s.controllers)
      if (other.name == c.name) e.fail("controller '" + c.name + "' is listed twice");
    s.controllers.push_back(c);
  }
  // The nominal system must suit the benchmark (an arm of n >= 3, a mode, a robot whose
  // feedforward lies inside its limits for the bounded scenarios): checked once, here.
  try {
    check_benchmark_system(s.system.system, s.options, s.scenarios);
  } catch (const InputError& e) {
    sys.fail(e.what());
  }

  // `generator` names how cases are drawn (sweep_case): a change to it must change every hash.
  json canonical{{"generator", "splitmix64(seed, case, fnv1a64(parameter name)); inverse-CDF truncated normal"},
                 {"system", io::system_file_text(s.system)},
                 {"scenarios", s.scenarios},
                 {"cases", s.cases},
                 {"grid", s.grid},
                 {"seed", s.seed},
                 {"options", options_json(s.options)}};
  for (const auto& c : s.controllers) canonical["controllers"].push_back({{"name", c.name}, {"cases", c.cases}});
  canonical["parameters"] = json::array();
  for (const auto& p : s.parameters) canonical["parameters"].push_back(parameter_json(p));
  s.canonical = canonical.dump();
  s.hash = hex16(fnv1a64(s.canonical));
  return s;
}

/// Writes `line` + '\n' with one write() (append mode) and fsyncs.
void append_line(int fd, const std::string& line, const std::string& path) {
  const std::string text = line + "\n";
  const char* p = text.data();
  std::size_t left = text.size();
  while (left > 0) {
    const ssize_t w = ::write(fd, p, left);
    if (w < 0) {
      if (errno == EINTR) continue;
      throw InputError("cannot append to " + path + ": " + std::strerror(errno));
    }
    p += w;
    left -= static_cast<std::size_t>(w);
  }
  if (::fsync(fd) != 0) throw InputError("cannot fsync " + path + ": " + std::strerror(errno));
}

/// The complete lines of `path`; cuts a torn last line (no newline) off the file itself.
std::vector<std::string> complete_lines(const std::string& path, bool truncate, int* torn) {
  std::vector<std::string> lines;
  std::ifstream in(path, std::ios::binary);
  if (!in) return lines;
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  std::size_t start = 0;
  for (std::size_t nl = text.find('\n'); nl != std::string::npos; nl = text.find('\n', start)) {
    lines.push_back(text.substr(start, nl - start));
    start = nl + 1;
  }
  if (start < text.size()) {
    if (torn) ++*torn;
    if (truncate && ::truncate(path.c_str(), static_cast<off_t>(start)) != 0)
      throw InputError("cannot cut the torn last line of " + path + ": " + std::strerror(errno));
  }
  return lines;
}

json record_of(const std::string& line, const std::string& path, std::size_t index) {
  try {
    return json::parse(line);
  } catch (const json::exception&) {
    throw InputError(io::line_place(path, static_cast<int>(index + 1)) +
                     ": not a sweep record (JSON): the folder is damaged; move it away or use another --out");
  }
}

/// A record's metric; NaN when absent or not a number (JSON has no NaN: nlohmann writes null).
double metric_of(const json& r, const std::string& name) {
  const auto it = r.find(name);
  return it != r.end() && it->is_number() ? it->get<double>() : std::numeric_limits<double>::quiet_NaN();
}

/// A run counts as a success when its status says so and its metrics are finite numbers.
std::string effective_status(const json& r) {
  std::string status = r.value("status", "");
  if (status == "success")
    for (const auto& [m, u] : sweep_metric_names())
      if (!std::isfinite(metric_of(r, m))) return "non-finite metrics";
  return status;
}

Estimate estimate(const std::vector<double>& v, const Statistic& stat, std::uint64_t seed) {
  std::vector<double> copy = v;
  return {v.empty() ? 0.0 : stat(copy), bootstrap_interval(v, stat, kResamples, seed)};
}

Estimate proportion(long hits, long n) {
  return {n > 0 ? static_cast<double>(hits) / static_cast<double>(n) : 0.0, wilson_interval(hits, n)};
}

const Statistic kMedian = [](std::vector<double>& x) { return quantile_of(x, 0.5); };
const Statistic kP90 = [](std::vector<double>& x) { return quantile_of(x, 0.9); };
const Statistic kMean = [](std::vector<double>& x) {
  double s = 0.0;
  for (double v : x) s += v;
  return x.empty() ? 0.0 : s / static_cast<double>(x.size());
};

MetricSummary summarize_metric(const std::vector<double>& v, const std::vector<long>& cases, std::uint64_t seed) {
  MetricSummary m;
  m.median = estimate(v, kMedian, mix64(seed + 1));
  m.p90 = estimate(v, kP90, mix64(seed + 2));
  m.mean = estimate(v, kMean, mix64(seed + 3));
  for (std::size_t i = 0; i < v.size(); ++i)
    if (m.worst_case < 0 || v[i] > m.worst) m.worst = v[i], m.worst_case = cases[i];
  return m;
}

json estimate_json(const Estimate& e) { return {{"value", e.value}, {"ci95", {e.ci.lo, e.ci.hi}}}; }

/// "12.3 [11.9, 12.8]" in `scale` units (e.g. 1e3: mm).
std::string fmt(const Estimate& e, double scale, int digits = 2) {
  char b[96];
  std::snprintf(b, sizeof b, "%.*f [%.*f, %.*f]", digits, scale * e.value, digits, scale * e.ci.lo, digits,
                scale * e.ci.hi);
  return b;
}

std::string metric_unit(const std::string& metric) {
  for (const auto& [n, u] : sweep_metric_names())
    if (n == metric) return u;
  return "";
}

/// The display scale and unit of a metric: m -> mm.
std::pair<double, std::string> display(const std::string& metric) {
  const std::string u = metric_unit(metric);
  if (u == "m") return {1e3, "mm"};
  return {1.0, u};
}

void write_boxplot(const std::string& dir, const SweepSpec& spec, const std::vector<std::string>& lines,
                   std::vector<std::string>& files) {
  // One block per (scenario, controller) of the successful runs: RMS and peak, mm.
  std::map<std::pair<std::string, std::string>, std::vector<std::pair<double, double>>> data;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const json r = record_of(lines[i], dir + "/records.jsonl", i);
    if (effective_status(r) != "success") continue;
    data[{r.value("scenario", ""), r.value("controller", "")}].emplace_back(
        1e3 * metric_of(r, "rms_tip_deflection"), 1e3 * metric_of(r, "peak_tip_deflection"));
  }
  std::ostringstream dat, labels;
  int block = 0;
  for (const auto& sc : spec.scenarios)
    for (const auto& c : spec.controllers) {
      const auto it = data.find({sc, c.name});
      dat << "# " << sc << " " << c.name << "\n";
      if (it == data.end() || it->second.empty()) dat << "nan nan\n";
      else
        for (const auto& [a, b] : it->second) dat << a << " " << b << "\n";
      dat << "\n\n";
      if (block) labels << ", ";
      labels << "\"" << (spec.scenarios.size() > 1 ? sc + "/" : "") << c.name << "\" " << block + 1;
      ++block;
    }
  const std::string data_file = dir + "/boxplot.dat";
  write_file_atomic(data_file, dat.str());
  files.push_back(data_file);
  std::ostringstream gp;
  gp << "set terminal pngcairo size 1100,480 font 'sans,10'\nset output '@OUT@'\n"
     << "set multiplot layout 1,2 title 'Robustness sweep " << spec.hash << ": " << spec.cases
     << " cases (successful runs)'\n"
     << "set style fill solid 0.35 border -1\nset style boxplot outliers pointtype 7\nset style data boxplot\n"
     << "set boxwidth 0.5\nset pointsize 0.4\nset xtics (" << labels.str() << ")\nset xrange [0.3:" << block + 0.7
     << "]\nset grid ytics\nunset key\n"
     << "set title 'RMS tip deflection w(L)'\nset ylabel 'mm'\n"
     << "plot for [i=0:" << block - 1 << "] '" << data_file << "' index i using (i+1):1\n"
     << "set title 'peak tip deflection |w(L)|'\nset ylabel 'mm'\n"
     << "plot for [i=0:" << block - 1 << "] '" << data_file << "' index i using (i+1):2\n"
     << "unset multiplot\n";
  const std::string png = dir + "/boxplot.png";
  render_png(png, gp.str());
  files.push_back(png);
}

}  // namespace

const std::vector<std::pair<std::string, std::string>>& sweep_parameter_names() {
  static const std::vector<std::pair<std::string, std::string>> p = {
      {"ei_scale", "plant EI / nominal EI, > 0"},
      {"rhoa_scale", "plant rhoA / nominal rhoA, > 0"},
      {"damping_ratio", "plant modal damping ratio of every mode, in [0, 1] (replaces the config's)"},
      {"damping_scale", "plant modal damping ratios / nominal (after damping_ratio), >= 0"},
      {"robot_mass_scale", "every plant robot's mass / nominal, > 0"},
      {"robot_position_shift", "m added to every plant robot's position along the load (stays on the load)"},
      {"noise_deflection", "std of the noise on each measured delta_i, modal units"},
      {"noise_rate", "std of the noise on each measured delta'_i, modal units / s"},
      {"delay_steps", "0 or 1 tick of delay of the law"},
      {"pulse_scale", "pulse force / the nominal pulse force (5, 15) N"},
      {"pulse_time_shift", "s added to every pulse start time (nominal 8 and 16 s)"},
  };
  return p;
}

const std::vector<std::pair<std::string, std::string>>& sweep_metric_names() {
  static const std::vector<std::pair<std::string, std::string>> m = {
      {"rms_tip_deflection", "m"},
      {"peak_tip_deflection", "m"},
      {"bound_violation_time", "s"},
      {"rms_effort", "N"},
  };
  return m;
}

SweepSpec parse_sweep_spec(const std::string& yaml, const std::string& source, const std::string& base_dir) {
  return read_spec(io::Node::load_string(yaml, source), source, base_dir);
}

SweepSpec load_sweep_spec(const std::string& path) {
  const std::string text = io::read_input_file(path, "sweep spec");
  return parse_sweep_spec(text, path, std::filesystem::path(path).parent_path().string());
}

RunPerturbation sweep_case(const SweepSpec& spec, long i, std::map<std::string, double>* values) {
  if (i < 0 || i >= spec.cases)
    throw InputError("sweep: case " + std::to_string(i) + " outside 0.." + std::to_string(spec.cases - 1));
  RunPerturbation p;
  long rest = i;  // grid: mixed-radix digits, the last list varying fastest
  std::vector<std::size_t> digit(spec.parameters.size(), 0);
  if (spec.grid)
    for (std::size_t j = spec.parameters.size(); j-- > 0;)
      if (spec.parameters[j].kind == SweepParameter::Kind::kList) {
        const long size = static_cast<long>(spec.parameters[j].values.size());
        digit[j] = static_cast<std::size_t>(rest % size);
        rest /= size;
      }
  for (std::size_t j = 0; j < spec.parameters.size(); ++j) {
    const SweepParameter& q = spec.parameters[j];
    // The stream of a parameter is the hash of its name: adding a parameter to a spec, or to
    // the toolkit's list, leaves the others' draws unchanged.
    const double u = case_uniform(spec.seed, i, fnv1a64(q.name));
    double v = q.value;
    switch (q.kind) {
      case SweepParameter::Kind::kFixed: break;
      case SweepParameter::Kind::kList:
        v = spec.grid ? q.values[digit[j]]
                      : q.values[std::min(q.values.size() - 1, static_cast<std::size_t>(u * static_cast<double>(q.values.size())))];
        break;
      case SweepParameter::Kind::kUniform: v = q.min + u * (q.max - q.min); break;
      case SweepParameter::Kind::kTruncatedNormal: {
        // Inverse CDF on [Phi(a), Phi(b)]: one uniform per draw, no rejection loop.
        const auto phi = [](double x) { return 0.5 * boost::math::erfc(-x / std::sqrt(2.0)); };
        const double pa = phi((q.min - q.mean) / q.std), pb = phi((q.max - q.mean) / q.std);
        v = std::clamp(q.mean + q.std * normal_quantile(pa + u * (pb - pa)), q.min, q.max);
        break;
      }
    }
    set_parameter(p, q.name, v);
    if (values) (*values)[q.name] = v;
  }
  p.noise_seed = static_cast<unsigned>(mix64(spec.seed ^ mix64(static_cast<std::uint64_t>(i) + 0x5eedULL)) >> 32);
  return p;
}

std::vector<SweepTask> sweep_tasks(const SweepSpec& spec) {
  std::vector<SweepTask> out;
  std::vector<int> order(spec.controllers.size());
  for (std::size_t c = 0; c < order.size(); ++c) order[c] = static_cast<int>(c);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return cost_rank(spec.controllers[static_cast<std::size_t>(a)].name) <
           cost_rank(spec.controllers[static_cast<std::size_t>(b)].name);
  });
  for (int c : order) {
    const long cases = spec.controllers[static_cast<std::size_t>(c)].cases < 0
                           ? spec.cases
                           : std::min(spec.cases, spec.controllers[static_cast<std::size_t>(c)].cases);
    for (long i = 0; i < cases; ++i)
      for (int s = 0; s < static_cast<int>(spec.scenarios.size()); ++s) out.push_back({i, s, c});
  }
  return out;
}

SweepOutput run_sweep_task(const SweepSpec& spec, const SweepTask& t, int rank) {
  if (t.scenario < 0 || t.scenario >= static_cast<int>(spec.scenarios.size()) || t.controller < 0 ||
      t.controller >= static_cast<int>(spec.controllers.size()))
    throw InputError("sweep: task outside the spec");
  std::map<std::string, double> values;
  const RunPerturbation p = sweep_case(spec, t.case_index, &values);
  const std::string& scenario = spec.scenarios[static_cast<std::size_t>(t.scenario)];
  const std::string& controller = spec.controllers[static_cast<std::size_t>(t.controller)].name;
  LqrVsMpcRun r;
  try {
    r = run_perturbed(spec.system.system, scenario, controller, spec.options, p);
  } catch (const std::exception& e) {
    r.status = "error";
    r.message = e.what();
  }
  double violation = 0.0;
  for (double v : r.bound_violation_time) violation += v;
  json rec{{"spec", spec.hash},
           {"case", t.case_index},
           {"scenario", scenario},
           {"controller", controller},
           {"parameters", values},
           {"noise_seed", p.noise_seed},
           {"status", r.status},
           {"message", r.message},
           {"rms_tip_deflection", r.rms_tip_deflection},
           {"peak_tip_deflection", r.peak_tip_deflection},
           {"bound_violation_time", violation},
           {"bound_violation_time_per_robot", r.bound_violation_time},
           {"rms_effort", r.rms_effort_total},
           {"lqr_cost", r.lqr_cost},
           {"peak_torque", r.peak_torque},
           {"qp_failures", r.qp_failures},
           {"time_above_tip_bound", r.time_above_tip_bound},
           {"relative_energy_residual", r.relative_energy_residual},
           {"simulator_note", r.simulator_note}};
  json timing{{"case", t.case_index},         {"scenario", scenario},         {"controller", controller},
              {"rank", rank},                 {"wall_time", r.wall_time},     {"solve_median", r.solve_median},
              {"solve_p99", r.solve_p99},     {"solve_max", r.solve_max},     {"solves", r.solves},
              {"missed_deadlines", r.missed_deadlines}};
  // Invalid UTF-8 in a message (from a library's exception) must not cost the record.
  return {rec.dump(-1, ' ', false, json::error_handler_t::replace),
          timing.dump(-1, ' ', false, json::error_handler_t::replace)};
}

SweepStore::SweepStore(const std::string& dir, const SweepSpec& spec) : dir_(dir) {
  make_directories(dir);
  lock_ = std::make_unique<FolderLock>(folder_lock_path(dir), dir);
  if (is_published_folder(dir))
    throw InputError(dir + " holds the output of another verb (" + dir + "/.magmas-output), not a sweep: use another --out");
  const std::string spec_file = dir + "/spec.json", records = dir + "/records.jsonl";
  std::error_code exists_error;
  if (std::filesystem::exists(spec_file, exists_error)) {
    std::ifstream in(spec_file);
    json j;
    try {
      j = json::parse(in);
    } catch (const json::exception&) {
      throw InputError(spec_file + ": not JSON: the folder is damaged; move it away or use another --out");
    }
    const std::string other = j.value("hash", "");
    if (other != spec.hash)
      throw InputError(dir + " holds the sweep of another spec (hash " + other + ", this spec " + spec.hash + ", " +
                       spec.source + "): use another --out, or remove the folder to start over");
  } else {
    json j{{"hash", spec.hash}, {"source", spec.source}, {"spec", json::parse(spec.canonical)}};
    write_file_atomic(spec_file, j.dump(1) + "\n");
  }
  const auto lines = complete_lines(records, true, &dropped_torn_);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const json r = record_of(lines[i], records, i);
    if (r.value("spec", "") != spec.hash)
      throw InputError(io::line_place(records, static_cast<int>(i + 1)) + ": a record of another spec (hash " +
                       r.value("spec", "") + ", this spec " + spec.hash + "): use another --out");
    done_.insert({r.value("case", -1L), r.value("scenario", ""), r.value("controller", "")});
  }
  complete_lines(dir + "/timings.jsonl", true, nullptr);
  records_fd_ = ::open(records.c_str(), O_CREAT | O_WRONLY | O_APPEND | O_CLOEXEC, 0644);
  timings_fd_ = ::open((dir + "/timings.jsonl").c_str(), O_CREAT | O_WRONLY | O_APPEND | O_CLOEXEC, 0644);
  if (records_fd_ < 0 || timings_fd_ < 0) throw InputError("cannot open " + records + " for appending");
}

SweepStore::~SweepStore() {
  for (int fd : {records_fd_, timings_fd_})
    if (fd >= 0) ::close(fd);
}

void SweepStore::append(const SweepOutput& out) {
  // The record first: a kill between the two loses a timing line, never a record.
  append_line(records_fd_, out.record, dir_ + "/records.jsonl");
  append_line(timings_fd_, out.timing, dir_ + "/timings.jsonl");
  const json r = json::parse(out.record);
  done_.insert({r.value("case", -1L), r.value("scenario", ""), r.value("controller", "")});
}

std::vector<SweepTask> remaining_tasks(const SweepSpec& spec, const std::set<SweepKey>& done) {
  std::vector<SweepTask> out;
  for (const auto& t : sweep_tasks(spec))
    if (!done.count({t.case_index, spec.scenarios[static_cast<std::size_t>(t.scenario)],
                     spec.controllers[static_cast<std::size_t>(t.controller)].name}))
      out.push_back(t);
  return out;
}

std::vector<std::string> read_sweep_records(const std::string& dir) {
  return complete_lines(dir + "/records.jsonl", false, nullptr);
}

SweepSummary summarize_sweep(const SweepSpec& spec, const std::vector<std::string>& lines) {
  SweepSummary s;
  s.hash = spec.hash;
  s.expected = static_cast<long>(sweep_tasks(spec).size());
  std::map<SweepKey, json> by_key;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    json r = record_of(lines[i], "records.jsonl", i);
    if (r.value("spec", "") != spec.hash)
      throw InputError(io::line_place("records.jsonl", static_cast<int>(i + 1)) + ": a record of another spec");
    SweepKey key{r.value("case", -1L), r.value("scenario", ""), r.value("controller", "")};
    by_key[key] = std::move(r);
  }
  s.records = static_cast<long>(by_key.size());
  const auto& metrics = sweep_metric_names();
  std::uint64_t group_seed = mix64(spec.seed ^ 0xb00752a9ULL);
  for (const auto& sc : spec.scenarios) {
    // Per controller: case -> record, for the pairs.
    std::map<std::string, std::map<long, const json*>> ok;
    for (const auto& c : spec.controllers) {
      SweepGroup g;
      g.scenario = sc;
      g.controller = c.name;
      std::map<std::string, std::vector<double>> values;
      std::vector<long> cases;
      for (const auto& [key, r] : by_key) {
        if (std::get<1>(key) != sc || std::get<2>(key) != c.name) continue;
        ++g.runs;
        const std::string status = effective_status(r);
        ++g.statuses[status];
        if (status != "success") {
          ++g.failures;
          g.failed_cases.push_back(std::get<0>(key));
          continue;
        }
        cases.push_back(std::get<0>(key));
        ok[c.name][std::get<0>(key)] = &r;
        for (const auto& [m, u] : metrics) values[m].push_back(metric_of(r, m));
      }
      g.failure_rate = proportion(g.failures, g.runs);
      for (const auto& [m, u] : metrics) g.metrics[m] = summarize_metric(values[m], cases, group_seed = mix64(group_seed));
      s.groups.push_back(std::move(g));
    }
    for (std::size_t a = 0; a < spec.controllers.size(); ++a)
      for (std::size_t b = a + 1; b < spec.controllers.size(); ++b)
        for (const char* m : {"rms_tip_deflection", "peak_tip_deflection"}) {
          SweepPair p;
          p.scenario = sc;
          p.a = spec.controllers[a].name;
          p.b = spec.controllers[b].name;
          p.metric = m;
          std::vector<double> d;
          long a_better = 0;
          for (const auto& [i, ra] : ok[p.a]) {
            const auto it = ok[p.b].find(i);
            if (it == ok[p.b].end()) continue;
            d.push_back(metric_of(*ra, m) - metric_of(*it->second, m));
            if (d.back() < 0.0) ++a_better;
          }
          p.cases = static_cast<long>(d.size());
          p.median_difference = estimate(d, kMedian, group_seed = mix64(group_seed));
          p.mean_difference = estimate(d, kMean, group_seed = mix64(group_seed));
          p.a_better = proportion(a_better, p.cases);
          s.pairs.push_back(p);
        }
  }
  return s;
}

std::string sweep_summary_json(const SweepSpec& spec, const SweepSummary& s) {
  json j{{"spec", spec.hash},
         {"source", spec.source},
         {"system", spec.system_source},
         {"cases", spec.cases},
         {"records", s.records},
         {"expected_records", s.expected},
         {"complete", s.records == s.expected},
         {"confidence", "95 %: percentile bootstrap (2000 resamples) for medians, p90 and means; Wilson score "
                        "intervals for rates. Statistics over the runs that succeeded; failures are counted apart"}};
  j["groups"] = json::array();
  for (const auto& g : s.groups) {
    json jg{{"scenario", g.scenario},
            {"controller", g.controller},
            {"runs", g.runs},
            {"failures", g.failures},
            {"failure_rate", estimate_json(g.failure_rate)},
            {"failed_cases", g.failed_cases},
            {"statuses", g.statuses}};
    for (const auto& [name, m] : g.metrics)
      jg["metrics"][name] = {{"unit", metric_unit(name)},
                             {"median", estimate_json(m.median)},
                             {"p90", estimate_json(m.p90)},
                             {"mean", estimate_json(m.mean)},
                             {"worst", m.worst},
                             {"worst_case", m.worst_case}};
    j["groups"].push_back(jg);
  }
  j["paired"] = json::array();
  for (const auto& p : s.pairs)
    j["paired"].push_back({{"scenario", p.scenario},
                           {"a", p.a},
                           {"b", p.b},
                           {"metric", p.metric},
                           {"unit", metric_unit(p.metric)},
                           {"cases", p.cases},
                           {"median_difference", estimate_json(p.median_difference)},
                           {"mean_difference", estimate_json(p.mean_difference)},
                           {"a_better_fraction", estimate_json(p.a_better)}});
  return j.dump(1) + "\n";
}

std::string sweep_summary_markdown(const SweepSpec& spec, const SweepSummary& s) {
  std::ostringstream md;
  md << "# Robustness sweep `" << spec.hash << "`\n\n"
     << "Spec `" << spec.source << "`, system `" << spec.system_source << "`, " << spec.cases
     << (spec.grid ? " grid" : " Monte Carlo") << " cases (seed " << spec.seed << "), " << spec.options.duration
     << " s per run; " << s.records << " of " << s.expected << " records"
     << (s.records == s.expected ? "" : " (**incomplete**: rerun the same command to finish)") << ".\n\n"
     << "Intervals are 95 %: percentile bootstrap (2000 resamples) for the median, p90 and mean, Wilson score for "
        "rates. The statistics cover the runs that succeeded; failures (a run whose simulation diverged, was "
        "inaccurate or whose controller failed) are counted apart. Worst: the sample maximum, with its case.\n\n"
     << "Parameters:\n\n";
  for (const auto& p : spec.parameters) md << "- `" << p.name << "`: " << parameter_json(p).dump() << "\n";
  if (spec.parameters.empty()) md << "- none (every case is the nominal system)\n";
  for (const auto& sc : spec.scenarios) {
    md << "\n## " << sc << "\n\n"
       << "| controller | runs | failure rate | RMS w(L) median (mm) | RMS p90 (mm) | RMS worst (mm) | peak median (mm) "
          "| peak p90 (mm) | peak worst (mm) | bound violation median (s) |\n"
       << "|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& g : s.groups) {
      if (g.scenario != sc) continue;
      const auto& rms = g.metrics.at("rms_tip_deflection");
      const auto& peak = g.metrics.at("peak_tip_deflection");
      char worst_rms[48], worst_peak[48];
      std::snprintf(worst_rms, sizeof worst_rms, "%.2f (case %ld)", 1e3 * rms.worst, rms.worst_case);
      std::snprintf(worst_peak, sizeof worst_peak, "%.2f (case %ld)", 1e3 * peak.worst, peak.worst_case);
      md << "| " << g.controller << " | " << g.runs << " | " << fmt(g.failure_rate, 100.0, 1) << " % | "
         << fmt(rms.median, 1e3) << " | " << fmt(rms.p90, 1e3) << " | " << worst_rms << " | " << fmt(peak.median, 1e3)
         << " | " << fmt(peak.p90, 1e3) << " | " << worst_peak << " | "
         << fmt(g.metrics.at("bound_violation_time").median, 1.0, 3) << " |\n";
    }
    md << "\nPaired on the same cases (a - b, both succeeded):\n\n"
       << "| a - b | metric | cases | median difference | mean difference | a lower in |\n|---|---|---|---|---|---|\n";
    for (const auto& p : s.pairs) {
      if (p.scenario != sc) continue;
      const auto [scale, unit] = display(p.metric);
      md << "| " << p.a << " - " << p.b << " | " << p.metric << " | " << p.cases << " | "
         << fmt(p.median_difference, scale, 3) << " " << unit << " | " << fmt(p.mean_difference, scale, 3) << " "
         << unit << " | " << fmt(p.a_better, 100.0, 1) << " % |\n";
    }
  }
  return md.str();
}

std::vector<std::string> write_sweep_summary(const SweepSpec& spec, const std::string& dir, bool figures,
                                             const ReportInputs& report, SweepSummary& summary) {
  const auto lines = read_sweep_records(dir);
  summary = summarize_sweep(spec, lines);
  std::vector<std::string> files;
  const std::string js = dir + "/summary.json", md = dir + "/summary.md";
  const std::string js_text = sweep_summary_json(spec, summary), md_text = sweep_summary_markdown(spec, summary);
  write_file_atomic(js, js_text);
  write_file_atomic(md, md_text);
  files.push_back(js);
  files.push_back(md);
  if (figures && !lines.empty()) write_boxplot(dir, spec, lines, files);
  if (report.enabled && !lines.empty()) {
    // The hardest case of the first controller in the first scenario, every controller on it.
    const std::string& scenario = spec.scenarios.front();
    long hardest = -1;
    double worst = -1.0;
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const json r = record_of(lines[i], dir + "/records.jsonl", i);
      if (r.value("scenario", "") != scenario || r.value("controller", "") != spec.controllers.front().name ||
          effective_status(r) != "success")
        continue;
      if (metric_of(r, "rms_tip_deflection") > worst) worst = metric_of(r, "rms_tip_deflection"), hardest = r.value("case", -1L);
    }
    std::vector<LqrVsMpcRun> runs;
    if (hardest >= 0) {
      const RunPerturbation p = sweep_case(spec, hardest);
      for (const auto& c : spec.controllers) {
        if (c.cases >= 0 && hardest >= c.cases) continue;
        const std::string log = dir + "/report_case" + std::to_string(hardest) + "_" + c.name + ".csv";
        runs.push_back(run_perturbed(spec.system.system, scenario, c.name, spec.options, p, log));
        files.push_back(log);
      }
    }
    ReportInputs inputs = report;
    try {
      inputs.files.emplace_back("sweep spec " + spec.source, io::read_input_file(spec.source, "sweep spec"));
    } catch (const InputError&) {
      // a spec parsed from text: its canonical form is in summary.json
    }
    inputs.files.emplace_back("system (" + spec.system_source + "), as read", io::system_file_text(spec.system));
    const SystemConfig plant =
        hardest >= 0 ? perturbed_plant(spec.system.system, scenario, sweep_case(spec, hardest)) : spec.system.system;
    const std::string html = dir + "/report.html";
    write_report(html, MagmasModel::build(plant),
                 sweep_report_spec(spec, lines, hardest, runs, inputs, md_text, js_text));
    files.push_back(html);
  }
  return files;
}

std::string sweep_progress_line(long done, long total, long failed, double elapsed) {
  char b[160];
  const double eta = done > 0 ? elapsed * static_cast<double>(total - done) / static_cast<double>(done) : 0.0;
  std::snprintf(b, sizeof b, "%ld/%ld tasks (%ld failed), %.0f s, ETA %.0f s", done, total, failed, elapsed, eta);
  return b;
}

SweepReport run_sweep(const SweepSpec& spec, const SweepRunOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  SweepReport rep;
  SweepStore store(o.out_dir, spec);
  const auto todo = remaining_tasks(spec, store.done());
  rep.tasks = static_cast<long>(sweep_tasks(spec).size());
  rep.skipped = rep.tasks - static_cast<long>(todo.size());
  rep.dropped_torn = store.dropped_torn();
  long failed = 0;
  auto last = t0;
  for (const auto& t : todo) {
    const SweepOutput out = run_sweep_task(spec, t);
    store.append(out);
    ++rep.ran;
    if (json::parse(out.record).value("status", "") != "success") ++failed;
    const auto now = std::chrono::steady_clock::now();
    if (o.progress && (now - last > std::chrono::seconds(1) || rep.ran == static_cast<long>(todo.size()))) {
      last = now;
      o.progress(sweep_progress_line(rep.ran, static_cast<long>(todo.size()), failed,
                                     std::chrono::duration<double>(now - t0).count()));
    }
  }
  rep.files = write_sweep_summary(spec, o.out_dir, o.figures, o.report, rep.summary);
  rep.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace magmas::studies
