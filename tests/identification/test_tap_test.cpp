// Round trips through the project's multibody simulator (identification/tap_test.hpp):
// the simulated tap test against closed-form modal superposition, then records ->
// spectrum -> fit recovering a known beam (two tip masses, noise, 0.5-5 % damping:
// EI and rhoA within 1 %), and the bare beam reported as not identifiable.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <utility>

#include "magmas/core/error.hpp"
#include "magmas/identification/beam_fit.hpp"
#include "magmas/identification/spectrum.hpp"
#include "magmas/identification/tap_test.hpp"
#include "magmas/io/record_file.hpp"

using magmas::BeamProperties;
using magmas::InputError;
using magmas::ModalBeam;
using magmas::PointMass;
using namespace magmas::identification;
using ::testing::HasSubstr;

namespace {

const BeamProperties kPaper{2.5, 51.3, 0.205};  // the paper's load (Sec. V)

TapTestSpec spec_for(double tip_mass, std::vector<double> zeta, std::uint64_t seed) {
  TapTestSpec s;
  s.beam = kPaper;
  if (tip_mass > 0.0) s.masses = {{kPaper.length, tip_mass}};
  s.modes = 4;
  s.damping_ratio = std::move(zeta);
  s.tap_position = 0.7 * kPaper.length;
  s.sensors = {{kPaper.length, SensorKind::kDeflection}, {0.1 * kPaper.length, SensorKind::kCurvature}};
  s.duration = 20.0;
  s.sample_rate = 500.0;
  s.noise_relative = 0.02;
  s.seed = seed;
  return s;
}

FitConfiguration configuration_of(const VibrationRecord& rec, const std::vector<PointMass>& masses, int modes) {
  SpectrumOptions opt;
  opt.modes = modes;
  const SpectrumResult s = analyse_spectrum(rec, opt);
  FitConfiguration c;
  c.label = rec.source;
  c.masses = masses;
  c.frequencies_hz.resize(modes);
  c.sigma_hz.resize(modes);
  for (int i = 0; i < modes; ++i) {
    c.frequencies_hz[i] = s.peaks[i].frequency_hz;
    c.sigma_hz[i] = s.peaks[i].frequency_sigma_hz;
  }
  return c;
}

}  // namespace

TEST(TapTest, SimulatorMatchesModalSuperposition) {
  // Independent value: modal superposition of the cantilever's exact impulse
  // responses h_i(t) = phi_i(x_tap) / wd_i exp(-zeta_i w_i t) sin(wd_i t), integrated
  // over the rectangular pulse (midpoint rule, 400 points), read at the tip:
  // w(L, t) = F sum_i phi_i(L) int_0^tau h_i(t - s) ds. Differences: the rig's finite
  // inertia (~1e-5), RK4 (~1e-5 at w dt = 0.28 for mode 4) and the midpoint rule.
  TapTestSpec s = spec_for(1.0, {0.005, 0.02, 0.03, 0.05}, 1);
  s.noise_relative = 0.0;
  s.duration = 4.0;
  const VibrationRecord rec = simulate_tap_test(s, "sim");
  ASSERT_EQ(rec.samples(), 2000);
  ASSERT_EQ(rec.channels(), 2);
  EXPECT_EQ(rec.channel_names[0], "deflection_2.5m");
  EXPECT_EQ(rec.channel_names[1], "curvature_0.25m");
  EXPECT_NEAR(rec.start_time, s.tap_duration, 1e-12);  // the first tick at the pulse's end
  const ModalBeam beam = ModalBeam::build(kPaper, s.masses, s.modes);
  const Eigen::VectorXd phi_tap = beam.shape_row(s.tap_position), phi_tip = beam.shape_row(kPaper.length),
                        curv = beam.shape_row(0.25, 2);
  double max_err = 0.0, max_amp = 0.0, max_err_c = 0.0, max_amp_c = 0.0;
  constexpr int kQuad = 400;
  for (int k = 0; k < rec.samples(); ++k) {
    const double t = rec.start_time + k * rec.sample_interval;
    double w = 0.0, c = 0.0;
    for (int i = 0; i < s.modes; ++i) {
      const double wn = beam.omega()[i], z = s.damping_ratio[i], wd = wn * std::sqrt(1 - z * z);
      double integral = 0.0;
      for (int j = 0; j < kQuad; ++j) {
        const double tau = t - (j + 0.5) * s.tap_duration / kQuad;
        integral += std::exp(-z * wn * tau) * std::sin(wd * tau) / wd;
      }
      const double delta = s.tap_force * phi_tap[i] * integral * s.tap_duration / kQuad;
      w += phi_tip[i] * delta;
      c += curv[i] * delta;
    }
    max_err = std::max(max_err, std::abs(rec.signals(k, 0) - w));
    max_amp = std::max(max_amp, std::abs(w));
    max_err_c = std::max(max_err_c, std::abs(rec.signals(k, 1) - c));
    max_amp_c = std::max(max_amp_c, std::abs(c));
  }
  EXPECT_GT(max_amp, 1e-3);  // a real tap: millimetres at the tip
  EXPECT_LT(max_err, 2e-4 * max_amp);  // measured 4e-5
  EXPECT_LT(max_err_c, 2e-4 * max_amp_c);  // measured 1e-5
}

TEST(TapTest, RoundTripTwoTipMassesWithinOnePercent) {
  // Round trip: the known beam, 0.5-5 % damping, 2 % noise, two tip-mass
  // configurations (a test rig's 0.5 kg, the 1 kg aerial robot), two channels each.
  for (std::uint64_t seed : {1u, 2u}) {
    BeamFitProblem prob;
    prob.length = kPaper.length;
    const std::vector<std::pair<double, std::vector<double>>> configs{{0.5, {0.005, 0.02, 0.03, 0.05}},
                                                                       {1.0, {0.01, 0.03, 0.04, 0.05}}};
    for (std::size_t c = 0; c < configs.size(); ++c) {
      const TapTestSpec s = spec_for(configs[c].first, configs[c].second, 10 * seed + c);
      const VibrationRecord rec = simulate_tap_test(s, "tip " + std::to_string(configs[c].first));
      prob.configurations.push_back(configuration_of(rec, s.masses, 2));
      SpectrumOptions opt;
      opt.modes = 2;
      const auto peaks = analyse_spectrum(rec, opt).peaks;
      const Eigen::VectorXd f_true = model_frequencies_hz(kPaper, s.masses, 2);
      for (int i = 0; i < 2; ++i) {
        EXPECT_NEAR(peaks[i].frequency_hz, f_true[i], 2e-3 * f_true[i]) << "config " << c << " mode " << i;
        EXPECT_NEAR(peaks[i].damping_ratio, s.damping_ratio[i], 0.2 * s.damping_ratio[i] + 0.002);
      }
    }
    const BeamFitResult r = fit_beam(prob);
    ASSERT_TRUE(r.converged) << r.solver_report;
    ASSERT_TRUE(r.identifiable) << r.explanation;
    EXPECT_NEAR(*r.EI, kPaper.EI, 0.01 * kPaper.EI) << "seed " << seed;
    EXPECT_NEAR(*r.rhoA, kPaper.rhoA, 0.01 * kPaper.rhoA) << "seed " << seed;
    // The stated 1-sigma covers the error (5 sigma, plus the rig's 1e-5 model bias).
    EXPECT_LT(std::abs(*r.EI - kPaper.EI), 5 * *r.EI_sigma + 1e-4 * kPaper.EI);
    EXPECT_LT(std::abs(*r.rhoA - kPaper.rhoA), 5 * *r.rhoA_sigma + 1e-4 * kPaper.rhoA);
  }
}

TEST(TapTest, BareBeamRecordIsNotIdentifiable) {
  // docs/paper-corrections.md C10: the bare beam's frequencies fix only EI/rhoA; the fit says so, reports
  // the ratio (within 1 %) and no EI, rhoA.
  const TapTestSpec s = spec_for(0.0, {0.01, 0.02, 0.03, 0.05}, 5);
  const VibrationRecord rec = simulate_tap_test(s, "bare");
  BeamFitProblem prob;
  prob.length = kPaper.length;
  prob.configurations = {configuration_of(rec, {}, 2)};
  const BeamFitResult r = fit_beam(prob);
  ASSERT_TRUE(r.converged) << r.solver_report;
  EXPECT_FALSE(r.identifiable);
  EXPECT_FALSE(r.EI.has_value());
  EXPECT_FALSE(r.rhoA.has_value());
  EXPECT_THAT(r.explanation, HasSubstr("not identifiable"));
  const double ratio = kPaper.EI / kPaper.rhoA;
  EXPECT_NEAR(r.ratio_EI_over_rhoA, ratio, 0.01 * ratio);
  // With the measured beam mass the same record separates them.
  prob.beam_mass = kPaper.rhoA * kPaper.length;
  const BeamFitResult r2 = fit_beam(prob);
  ASSERT_TRUE(r2.identifiable) << r2.explanation;
  EXPECT_NEAR(*r2.EI, kPaper.EI, 0.01 * kPaper.EI);
}

TEST(TapTest, BadSpecNamesTheField) {
  auto msg = [](const TapTestSpec& s) -> std::string {
    try {
      simulate_tap_test(s);
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  };
  TapTestSpec s = spec_for(1.0, {0.01}, 1);
  s.damping_ratio = {0.01, 0.02};
  EXPECT_THAT(msg(s), HasSubstr("damping_ratio (count) = 2, expected 1 or one per mode"));
  s = spec_for(1.0, {0.01}, 1);
  s.sensors.push_back({3.0, SensorKind::kDeflection});
  EXPECT_THAT(msg(s), HasSubstr("sensor position = 3, expected in (0, L]"));
  s = spec_for(1.0, {0.01}, 1);
  s.tap_duration = 0.0;
  EXPECT_THAT(msg(s), HasSubstr("tap_duration = 0"));
  s = spec_for(1.0, {0.01}, 1);
  s.duration = 0.01;
  EXPECT_THAT(msg(s), HasSubstr(">= 16 samples"));
}

TEST(TapTest, ShippedExampleRecordsRecoverTheBeam) {
  // experiments/data/ (made by `magmas identify --make-example`, see its README): the
  // paper's load with 0.5 kg and 1 kg at the tip. The fit recovers it to 0.1 %.
  const std::string dir = std::string(MAGMAS_SOURCE_DIR) + "/experiments/data/";
  BeamFitProblem prob;
  prob.length = kPaper.length;
  for (const auto& [file, tip] : std::vector<std::pair<std::string, double>>{{"tap_tip0.5kg.csv", 0.5}, {"tap_tip1kg.csv", 1.0}}) {
    const VibrationRecord rec = magmas::io::read_vibration_csv(dir + file);
    EXPECT_EQ(rec.channels(), 2);
    EXPECT_NEAR(rec.duration(), 25.0, 1e-9);
    prob.configurations.push_back(configuration_of(rec, {{kPaper.length, tip}}, 2));
  }
  const BeamFitResult r = fit_beam(prob);
  ASSERT_TRUE(r.identifiable) << r.explanation;
  EXPECT_NEAR(*r.EI, kPaper.EI, 1e-3 * kPaper.EI);
  EXPECT_NEAR(*r.rhoA, kPaper.rhoA, 1e-3 * kPaper.rhoA);
}

TEST(TapTest, ProjectedLocalFitsReproduceTheDenseSolveOnTheShippedRecords) {
  // The local fits and the bootstrap model eliminate the per-channel unknowns (cost linear in
  // the channels); the dense least squares they replace gave, on the shipped records (commit
  // 51dfd2d, `magmas identify --json`): f_n, its bootstrap sigma, zeta of modes 1 and 2.
  const std::string dir = std::string(MAGMAS_SOURCE_DIR) + "/experiments/data/";
  struct Old {
    const char* file;
    double f[2], sigma[2], zeta[2];
  };
  const Old old[] = {{"tap_tip0.5kg.csv", {0.6335940468007328, 6.55538477626957}, {9.649662428190337e-06, 0.0014715933362196866},
                      {0.005018302849878002, 0.019904982327253386}},
                     {"tap_tip1kg.csv", {0.47173136749440586, 6.392470234660118}, {9.873254061612904e-06, 0.0016229133540247662},
                      {0.010039244889055568, 0.030050315878717048}}};
  // Since then the local fit's denominator is written in w = (1 - u) / kappa instead of powers of
  // u (no cancellation at high sampling rates) and the FFTs run in place: the same least squares
  // up to rounding, measured 4e-5 sigma in f_n and 1e-5 relative in zeta (whose sigma is ~1e-3
  // relative); the bounds are 1e-3 sigma and 1e-4 relative.
  for (const auto& o : old) {
    SpectrumOptions opt;
    opt.modes = 2;
    const SpectrumResult s = analyse_spectrum(magmas::io::read_vibration_csv(dir + o.file), opt);
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(s.peaks[i].frequency_hz, o.f[i], 1e-3 * o.sigma[i]) << o.file << " mode " << i + 1;
      EXPECT_NEAR(s.peaks[i].frequency_sigma_hz, o.sigma[i], 1e-4 * o.sigma[i]) << o.file << " mode " << i + 1;
      EXPECT_NEAR(s.peaks[i].damping_ratio, o.zeta[i], 1e-4 * o.zeta[i]) << o.file << " mode " << i + 1;
    }
  }
}

TEST(TapTest, LocalFitSigmaOfTheLowestModeIsSane) {
  // With the denominator in powers of u the local fit's residual cancelled for mode 1 of the
  // shipped records (0.47-0.63 Hz at 200 Hz): --bootstrap 0 gave sigma = 0 Hz (1 kg) and 9.5e-5
  // Hz (0.5 kg, 10x the bootstrap's). In w = (1 - u) / kappa: 0.6-0.7 x the bootstrap's sigma
  // (the local sigma is known to be too small, spectrum.hpp step 9).
  const std::string dir = std::string(MAGMAS_SOURCE_DIR) + "/experiments/data/";
  for (const char* file : {"tap_tip0.5kg.csv", "tap_tip1kg.csv"}) {
    const VibrationRecord rec = magmas::io::read_vibration_csv(dir + file);
    SpectrumOptions opt;
    opt.modes = 2;
    const SpectrumResult boot = analyse_spectrum(rec, opt);
    opt.bootstrap_replicas = 0;
    const SpectrumResult local = analyse_spectrum(rec, opt);
    for (int i = 0; i < 2; ++i) {
      const double ratio = local.peaks[static_cast<std::size_t>(i)].frequency_sigma_hz / boot.peaks[static_cast<std::size_t>(i)].frequency_sigma_hz;
      EXPECT_GT(ratio, 0.3) << file << " mode " << i + 1;
      EXPECT_LT(ratio, 1.2) << file << " mode " << i + 1;
    }
  }
}

/// Two modes of `rec` by the default analysis and by the unpadded one of long records, forced.
static std::pair<SpectrumResult, SpectrumResult> padded_and_unpadded(const VibrationRecord& rec) {
  SpectrumOptions opt;
  opt.modes = 2;
  SpectrumResult padded = analyse_spectrum(rec, opt);
  opt.max_padded_length = 16;
  return {std::move(padded), analyse_spectrum(rec, opt)};
}

TEST(TapTest, UnpaddedAnalysisOfLongRecordsAgreesWithThePaddedOne) {
  // A long record (its padded FFT beyond max_padded_length) is analysed unpadded, cropped to a
  // 2-3-5-7-smooth length. Forced on a record whose peaks span many record bins (300 s at 200 Hz
  // of the paper's load with 1 kg at the tip, 2 % noise; and its first 59999 samples, cropped
  // to 59535 = 3^5 5 7^2), f_n and zeta agree with the padded analysis within 1.5 sigma
  // (measured at most 0.91 sigma: another estimator, not the same one rounded differently: its
  // fit band spans other bins) and the sigmas within a factor 2.5 (measured: mode 1 0.50x, mode
  // 2 0.94-1.05x; the unpadded sigmas come from the fit-band bootstrap, the padded ones from the
  // time-domain one: their calibration is what the Uncertainty Monte Carlos check). On the shipped 25 s
  // records (mode 1's peak narrower than a record bin: padding matters) the unpadded estimates
  // are merely consistent, within 3 of their own sigmas, up to 6x larger. Both are calibrated
  // (Uncertainty.UnpaddedAnalysisOfLongRecordsIsCalibratedToo); the default pads such records.
  const FreeDecaySpec spec{.beam = {2.5, 51.3, 0.205}, .masses = {{2.5, 1.0}}, .modes = 4,
                           .damping_ratio = {0.01, 0.03, 0.04, 0.05}, .tap_position = 1.75, .tap_impulse = 0.1,
                           .sensors = {{2.5, SensorKind::kDeflection}, {0.25, SensorKind::kCurvature}},
                           .duration = 300.0, .sample_rate = 200.0, .noise_relative = 0.02, .seed = 7};
  const VibrationRecord whole = simulate_free_decay(spec, "long");  // modal superposition
  for (int crop : {0, 1}) {
    const VibrationRecord rec = crop == 0 ? whole : record_slice(whole, 0, whole.samples() - 1);
    const auto [padded, unpadded] = padded_and_unpadded(rec);
    EXPECT_EQ(padded.analysed_samples, rec.samples());
    EXPECT_EQ(unpadded.analysed_samples, crop == 0 ? 60000 : 59535);
    for (int i = 0; i < 2; ++i) {
      const ModalPeak &a = padded.peaks[static_cast<std::size_t>(i)], &b = unpadded.peaks[static_cast<std::size_t>(i)];
      std::printf("crop %d mode %d: f %.9g vs %.9g (%.3f sigma), zeta %.6g vs %.6g (%.3f sigma), sigma_f %.3g vs %.3g\n", crop,
                  i + 1, a.frequency_hz, b.frequency_hz, (b.frequency_hz - a.frequency_hz) / a.frequency_sigma_hz, a.damping_ratio,
                  b.damping_ratio, (b.damping_ratio - a.damping_ratio) / a.damping_sigma, a.frequency_sigma_hz, b.frequency_sigma_hz);
      EXPECT_NEAR(b.frequency_hz, a.frequency_hz, 1.5 * a.frequency_sigma_hz) << "mode " << i + 1;
      EXPECT_NEAR(b.damping_ratio, a.damping_ratio, 1.5 * a.damping_sigma) << "mode " << i + 1;
      EXPECT_GT(b.frequency_sigma_hz, a.frequency_sigma_hz / 2.5) << "mode " << i + 1;
      EXPECT_LT(b.frequency_sigma_hz, a.frequency_sigma_hz * 2.5) << "mode " << i + 1;
    }
  }
  const std::string dir = std::string(MAGMAS_SOURCE_DIR) + "/experiments/data/";
  for (const char* file : {"tap_tip0.5kg.csv", "tap_tip1kg.csv"}) {
    const VibrationRecord rec = magmas::io::read_vibration_csv(dir + file);
    const auto [padded, unpadded] = padded_and_unpadded(rec);
    for (int i = 0; i < 2; ++i) {
      const ModalPeak &a = padded.peaks[static_cast<std::size_t>(i)], &b = unpadded.peaks[static_cast<std::size_t>(i)];
      EXPECT_NEAR(b.frequency_hz, a.frequency_hz, 3.0 * b.frequency_sigma_hz) << file << " mode " << i + 1;
      EXPECT_NEAR(b.damping_ratio, a.damping_ratio, 3.0 * b.damping_sigma) << file << " mode " << i + 1;
    }
  }
}
