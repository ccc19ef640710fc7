#include "magmas/identification/free_decay.hpp"

#include <cmath>
#include <random>
#include <sstream>

#include "magmas/core/error.hpp"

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
  auto bad = [](const std::string& field, double v, const std::string& expected) {
    std::ostringstream s;
    s << "free-decay spec: " << field << " = " << v << ", expected " << expected;
    throw InputError(s.str());
  };
  const double length = spec.beam.length;
  if (spec.modes < 1 || spec.modes > 30) bad("modes", spec.modes, "1..30");
  if (spec.damping_ratio.size() != 1 && static_cast<int>(spec.damping_ratio.size()) != spec.modes)
    bad("damping_ratio (count)", static_cast<double>(spec.damping_ratio.size()), "1 or one per mode");
  for (double z : spec.damping_ratio)
    if (!(z >= 0.0 && z < 1.0)) bad("damping_ratio", z, "in [0, 1)");
  if (spec.sensors.empty()) bad("sensors (count)", 0, ">= 1");
  if (!(spec.duration > 0.0) || !std::isfinite(spec.duration)) bad("duration", spec.duration, "> 0 s");
  if (!(spec.sample_rate > 0.0) || !std::isfinite(spec.sample_rate)) bad("sample_rate", spec.sample_rate, "> 0 Hz");
  if (!(spec.noise_relative >= 0.0) || !std::isfinite(spec.noise_relative)) bad("noise_relative", spec.noise_relative, ">= 0");
  if (!std::isfinite(spec.tap_impulse)) bad("tap_impulse", spec.tap_impulse, "a finite impulse, N s");
  const ModalBeam beam = ModalBeam::build(spec.beam, spec.masses, spec.modes);
  const double tap = spec.tap_position > 0.0 ? spec.tap_position : length;
  if (!(tap <= length)) bad("tap_position", tap, "in (0, L]");
  for (const auto& s : spec.sensors)
    if (!(s.position > 0.0 && s.position <= length)) bad("sensor position", s.position, "in (0, L]");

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
