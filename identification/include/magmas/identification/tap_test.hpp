#pragma once
/// \file tap_test.hpp
/// A simulated hammer-tap test of the load, by the project's multibody simulator
/// (magmas::sim::Simulator on the MAGMaS model of eq. (10)): the forward model of the
/// round-trip tests and of the example records in experiments/data/.
///
/// The rig: the load clamped (clamp angle 0) to the end of a single massive link
/// (`rig_length`, `rig_inertia` about its joint) that stands in for a fixed clamp; the
/// known point masses are aerial robots with zero thrust (passive point masses, as a
/// test rig's tip mass). The rig's finite inertia couples with the load's vibration:
/// the frequency shift is of the order of (load's rotational inertia about the rig
/// joint) / rig_inertia, about 1e-5 with the default 1e6 kg m^2 (checked by the tests
/// against ModalBeam). Gravity is 0: the test is in the horizontal plane, so the beam
/// vibrates about its straight shape (a vertical test would only add a static offset,
/// which the spectrum's detrend removes).
///
/// The tap: a world-frame force `tap_force` (N, along y: perpendicular to the load)
/// on the load at `tap_position` during [0, tap_duration) (a ForcePulse; a short pulse
/// excites the modes below ~1 / (2 tap_duration)). The record starts at the first
/// sample at or after the pulse's end (a free decay, as spectrum.hpp assumes) and
/// samples every 1 / sample_rate s: the simulator's controller ticks (control_rate =
/// sample_rate; RK4 with step min(dt, 1/sample_rate)) read the state.
///
/// Channels, per Sensor (free_decay.hpp), in the load frame: deflection w(x) = Phi(x)
/// delta (m), curvature Phi''(x) delta (1/m; a strain gauge reads (h/2) times it) or
/// acceleration Phi(x) deltaddot (m/s^2, deltaddot from forward_dynamics at the
/// sample). White Gaussian noise (std::mt19937_64, `seed`) of `noise_relative` times
/// each noise-free channel's RMS is added.
/// Units: SI (m, kg, s, N, kg m^2).
#include <cstdint>
#include <string>
#include <vector>

#include "magmas/beam/modal_beam.hpp"
#include "magmas/identification/free_decay.hpp"
#include "magmas/identification/vibration_record.hpp"

namespace magmas::identification {

struct TapTestSpec {
  BeamProperties beam;
  std::vector<PointMass> masses;      ///< known point masses on the load (mass > 0), distinct positions in (0, L]
  int modes = 4;                      ///< modes of the simulated model, 1..30
  std::vector<double> damping_ratio;  ///< zeta per mode (one value: all modes), in [0, 1)
  double tap_position = 0.0;          ///< m, in (0, L] (0: the tip)
  double tap_force = 20.0;            ///< N (non-zero)
  double tap_duration = 2e-3;         ///< s, > 0
  std::vector<Sensor> sensors;        ///< channels, >= 1
  double duration = 20.0;             ///< s of record, > 0
  double sample_rate = 500.0;         ///< Hz, > 0
  double dt = 1e-3;                   ///< RK4 step bound, s, > 0
  double noise_relative = 0.01;       ///< noise RMS / channel RMS, >= 0
  std::uint64_t seed = 1;
  double rig_length = 0.2;            ///< m, > 0
  double rig_inertia = 1e6;           ///< kg m^2 about the rig joint, > 0
};

/// The record (source = `source`; channel names like "deflection_2.5m"). Throws
/// InputError naming the field for an out-of-range spec (and the model's, the
/// simulator's errors), NumericalError if the simulation fails.
VibrationRecord simulate_tap_test(const TapTestSpec& spec, const std::string& source = "tap test");

}  // namespace magmas::identification
