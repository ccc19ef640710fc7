#pragma once
// Internal to magmas_identification: the checks shared by the synthetic-record specs
// (free_decay.hpp's FreeDecaySpec, tap_test.hpp's TapTestSpec).
#include <cmath>
#include <string>
#include <vector>

#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/identification/free_decay.hpp"

namespace magmas::identification::detail {

/// InputError "<spec>: <field> = <value>, expected <expected>".
[[noreturn]] inline void bad_spec(const std::string& spec, const std::string& field, double v, const std::string& expected) {
  throw InputError(spec + ": " + field + " = " + format_number(v, 6) + ", expected " + expected);
}

/// Modes 1..30, damping ratios (one, or one per mode, in [0, 1)), sensors (>= 1, in
/// (0, L]), record duration and rate (> 0), noise (>= 0); returns the tap position
/// (0 means the tip), checked in (0, L].
inline double check_record_spec(const std::string& spec, double length, int modes, const std::vector<double>& damping,
                                const std::vector<Sensor>& sensors, double tap_position, double duration,
                                double sample_rate, double noise_relative) {
  if (modes < 1 || modes > 30) bad_spec(spec, "modes", modes, "1..30");
  if (damping.size() != 1 && static_cast<int>(damping.size()) != modes)
    bad_spec(spec, "damping_ratio (count)", static_cast<double>(damping.size()), "1 or one per mode");
  for (double z : damping)
    if (!(z >= 0.0 && z < 1.0)) bad_spec(spec, "damping_ratio", z, "in [0, 1)");
  if (sensors.empty()) bad_spec(spec, "sensors (count)", 0, ">= 1");
  for (const auto& s : sensors)
    if (!(s.position > 0.0 && s.position <= length)) bad_spec(spec, "sensor position", s.position, "in (0, L]");
  if (!(duration > 0.0) || !std::isfinite(duration)) bad_spec(spec, "duration", duration, "> 0 s");
  if (!(sample_rate > 0.0) || !std::isfinite(sample_rate)) bad_spec(spec, "sample_rate", sample_rate, "> 0 Hz");
  if (!(noise_relative >= 0.0) || !std::isfinite(noise_relative)) bad_spec(spec, "noise_relative", noise_relative, ">= 0");
  const double tap = tap_position > 0.0 ? tap_position : length;
  if (!(tap <= length) || !std::isfinite(tap)) bad_spec(spec, "tap_position", tap, "in (0, L]");
  return tap;
}

}  // namespace magmas::identification::detail
