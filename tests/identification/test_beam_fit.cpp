// Fit of EI and rhoA: closed-form anchors (bare cantilever table, static deflection),
// exact round trips, covariance against a finite-difference Jacobian, the
// non-identifiable bare-beam case, and the full records -> spectrum -> fit round trip.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include <Eigen/LU>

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

constexpr double kPi = std::numbers::pi;
// Clamped-free beam, roots of 1 + cos(x) cosh(x) = 0 (e.g. Blevins, Formulas for
// natural frequency and mode shape, Table 8-1).
constexpr double kBetaL[2] = {1.875104068711961, 4.694091132974175};
const BeamProperties kPaper{2.5, 51.3, 0.205};  // the paper's load (Sec. V)

FitConfiguration exact_config(const BeamProperties& beam, double tip_mass, int modes, double rel_sigma) {
  FitConfiguration c;
  c.label = "tip " + std::to_string(tip_mass) + " kg";
  if (tip_mass > 0.0) c.masses.push_back({beam.length, tip_mass});
  c.frequencies_hz = model_frequencies_hz(beam, c.masses, modes);
  c.sigma_hz = rel_sigma * c.frequencies_hz;
  return c;
}

}  // namespace

TEST(BeamFit, PaperBareFrequenciesWithKnownMassGiveEI) {
  // Sec. V: 1.44 and 8.98 Hz measured on the bare 2.5 m load; rhoA = 0.205 kg/m known
  // through the beam mass. Independent value: f_i = c_i sqrt(EI) with
  // c_i = (beta_i L)^2 / (2 pi L^2 sqrt(rhoA)) is linear in sqrt(EI): weighted LS.
  BeamFitProblem prob;
  prob.length = 2.5;
  FitConfiguration c;
  c.label = "paper bare load";
  c.frequencies_hz = Eigen::Vector2d(1.44, 8.98);
  c.sigma_hz = Eigen::Vector2d(0.01, 0.01);
  prob.configurations = {c};
  prob.beam_mass = 0.205 * 2.5;
  prob.beam_mass_sigma = 1e-9;
  const auto r = fit_beam(prob);
  ASSERT_TRUE(r.converged) << r.solver_report;
  ASSERT_TRUE(r.identifiable) << r.explanation;
  double num = 0, den = 0;
  for (int i = 0; i < 2; ++i) {
    const double ci = kBetaL[i] * kBetaL[i] / (2 * kPi * 2.5 * 2.5 * std::sqrt(0.205));
    num += ci * c.frequencies_hz[i];
    den += ci * ci;
  }
  const double ei = std::pow(num / den, 2);
  EXPECT_NEAR(*r.EI, ei, 1e-6 * ei);
  EXPECT_NEAR(*r.rhoA, 0.205, 1e-8);
  EXPECT_NEAR(*r.EI, 52.9, 0.5);  // the measured frequencies lie ~1.5 % above the model's 1.416/8.876
}

TEST(BeamFit, BareBeamIsNotIdentifiable) {
  BeamFitProblem prob;
  prob.length = kPaper.length;
  prob.configurations = {exact_config(kPaper, 0.0, 2, 1e-3)};
  const auto r = fit_beam(prob);
  ASSERT_TRUE(r.converged) << r.solver_report;
  EXPECT_FALSE(r.identifiable);
  EXPECT_FALSE(r.EI.has_value());
  EXPECT_FALSE(r.rhoA.has_value());
  EXPECT_THAT(r.explanation, HasSubstr("EI/rhoA"));
  EXPECT_NEAR(r.ratio_EI_over_rhoA, kPaper.EI / kPaper.rhoA, 1e-6 * kPaper.EI / kPaper.rhoA);
  // The ratio's sigma: ln f_i = const + ln(ratio)/2, so sigma(ln ratio) = 2 / sqrt(sum (f_i/sigma_i)^2)
  // relative = 2 / sqrt(2 / 1e-6) (both frequencies at 0.1 %).
  EXPECT_NEAR(r.ratio_sigma / r.ratio_EI_over_rhoA, 2.0 / std::sqrt(2.0 / 1e-6), 1e-6);
}

TEST(BeamFit, TinyMassIsPoorlyIdentifiable) {
  BeamFitProblem prob;
  prob.length = kPaper.length;
  prob.configurations = {exact_config(kPaper, 1e-4, 2, 1e-2)};
  const auto r = fit_beam(prob);
  EXPECT_FALSE(r.identifiable);
  EXPECT_FALSE(r.EI.has_value());
  EXPECT_NEAR(r.ratio_EI_over_rhoA, kPaper.EI / kPaper.rhoA, 1e-3 * kPaper.EI / kPaper.rhoA);
}

TEST(BeamFit, ExactTwoTipMassesRoundTrip) {
  BeamFitProblem prob;
  prob.length = kPaper.length;
  prob.configurations = {exact_config(kPaper, 0.5, 2, 1e-3), exact_config(kPaper, 1.0, 2, 1e-3)};
  const auto r = fit_beam(prob);
  ASSERT_TRUE(r.identifiable) << r.explanation;
  EXPECT_NEAR(*r.EI, kPaper.EI, 1e-6 * kPaper.EI);
  EXPECT_NEAR(*r.rhoA, kPaper.rhoA, 1e-6 * kPaper.rhoA);
  EXPECT_LT(r.chi2, 1e-8);
  EXPECT_EQ(r.dof, 2);

  // Covariance against an independent finite-difference Jacobian of the forward model
  // in (ln EI, ln rhoA): cov = (J^T J)^{-1} (chi2 ~ 0, so no scaling).
  Eigen::MatrixXd j(4, 2);
  const double h = 1e-5;
  for (int col = 0; col < 2; ++col) {
    Eigen::VectorXd fp(4), fm(4);
    for (int sgn : {1, -1}) {
      BeamProperties b = kPaper;
      (col == 0 ? b.EI : b.rhoA) *= std::exp(sgn * h);
      Eigen::VectorXd f(4);
      for (int c = 0; c < 2; ++c)
        f.segment(2 * c, 2) = model_frequencies_hz(b, prob.configurations[c].masses, 2)
                                  .cwiseQuotient(prob.configurations[c].sigma_hz);
      (sgn > 0 ? fp : fm) = f;
    }
    j.col(col) = (fp - fm) / (2 * h);
  }
  const Eigen::Matrix2d cov = (j.transpose() * j).inverse();
  EXPECT_NEAR(*r.EI_sigma / *r.EI, std::sqrt(cov(0, 0)), 1e-4 * std::sqrt(cov(0, 0)));
  EXPECT_NEAR(*r.rhoA_sigma / *r.rhoA, std::sqrt(cov(1, 1)), 1e-4 * std::sqrt(cov(1, 1)));
  EXPECT_NEAR(*r.correlation, cov(0, 1) / std::sqrt(cov(0, 0) * cov(1, 1)), 1e-4);
}

TEST(BeamFit, StaticTipDeflectionSeparatesABareBeam) {
  // w = P L^3 / (3 EI) fixes EI; the bare frequencies then fix rhoA.
  BeamFitProblem prob;
  prob.length = kPaper.length;
  prob.configurations = {exact_config(kPaper, 0.0, 2, 1e-3)};
  const double load = 2.0;
  prob.static_tip = StaticTipDeflection{load, load * std::pow(kPaper.length, 3) / (3 * kPaper.EI), 1e-5};
  const auto r = fit_beam(prob);
  ASSERT_TRUE(r.identifiable) << r.explanation;
  EXPECT_NEAR(*r.EI, kPaper.EI, 1e-5 * kPaper.EI);
  EXPECT_NEAR(*r.rhoA, kPaper.rhoA, 1e-5 * kPaper.rhoA);
  EXPECT_NEAR(*r.static_tip_residual, 0.0, 1e-9);
}

TEST(BeamFit, BadProblemsNameTheField) {
  BeamFitProblem prob;
  prob.length = 2.5;
  auto msg = [&]() -> std::string {
    try {
      fit_beam(prob);
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_THAT(msg(), HasSubstr("configurations: none given"));
  FitConfiguration c;
  c.label = "r1.csv";
  c.frequencies_hz = Eigen::Vector2d(8.0, 1.4);
  c.sigma_hz = Eigen::Vector2d(0.01, 0.01);
  prob.configurations = {c};
  EXPECT_THAT(msg(), HasSubstr("configurations[0] (r1.csv).frequencies_hz[1] = 1.4 Hz, expected increasing"));
  prob.configurations[0].frequencies_hz = Eigen::Vector2d(1.4, 8.0);
  prob.configurations[0].sigma_hz[0] = 0.0;
  EXPECT_THAT(msg(), HasSubstr("sigma_hz[0] = 0"));
  prob.configurations[0].sigma_hz[0] = 0.01;
  prob.configurations[0].masses = {{3.0, 1.0}};
  EXPECT_THAT(msg(), HasSubstr("masses[0].position = 3 m, expected in (0, L = 2.5]"));
  prob.configurations[0].masses.clear();
  prob.length = -1;
  EXPECT_THAT(msg(), HasSubstr("length = -1 m"));
}

// Round trip: free vibration of a known beam (the paper's load), 0.5-5 %
// damping, noise, two tip-mass configurations, two channels; EI and rhoA within 1 %.
TEST(BeamFit, RecordsRoundTripWithinOnePercent) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    BeamFitProblem prob;
    prob.length = kPaper.length;
    std::vector<double> tip_masses{0.5, 1.0};
    for (std::size_t c = 0; c < tip_masses.size(); ++c) {
      FreeDecaySpec spec;
      spec.beam = kPaper;
      spec.masses = {{kPaper.length, tip_masses[c]}};
      spec.modes = 4;
      spec.damping_ratio = {0.005 + 0.01 * c, 0.02, 0.04, 0.05};
      spec.tap_position = 0.7 * kPaper.length;
      spec.sensors = {{kPaper.length, SensorKind::kDeflection}, {0.5 * kPaper.length, SensorKind::kAcceleration}};
      spec.duration = 20.0;
      spec.sample_rate = 500.0;
      spec.noise_relative = 0.02;
      spec.seed = seed * 10 + c;
      const auto rec = simulate_free_decay(spec, "config" + std::to_string(c));
      SpectrumOptions opt;
      opt.modes = 2;
      const auto s = analyse_spectrum(rec, opt);
      FitConfiguration fc;
      fc.label = rec.source;
      fc.masses = spec.masses;
      fc.frequencies_hz.resize(2);
      fc.sigma_hz.resize(2);
      for (int i = 0; i < 2; ++i) {
        fc.frequencies_hz[i] = s.peaks[i].frequency_hz;
        fc.sigma_hz[i] = s.peaks[i].frequency_sigma_hz;
        EXPECT_NEAR(s.peaks[i].damping_ratio, spec.damping_ratio[i], 0.2 * spec.damping_ratio[i] + 0.002);
      }
      prob.configurations.push_back(fc);
    }
    const auto r = fit_beam(prob);
    ASSERT_TRUE(r.identifiable) << r.explanation;
    EXPECT_NEAR(*r.EI, kPaper.EI, 0.01 * kPaper.EI) << "seed " << seed;
    EXPECT_NEAR(*r.rhoA, kPaper.rhoA, 0.01 * kPaper.rhoA) << "seed " << seed;
    EXPECT_LT(std::abs(*r.EI - kPaper.EI), 5 * *r.EI_sigma + 1e-3 * kPaper.EI);
    EXPECT_LT(std::abs(*r.rhoA - kPaper.rhoA), 5 * *r.rhoA_sigma + 1e-3 * kPaper.rhoA);
  }
}
