// Calibrated uncertainty of the identification (spectrum.hpp step 9, the parametric
// bootstrap; beam_fit.hpp): Monte Carlo over fixed seeds against the known truth. The
// stated 2-sigma interval must cover the truth in 90-98 % of the runs (2-sigma of a
// Gaussian: 95.4 %) for f1, f2 of every record and for EI and rhoA of the two-record
// fit, at 2 % and 5 % noise (white, as a fraction of each channel's RMS), on records
// of a load with 4 modes of which 2 are identified. Also a short and a strongly damped
// record (one damped sinusoid: the truth is exact).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "magmas/identification/beam_fit.hpp"
#include "magmas/identification/free_decay.hpp"
#include "magmas/identification/spectrum.hpp"

using magmas::BeamProperties;
using magmas::PointMass;
using namespace magmas::identification;

namespace {

const BeamProperties kPaper{2.5, 51.3, 0.205};  // the paper's load (Sec. V)

/// A tap test of the paper's load with `tip_mass` at the tip, 4 modes, tip deflection
/// and curvature near the clamp. 15 s at 128 Hz keeps the Monte Carlo cheap: f1 =
/// 0.47 Hz (1 kg) still has 7 periods, mode 4 (42 Hz) stays below fs/2.
FreeDecaySpec tap(double tip_mass, double noise, std::uint64_t seed, double duration = 15.0) {
  FreeDecaySpec s;
  s.beam = kPaper;
  s.masses = {{kPaper.length, tip_mass}};
  s.modes = 4;
  s.damping_ratio = tip_mass < 0.75 ? std::vector<double>{0.005, 0.02, 0.03, 0.05} : std::vector<double>{0.01, 0.03, 0.04, 0.05};
  s.tap_position = 0.7 * kPaper.length;
  s.sensors = {{kPaper.length, SensorKind::kDeflection}, {0.25, SensorKind::kCurvature}};
  s.duration = duration;
  s.sample_rate = 128.0;
  s.noise_relative = noise;
  s.seed = seed;
  return s;
}

struct Coverage {
  int inside = 0, runs = 0;
  void add(double estimate, double sigma, double truth) {
    ++runs;
    inside += std::abs(estimate - truth) <= 2.0 * sigma;
  }
  double fraction() const { return runs > 0 ? static_cast<double>(inside) / runs : 0.0; }
};

struct MonteCarlo {
  Coverage f1, f2, ei, rhoa;
};

/// `seeds` runs of the two-record identification (0.5 kg and 1 kg at the tip);
/// `max_padded_length` small: the unpadded analysis of long records, forced.
MonteCarlo run(double noise, int seeds, int replicas, int max_padded_length = SpectrumOptions{}.max_padded_length,
               double duration = 15.0) {
  MonteCarlo mc;
  SpectrumOptions opt;
  opt.modes = 2;
  opt.bootstrap_replicas = replicas;
  opt.max_padded_length = max_padded_length;
  SpectrumWorkspace ws;
  SpectrumResult s;
  for (int seed = 1; seed <= seeds; ++seed) {
    BeamFitProblem prob;
    prob.length = kPaper.length;
    for (double tip : {0.5, 1.0}) {
      const FreeDecaySpec spec = tap(tip, noise, 1000 * static_cast<std::uint64_t>(seed) + (tip < 0.75 ? 1 : 2), duration);
      analyse_spectrum(simulate_free_decay(spec, "mc"), opt, ws, s);
      const Eigen::VectorXd truth = model_frequencies_hz(kPaper, spec.masses, 2);
      mc.f1.add(s.peaks[0].frequency_hz, s.peaks[0].frequency_sigma_hz, truth[0]);
      mc.f2.add(s.peaks[1].frequency_hz, s.peaks[1].frequency_sigma_hz, truth[1]);
      prob.configurations.push_back(configuration_from_spectrum(s, spec.masses));
    }
    const BeamFitResult r = fit_beam(prob);
    if (!r.identifiable) {
      ADD_FAILURE() << "seed " << seed << ": " << r.explanation;
      continue;
    }
    mc.ei.add(*r.EI, *r.EI_sigma, kPaper.EI);
    mc.rhoa.add(*r.rhoA, *r.rhoA_sigma, kPaper.rhoA);
  }
  return mc;
}

void expect_calibrated(const Coverage& c, const char* what, double noise, double lowest = 0.90, double highest = 0.98) {
  EXPECT_GE(c.fraction(), lowest) << what << " at " << 100 * noise << " % noise: " << c.inside << " of " << c.runs;
  EXPECT_LE(c.fraction(), highest) << what << " at " << 100 * noise << " % noise: " << c.inside << " of " << c.runs;
  std::printf("coverage of 2 sigma, %s, %g %% noise: %d / %d = %.3f\n", what, 100 * noise, c.inside, c.runs, c.fraction());
}

}  // namespace

// Under AddressSanitizer a fit costs ~5x (127 s for this test, the longest of the sanitized suite):
// the sanitizer build runs the first 8 of the 60 seeds, which take every code path the memory checks
// need, with a loose bound (>= 0.75 inside; measured 0.94-1.0 on those seeds); the calibration band
// itself is asserted by the Release run of the same test.
#ifdef __SANITIZE_ADDRESS__
constexpr int kMonteCarloSeeds = 8;
constexpr double kCoverageLowest = 0.75, kCoverageHighest = 1.0;
#else
constexpr int kMonteCarloSeeds = 60;
constexpr double kCoverageLowest = 0.90, kCoverageHighest = 0.98;
#endif

TEST(Uncertainty, TwoSigmaCoversTheTruthAtTwoAndFivePercentNoise) {
  for (double noise : {0.02, 0.05}) {
    const MonteCarlo mc = run(noise, kMonteCarloSeeds, 30);
    expect_calibrated(mc.f1, "f1", noise, kCoverageLowest, kCoverageHighest);
    expect_calibrated(mc.f2, "f2", noise, kCoverageLowest, kCoverageHighest);
    expect_calibrated(mc.ei, "EI", noise, kCoverageLowest, kCoverageHighest);
    expect_calibrated(mc.rhoa, "rhoA", noise, kCoverageLowest, kCoverageHighest);
  }
}

TEST(Uncertainty, UnpaddedAnalysisOfLongRecordsIsCalibratedToo) {
  // A long record is analysed without zero padding (spectrum.hpp, step 4) and bootstrapped in
  // its fit bands only (step 9); forced here on the short records of the main Monte Carlo, the
  // hardest case for it (mode 1's half-power band spans ~0.6 record bins), at 2 % noise: its
  // sigmas cover at least nominally (measured 0.93-0.98: slightly conservative here).
  const MonteCarlo mc = run(0.02, kMonteCarloSeeds, 30, 16);
  expect_calibrated(mc.f1, "f1 (unpadded)", 0.02, kCoverageLowest, 1.0);
  expect_calibrated(mc.f2, "f2 (unpadded)", 0.02, kCoverageLowest, 1.0);
  expect_calibrated(mc.ei, "EI (unpadded)", 0.02, kCoverageLowest, 1.0);
  expect_calibrated(mc.rhoa, "rhoA (unpadded)", 0.02, kCoverageLowest, 1.0);
}

TEST(Uncertainty, BandBootstrapOfLongRecordsIsCalibrated) {
  // The fit-band bootstrap of long records (spectrum.hpp, step 9) where it is meant to run:
  // 300 s records (mode 1 spans ~2 record bins), forced unpadded, 2 % noise: the coverage of
  // 2 sigma is nominal (0.954) for f1, f2, EI and rhoA (measured 0.950-0.958).
  const MonteCarlo mc = run(0.02, kMonteCarloSeeds, 30, 16, 300.0);
  expect_calibrated(mc.f1, "f1 (band bootstrap)", 0.02, kCoverageLowest, kCoverageHighest);
  expect_calibrated(mc.f2, "f2 (band bootstrap)", 0.02, kCoverageLowest, kCoverageHighest);
  expect_calibrated(mc.ei, "EI (band bootstrap)", 0.02, kCoverageLowest, kCoverageHighest);
  expect_calibrated(mc.rhoa, "rhoA (band bootstrap)", 0.02, kCoverageLowest, kCoverageHighest);
}

TEST(Uncertainty, ShortAndStronglyDampedRecords) {
  // One damped sinusoid (the truth exact): a short record (6 periods) and a strongly
  // damped one (zeta = 0.1, gone after a quarter of the record), 5 % noise.
  struct Case {
    double fn, zeta, duration;
  };
  for (const Case& k : {Case{1.0, 0.01, 6.0}, Case{3.0, 0.1, 8.0}}) {
    Coverage f, z;
    SpectrumOptions opt;
    opt.modes = 1;
    for (unsigned seed = 1; seed <= 60; ++seed) {
      VibrationRecord rec;
      rec.source = "damped";
      rec.channel_names = {"x"};
      rec.sample_interval = 0.01;
      const int n = static_cast<int>(k.duration / rec.sample_interval);
      rec.signals.resize(n, 1);
      const double wn = 2 * std::numbers::pi * k.fn, wd = wn * std::sqrt(1 - k.zeta * k.zeta);
      for (int i = 0; i < n; ++i)
        rec.signals(i, 0) = std::exp(-k.zeta * wn * i * 0.01) * std::sin(wd * i * 0.01 + 0.1 * seed);
      const double rms = std::sqrt(rec.signals.squaredNorm() / n);
      std::mt19937_64 rng(seed);
      std::normal_distribution<double> normal;
      for (int i = 0; i < n; ++i) rec.signals(i, 0) += 0.05 * rms * normal(rng);
      const SpectrumResult s = analyse_spectrum(rec, opt);
      f.add(s.peaks[0].frequency_hz, s.peaks[0].frequency_sigma_hz, k.fn);
      z.add(s.peaks[0].damping_ratio, s.peaks[0].damping_sigma, k.zeta);
    }
    // 60 records: the 0.90-0.98 band of the main Monte Carlo is met by a calibrated sigma only
    // with probability ~0.75 here (59 of 60 inside has probability 0.17), so this one checks
    // that sigma is not too small, and not absurdly large.
    expect_calibrated(f, k.zeta > 0.05 ? "f (zeta 0.1)" : "f (6 periods)", 0.05, 0.90, 1.0);
    EXPECT_GE(z.fraction(), 0.85) << "zeta " << k.zeta;
  }
}

TEST(Uncertainty, SameRecordSameSigmasOtherRecordsIndependentDraws) {
  // The bootstrap's draws derive from the seed and the record: reproducible for one record,
  // different for another (a common draw would make every record's sigma err alike).
  const VibrationRecord a = simulate_free_decay(tap(1.0, 0.02, 1), "a");
  const VibrationRecord b = simulate_free_decay(tap(1.0, 0.02, 2), "b");
  SpectrumOptions opt;
  opt.modes = 2;
  const SpectrumResult a1 = analyse_spectrum(a, opt), a2 = analyse_spectrum(a, opt);
  EXPECT_EQ(a1.peaks[0].frequency_sigma_hz, a2.peaks[0].frequency_sigma_hz);
  EXPECT_EQ(a1.peaks[1].damping_sigma, a2.peaks[1].damping_sigma);
  // The same noise-free record with a different seed gives another sigma (its own draws).
  opt.bootstrap_seed = 2;
  const SpectrumResult a3 = analyse_spectrum(a, opt);
  EXPECT_NE(a1.peaks[0].frequency_sigma_hz, a3.peaks[0].frequency_sigma_hz);
  opt.bootstrap_seed = 1;
  const SpectrumResult b1 = analyse_spectrum(b, opt);
  EXPECT_NE(a1.peaks[0].frequency_sigma_hz / a1.peaks[0].frequency_hz,
            b1.peaks[0].frequency_sigma_hz / b1.peaks[0].frequency_hz);
}
