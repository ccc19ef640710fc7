// Spectra of free-decay records: sub-bin accuracy on damped sinusoids (known truth),
// the exponential window's damping removed, leakage ripples rejected, bad records named.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "magmas/core/error.hpp"
#include "magmas/identification/decay_fit.hpp"
#include "magmas/identification/spectrum.hpp"

using magmas::InputError;
using namespace magmas::identification;
using ::testing::HasSubstr;

namespace {

constexpr double kPi = std::numbers::pi;

struct Mode {
  double fn, zeta, amplitude, phase;
};

/// Sum of damped sinusoids x(t) = sum A exp(-zeta wn t) sin(wd t + phase) (+ noise of
/// `noise` times the clean RMS), per channel the same modes with channel gains.
VibrationRecord damped_record(const std::vector<Mode>& modes, double duration, double rate, double noise,
                              unsigned seed, int channels = 1) {
  VibrationRecord rec;
  rec.source = "synthetic.csv";
  rec.sample_interval = 1.0 / rate;
  const int n = static_cast<int>(duration * rate);
  rec.signals.setZero(n, channels);
  for (int c = 0; c < channels; ++c) {
    rec.channel_names.push_back("ch" + std::to_string(c));
    for (std::size_t j = 0; j < modes.size(); ++j) {
      const auto& m = modes[j];
      const double wn = 2 * kPi * m.fn, wd = wn * std::sqrt(1 - m.zeta * m.zeta);
      const double gain = 1.0 + 0.5 * c * (j % 2 == 0 ? 1.0 : -1.5);
      for (int k = 0; k < n; ++k) {
        const double t = k / rate;
        rec.signals(k, c) += gain * m.amplitude * std::exp(-m.zeta * wn * t) * std::sin(wd * t + m.phase + c);
      }
    }
  }
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  for (int c = 0; c < channels; ++c) {
    const double rms = std::sqrt(rec.signals.col(c).squaredNorm() / n);
    for (int k = 0; k < n; ++k) rec.signals(k, c) += noise * rms * normal(rng);
  }
  return rec;
}

std::string error_of(const VibrationRecord& rec, const SpectrumOptions& opt) {
  try {
    analyse_spectrum(rec, opt);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(Spectrum, SubBinAccuracyOnDampedSinusoid) {
  // 20 s at 500 Hz: the record's bin is 0.05 Hz; the truth lies between bins.
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const Mode m{3.32171 + 0.01 * seed, 0.02, 1.0, 0.3 * seed};
    const auto rec = damped_record({m}, 20.0, 500.0, 0.01, seed);
    SpectrumOptions opt;
    opt.modes = 1;
    const auto s = analyse_spectrum(rec, opt);
    ASSERT_EQ(s.peaks.size(), 1u);
    const auto& p = s.peaks[0];
    EXPECT_NEAR(s.bin_width_hz, 0.05, 1e-12);
    EXPECT_LT(std::abs(p.frequency_hz - m.fn), 0.002 * s.bin_width_hz) << "seed " << seed;
    EXPECT_NEAR(p.damping_ratio, m.zeta, 0.02 * m.zeta) << "window damping removed, seed " << seed;
    // The stated uncertainty is small against the bin and not wildly off the error.
    EXPECT_LT(p.frequency_sigma_hz, 0.01 * s.bin_width_hz);
    EXPECT_LT(std::abs(p.frequency_hz - m.fn), 6.0 * p.frequency_sigma_hz + 1e-6);
    EXPECT_GT(p.damping_sigma, 0.0);
    // The raw FFT maximum is only bin-accurate: refinement is what buys the accuracy.
    EXPECT_LT(std::abs(p.peak_frequency_hz - p.damped_frequency_hz), 1.0 * s.padded_bin_hz + 1e-9);
  }
}

TEST(Spectrum, NoiselessSingleModeIsExact) {
  // The local rational model is exact for one damped sinusoid of N samples.
  const Mode m{7.123456, 0.05, 2.0, 1.0};
  const auto rec = damped_record({m}, 10.0, 200.0, 0.0, 1);
  SpectrumOptions opt;
  opt.modes = 1;
  const auto p = analyse_spectrum(rec, opt).peaks.at(0);
  EXPECT_NEAR(p.frequency_hz, m.fn, 1e-4);
  EXPECT_NEAR(p.damping_ratio, m.zeta, 1e-4);
  EXPECT_NEAR(p.damped_frequency_hz, m.fn * std::sqrt(1 - m.zeta * m.zeta), 1e-4);
}

TEST(Spectrum, TwoModesTwoChannels) {
  const std::vector<Mode> modes{{1.416, 0.01, 1.0, 0.0}, {8.876, 0.03, 0.3, 0.5}, {24.85, 0.04, 0.1, 1.0}};
  const auto rec = damped_record(modes, 20.0, 500.0, 0.02, 7, 2);
  SpectrumOptions opt;
  opt.modes = 2;
  const auto s = analyse_spectrum(rec, opt);
  ASSERT_EQ(s.peaks.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(s.peaks[i].frequency_hz, modes[i].fn, 1e-3 * modes[i].fn);
    EXPECT_NEAR(s.peaks[i].damping_ratio, modes[i].zeta, 0.1 * modes[i].zeta);
  }
}

TEST(Spectrum, HalfPowerFallbackAgreesRoughly) {
  // Second method: the half-power bandwidth of the power spectrum, computed here
  // independently, agrees with the decay from the rational fit.
  const Mode m{5.0, 0.03, 1.0, 0.0};
  const auto rec = damped_record({m}, 40.0, 200.0, 0.0, 1);
  SpectrumOptions opt;
  opt.modes = 1;
  opt.pad_factor = 16;
  const auto s = analyse_spectrum(rec, opt);
  int k0 = 0;
  s.power.maxCoeff(&k0);
  int l = k0, r = k0;
  while (s.power[l - 1] > 0.5 * s.power[k0]) --l;
  while (s.power[r + 1] > 0.5 * s.power[k0]) ++r;
  const double bandwidth = (r - l + 1) * s.padded_bin_hz;
  const double zeta_hp = (kPi * bandwidth - s.window_decay_rate) / (2 * kPi * m.fn);
  EXPECT_NEAR(zeta_hp, s.peaks[0].damping_ratio, 0.1 * m.zeta);
}

TEST(Spectrum, RectangularWindowRipplesAreNotModes) {
  // An undamped sinusoid with a rectangular window leaks into sinc sidelobes (-13 dB):
  // local maxima well above the noise floor that the prominence test must reject.
  const Mode m{4.2571, 0.0, 1.0, 0.2};
  const auto rec = damped_record({m}, 10.0, 200.0, 1e-4, 3);
  SpectrumOptions opt;
  opt.modes = 1;
  opt.window_end = 1.0;  // rectangular
  opt.min_decay = 0.0;   // the undamped sinusoid stands for a mode here, not for a line
  const auto s = analyse_spectrum(rec, opt);
  EXPECT_GT(s.rejected_hz.size(), 4u);
  EXPECT_NEAR(s.peaks.at(0).frequency_hz, m.fn, 1e-4);
  opt.modes = 2;
  EXPECT_THAT(error_of(rec, opt), HasSubstr("synthetic.csv: found 1 peak(s) (4.2"));
}

TEST(Spectrum, FewerPeaksThanAsked) {
  const auto rec = damped_record({{3.0, 0.01, 1.0, 0.0}, {11.0, 0.01, 1.0, 0.0}}, 20.0, 200.0, 0.01, 2);
  SpectrumOptions opt;
  opt.modes = 3;
  const auto msg = error_of(rec, opt);
  EXPECT_THAT(msg, HasSubstr("synthetic.csv: found 2 peak(s)"));
  EXPECT_THAT(msg, HasSubstr("asked for 3 modes"));
}

TEST(Spectrum, PureNoiseHasNoPeak) {
  const auto rec = damped_record({{3.0, 0.01, 0.0, 0.0}}, 20.0, 200.0, 0.0, 2);
  VibrationRecord noisy = rec;
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  for (int k = 0; k < noisy.samples(); ++k) noisy.signals(k, 0) = normal(rng);
  EXPECT_THAT(error_of(noisy, SpectrumOptions{}), HasSubstr("synthetic.csv: no peak above the noise floor"));
  EXPECT_THAT(error_of(rec, SpectrumOptions{}), HasSubstr("synthetic.csv: no peak above the noise floor"));
}

TEST(Spectrum, RecordTooShort) {
  // 1 s of a 0.47 Hz mode: under half a period.
  const auto rec = damped_record({{0.472, 0.01, 1.0, 0.0}, {6.39, 0.01, 0.2, 0.0}}, 1.0, 500.0, 0.001, 2);
  EXPECT_THAT(error_of(rec, SpectrumOptions{}), HasSubstr("synthetic.csv: record too short to resolve the modes"));
  // 1.2 s of a 4 Hz mode: about 5 periods, fewer than asked by min_cycles = 8.
  const auto rec2 = damped_record({{4.0, 0.01, 1.0, 0.0}}, 1.2, 500.0, 0.001, 2);
  SpectrumOptions opt;
  opt.modes = 1;
  opt.min_cycles = 8;
  EXPECT_THAT(error_of(rec2, opt), HasSubstr("record too short to resolve the mode at 4"));
}

TEST(Spectrum, OptionsAreValidated) {
  const auto rec = damped_record({{3.0, 0.01, 1.0, 0.0}}, 5.0, 200.0, 0.01, 2);
  SpectrumOptions opt;
  opt.window_end = 0.0;
  EXPECT_THAT(error_of(rec, opt), HasSubstr("window_end = 0"));
  opt = SpectrumOptions{};
  opt.modes = 0;
  EXPECT_THAT(error_of(rec, opt), HasSubstr("modes = 0"));
}

// ---- Time-domain refinement (decay_fit.hpp) ----

TEST(DecayFit, NoiseFreeDampedSinusoidsExact) {
  const std::vector<Mode> modes = {{3.1, 0.02, 1.0, 0.3}, {17.3, 0.01, 0.4, 1.1}};
  const VibrationRecord rec = damped_record(modes, 4.0, 200.0, 0.0, 1, 2);
  SpectrumOptions so;
  so.bootstrap_replicas = 0;
  const SpectrumResult s = analyse_spectrum(rec, so);
  const DecayFitResult f = fit_free_decay(rec, s.peaks);
  ASSERT_TRUE(f.accepted) << f.message;
  ASSERT_EQ(f.modes.size(), 2U);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_NEAR(f.modes[i].frequency_hz / modes[i].fn - 1.0, 0.0, 1e-8) << i;
    EXPECT_NEAR(f.modes[i].damping_ratio / modes[i].zeta - 1.0, 0.0, 1e-8) << i;
    EXPECT_NEAR(f.modes[i].damped_frequency_hz, modes[i].fn * std::sqrt(1 - modes[i].zeta * modes[i].zeta),
                1e-8 * modes[i].fn);
  }
  EXPECT_LT(f.final_rms, 1e-9);
}

/// Monte Carlo of `records` noisy records of `duration` s: RMS errors of f_n (relative) by the
/// spectrum and the time fit, the z-scores' standard deviation of the time fit's f_n and zeta.
struct DecayMonteCarlo {
  double spectrum_rms = 0.0, time_rms = 0.0, z_std_f = 0.0, z_std_zeta = 0.0;
  int accepted = 0;
};

DecayMonteCarlo decay_monte_carlo(double duration, int records, unsigned seed) {
  const std::vector<Mode> modes = {{3.1, 0.02, 1.0, 0.3}, {17.3, 0.01, 0.4, 1.1}};
  SpectrumOptions so;
  so.bootstrap_replicas = 0;  // the estimate does not depend on it
  double es = 0.0, et = 0.0, zf = 0.0, zz = 0.0;
  int terms = 0;
  DecayMonteCarlo out;
  for (int r = 0; r < records; ++r) {
    const VibrationRecord rec = damped_record(modes, duration, 200.0, 0.1, seed + static_cast<unsigned>(r), 2);
    const SpectrumResult s = analyse_spectrum(rec, so);
    DecayFitOptions fo;
    fo.max_shift_sigmas = 0.0;  // no bootstrap: the spectrum's sigma is the local fit's, too small to judge by
    const DecayFitResult f = fit_free_decay(rec, s.peaks, fo);
    out.accepted += f.accepted ? 1 : 0;
    for (std::size_t i = 0; i < modes.size(); ++i) {
      const double fs = f.accepted ? f.modes[i].frequency_hz : s.peaks[i].frequency_hz;
      es += std::pow(s.peaks[i].frequency_hz / modes[i].fn - 1.0, 2);
      et += std::pow(fs / modes[i].fn - 1.0, 2);
      if (f.accepted) {
        zf += std::pow((f.modes[i].frequency_hz - modes[i].fn) / f.modes[i].frequency_sigma_hz, 2);
        zz += std::pow((f.modes[i].damping_ratio - modes[i].zeta) / f.modes[i].damping_sigma, 2);
        ++terms;
      }
    }
  }
  const double m = static_cast<double>(records * static_cast<int>(modes.size()));
  out.spectrum_rms = std::sqrt(es / m);
  out.time_rms = std::sqrt(et / m);
  out.z_std_f = std::sqrt(zf / std::max(terms, 1));
  out.z_std_zeta = std::sqrt(zz / std::max(terms, 1));
  return out;
}

TEST(DecayFit, ShortNoisyRecordsCalibratedAndMoreAccurateThanTheSpectrum) {
  const DecayMonteCarlo mc = decay_monte_carlo(4.0, 200, 1000);
  std::printf("4 s records, 10 %% noise: f_n relative RMS error spectrum %.3g, time fit %.3g; z std f %.3f zeta %.3f; "
              "accepted %d / 200\n",
              mc.spectrum_rms, mc.time_rms, mc.z_std_f, mc.z_std_zeta, mc.accepted);
  EXPECT_GE(mc.accepted, 198);
  EXPECT_LT(mc.time_rms, 0.8 * mc.spectrum_rms);  // strictly better on a short record
  EXPECT_GT(mc.z_std_f, 0.8);
  EXPECT_LT(mc.z_std_f, 1.25);
  EXPECT_GT(mc.z_std_zeta, 0.8);
  EXPECT_LT(mc.z_std_zeta, 1.25);
}

TEST(DecayFit, LongRecordsAtLeastAsAccurate) {
  const DecayMonteCarlo mc = decay_monte_carlo(20.0, 25, 5000);
  std::printf("20 s records, 10 %% noise: f_n relative RMS error spectrum %.3g, time fit %.3g; z std f %.3f zeta %.3f\n",
              mc.spectrum_rms, mc.time_rms, mc.z_std_f, mc.z_std_zeta);
  EXPECT_LE(mc.time_rms, mc.spectrum_rms);
}

TEST(DecayFit, BadStartKeepsTheSpectrumAndSaysWhy) {
  const std::vector<Mode> modes = {{3.1, 0.02, 1.0, 0.3}};
  const VibrationRecord rec = damped_record(modes, 4.0, 200.0, 0.05, 3, 1);
  ModalPeak p;
  p.frequency_hz = 9.0;  // far from the mode: the fit cannot reach it within 2 bins
  p.damping_ratio = 0.02;
  const DecayFitResult f = fit_free_decay(rec, {p});
  EXPECT_FALSE(f.accepted);
  EXPECT_THAT(f.message, HasSubstr("spectrum's values kept"));
  EXPECT_THROW(fit_free_decay(rec, {}), InputError);
}
