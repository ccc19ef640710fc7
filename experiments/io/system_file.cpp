#include "magmas/io/system_file.hpp"
#include "magmas/io/load_file.hpp"
#include "magmas/io/yaml_writer.hpp"
#include "magmas/core/atomic_file.hpp"
#include "magmas/core/format.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <sstream>
#include <vector>

#include "magmas/core/error.hpp"
#include "magmas/io/input_file.hpp"

namespace magmas::io {

namespace {

Eigen::Vector3d read_vector3(const Node& node, bool positive) {
  const auto v = node.as_double_list();
  if (v.size() != 3) node.fail("expected a list of 3 numbers (x, y, theta), found " + node.value_text());
  for (double x : v)
    if (positive && !(x > 0.0)) node.fail("expected 3 positive numbers, found " + node.value_text());
  return {v[0], v[1], v[2]};
}

// The optional `control:` block (ControlGains; defaults in control_gains.hpp and README.md).
void read_control(const Node& n, control::ControlGains& g) {
  n.reject_unknown({"Ke", "De", "attitude_gain", "lqr_q_velocity", "lqr_q_deflection", "lqr_r_thrust",
                    "nominal_pose", "elbow", "null_space_damping"});
  if (auto v = n.optional("Ke")) g.Ke = read_vector3(*v, true);
  if (auto v = n.optional("De")) g.De = read_vector3(*v, true);
  if (auto v = n.optional("attitude_gain")) g.attitude_gain = v->positive();
  if (auto v = n.optional("lqr_q_velocity")) g.lqr_q_velocity = v->non_negative();
  if (auto v = n.optional("lqr_q_deflection")) g.lqr_q_deflection = v->non_negative();
  if (auto v = n.optional("lqr_r_thrust")) g.lqr_r_thrust = v->positive();
  if (auto v = n.optional("null_space_damping")) g.null_space_damping = v->non_negative();
  if (auto v = n.optional("nominal_pose")) g.nominal_pose = read_vector3(*v, false);
  if (auto v = n.optional("elbow")) {
    g.elbow = v->as_int();
    if (g.elbow != 1 && g.elbow != -1) v->fail("expected 1 (elbow up) or -1 (elbow down), found " + v->value_text());
  }
}

// The keys of a `load:` block, in a system file and in a load file (load_file.hpp).
const std::vector<std::string>& load_keys() {
  static const std::vector<std::string> keys{"length", "EI", "rhoA", "clamp_angle", "modes", "damping_ratio"};
  return keys;
}

// A `load:` block as written: the one reader of its keys and their checks, for a system file
// (`complete`: clamp_angle and modes required) and for a load file (both optional).
struct LoadBlock {
  double length = 0.0, EI = 0.0, rhoA = 0.0;
  std::optional<double> clamp_angle;
  std::optional<int> modes;
  std::vector<double> damping_ratio;  // as written (a scalar: one value)
  Node length_node, damping;
};

LoadBlock read_load_block(const Node& load, bool complete) {
  load.reject_unknown(load_keys());
  LoadBlock b{0.0, 0.0, 0.0, std::nullopt, std::nullopt, {}, load["length"], load["damping_ratio"]};
  b.length = b.length_node.positive();
  b.EI = load.get_positive("EI");
  b.rhoA = load.get_positive("rhoA");
  if (complete || load.optional("clamp_angle")) b.clamp_angle = load["clamp_angle"].as_double();
  if (complete || load.optional("modes")) b.modes = load["modes"].int_in_range(0, 30);
  b.damping_ratio = b.damping.as_double_list();
  for (double z : b.damping_ratio)
    if (!(z >= 0.0)) b.damping.fail("expected damping ratios >= 0, found " + b.damping.value_text());
  if (b.modes && !b.damping.is_scalar() && static_cast<int>(b.damping_ratio.size()) != *b.modes)
    b.damping.fail("expected a single damping ratio or one per mode (" + std::to_string(*b.modes) + "), found " +
                   b.damping.value_text());
  if (b.damping_ratio.empty() && (!b.modes || *b.modes > 0))
    b.damping.fail("expected a single damping ratio or one per mode, found " + b.damping.value_text());
  return b;
}

std::string text_or_empty(const Node& parent, const std::string& key) {
  const auto v = parent.optional(key);
  return v ? v->as_string() : std::string();
}

std::optional<double> optional_double(const Node& parent, const std::string& key) {
  const auto v = parent.optional(key);
  return v ? std::optional<double>(v->as_double()) : std::nullopt;
}

LoadIdentification read_identification(const Node& n) {
  n.reject_unknown({"tool", "status", "sources", "EI_sigma", "rhoA_sigma", "correlation", "damping_ratio_sigma",
                    "chi2", "dof"});
  LoadIdentification id;
  id.tool = text_or_empty(n, "tool");
  id.status = text_or_empty(n, "status");
  if (auto sources = n.optional("sources"))
    for (const Node& s : sources->elements()) {
      s.reject_unknown({"file", "tip_mass", "tip_position"});
      id.sources.push_back({s["file"].as_string(), s.optional("tip_mass") ? s["tip_mass"].non_negative() : 0.0,
                            s.optional("tip_position") ? s["tip_position"].non_negative() : 0.0});
    }
  if (auto v = n.optional("EI_sigma")) id.EI_sigma = v->non_negative();
  if (auto v = n.optional("rhoA_sigma")) id.rhoA_sigma = v->non_negative();
  if (auto v = n.optional("correlation")) id.correlation = v->in_range(-1.0, 1.0);
  id.chi2 = optional_double(n, "chi2");
  if (auto v = n.optional("dof")) id.dof = v->as_int();
  if (auto v = n.optional("damping_ratio_sigma")) id.damping_ratio_sigma = v->as_double_list();
  return id;
}

}  // namespace

AerialRobotConfig default_robot(double mass) {
  AerialRobotConfig r;
  r.mass = mass;
  r.thrust_min = 0.0;
  r.thrust_max = 3.0 * mass * 9.81;
  return r;
}

SystemFile read_system_file(const Node& root) {
  SystemFile file;
  SystemConfig& c = file.system;
  root.reject_unknown({"gravity", "arm", "load", "aerial_robots", "control", "name", "description"});
  const std::string src = root.where();
  c.source = src.substr(0, src.find(':'));

  c.gravity = root["gravity"].non_negative();

  const Node arm = root["arm"];
  arm.reject_unknown({"links", "torque_limit"});
  const auto links = arm["links"].elements();
  if (links.empty()) arm["links"].fail("expected at least one link");
  for (const Node& l : links) {
    l.reject_unknown({"mass", "length", "com", "inertia"});
    LinkConfig lc;
    lc.mass = l.get_positive("mass");
    lc.length = l.get_positive("length");
    lc.com = l.optional("com") ? l["com"].in_range(0.0, lc.length) : lc.length / 2.0;
    lc.inertia = l.optional("inertia") ? l["inertia"].non_negative() : lc.mass * lc.length * lc.length / 12.0;
    c.links.push_back(lc);
  }
  if (auto tl = arm.optional("torque_limit")) {
    c.torque_limit = tl->as_double_list();
    if (c.torque_limit.size() == 1 && links.size() > 1) c.torque_limit.assign(links.size(), c.torque_limit[0]);
    if (c.torque_limit.size() != links.size())
      tl->fail("expected one torque limit per link (" + std::to_string(links.size()) + ") or a single value, found " +
               tl->value_text());
    for (double v : c.torque_limit)
      if (!(v > 0.0)) tl->fail("expected positive torque limits (N m), found " + tl->value_text());
  }

  const Node load = root["load"];
  const LoadBlock block = read_load_block(load, true);
  c.load.length = block.length;
  c.load.EI = block.EI;
  c.load.rhoA = block.rhoA;
  c.load.clamp_angle = *block.clamp_angle;
  c.load.modes = *block.modes;
  c.load.damping_ratio = block.damping_ratio;
  if (block.damping.is_scalar()) c.load.damping_ratio.assign(c.load.modes, c.load.damping_ratio[0]);

  if (auto robots = root.optional("aerial_robots")) {
    for (const Node& r : robots->elements()) {
      r.reject_unknown({"mass", "position", "thrust_min", "thrust_max"});
      AerialRobotConfig rc = default_robot(r.get_positive("mass"));
      rc.position = r["position"].as_double();
      if (!(rc.position > 0.0 && rc.position <= c.load.length))
        r["position"].fail("expected a position in (0, load.length = " + std::to_string(c.load.length) +
                           "] m, found " + r["position"].value_text());
      for (const auto& other : c.aerial_robots)
        if (std::abs(other.position - rc.position) < 1e-9 * c.load.length)
          r["position"].fail("two aerial robots at one position (" + r["position"].value_text() + " m)");
      rc.thrust_min = r.get_double_or("thrust_min", rc.thrust_min);
      rc.thrust_max = r.get_double_or("thrust_max", rc.thrust_max);
      if (!(rc.thrust_max > rc.thrust_min))
        r.fail("expected thrust_max > thrust_min, found [" + std::to_string(rc.thrust_min) + ", " +
               std::to_string(rc.thrust_max) + "] N");
      c.aerial_robots.push_back(rc);
    }
    std::stable_sort(c.aerial_robots.begin(), c.aerial_robots.end(),
                     [](const auto& a, const auto& b) { return a.position < b.position; });
  }
  if (auto ctl = root.optional("control")) read_control(*ctl, file.gains);
  require_valid(c.validate());
  return file;
}

Node load_yaml_file(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": is a directory, expected " + what);
  return Node::load_file(path);
}

void throw_yaml_error(const std::string& source, const YAML::Exception& e) {
  const std::string place = e.mark.is_null() ? source
                                             : line_place(source, e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1);
  throw InputError(place + ": a list or a map is used as a key, or a value is of the wrong kind (" + e.msg +
                   "): expected `name: value` with a plain name as the key");
}

SystemFile parse_system_file(const std::string& text, const std::string& source) {
  return with_yaml_places(source, [&] { return read_system_file(Node::load_string(text, source)); });
}

SystemFile load_system_file(const std::string& path) {
  return with_yaml_places(path, [&] { return read_system_file(load_yaml_file(path, "a system file (YAML)")); });
}

SystemConfig load_system(const std::string& path) { return load_system_file(path).system; }

SystemConfig parse_system(const std::string& text, const std::string& source) {
  return parse_system_file(text, source).system;
}

SystemFile load_system_file(const std::string& config_path, const std::string& load_path) {
  SystemFile file = load_system_file(config_path);
  if (!load_path.empty()) apply_load_file(file.system, load_load_file(load_path));
  return file;
}

SystemConfig load_system(const std::string& config_path, const std::string& load_path) {
  return load_system_file(config_path, load_path).system;
}

// ---- load files (load_file.hpp)

static LoadFile read_load_file(const std::string& text, const std::string& source);

LoadFile parse_load_file(const std::string& text, const std::string& source) {
  return with_yaml_places(source, [&] { return read_load_file(text, source); });
}

LoadFile load_load_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": is a directory, expected a load file (YAML)");
  return parse_load_file(read_input_file(path, "the load file for reading"), path);
}

static LoadFile read_load_file(const std::string& text, const std::string& source) {
  const Node root = Node::load_string(text, source);
  root.reject_unknown({"load", "identification"});
  const LoadBlock b = read_load_block(root["load"], false);
  LoadFile f;
  f.length = b.length;
  f.EI = b.EI;
  f.rhoA = b.rhoA;
  f.damping_ratio = b.damping_ratio;
  f.damping_for_every_mode = b.damping.is_scalar();
  f.modes = b.modes;
  f.clamp_angle = b.clamp_angle;
  if (auto id = root.optional("identification")) f.identification = read_identification(*id);
  f.source = source;
  f.length_place = b.length_node.where();
  f.damping_place = b.damping.where();
  return f;
}

void apply_load_file(SystemConfig& c, const LoadFile& f) {
  const std::string length_place = f.length_place.empty() ? f.source + ": key `load.length`" : f.length_place;
  const std::string damping_place =
      f.damping_place.empty() ? f.source + ": key `load.damping_ratio`" : f.damping_place;
  const int m = c.load.modes;
  const bool every_mode = f.damping_for_every_mode && f.damping_ratio.size() == 1;
  if (!every_mode && static_cast<int>(f.damping_ratio.size()) < m)
    fail_at(damping_place, std::to_string(f.damping_ratio.size()) + " damping ratio(s) " +
                               yaml_list(f.damping_ratio) + " for the " + std::to_string(m) + " modes of " + c.source +
                               " (load.modes): expected a single value or at least " + std::to_string(m) +
                               " (identify with --modes " + std::to_string(m) + ")");
  for (std::size_t j = 0; j < c.aerial_robots.size(); ++j)
    if (!(c.aerial_robots[j].position <= f.length))
      fail_at(length_place, format_number(f.length) + " m is shorter than the position " +
                                format_number(c.aerial_robots[j].position) + " m of aerial robot " +
                                std::to_string(j + 1) + " in " + c.source + ": expected a length >= " +
                                format_number(c.aerial_robots[j].position) + " m");
  c.load.length = f.length;
  c.load.EI = f.EI;
  c.load.rhoA = f.rhoA;
  if (every_mode)
    c.load.damping_ratio.assign(static_cast<std::size_t>(m), f.damping_ratio[0]);
  else
    c.load.damping_ratio.assign(f.damping_ratio.begin(), f.damping_ratio.begin() + m);
  try {
    require_valid(c.validate());
  } catch (const InputError& e) {
    throw InputError(f.source + ": applied to " + c.source + ": " + e.what());
  }
}

std::string load_file_text(const LoadFile& f) {
  std::ostringstream y;
  y << "# A load file (experiments/io/include/magmas/io/load_file.hpp): use it with --load FILE on any verb\n"
       "# that takes --config; it replaces load.length, EI, rhoA and damping_ratio, and the config keeps\n"
       "# its load.modes and load.clamp_angle.\n";
  const auto& id = f.identification;
  if (id) {
    y << "# Identified by " << (id->tool.empty() ? std::string("magmas identify") : id->tool) << " from:\n";
    for (const auto& s : id->sources)
      y << "#   " << s.file << " (tip mass " << format_number(s.tip_mass, 6) << " kg at x = "
        << format_number(s.tip_position, 6) << " m)\n";
    if (id->EI_sigma && id->rhoA_sigma)
      y << "# EI = " << format_number(f.EI, 6) << " +- " << format_number(*id->EI_sigma, 3) << " N m^2, rhoA = "
        << format_number(f.rhoA, 6) << " +- " << format_number(*id->rhoA_sigma, 3) << " kg/m (1-sigma)"
        << (id->correlation ? ", correlation " + format_number(*id->correlation, 3) : std::string()) << "\n";
  }
  y << "load:\n  length: " << yaml_number(f.length) << "\n  EI: " << yaml_number(f.EI)
    << "\n  rhoA: " << yaml_number(f.rhoA) << "\n";
  if (f.damping_ratio.empty()) {
    y << "  # damping_ratio: not measured (no vibration record): add one value or one per mode before\n"
         "  # using this file with --load\n";
  } else {
    if (f.modes) y << "  modes: " << *f.modes << "                  # damping ratios given for modes 1.." << *f.modes << "\n";
    y << "  damping_ratio: "
      << (f.damping_for_every_mode ? yaml_number(f.damping_ratio.front()) : yaml_list(f.damping_ratio)) << "\n";
  }
  if (f.clamp_angle)
    y << "  clamp_angle: " << yaml_number(*f.clamp_angle) << "\n";
  else
    y << "  clamp_angle: 0            # NOT identified: a placeholder; --load keeps the config's clamp_angle\n";
  if (id) {
    y << "identification:\n";
    if (!id->tool.empty()) y << "  tool: " << yaml_quoted(id->tool) << "\n";
    if (!id->status.empty()) y << "  status: " << yaml_quoted(id->status) << "\n";
    if (!id->sources.empty()) {
      y << "  sources:\n";
      for (const auto& s : id->sources)
        y << "    - {file: " << yaml_quoted(s.file) << ", tip_mass: " << yaml_number(s.tip_mass)
          << ", tip_position: " << yaml_number(s.tip_position) << "}\n";
    }
    const auto number = [&y](const char* key, const std::optional<double>& v) {
      if (v) y << "  " << key << ": " << yaml_number(*v) << "\n";
    };
    number("EI_sigma", id->EI_sigma);
    number("rhoA_sigma", id->rhoA_sigma);
    number("correlation", id->correlation);
    if (!id->damping_ratio_sigma.empty()) y << "  damping_ratio_sigma: " << yaml_list(id->damping_ratio_sigma) << "\n";
    number("chi2", id->chi2);
    if (id->dof) y << "  dof: " << *id->dof << "\n";
  }
  return y.str();
}

void write_load_file(const std::string& path, const LoadFile& file) { write_file_atomic(path, load_file_text(file)); }

// ---- writing a system file

std::string system_file_text(const SystemFile& file, const std::string& comment, const std::string& description) {
  const SystemConfig& c = file.system;
  const control::ControlGains& g = file.gains;
  std::ostringstream y;
  y << yaml_comment(comment);
  if (!description.empty()) y << "description: " << yaml_quoted(description) << "\n";
  y << "gravity: " << yaml_number(c.gravity) << "\narm:\n  links:\n";
  for (const LinkConfig& l : c.links)
    y << "    - {mass: " << yaml_number(l.mass) << ", length: " << yaml_number(l.length)
      << ", com: " << yaml_number(l.com) << ", inertia: " << yaml_number(l.inertia) << "}\n";
  if (!c.torque_limit.empty()) y << "  torque_limit: " << yaml_list(c.torque_limit) << "\n";
  y << "load:\n  length: " << yaml_number(c.load.length) << "\n  EI: " << yaml_number(c.load.EI)
    << "\n  rhoA: " << yaml_number(c.load.rhoA) << "\n  clamp_angle: " << yaml_number(c.load.clamp_angle)
    << "\n  modes: " << c.load.modes << "\n  damping_ratio: " << yaml_list(c.load.damping_ratio) << "\n";
  y << "aerial_robots:" << (c.aerial_robots.empty() ? " []" : "") << "\n";
  for (const AerialRobotConfig& r : c.aerial_robots)
    y << "  - {mass: " << yaml_number(r.mass) << ", position: " << yaml_number(r.position)
      << ", thrust_min: " << yaml_number(r.thrust_min) << ", thrust_max: " << yaml_number(r.thrust_max) << "}\n";
  y << "control:\n  Ke: " << yaml_list(g.Ke) << "\n  De: " << yaml_list(g.De)
    << "\n  attitude_gain: " << yaml_number(g.attitude_gain) << "\n  lqr_q_velocity: " << yaml_number(g.lqr_q_velocity)
    << "\n  lqr_q_deflection: " << yaml_number(g.lqr_q_deflection) << "\n  lqr_r_thrust: " << yaml_number(g.lqr_r_thrust)
    << "\n  nominal_pose: " << yaml_list(g.nominal_pose) << "\n  elbow: " << g.elbow
    << "\n  null_space_damping: " << yaml_number(g.null_space_damping) << "\n";
  return y.str();
}

void write_system_file(const std::string& path, const SystemFile& file, const std::string& comment,
                       const std::string& description) {
  write_file_atomic(path, system_file_text(file, comment, description));
}

}  // namespace magmas::io
