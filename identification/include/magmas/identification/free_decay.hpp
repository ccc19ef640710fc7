#pragma once
/// \file free_decay.hpp
/// Synthetic free-decay (hammer-tap) records of a clamped beam with point masses, by
/// modal superposition of lib's modal model (magmas::ModalBeam, paper eqs. (2)-(8)):
///
///   delta_i(t) = J phi_i(x_tap) / omega_d,i  exp(-zeta_i omega_i t) sin(omega_d,i t),
///   omega_d,i = omega_i sqrt(1 - zeta_i^2),
///
/// the response of each mode (unit modal mass) to an impulse J at x_tap at t = 0, and a
/// sensor at x reads w(x,t) = Phi(x) delta(t) (deflection, m), Phi''(x) delta(t)
/// (curvature, 1/m; a strain gauge reads (h/2) times it) or Phi(x) delta''(t)
/// (acceleration, m/s^2). White Gaussian noise (fixed seed) of `noise_relative` times
/// each noise-free channel's RMS is added. It is the forward model of the tests, of the
/// shipped example records and of the benchmark; the multibody simulator can replace
/// it later without changing the identification.
/// Units: SI (m, kg, s, N s).
#include <cstdint>
#include <string>
#include <vector>

#include "magmas/beam/modal_beam.hpp"
#include "magmas/identification/vibration_record.hpp"

namespace magmas::identification {

enum class SensorKind { kDeflection, kCurvature, kAcceleration };

struct Sensor {
  double position = 0.0;  ///< m from the clamp, in (0, L]
  SensorKind kind = SensorKind::kDeflection;
};

/// The name of a channel: "deflection_2.5m", "curvature_0.25m", "acceleration_1.25m".
std::string sensor_channel_name(const Sensor& sensor);

struct FreeDecaySpec {
  BeamProperties beam;
  std::vector<PointMass> masses;      ///< tip mass, aerial robots (known in the fit)
  int modes = 4;                      ///< modes superposed (>= 1)
  std::vector<double> damping_ratio;  ///< zeta per mode (one value: all modes), in [0, 1)
  double tap_position = 0.0;          ///< m, in (0, L] (0: the tip)
  double tap_impulse = 0.1;           ///< N s
  std::vector<Sensor> sensors;        ///< channels, >= 1
  double duration = 20.0;             ///< s
  double sample_rate = 500.0;         ///< Hz
  double noise_relative = 0.01;       ///< noise RMS / channel RMS, >= 0
  std::uint64_t seed = 1;
};

/// The record (source = `source`), channel names like "deflection_2.5m". Throws
/// InputError naming the field for out-of-range specs (and ModalBeam's errors).
VibrationRecord simulate_free_decay(const FreeDecaySpec& spec, const std::string& source = "simulated");

}  // namespace magmas::identification
