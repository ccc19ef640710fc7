// Records that are not one clean free decay (spectrum.hpp, steps 8 and the record
// checks): two hammer taps, a clipped sensor, a mains line, and what is not a mode.
// Truth: the modal model (model_frequencies_hz) of the simulated load; records by modal
// superposition (free_decay.hpp), noise as a fraction of each channel's RMS.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "magmas/core/error.hpp"
#include "magmas/identification/beam_fit.hpp"
#include "magmas/identification/free_decay.hpp"
#include "magmas/identification/spectrum.hpp"

using magmas::BeamProperties;
using magmas::InputError;
using magmas::PointMass;
using namespace magmas::identification;
using ::testing::HasSubstr;

namespace {

const BeamProperties kPaper{2.5, 51.3, 0.205};  // the paper's load (Sec. V)

FreeDecaySpec tap(double tip_mass, int modes, double duration, double rate, double noise, std::uint64_t seed) {
  FreeDecaySpec s;
  s.beam = kPaper;
  s.masses = {{kPaper.length, tip_mass}};
  s.modes = modes;
  s.damping_ratio = {0.01};
  s.tap_position = 0.7 * kPaper.length;
  s.sensors = {{kPaper.length, SensorKind::kDeflection}, {0.25, SensorKind::kCurvature}};
  s.duration = duration;
  s.sample_rate = rate;
  s.noise_relative = noise;
  s.seed = seed;
  return s;
}

/// A noise-free tap at t = 0 plus a second one (impulse `second`) at t2, then `noise`
/// times each channel's RMS of white noise.
VibrationRecord two_taps(double tip_mass, double t2, double second, double noise, std::uint64_t seed) {
  FreeDecaySpec a = tap(tip_mass, 4, 25.0, 200.0, 0.0, seed);
  VibrationRecord rec = simulate_free_decay(a, "two_taps.csv");
  FreeDecaySpec b = a;
  b.tap_impulse = second * a.tap_impulse;
  b.tap_position = 0.5 * kPaper.length;
  b.duration = 25.0 - t2;
  const VibrationRecord late = simulate_free_decay(b);
  const int shift = static_cast<int>(std::lround(t2 * 200.0));
  rec.signals.bottomRows(late.samples()) += late.signals.topRows(rec.samples() - shift);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  for (int c = 0; c < rec.channels(); ++c) {
    const double rms = std::sqrt(rec.signals.col(c).squaredNorm() / rec.samples());
    for (int k = 0; k < rec.samples(); ++k) rec.signals(k, c) += noise * rms * normal(rng);
  }
  return rec;
}

SpectrumResult spectrum(const VibrationRecord& rec, int modes) {
  SpectrumOptions opt;
  opt.modes = modes;
  return analyse_spectrum(rec, opt);
}

std::string error_of(const VibrationRecord& rec, int modes) {
  try {
    spectrum(rec, modes);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}


}  // namespace

TEST(RecordChecks, SecondTapIsFoundAndTheLastFreeDecayAnalysed) {
  // Two taps of the same strength, the second at 9 s, 2 % noise: the energy of the
  // curvature channel (modes 2-4, long decayed) jumps; the analysis then runs on the
  // free decay after it, and the two-record fit recovers the beam within 3 sigma.
  BeamFitProblem prob;
  prob.length = kPaper.length;
  for (double tip : {0.5, 1.0}) {
    const VibrationRecord rec = two_taps(tip, 9.0, 1.0, 0.02, tip < 0.75 ? 3 : 4);
    const std::vector<Excitation> ex = find_excitations(rec, 0.4);
    ASSERT_EQ(ex.size(), 1u) << "tip " << tip;
    EXPECT_NEAR(ex[0].time_s, 9.0, 2.0 / 0.4 / 4 + 0.05);  // within one hop of the window
    EXPECT_GE(ex[0].decay_from_s, 9.0);
    const SpectrumResult s = spectrum(rec, 2);
    ASSERT_EQ(s.excitation_times_s.size(), 1u);
    EXPECT_GE(s.analysed_from_s, 9.0);
    EXPECT_LT(s.analysed_from_s, 9.0 + 2.0 / 0.4 + 0.05);
    ASSERT_FALSE(s.warnings.empty());
    EXPECT_THAT(s.warnings[0], HasSubstr("two_taps.csv: the record holds a later excitation at t = "));
    EXPECT_THAT(s.warnings[0], HasSubstr("analysed the last free decay, from"));
    const Eigen::VectorXd truth = model_frequencies_hz(kPaper, {{kPaper.length, tip}}, 2);
    for (int i = 0; i < 2; ++i)
      EXPECT_LT(std::abs(s.peaks[i].frequency_hz - truth[i]), 3 * s.peaks[i].frequency_sigma_hz) << "tip " << tip << " mode " << i;
    prob.configurations.push_back(configuration_from_spectrum(s, {{kPaper.length, tip}}));
  }
  const BeamFitResult r = fit_beam(prob);
  ASSERT_TRUE(r.identifiable) << r.explanation;
  EXPECT_LT(std::abs(*r.EI - kPaper.EI), 3 * *r.EI_sigma) << *r.EI << " +- " << *r.EI_sigma;
  EXPECT_LT(std::abs(*r.rhoA - kPaper.rhoA), 3 * *r.rhoA_sigma) << *r.rhoA << " +- " << *r.rhoA_sigma;
}

TEST(RecordChecks, SecondTapTooLateIsRefusedNamingTheTimes) {
  // The second tap at 23 s of 25: 2 s of free decay after it hold under 1 period of
  // f1 = 0.47 Hz: refuse, naming the time.
  const VibrationRecord rec = two_taps(1.0, 23.0, 1.0, 0.02, 5);
  const std::string msg = error_of(rec, 2);
  EXPECT_THAT(msg, HasSubstr("two_taps.csv: a later excitation at t = 2"));
  EXPECT_THAT(msg, HasSubstr("cut the record to one free decay or tap once"));
}

TEST(RecordChecks, OneCleanTapHasNoExcitationAndNoWarning) {
  // Invariant: a free decay's short-time energy never jumps (both tip masses, 5 % noise).
  for (double tip : {0.5, 1.0}) {
    const VibrationRecord rec = simulate_free_decay(tap(tip, 4, 25.0, 200.0, 0.05, 7), "clean.csv");
    EXPECT_TRUE(find_excitations(rec, 0.4).empty()) << "tip " << tip;
    const SpectrumResult s = spectrum(rec, 2);
    EXPECT_TRUE(s.warnings.empty()) << s.warnings.front();
    EXPECT_NEAR(s.analysed_from_s, 0.0, 1e-12);
    EXPECT_TRUE(s.clipped_channels.empty());
  }
}

TEST(RecordChecks, ClippedSensorWarnsAndItsHarmonicsAreNotModes) {
  // The tip deflection saturates at 40 % of its peak: flat tops, and odd harmonics of
  // mode 1 (3 x 0.472 = 1.42 Hz, 5x, ...) below mode 2 (6.39 Hz).
  VibrationRecord rec = simulate_free_decay(tap(1.0, 4, 25.0, 200.0, 0.02, 11), "clipped.csv");
  const double limit = 0.4 * rec.signals.col(0).cwiseAbs().maxCoeff();
  rec.signals.col(0) = rec.signals.col(0).cwiseMax(-limit).cwiseMin(limit);
  const SpectrumResult s = spectrum(rec, 2);
  ASSERT_EQ(s.clipped_channels.size(), 1u);
  EXPECT_EQ(s.clipped_channels[0], "deflection_2.5m");
  EXPECT_THAT(s.warnings.at(0), HasSubstr("clipped.csv: channel 'deflection_2.5m' looks clipped (saturated)"));
  EXPECT_FALSE(s.harmonics_hz.empty());
  const Eigen::VectorXd truth = model_frequencies_hz(kPaper, {{kPaper.length, 1.0}}, 2);
  EXPECT_NEAR(s.peaks[1].frequency_hz, truth[1], 0.01 * truth[1]) << "mode 2, not a harmonic of mode 1";
  for (double h : s.harmonics_hz) {
    const double k = h / s.peaks[0].damped_frequency_hz;
    EXPECT_NEAR(k, std::round(k), 0.01) << h;
  }
  // A mode the model predicts at such a multiple is kept.
  SpectrumOptions opt;
  opt.modes = 2;
  opt.predicted_modes_hz = {s.harmonics_hz.front()};
  EXPECT_NEAR(analyse_spectrum(rec, opt).peaks[1].frequency_hz, s.harmonics_hz.front(), 1e-9);
}

TEST(RecordChecks, MainsLineIsNotAMode) {
  // A load with 3 modes (0.47, 6.39, 20 Hz) and a 50 Hz line of half the channel's RMS
  // on both channels: 3 modes are the load's, a 4th is not there.
  VibrationRecord rec = simulate_free_decay(tap(1.0, 3, 25.0, 200.0, 0.02, 13), "mains.csv");
  for (int c = 0; c < rec.channels(); ++c) {
    const double rms = std::sqrt(rec.signals.col(c).squaredNorm() / rec.samples());
    for (int k = 0; k < rec.samples(); ++k)
      rec.signals(k, c) += 0.5 * rms * std::sin(2 * std::numbers::pi * 50.0 * k / 200.0 + c);
  }
  const Eigen::VectorXd truth = model_frequencies_hz(kPaper, {{kPaper.length, 1.0}}, 3);
  const SpectrumResult s = spectrum(rec, 3);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(s.peaks[i].frequency_hz, truth[i], 0.01 * truth[i]) << "mode " << i;
  const std::string msg = error_of(rec, 4);
  EXPECT_THAT(msg, HasSubstr("mains.csv: found 3 peak(s)"));
  EXPECT_THAT(msg, HasSubstr("asked for 4 modes"));
  EXPECT_THAT(msg, HasSubstr("50 Hz does not decay"));
}

TEST(RecordChecks, PreTriggerSegmentIsCut) {
  // 8 s of sensor noise before the tap (longer than one detection window, 2 / f1 =
  // 4.2 s): an excitation at 8 s, the decay analysed after it.
  VibrationRecord rec = simulate_free_decay(tap(1.0, 4, 25.0, 200.0, 0.0, 17), "pretrigger.csv");
  VibrationRecord padded = rec;
  padded.signals.setZero(rec.samples() + 1600, rec.channels());
  padded.signals.bottomRows(rec.samples()) = rec.signals;
  std::mt19937_64 rng(17);
  std::normal_distribution<double> normal;
  for (int c = 0; c < padded.channels(); ++c) {
    const double rms = std::sqrt(rec.signals.col(c).squaredNorm() / rec.samples());
    for (int k = 0; k < padded.samples(); ++k) padded.signals(k, c) += 0.02 * rms * normal(rng);
  }
  const SpectrumResult s = spectrum(padded, 2);
  ASSERT_EQ(s.excitation_times_s.size(), 1u);
  EXPECT_NEAR(s.excitation_times_s[0], 8.0, 2.0 / 0.4 / 4 + 0.05);
  const Eigen::VectorXd truth = model_frequencies_hz(kPaper, {{kPaper.length, 1.0}}, 2);
  for (int i = 0; i < 2; ++i) EXPECT_LT(std::abs(s.peaks[i].frequency_hz - truth[i]), 3 * s.peaks[i].frequency_sigma_hz);
}

TEST(RecordChecks, ASecondModeNearAHighMultipleOfTheFirstIsAMode) {
  // A clean cantilever with a tip mass has f2 / f1 between 6.3 and 15: mode 2 may sit within
  // the estimates' error of k x f1 for some k > 5 (here exactly 14 x, as a 1 kg tip gives
  // about 13.6), and without a clipped channel it is a mode, not a harmonic.
  VibrationRecord rec;
  rec.source = "k14.csv";
  rec.channel_names = {"deflection"};
  rec.sample_interval = 1.0 / 128.0;
  const int n = 15 * 128;
  rec.signals.resize(n, 1);
  const double f1 = 0.47, f2 = 14.0 * f1;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal;
  for (int i = 0; i < n; ++i) {
    const double t = i * rec.sample_interval;
    rec.signals(i, 0) = std::exp(-0.01 * 2 * std::numbers::pi * f1 * t) * std::sin(2 * std::numbers::pi * f1 * t) +
                        0.3 * std::exp(-0.02 * 2 * std::numbers::pi * f2 * t) * std::sin(2 * std::numbers::pi * f2 * t) +
                        0.005 * normal(rng);
  }
  const SpectrumResult s = spectrum(rec, 2);
  ASSERT_EQ(s.peaks.size(), 2u);
  EXPECT_NEAR(s.peaks[1].damped_frequency_hz, f2, 0.01 * f2);
  EXPECT_TRUE(s.harmonics_hz.empty());
}

TEST(RecordChecks, AWeakModeWithUncertainDampingIsAModeNotALine) {
  // One channel, 15 s: mode 2 at 5 % of mode 1's amplitude has zeta = 0.03 estimated with a
  // sigma of ~0.01-0.02, consistent with no decay but just as much with a strong one. Only a
  // peak that provably does not decay (at zeta + 2 sigma) is a line; these were rejected as
  // lines in about 4 records of 10.
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    VibrationRecord rec;
    rec.source = "weak.csv";
    rec.channel_names = {"deflection"};
    rec.sample_interval = 1.0 / 128.0;
    const int n = 15 * 128;
    rec.signals.resize(n, 1);
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> normal;
    const double f[2] = {0.4717, 6.39}, z[2] = {0.01, 0.03}, a[2] = {1.0, 0.05};
    for (int i = 0; i < n; ++i) {
      const double t = i * rec.sample_interval;
      double v = 0.0;
      for (int k = 0; k < 2; ++k) {
        const double wn = 2 * std::numbers::pi * f[k];
        v += a[k] * std::exp(-z[k] * wn * t) * std::sin(wn * std::sqrt(1 - z[k] * z[k]) * t + 0.3 * k);
      }
      rec.signals(i, 0) = v;
    }
    const double rms = std::sqrt(rec.signals.squaredNorm() / n);
    for (int i = 0; i < n; ++i) rec.signals(i, 0) += 0.02 * rms * normal(rng);
    const SpectrumResult s = spectrum(rec, 2);
    ASSERT_EQ(s.peaks.size(), 2u) << "seed " << seed;
    // Weak and short: a few % off, within its stated uncertainty (4 sigma: 12 records).
    EXPECT_NEAR(s.peaks[1].frequency_hz, f[1], 4.0 * s.peaks[1].frequency_sigma_hz) << "seed " << seed;
    EXPECT_LT(s.peaks[1].frequency_sigma_hz, 0.05 * f[1]) << "seed " << seed;
    EXPECT_TRUE(s.lines_hz.empty()) << "seed " << seed;
  }
}

// ---- Free decays of a record with several taps (free_decay_windows).

TEST(RecordChecks, EachTapStartsAFreeDecayWindowAndAPreTriggerIsNotUsed) {
  // 6 s of sensor noise, then taps at 6 s and 22 s (1 kg at the tip: f1 = 0.472 Hz, a
  // detection window of 2 / f1 = 4.2 s, hop 1.06 s; a decay needs 5 periods, 10.6 s).
  const double fs = 200.0;
  FreeDecaySpec a = tap(1.0, 4, 34.0, fs, 0.0, 5);  // to the record's end
  const VibrationRecord first = simulate_free_decay(a);
  VibrationRecord rec = first;
  rec.source = "taps.csv";
  rec.signals.setZero(static_cast<int>(40.0 * fs), first.channels());
  rec.signals.middleRows(static_cast<int>(6.0 * fs), first.samples()) += first.signals;
  a.duration = 18.0;
  a.tap_position = 0.5 * kPaper.length;
  const VibrationRecord second = simulate_free_decay(a);
  rec.signals.middleRows(static_cast<int>(22.0 * fs), second.samples()) += second.signals;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal;
  for (int c = 0; c < rec.channels(); ++c) {
    const double rms = std::sqrt(first.signals.col(c).squaredNorm() / first.samples());
    for (int k = 0; k < rec.samples(); ++k) rec.signals(k, c) += 0.01 * rms * normal(rng);
  }
  const auto w = free_decay_windows(rec, 0.47, 5.0 / 0.47);
  ASSERT_EQ(w.size(), 3u);
  EXPECT_FALSE(w[0].used);  // the noise before the first tap
  EXPECT_FALSE(w[0].note.empty());
  ASSERT_TRUE(w[1].used) << w[1].note;
  ASSERT_TRUE(w[2].used) << w[2].note;
  // Each decay starts after its tap, within one detector hop, and ends before the next tap.
  const double hop = 0.25 * 2.0 / 0.47;
  EXPECT_GT(w[1].from_s, 6.0);
  EXPECT_LT(w[1].from_s, 6.0 + hop + 0.05);
  EXPECT_LT(w[1].to_s, 22.0);
  EXPECT_GT(w[2].from_s, 22.0);
  EXPECT_LT(w[2].from_s, 22.0 + hop + 0.05);
  EXPECT_DOUBLE_EQ(w[2].to_s, 40.0);
  // Each window alone is a clean free decay: the modes within 3 sigma of the model.
  const Eigen::VectorXd truth = model_frequencies_hz(kPaper, {{kPaper.length, 1.0}}, 2);
  for (int k = 1; k <= 2; ++k) {
    SpectrumOptions opt;
    opt.modes = 2;
    opt.detect_excitations = false;
    const SpectrumResult s = analyse_spectrum(record_slice(rec, w[k].from_index, w[k].to_index), opt);
    for (int i = 0; i < 2; ++i)
      EXPECT_LT(std::abs(s.peaks[i].frequency_hz - truth[i]), 3 * s.peaks[i].frequency_sigma_hz) << k << " " << i;
  }
}

TEST(RecordChecks, ATapInsideTheFirstDetectorWindowStartsTheDecay) {
  // 1 s of noise (less than the 4.2 s detection window) before the tap at 1 s.
  const double fs = 200.0;
  const VibrationRecord d = simulate_free_decay(tap(1.0, 4, 25.0, fs, 0.0, 6));
  VibrationRecord rec = d;
  rec.signals.setZero(d.samples() + 200, d.channels());
  rec.signals.bottomRows(d.samples()) = d.signals;
  std::mt19937_64 rng(6);
  std::normal_distribution<double> normal;
  for (int c = 0; c < rec.channels(); ++c)
    for (int k = 0; k < rec.samples(); ++k) rec.signals(k, c) += 0.01 * d.signals.col(c).cwiseAbs().maxCoeff() * normal(rng);
  const auto w = free_decay_windows(rec, 0.47, 5.0 / 0.47);
  ASSERT_EQ(w.size(), 1u);
  ASSERT_TRUE(w[0].used);
  EXPECT_GE(w[0].from_s, 1.0);  // at the first hop (W / 4 = 1.06 s) after the tap
  EXPECT_LT(w[0].from_s, 1.0 + 0.25 * 2.0 / 0.47 + 0.01);
  EXPECT_NEAR(w[0].excitation_s, w[0].from_s, 1e-12);
}

TEST(RecordChecks, HugeAmplitudesAreNotConstantAndGiveTheSameModes) {
  // 1e305 x the record: its energy overflows a double; the analysis must see the same signal.
  const VibrationRecord rec = simulate_free_decay(tap(1.0, 4, 25.0, 200.0, 0.02, 8), "huge.csv");
  VibrationRecord huge = rec;
  for (int c = 0; c < huge.channels(); ++c) huge.signals.col(c) *= 1e305 / rec.signals.col(c).cwiseAbs().maxCoeff();
  VibrationRecord tiny = rec;
  tiny.signals *= 1e-200;
  const SpectrumResult a = spectrum(rec, 2), b = spectrum(huge, 2), c = spectrum(tiny, 2);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(b.peaks[i].frequency_hz, a.peaks[i].frequency_hz, 1e-8 * a.peaks[i].frequency_hz);  // rounding
    EXPECT_NEAR(c.peaks[i].frequency_hz, a.peaks[i].frequency_hz, 1e-8 * a.peaks[i].frequency_hz);
    EXPECT_NEAR(b.peaks[i].damping_ratio, a.peaks[i].damping_ratio, 1e-6);
  }
  const auto w = free_decay_windows(huge, 0.47, 5.0 / 0.47);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_TRUE(w[0].used);
}

TEST(RecordChecks, MoreChannelsThanTheLimitAreRefusedWithTheEstimate) {
  const VibrationRecord rec = simulate_free_decay(tap(1.0, 2, 10.0, 100.0, 0.02, 9), "wide.csv");
  VibrationRecord wide = rec;
  wide.signals = rec.signals.replicate(1, kMaxSpectrumChannels / 2 + 1);
  wide.channel_names.assign(static_cast<std::size_t>(wide.channels()), "x");
  const std::string e = error_of(wide, 2);
  EXPECT_THAT(e, HasSubstr("wide.csv: " + std::to_string(wide.channels()) + " channels, expected at most 64 (about "));
  EXPECT_THAT(e, HasSubstr(" MiB here)"));
}

TEST(RecordChecks, CopiesOfAChannelGiveTheOneChannelResult) {
  // The per-channel unknowns are eliminated (variable projection) in the local fits and the
  // bootstrap model: C scaled copies of one channel (normalised by their RMS: identical
  // spectra) have the same least-squares poles as the channel alone.
  FreeDecaySpec s = tap(1.0, 4, 25.0, 200.0, 0.02, 10);
  s.sensors = {{kPaper.length, SensorKind::kDeflection}};
  const VibrationRecord one = simulate_free_decay(s, "one.csv");
  VibrationRecord many = one;
  many.signals = one.signals.replicate(1, 12);
  for (int c = 0; c < 12; ++c) many.signals.col(c) *= 1.0 + c;
  many.channel_names.assign(12, "x");
  SpectrumOptions opt;
  opt.modes = 2;
  opt.bootstrap_replicas = 0;
  const SpectrumResult a = analyse_spectrum(one, opt), b = analyse_spectrum(many, opt);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(b.peaks[i].frequency_hz, a.peaks[i].frequency_hz, 1e-8 * a.peaks[i].frequency_hz);  // rounding
    EXPECT_NEAR(b.peaks[i].damping_ratio, a.peaks[i].damping_ratio, 1e-8);
  }
}
