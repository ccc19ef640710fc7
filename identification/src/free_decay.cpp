#include "magmas/identification/free_decay.hpp"

#include <cmath>
#include <random>
#include <sstream>

#include "magmas/core/error.hpp"
#include "spec_checks.hpp"

namespace magmas::identification {

std::string sensor_channel_name(const Sensor& sensor) {
  std::ostringstream name;
  name << (sensor.kind == SensorKind::kDeflection   ? "deflection_"
           : sensor.kind == SensorKind::kCurvature ? "curvature_"
                                                    : "acceleration_")
       << sensor.position << "m";
  return name.str();
}

VibrationRecord simulate_free_decay(const FreeDecaySpec& spec, const std::string& source) {
  const double length = spec.beam.length;
  const double tap = detail::check_record_spec("free-decay spec", length, spec.modes, spec.damping_ratio, spec.sensors,
                                               spec.tap_position, spec.duration, spec.sample_rate, spec.noise_relative);
  if (!std::isfinite(spec.tap_impulse)) detail::bad_spec("free-decay spec", "tap_impulse", spec.tap_impulse, "a finite impulse, N s");
  const ModalBeam beam = ModalBeam::build(spec.beam, spec.masses, spec.modes);

  const int n = static_cast<int>(std::floor(spec.duration * spec.sample_rate));
  const int channels = static_cast<int>(spec.sensors.size());
  const int modes = beam.modes();
  VibrationRecord rec;
  rec.source = source;
  rec.start_time = 0.0;
  rec.sample_interval = 1.0 / spec.sample_rate;
  rec.signals.setZero(n, channels);
  Eigen::MatrixXd gain(channels, modes);  // sensor reading per unit modal coordinate
  for (int c = 0; c < channels; ++c) {
    const auto& s = spec.sensors[c];
    const int derivative = s.kind == SensorKind::kCurvature ? 2 : 0;
    gain.row(c) = beam.shape_row(s.position, derivative).transpose();
    rec.channel_names.push_back(sensor_channel_name(s));
  }
  const Eigen::VectorXd phi_tap = beam.shape_row(tap);
  for (int i = 0; i < modes; ++i) {
    const double zeta = spec.damping_ratio.size() == 1 ? spec.damping_ratio[0] : spec.damping_ratio[i];
    const double wn = beam.omega()[i];
    const double wd = wn * std::sqrt(1.0 - zeta * zeta);
    const double sigma = zeta * wn;
    const double amp = spec.tap_impulse * phi_tap[i] / wd;
    for (int k = 0; k < n; ++k) {
      const double t = k * rec.sample_interval;
      const double e = amp * std::exp(-sigma * t);
      const double sn = std::sin(wd * t), cs = std::cos(wd * t);
      const double disp = e * sn;
      const double acc = e * ((sigma * sigma - wd * wd) * sn - 2.0 * sigma * wd * cs);
      for (int c = 0; c < channels; ++c)
        rec.signals(k, c) += gain(c, i) * (spec.sensors[c].kind == SensorKind::kAcceleration ? acc : disp);
    }
  }
  if (spec.noise_relative > 0.0) {
    std::mt19937_64 rng(spec.seed);
    std::normal_distribution<double> normal(0.0, 1.0);
    for (int c = 0; c < channels; ++c) {
      const double rms = std::sqrt(rec.signals.col(c).squaredNorm() / std::max(1, n));
      for (int k = 0; k < n; ++k) rec.signals(k, c) += spec.noise_relative * rms * normal(rng);
    }
  }
  return rec;
}

}  // namespace magmas::identification
