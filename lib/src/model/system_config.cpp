#include "magmas/model/system_config.hpp"

#include <cmath>
#include <sstream>

#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"

namespace magmas {

namespace {

std::string fail(const SystemConfig& c, const std::string& key, const std::string& msg) {
  return (c.source.empty() ? std::string("config") : c.source) + ": key `" + key + "`: " + msg;
}

ValidationError require_positive(const SystemConfig& c, const std::string& key, double v) {
  if (!(std::isfinite(v) && v > 0.0)) return fail(c, key, "expected a positive number, found " + format_number(v));
  return std::nullopt;
}

/// The ranges the models can handle (system_config.hpp, README "Configuration"), checked after
/// the signs: every mass against the load's mass rhoA L, and the load's modal frequencies.
ValidationError physical_ranges(const SystemConfig& c) {
  const double load_mass = c.load.rhoA * c.load.length;
  if (!std::isfinite(load_mass))  // rhoA and length are each finite, their product overflowed
    return fail(c, "load.rhoA", "rhoA = " + format_number(c.load.rhoA) + " kg/m over length " +
                                    format_number(c.load.length) +
                                    " m gives an infinite load mass rhoA L: expected a finite mass");
  const auto ratio = [&](const std::string& key, double mass) -> ValidationError {
    const double r = mass / load_mass;
    if (std::isfinite(r) && r >= kMinMassRatio && r <= kMaxMassRatio) return std::nullopt;
    return fail(c, key, format_number(mass) + " kg is " + format_number(r, 3) + " times the load's mass rhoA L = " +
                            format_number(load_mass) + " kg: expected a ratio in [" + format_number(kMinMassRatio) +
                            ", " + format_number(kMaxMassRatio) +
                            "] (the mass matrix's condition number grows as the ratio: beyond it the "
                            "accelerations keep fewer than 7 significant digits)");
  };
  for (std::size_t i = 0; i < c.links.size(); ++i)
    if (auto e = ratio("arm.links[" + std::to_string(i) + "].mass", c.links[i].mass)) return e;
  for (std::size_t i = 0; i < c.aerial_robots.size(); ++i)
    if (auto e = ratio("aerial_robots[" + std::to_string(i) + "].mass", c.aerial_robots[i].mass)) return e;
  // The bare clamped-free beam's frequencies omega_i = (beta_i L)^2 sqrt(EI / (rhoA L^4)),
  // beta_1 L = 1.8751, beta_i L ~ (i - 1/2) pi; the robots (within the mass ratios) move them
  // by a bounded factor.
  const double scale = std::sqrt(c.load.EI / c.load.rhoA) / (c.load.length * c.load.length);
  const double lowest = 1.8751 * 1.8751 * scale;
  const double z_top = c.load.modes <= 1 ? 1.8751 : (c.load.modes - 0.5) * 3.14159265358979;
  const double highest = z_top * z_top * scale;
  if (!(std::isfinite(lowest) && lowest >= kMinModalFrequency))
    return fail(c, "load.EI", "EI = " + format_number(c.load.EI) + " N m^2 with rhoA = " + format_number(c.load.rhoA) +
                                  " kg/m and length " + format_number(c.load.length) +
                                  " m gives a first modal frequency of " + format_number(lowest, 3) +
                                  " rad/s: expected >= " + format_number(kMinModalFrequency) +
                                  " rad/s (a slower mode does not vibrate within any run; the load is a rigid "
                                  "body there: use load.modes: 0)");
  if (c.load.modes > 0 && !(std::isfinite(highest) && highest <= kMaxModalFrequency))
    return fail(c, "load.EI", "EI = " + format_number(c.load.EI) + " N m^2 with rhoA = " + format_number(c.load.rhoA) +
                                  " kg/m and length " + format_number(c.load.length) + " m gives mode " +
                                  std::to_string(c.load.modes) + " at " + format_number(highest, 3) +
                                  " rad/s: expected <= " + format_number(kMaxModalFrequency) +
                                  " rad/s (RK4 would need more than 2000 substeps per 1 ms step, the adaptive "
                                  "integrator steps below 1 us; use fewer load.modes)");
  return std::nullopt;
}

}  // namespace

ValidationError SystemConfig::validate() const {
  if (!(std::isfinite(gravity) && gravity >= 0.0 && gravity <= kMaxGravity))
    return fail(*this, "gravity", "expected a number in [0, " + format_number(kMaxGravity) + "] (m/s^2), found " +
                                      format_number(gravity));
  if (links.empty()) return fail(*this, "arm.links", "expected at least one link");
  for (std::size_t i = 0; i < links.size(); ++i) {
    const std::string p = "arm.links[" + std::to_string(i) + "]";
    if (auto e = require_positive(*this, p + ".mass", links[i].mass)) return e;
    if (auto e = require_positive(*this, p + ".length", links[i].length)) return e;
    if (!(links[i].com >= 0.0 && links[i].com <= links[i].length))
      return fail(*this, p + ".com", "expected a distance in [0, length = " + format_number(links[i].length) + "] m, found " +
                                  format_number(links[i].com));
    if (!(std::isfinite(links[i].inertia) && links[i].inertia >= 0.0))
      return fail(*this, p + ".inertia", "expected a number >= 0 (kg m^2), found " + format_number(links[i].inertia));
  }
  if (!torque_limit.empty() && torque_limit.size() != links.size())
    return fail(*this, "arm.torque_limit",
         "expected one limit per link (" + std::to_string(links.size()) + "), found " +
             std::to_string(torque_limit.size()));
  for (std::size_t i = 0; i < torque_limit.size(); ++i)
    if (!(torque_limit[i] > 0.0))
      return fail(*this, "arm.torque_limit[" + std::to_string(i) + "]", "expected a positive torque (N m), found " +
                                                                    format_number(torque_limit[i]));
  if (auto e = require_positive(*this, "load.length", load.length)) return e;
  if (auto e = require_positive(*this, "load.EI", load.EI)) return e;
  if (auto e = require_positive(*this, "load.rhoA", load.rhoA)) return e;
  if (!std::isfinite(load.clamp_angle)) return fail(*this, "load.clamp_angle", "expected a finite angle in rad");
  if (load.modes < 0 || load.modes > 30)
    return fail(*this, "load.modes", "expected a whole number in 0..30, found " + std::to_string(load.modes));
  if (static_cast<int>(load.damping_ratio.size()) != load.modes)
    return fail(*this, "load.damping_ratio",
         "expected one damping ratio per mode (" + std::to_string(load.modes) + "), found " +
             std::to_string(load.damping_ratio.size()));
  for (std::size_t i = 0; i < load.damping_ratio.size(); ++i)
    if (!(std::isfinite(load.damping_ratio[i]) && load.damping_ratio[i] >= 0.0))
      return fail(*this, "load.damping_ratio[" + std::to_string(i) + "]",
           "expected a damping ratio >= 0, found " + format_number(load.damping_ratio[i]));
  for (std::size_t i = 0; i < aerial_robots.size(); ++i) {
    const std::string p = "aerial_robots[" + std::to_string(i) + "]";
    const auto& r = aerial_robots[i];
    if (auto e = require_positive(*this, p + ".mass", r.mass)) return e;
    if (!(r.position > 0.0 && r.position <= load.length))
      return fail(*this, p + ".position",
           "expected a position in (0, load.length = " + format_number(load.length) + "] m, found " + format_number(r.position));
    if (!(std::isfinite(r.thrust_min) && std::isfinite(r.thrust_max) && r.thrust_max > r.thrust_min))
      return fail(*this, p + ".thrust_max",
           "expected thrust_max > thrust_min, found [" + format_number(r.thrust_min) + ", " + format_number(r.thrust_max) + "] N");
    for (std::size_t j = 0; j < i; ++j)
      if (std::abs(aerial_robots[j].position - r.position) < 1e-9 * load.length)
        return fail(*this, p + ".position",
             "two aerial robots at one position (" + format_number(r.position) + " m): aerial_robots[" +
                 std::to_string(j) + "] is there already");
  }
  return physical_ranges(*this);
}

SystemConfig paper_system() {
  SystemConfig c;
  c.gravity = 9.81;
  for (int i = 0; i < 3; ++i) c.links.push_back({4.0, 0.4, 0.2, 4.0 * 0.4 * 0.4 / 12.0});
  c.load.length = 2.5;
  c.load.EI = 51.3;
  c.load.rhoA = 0.205;
  c.load.clamp_angle = 0.0;
  c.load.modes = 2;
  c.load.damping_ratio = {0.0, 0.0};
  c.aerial_robots.push_back({1.0, 2.5, 0.0, 3.0 * 1.0 * 9.81});
  c.source = "paper_system()";
  return c;
}

}  // namespace magmas
