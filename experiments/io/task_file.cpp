#include "magmas/io/task_file.hpp"

#include <cmath>
#include <string>
#include <vector>

#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/io/system_file.hpp"
#include "magmas/io/yaml_reader.hpp"

namespace magmas::io {

using ocp::PlanTask;
using ocp::TipWaypoint;
using ocp::Transcription;

namespace {

/// A scalar (every item) or a list of `count` values, one per joint or robot.
Eigen::VectorXd per_item(const Node& node, int count, const char* what, bool positive) {
  if (count == 0)
    node.fail(std::string("the system has no ") + what + ", found " + node.value_text() + " (remove the key)");
  std::vector<double> v = node.as_double_list();
  if (v.size() == 1 && count > 1) v.assign(count, v[0]);
  if (static_cast<int>(v.size()) != count)
    node.fail("expected a scalar or " + std::to_string(count) + " values (one per " + what + "), found " +
              std::to_string(v.size()) + " values " + node.value_text());
  for (double x : v)
    if (!std::isfinite(x) || (positive && !(x > 0.0)))
      node.fail(std::string("expected ") + (positive ? "positive " : "finite ") + "values, found " + node.value_text());
  return Eigen::Map<Eigen::VectorXd>(v.data(), count);
}

Eigen::VectorXd fixed_list(const Node& node, int lo, int hi, const char* what) {
  std::vector<double> v = node.as_double_list();
  if (static_cast<int>(v.size()) < lo || static_cast<int>(v.size()) > hi)
    node.fail(std::string("expected ") + what + ", found " + node.value_text());
  for (double x : v)
    if (!std::isfinite(x)) node.fail("expected finite values, found " + node.value_text());
  return Eigen::Map<Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

PlanTask read_task(const Node& root, const SystemConfig& sys) {
  PlanTask t;
  const int n = sys.n(), k = sys.k();
  root.reject_unknown({"transcription", "intervals", "horizon", "initial", "target", "waypoints", "weights",
                       "bounds", "elbow", "solver"});
  if (auto tr = root.optional("transcription")) {
    const std::string s = tr->as_string();
    if (s == "hermite-simpson") t.grid.transcription = Transcription::kHermiteSimpson;
    else if (s == "trapezoidal") t.grid.transcription = Transcription::kTrapezoidal;
    else tr->fail("expected hermite-simpson or trapezoidal, found '" + s + "'");
  }
  if (auto iv = root.optional("intervals")) t.grid.intervals = iv->int_in_range(1, ocp::CollocationGrid::kMaxIntervals);
  const Node hz = root["horizon"];
  t.grid.free_final_time = hz.has("free") && hz["free"].as_bool();
  if (t.grid.free_final_time)
    hz.reject_unknown({"free", "min", "max", "guess", "time_weight"});
  else
    hz.reject_unknown({"final_time", "free"});
  if (t.grid.free_final_time) {
    t.grid.final_time_min = hz.get_positive("min");
    t.grid.final_time_max = hz["max"].in_range(t.grid.final_time_min, 1e4);
    t.grid.final_time = hz.has("guess") ? hz["guess"].in_range(t.grid.final_time_min, t.grid.final_time_max)
                                   : 0.5 * (t.grid.final_time_min + t.grid.final_time_max);
    t.grid.time_weight = hz.has("time_weight") ? hz["time_weight"].non_negative() : 1.0;
  } else {
    t.grid.final_time = hz["final_time"].in_range(1e-3, 1e4);
  }
  const Node ini = root["initial"];
  ini.reject_unknown({"tip", "joint_angles"});
  if (ini.has("joint_angles") && ini.has("tip"))
    ini["tip"].fail("both `initial.tip` and `initial.joint_angles` are given (" + ini["joint_angles"].where() +
                    "): expected one of them, the arm's start given by its joint angles or by the tip position");
  if (ini.has("joint_angles")) {
    t.initial_joint_angles = per_item(ini["joint_angles"], n, "joint", false);
  } else {
    const Eigen::VectorXd tip = fixed_list(ini["tip"], 2, 3, "[x, y] or [x, y, angle] (m, m, rad)");
    t.initial_tip.head<2>() = tip.head<2>();
    t.initial_tip_has_angle = tip.size() == 3;
    if (t.initial_tip_has_angle) t.initial_tip(2) = tip(2);
  }
  const Node tg = root["target"];
  tg.reject_unknown({"tip", "tip_deflection"});
  const Eigen::VectorXd tip = fixed_list(tg["tip"], 2, 3, "[x, y] or [x, y, angle] (m, m, rad)");
  t.target_tip = tip.head<2>();
  if (tip.size() == 3) t.target_tip_angle = tip(2);
  if (tg.has("tip_deflection")) t.target_tip_deflection = tg["tip_deflection"].in_range(-1.0, 1.0);
  if (auto wp = root.optional("waypoints")) {
    for (const Node& e : wp->elements()) {
      e.reject_unknown({"time", "tip"});
      TipWaypoint w;
      w.time = e["time"].in_range(0.0, t.grid.final_time);
      if (t.grid.free_final_time) e.fail("waypoints need a fixed horizon (horizon.final_time)");
      w.position = fixed_list(e["tip"], 2, 2, "[x, y] (m)");
      t.waypoints.push_back(w);
    }
  }
  if (auto w = root.optional("weights")) {
    w->reject_unknown({"effort", "thrust_deviation", "vibration", "smoothness"});
    t.weights.effort = w->get_double_or("effort", t.weights.effort);
    t.weights.thrust_deviation = w->get_double_or("thrust_deviation", t.weights.thrust_deviation);
    t.weights.vibration = w->get_double_or("vibration", t.weights.vibration);
    t.weights.smoothness = w->get_double_or("smoothness", t.weights.smoothness);
    for (const char* key : {"effort", "thrust_deviation", "vibration", "smoothness"})
      if (w->has(key)) (*w)[key].non_negative();
  }
  t.joint_angle_lower = Eigen::VectorXd::Constant(n, -M_PI);
  t.joint_angle_upper = Eigen::VectorXd::Constant(n, M_PI);
  t.joint_velocity_max = Eigen::VectorXd::Constant(n, 5.0);
  t.torque_max = sys.torque_limit.empty() ? Eigen::VectorXd::Constant(n, 200.0)
                                          : Eigen::Map<const Eigen::VectorXd>(sys.torque_limit.data(), n).eval();
  t.thrust_max.resize(k);
  t.thrust_min.resize(k);
  for (int j = 0; j < k; ++j) {
    t.thrust_max(j) = sys.aerial_robots[j].thrust_max;
    t.thrust_min(j) = std::max(0.0, sys.aerial_robots[j].thrust_min);
  }
  if (auto b = root.optional("bounds")) {
    b->reject_unknown({"joint_angle", "joint_velocity", "torque", "thrust_max", "thrust_min", "min_height"});
    if (b->has("min_height")) t.min_height = (*b)["min_height"].in_range(-100.0, 100.0);
    if (auto ja = b->optional("joint_angle")) {
      ja->reject_unknown({"lower", "upper"});
      if (ja->has("lower")) t.joint_angle_lower = per_item((*ja)["lower"], n, "joint", false);
      if (ja->has("upper")) t.joint_angle_upper = per_item((*ja)["upper"], n, "joint", false);
      for (int i = 0; i < n; ++i)
        if (!(t.joint_angle_lower(i) < t.joint_angle_upper(i)))
          ja->fail("lower[" + std::to_string(i) + "] must be < upper[" + std::to_string(i) + "]");
    }
    if (b->has("joint_velocity")) t.joint_velocity_max = per_item((*b)["joint_velocity"], n, "joint", true);
    if (b->has("torque")) t.torque_max = per_item((*b)["torque"], n, "joint", true);
    if (b->has("thrust_max")) {
      const Eigen::VectorXd tm = per_item((*b)["thrust_max"], k, "aerial robot", true);
      for (int j = 0; j < k; ++j)
        if (tm(j) > t.thrust_max(j))
          (*b)["thrust_max"].fail("aerial robot " + std::to_string(j + 1) + ": " + format_number(tm(j)) +
                                  " N is above its limit in the system config (" + format_number(t.thrust_max(j)) +
                                  " N, aerial_robots[" + std::to_string(j) + "].thrust_max)");
      t.thrust_max = tm;
    }
    if (b->has("thrust_min")) {
      t.thrust_min = per_item((*b)["thrust_min"], k, "aerial robot", false);
      for (int j = 0; j < k; ++j)
        if (!(t.thrust_min(j) >= 0.0 && t.thrust_min(j) < t.thrust_max(j)))
          (*b)["thrust_min"].fail("expected 0 <= thrust_min < thrust_max");
    }
  }
  for (int j = 0; j < k; ++j)
    if (!(t.thrust_min(j) < t.thrust_max(j)))
      throw InputError(root.where() + ": aerial robot " + std::to_string(j + 1) + ": thrust_min = " +
                       format_number(t.thrust_min(j)) + " N is not below thrust_max = " +
                       format_number(t.thrust_max(j)) + " N (bounds.thrust_min / bounds.thrust_max)");
  if (auto e = root.optional("elbow")) {
    t.elbow = e->as_int();
    if (t.elbow != 1 && t.elbow != -1) e->fail("expected 1 (elbow up) or -1 (elbow down), found " + e->value_text());
  }
  if (auto s = root.optional("solver")) {
    s->reject_unknown({"hessian", "max_iterations", "tolerance", "mu_strategy", "scaling"});
    if (auto h = s->optional("hessian")) {
      const std::string v = h->as_string();
      if (v == "exact") t.solver.exact_hessian = true;
      else if (v == "limited-memory") t.solver.exact_hessian = false;
      else h->fail("expected exact or limited-memory, found '" + v + "'");
    }
    if (auto mi = s->optional("max_iterations")) t.solver.max_iterations = mi->int_in_range(0, 100000);
    if (auto tol = s->optional("tolerance")) t.solver.tolerance = tol->in_range(1e-14, 1e-1);
    if (auto mu = s->optional("mu_strategy")) {
      const std::string v = mu->as_string();
      if (v != "monotone" && v != "adaptive") mu->fail("expected monotone or adaptive, found '" + v + "'");
      t.solver.mu_strategy = v;
    }
    if (auto sc = s->optional("scaling")) {
      const std::string v = sc->as_string();
      if (v != "gradient-based" && v != "none") sc->fail("expected gradient-based or none, found '" + v + "'");
      t.solver.nlp_scaling_method = v;
    }
  }
  return t;
}

}  // namespace

PlanTask load_task(const std::string& path, const SystemConfig& system) {
  PlanTask t = with_yaml_places(path, [&] { return read_task(load_yaml_file(path, "a task file (YAML)"), system); });
  t.source = path;
  return t;
}

PlanTask parse_task(const std::string& yaml, const SystemConfig& system, const std::string& source) {
  PlanTask t = with_yaml_places(source, [&] { return read_task(Node::load_string(yaml, source), system); });
  t.source = source;
  return t;
}

}  // namespace magmas::io
