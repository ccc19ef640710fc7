#include "magmas/identification/tap_test.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include "magmas/core/error.hpp"
#include "magmas/model/system_config.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/model/magmas_model.hpp"
#include "magmas/sim/simulator.hpp"
#include "spec_checks.hpp"

namespace magmas::identification {
namespace {


[[noreturn]] void bad(const std::string& field, double v, const std::string& expected) {
  detail::bad_spec("tap-test spec", field, v, expected);
}

/// Samples the load's sensors at the simulator's controller ticks from the
/// record's start on (see the header); the rig is free (zero inputs).
class SensorObserver final : public sim::Observer {
 public:
  SensorObserver(const MagmasModel& model, const std::vector<Sensor>& sensors, double start, int samples)
      : model_(model), data_(model), start_(start), signals_(Eigen::MatrixXd::Zero(samples, static_cast<int>(sensors.size()))),
        gain_(static_cast<int>(sensors.size()), model.m()), acceleration_(sensors.size()),
        u_(Eigen::VectorXd::Zero(model.nu())) {
    for (std::size_t c = 0; c < sensors.size(); ++c) {
      const int derivative = sensors[c].kind == SensorKind::kCurvature ? 2 : 0;
      gain_.row(static_cast<Eigen::Index>(c)) = model.beam().shape_row(sensors[c].position, derivative).transpose();
      acceleration_[c] = sensors[c].kind == SensorKind::kAcceleration;
    }
  }

  void on_tick(double t, const sim::SimState& state, const sim::Command&, const sim::Command&) override {
    // Ticks are on the grid j / rate; the tolerance absorbs its rounding.
    if (t < start_ - 1e-9 || count_ >= signals_.rows()) return;
    const int n = model_.n(), m = model_.m();
    bool need_acc = false;
    for (bool a : acceleration_) need_acc = need_acc || a;
    if (need_acc) forward_dynamics<double>(model_, data_, state.q, state.qdot, u_, state.theta_ar);
    for (Eigen::Index c = 0; c < signals_.cols(); ++c)
      signals_(count_, c) = acceleration_[static_cast<std::size_t>(c)] ? gain_.row(c).dot(data_.qddot.segment(n, m))
                                                                        : gain_.row(c).dot(state.q.segment(n, m));
    if (count_ == 0) first_time_ = t;
    ++count_;
  }

  Eigen::Index count() const { return count_; }
  double first_time() const { return first_time_; }
  const Eigen::MatrixXd& signals() const { return signals_; }

 private:
  const MagmasModel& model_;
  MagmasData<double> data_;
  double start_;
  Eigen::MatrixXd signals_;
  Eigen::MatrixXd gain_;  // sensor reading per unit modal coordinate (or acceleration), C x m
  std::vector<bool> acceleration_;
  Eigen::VectorXd u_;
  Eigen::Index count_ = 0;
  double first_time_ = 0.0;
};

}  // namespace

VibrationRecord simulate_tap_test(const TapTestSpec& spec, const std::string& source) {
  const double length = spec.beam.length;
  const double tap = detail::check_record_spec("tap-test spec", length, spec.modes, spec.damping_ratio, spec.sensors,
                                               spec.tap_position, spec.duration, spec.sample_rate, spec.noise_relative);
  for (const auto& pm : spec.masses)
    if (!(pm.mass > 0.0) || !std::isfinite(pm.mass)) bad("masses[].mass", pm.mass, "> 0 kg");
  if (!(spec.tap_force != 0.0) || !std::isfinite(spec.tap_force)) bad("tap_force", spec.tap_force, "a non-zero force, N");
  if (!(spec.tap_duration > 0.0) || !std::isfinite(spec.tap_duration)) bad("tap_duration", spec.tap_duration, "> 0 s");
  if (!(spec.dt > 0.0) || !std::isfinite(spec.dt)) bad("dt", spec.dt, "> 0 s");
  if (!(spec.rig_length > 0.0) || !std::isfinite(spec.rig_length)) bad("rig_length", spec.rig_length, "> 0 m");
  if (!(spec.rig_inertia > 0.0) || !std::isfinite(spec.rig_inertia)) bad("rig_inertia", spec.rig_inertia, "> 0 kg m^2");

  // 1. The rig as a MAGMaS: one massive link, the load, the point masses as
  //    zero-thrust aerial robots (sorted by position, as SystemConfig requires).
  SystemConfig cfg;
  cfg.source = source;
  cfg.gravity = 0.0;
  // Inertia about the joint = m com^2 + I_c; all of it in I_c with a small link mass.
  const double rig_mass = 1.0;
  cfg.links = {{rig_mass, spec.rig_length, 0.5 * spec.rig_length,
                std::max(0.0, spec.rig_inertia - rig_mass * 0.25 * spec.rig_length * spec.rig_length)}};
  cfg.load.length = length;
  cfg.load.EI = spec.beam.EI;
  cfg.load.rhoA = spec.beam.rhoA;
  cfg.load.clamp_angle = 0.0;
  cfg.load.modes = spec.modes;
  cfg.load.damping_ratio = spec.damping_ratio.size() == 1 ? std::vector<double>(spec.modes, spec.damping_ratio[0])
                                                          : spec.damping_ratio;
  std::vector<PointMass> masses = spec.masses;
  std::sort(masses.begin(), masses.end(), [](const PointMass& a, const PointMass& b) { return a.position < b.position; });
  for (const auto& pm : masses) cfg.aerial_robots.push_back({pm.mass, pm.position, 0.0, 1.0});
  const MagmasModel model = MagmasModel::build(cfg);

  // 2. Simulation: the pulse, then the free decay sampled at the controller ticks.
  const double rate = spec.sample_rate;
  const int samples = static_cast<int>(std::floor(spec.duration * rate + 1e-9));
  if (samples < 16) bad("duration x sample_rate", spec.duration * rate, ">= 16 samples");
  const double start = std::ceil(spec.tap_duration * rate - 1e-9) / rate;  // first tick at or after the pulse
  sim::SimulationOptions so;
  so.duration = start + (samples - 0.5) / rate;
  so.dt = std::min(spec.dt, 1.0 / rate);
  so.control_rate = rate;
  sim::ForcePulse pulse;
  pulse.position = tap;
  pulse.force = Eigen::Vector2d(0.0, spec.tap_force);
  pulse.start = 0.0;
  pulse.duration = spec.tap_duration;
  so.pulses = {pulse};
  sim::Simulator simulator(model, so);
  SensorObserver recorder(model, spec.sensors, start, samples);
  sim::ConstantInput free_rig(sim::Command::zero(model));
  sim::SimState s0 = sim::SimState::zero(model);
  const sim::SimulationResult r = simulator.run(s0, free_rig, &recorder);
  if (!r.ok()) throw NumericalError("simulate_tap_test (" + source + "): the simulation failed: " + r.message);
  if (recorder.count() != samples)
    throw NumericalError("simulate_tap_test (" + source + "): recorded " + std::to_string(recorder.count()) +
                         " samples, expected " + std::to_string(samples));

  // 3. The record, with noise.
  VibrationRecord rec;
  rec.source = source;
  rec.start_time = recorder.first_time();
  rec.sample_interval = 1.0 / rate;
  rec.signals = recorder.signals();
  for (const auto& s : spec.sensors) rec.channel_names.push_back(sensor_channel_name(s));
  if (spec.noise_relative > 0.0) {
    std::mt19937_64 rng(spec.seed);
    std::normal_distribution<double> normal(0.0, 1.0);
    for (int c = 0; c < rec.channels(); ++c) {
      const double rms = std::sqrt(rec.signals.col(c).squaredNorm() / samples);
      for (int k = 0; k < samples; ++k) rec.signals(k, c) += spec.noise_relative * rms * normal(rng);
    }
  }
  return rec;
}

}  // namespace magmas::identification
