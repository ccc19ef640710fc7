#include "cli/common.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/io/input_file.hpp"
#include "magmas/model/dynamics.hpp"

namespace magmas::cli {

Eigen::VectorXd parse_vector(const std::string& flag, const std::string& text, int expected_size) {
  if (!text.empty() && (text.front() == ',' || text.back() == ',' || text.find(",,") != std::string::npos))
    throw InputError(flag + ": '" + text + "' has an empty item, expected " + std::to_string(expected_size) +
                     " comma-separated numbers v1,v2,...");
  const auto v = parse_number_list(flag, text);
  if (static_cast<int>(v.size()) != expected_size)
    throw InputError(flag + ": expected " + std::to_string(expected_size) + " values, found " +
                     std::to_string(v.size()) + " ('" + text + "')");
  return Eigen::Map<const Eigen::VectorXd>(v.data(), expected_size);
}

namespace {

/// The number as typed, for messages: at most 40 characters.
std::string shown(const std::string& text) {
  return "'" + (text.size() > 40 ? text.substr(0, 37) + "..." : text) + "'";
}

std::string range_text(const NumberRange& r) {
  const std::string kind = r.integer ? "a whole number" : "a finite number";
  const std::string unit = r.unit.empty() ? "" : " (" + r.unit + ")";
  const bool has_lo = r.lo > -1e300, has_hi = r.hi < 1e300;
  if (has_lo && has_hi && r.integer) return kind + " in " + format_number(r.lo) + ".." + format_number(r.hi) + unit;
  if (has_lo && has_hi)
    return kind + " in " + (r.lo_open ? "(" : "[") + format_number(r.lo) + ", " + format_number(r.hi) + "]" + unit;
  if (has_lo) return kind + (r.lo_open ? " > " : " >= ") + format_number(r.lo) + unit;
  if (has_hi) return kind + " <= " + format_number(r.hi) + unit;
  return kind + unit;
}

}  // namespace

CLI::Validator number_in(const NumberRange& range) {
  const std::string expected = range_text(range);
  return CLI::Validator(
      [range, expected](std::string& text) -> std::string {
        const auto b = text.find_first_not_of(" \t"), e = text.find_last_not_of(" \t");
        const std::string t = b == std::string::npos ? "" : text.substr(b, e - b + 1);
        double v = 0.0;
        std::size_t used = 0;
        try {
          v = std::stod(t, &used);
        } catch (const std::out_of_range&) {
          return shown(text) + " is out of the range of a double, expected " + expected;
        } catch (const std::exception&) {
          used = 0;
        }
        if (t.empty() || used != t.size()) return shown(text) + " is not a number, expected " + expected;
        if (!std::isfinite(v)) return shown(text) + ", expected " + expected;
        if (range.integer && v != std::floor(v)) return shown(text) + " is not whole, expected " + expected;
        const bool low = range.lo_open ? !(v > range.lo) : !(v >= range.lo);
        if (low || !(v <= range.hi)) return shown(text) + ", expected " + expected;
        if (range.integer) text = std::to_string(static_cast<long long>(v));  // "1e3" -> "1000" for CLI11
        return "";
      },
      "", "");
}

CLI::Validator finite_number(const std::string& unit) { return number_in({-1e300, 1e300, false, false, unit}); }
CLI::Validator positive_number(const std::string& unit, double hi) { return number_in({0.0, hi, true, false, unit}); }
CLI::Validator non_negative_number(const std::string& unit, double hi) {
  return number_in({0.0, hi, false, false, unit});
}
CLI::Validator whole_number(long lo, long hi) {
  return number_in({static_cast<double>(lo), static_cast<double>(hi), false, true, ""});
}

CLI::Validator non_empty_list() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        if (text.find_first_not_of(" \t") == std::string::npos)
          return "empty value: give a value, or leave the flag out for its default";
        for (const std::string& item : split_list(text))
          if (item.find_first_not_of(" \t") == std::string::npos)
            return shown(text) + " has an empty item (a leading, trailing or doubled comma), expected a,b,...";
        return "";
      },
      "", "");
}

CLI::Validator non_empty_value() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        return text.empty() ? "empty value: give a file, or leave the flag out for its default" : "";
      },
      "", "");
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const auto b = item.find_first_not_of(" \t"), e = item.find_last_not_of(" \t");
    out.push_back(b == std::string::npos ? "" : item.substr(b, e - b + 1));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::string bytes_text(double bytes) {
  const char* units[] = {"B", "kB", "MB", "GB", "TB", "PB"};
  int u = 0;
  while (bytes >= 1000.0 && u < 5) {
    bytes /= 1000.0;
    ++u;
  }
  return format_number(bytes, 2) + " " + units[u];
}

std::string seconds_text(double s) {
  if (s < 120.0) return format_number(s, 2) + " s";
  if (s < 7200.0) return format_number(s / 60.0, 2) + " min";
  if (s < 2.0 * 86400.0) return format_number(s / 3600.0, 2) + " h";
  if (s < 2.0 * 365.0 * 86400.0) return format_number(s / 86400.0, 2) + " days";
  return format_number(s / (365.0 * 86400.0), 2) + " years";
}

double time_call(const std::function<void()>& f) {
  std::vector<double> t;
  const auto start = std::chrono::steady_clock::now();
  while (t.size() < 3 || (t.size() < 25 && std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < 0.02)) {
    const auto a = std::chrono::steady_clock::now();
    f();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count());
  }
  std::nth_element(t.begin(), t.begin() + static_cast<long>(t.size() / 2), t.end());
  return t[t.size() / 2];
}

WorkEstimate simulation_work(const MagmasModel& model, const SimulationSize& z) {
  const double ticks = z.duration * z.control_rate;
  double steps = ticks, evaluations = 6.0;
  if (z.rk4) {
    const Eigen::VectorXd& k = model.stiffness_diag();
    const double omega = k.size() ? std::sqrt(k.maxCoeff()) : 0.0;
    const double substeps = std::max(1.0, std::ceil(z.dt * omega / z.max_step_omega));
    steps = std::max(z.duration / z.dt * substeps, ticks);
    evaluations = 4.0;
  }
  MagmasData<double> data(model);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq()), u = Eigen::VectorXd::Zero(model.nu());
  const Eigen::VectorXd theta_ar = Eigen::VectorXd::Zero(model.k());
  const double eval_s = time_call([&] { forward_dynamics<double>(model, data, q, q, u, theta_ar); });
  const double rows = z.duration * z.log_rate + 1.0;
  const double columns = 10.0 + 4.0 * model.nq() + 3.0 * model.k();
  WorkEstimate e;
  e.flags = "--duration/--dt/--rate/--log-rate";
  e.what = (z.runs > 1.0 ? format_number(z.runs) + " runs of " : std::string()) + format_number(steps, 3) +
           " integrator steps and " + format_number(rows, 3) + " log rows" + (z.runs > 1.0 ? " each" : "");
  e.count = z.runs * std::max(steps, rows);
  // 2.7: the step's own work around the evaluations (measured: simulate, paper's system, 1000 s:
  // 5.9 s for 1e6 steps).
  e.seconds = z.runs * ((steps * evaluations * 2.7 + ticks * z.tick_evaluations) * eval_s + rows * columns * 1e-7);
  e.disk_bytes = z.runs * rows * columns * 20.0;
  e.memory_bytes = z.keeps_logs ? rows * columns * 8.0 : 0.0;
  return e;
}

void require_within_limits(const std::string& verb, const WorkEstimate& e, bool force) {
  std::string over;
  const auto add = [&over](const std::string& s) { over += (over.empty() ? "" : "; ") + s; };
  if (e.seconds > kMaxSeconds)
    add("~" + seconds_text(e.seconds) + " of work (limit " + seconds_text(kMaxSeconds) + ")");
  if (e.memory_bytes > kMaxMemoryBytes)
    add("~" + bytes_text(e.memory_bytes) + " of memory (limit " + bytes_text(kMaxMemoryBytes) + ")");
  if (e.disk_bytes > kMaxDiskBytes)
    add("~" + bytes_text(e.disk_bytes) + " written (limit " + bytes_text(kMaxDiskBytes) + ")");
  const bool too_many = !(e.count <= kMaxCount);  // also NaN
  if (too_many) add("more than " + format_number(kMaxCount) + ", the most any run may do even with --force");
  if (over.empty()) {
    if (e.seconds > kProgressSeconds) progress(verb, e.what + ", estimated " + seconds_text(e.seconds));
    return;
  }
  const std::string text = e.flags + ": " + e.what + " would take " + over;
  if (too_many || !force) throw InputError(text + (too_many ? "" : "; pass --force to run anyway"));
  progress(verb, "--force: running although " + text);
}

void print_json(const json& j) { std::cout << j.dump(2) << "\n"; }

void set_command_line(int argc, const char* const* argv) {
  std::string line;
  for (int i = 0; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool plain = !arg.empty() && arg.find_first_of(" \t'\"\\$") == std::string::npos;
    line += (i ? " " : "") + (plain ? arg : "'" + arg + "'");
  }
  studies::set_report_command_line(line);
}

studies::ReportInputs report_inputs(const SystemInput& input,
                                    const std::vector<std::pair<std::string, std::string>>& extra) {
  studies::ReportInputs r;
  r.files.emplace_back("system file " + input.config_path(), io::read_input_file(input.config_path(), "system file"));
  if (!input.load.empty()) r.files.emplace_back("--load " + input.load, io::read_input_file(input.load, "load file"));
  for (const auto& [title, path] : extra) r.files.emplace_back(title + " " + path, io::read_input_file(path, title));
  return r;
}

std::string default_config_path() {
  namespace fs = std::filesystem;
  const fs::path src = fs::path(MAGMAS_SOURCE_DIR) / "experiments" / "configs" / "paper.yaml";
  if (fs::exists(src)) return src.string();
  return "experiments/configs/paper.yaml";
}

std::string SystemInput::config_path() const { return config.empty() ? default_config_path() : config; }

io::SystemFile SystemInput::read() const {
  io::SystemFile file = io::load_system_file(config_path(), load);
  const SystemConfig& c = file.system;
  // One evaluation of the equation of motion costs about (n + m)^3 flops (the mass matrix and
  // its solve) plus n k (the robots' Jacobians); measured: 2.5 us for the paper's 3 links + 2 modes.
  const double size = c.n() + c.m();
  const double eval_s = 2.5e-6 * (size * size * size + 10.0 * c.n() * c.k()) / 125.0;
  // A run of the paper's study: 6 runs of 30 s at 1 kHz of 4 evaluations (RK4).
  const double study_s = eval_s * 4.0 * 30.0 * 1000.0 * 6.0;
  const auto refuse = [&](const std::string& key, int count, int limit) {
    if (count <= limit || force) return;
    throw InputError(c.source + ": key `" + key + "`: " + std::to_string(count) + " " +
                     (key == "arm.links" ? "links" : "aerial robots") + ", the limit is " + std::to_string(limit) +
                     ": one evaluation of the equation of motion would cost ~" + seconds_text(eval_s) +
                     " and the paper's study ~" + seconds_text(study_s) + " (O((n + m)^3)); pass --force to run anyway");
  };
  refuse("arm.links", c.n(), kMaxLinks);
  refuse("aerial_robots", c.k(), kMaxRobots);
  return file;
}

std::string SystemInput::load_note(const SystemConfig& c) const {
  if (load.empty()) return "";
  std::string zeta;
  for (std::size_t i = 0; i < c.load.damping_ratio.size(); ++i)
    zeta += (i ? ", " : "") + format_number(c.load.damping_ratio[i], 4);
  return "load from " + load + " (--load): length " + format_number(c.load.length, 6) + " m, EI " +
         format_number(c.load.EI, 6) + " N m^2, rhoA " + format_number(c.load.rhoA, 6) + " kg/m, damping_ratio [" +
         zeta + "]; modes (" + std::to_string(c.load.modes) + ") and clamp_angle (" +
         format_number(c.load.clamp_angle, 6) + " rad) from " + config_path();
}

void SystemInput::annotate(json& j) const { j["load_file"] = load.empty() ? json(nullptr) : json(load); }

void add_system_options(CLI::App* cmd, SystemInput& input, const std::string& config_help) {
  cmd->add_option("--config", input.config, config_help)->check(non_empty_value());
  cmd->add_flag("--force", input.force,
                "Run although the estimated work (time, memory, output) or the system's size exceeds the limits "
                "(README \"Limits\")");
  cmd->add_option("--load", input.load,
                  "Load file (YAML, e.g. DIR/load.yaml of `magmas identify --out DIR`): replaces the config's "
                  "load.length, EI, rhoA and damping_ratio; load.modes and clamp_angle stay the config's")
      ->check(non_empty_value());
}

void print_load_note(const SystemInput& input, const SystemConfig& system) {
  if (!input.load.empty()) std::printf("%s\n\n", input.load_note(system).c_str());
}

void progress(const std::string& verb, const std::string& message) {
  std::cerr << "magmas " << verb << ": " << message << std::endl;
}

}  // namespace magmas::cli
