#include "magmas/io/system_file.hpp"

#include <algorithm>
#include <cmath>

#include "magmas/core/error.hpp"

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

}  // namespace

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
  load.reject_unknown({"length", "EI", "rhoA", "clamp_angle", "modes", "damping_ratio"});
  c.load.length = load.get_positive("length");
  c.load.EI = load.get_positive("EI");
  c.load.rhoA = load.get_positive("rhoA");
  c.load.clamp_angle = load["clamp_angle"].as_double();
  c.load.modes = load["modes"].int_in_range(0, 30);
  const Node damping = load["damping_ratio"];
  c.load.damping_ratio = damping.as_double_list();
  if (damping.is_scalar()) c.load.damping_ratio.assign(c.load.modes, c.load.damping_ratio[0]);
  if (static_cast<int>(c.load.damping_ratio.size()) != c.load.modes)
    damping.fail("expected a single damping ratio or one per mode (" + std::to_string(c.load.modes) +
                 "), found " + damping.value_text());
  for (double z : c.load.damping_ratio)
    if (!(z >= 0.0)) damping.fail("expected damping ratios >= 0, found " + damping.value_text());

  if (auto robots = root.optional("aerial_robots")) {
    for (const Node& r : robots->elements()) {
      r.reject_unknown({"mass", "position", "thrust_min", "thrust_max"});
      AerialRobotConfig rc;
      rc.mass = r.get_positive("mass");
      rc.position = r["position"].as_double();
      if (!(rc.position > 0.0 && rc.position <= c.load.length))
        r["position"].fail("expected a position in (0, load.length = " + std::to_string(c.load.length) +
                           "] m, found " + r["position"].value_text());
      for (const auto& other : c.aerial_robots)
        if (std::abs(other.position - rc.position) < 1e-9 * c.load.length)
          r["position"].fail("two aerial robots at one position (" + r["position"].value_text() + " m)");
      rc.thrust_min = r.get_double_or("thrust_min", 0.0);
      rc.thrust_max = r.get_double_or("thrust_max", 3.0 * rc.mass * 9.81);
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

SystemFile parse_system_file(const std::string& text, const std::string& source) {
  return read_system_file(Node::load_string(text, source));
}

SystemFile load_system_file(const std::string& path) { return read_system_file(Node::load_file(path)); }

SystemConfig load_system(const std::string& path) { return load_system_file(path).system; }

SystemConfig parse_system(const std::string& text, const std::string& source) {
  return parse_system_file(text, source).system;
}

}  // namespace magmas::io
