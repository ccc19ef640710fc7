#include "cli/common.hpp"

#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/io/input_file.hpp"

namespace magmas::cli {

Eigen::VectorXd parse_vector(const std::string& flag, const std::string& text, int expected_size) {
  const auto v = parse_number_list(flag, text);
  if (static_cast<int>(v.size()) != expected_size)
    throw InputError(flag + ": expected " + std::to_string(expected_size) + " values, found " +
                     std::to_string(v.size()) + " ('" + text + "')");
  return Eigen::Map<const Eigen::VectorXd>(v.data(), expected_size);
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

io::SystemFile SystemInput::read() const { return io::load_system_file(config_path(), load); }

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
  cmd->add_option("--config", input.config, config_help);
  cmd->add_option("--load", input.load,
                  "Load file (YAML, e.g. DIR/load.yaml of `magmas identify --out DIR`): replaces the config's "
                  "load.length, EI, rhoA and damping_ratio; load.modes and clamp_angle stay the config's");
}

void print_load_note(const SystemInput& input, const SystemConfig& system) {
  if (!input.load.empty()) std::printf("%s\n\n", input.load_note(system).c_str());
}

void progress(const std::string& verb, const std::string& message) {
  std::cerr << "magmas " << verb << ": " << message << std::endl;
}

}  // namespace magmas::cli
