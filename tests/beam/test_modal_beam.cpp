// Tests of the modal model of the flexible load (magmas/beam/modal_beam.hpp).
// Independent references: classical cantilever roots, the asymptotic formula,
// a Hermite-cubic finite-element model written here (second method), the
// static flexibility L^3 / (3 EI), and the shear/moment identities at the clamp.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>

#include "magmas/beam/modal_beam.hpp"
#include "magmas/core/error.hpp"

namespace magmas {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
constexpr double kPi = std::numbers::pi;

// The paper's load (Sec. V, docs/paper-corrections.md C8).
const BeamProperties kPaperLoad{2.5, 51.3, 0.205};
const BeamProperties kUnit{1.0, 1.0, 1.0};

// ---------------------------------------------------------------------------
// Second method: Hermite-cubic finite elements (consistent mass), clamp at 0,
// point masses lumped at nodes (positions must be on the element grid).
// ---------------------------------------------------------------------------
Eigen::VectorXd fe_omegas(const BeamProperties& b, const std::vector<PointMass>& masses, int elements, int count) {
  const int n = 2 * elements;  // (w, w') at nodes 1..elements
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n, n), M = Eigen::MatrixXd::Zero(n, n);
  const double h = b.length / elements;
  Eigen::Matrix4d ke, me;
  ke << 12, 6 * h, -12, 6 * h, 6 * h, 4 * h * h, -6 * h, 2 * h * h, -12, -6 * h, 12, -6 * h, 6 * h, 2 * h * h,
      -6 * h, 4 * h * h;
  ke *= b.EI / (h * h * h);
  me << 156, 22 * h, 54, -13 * h, 22 * h, 4 * h * h, 13 * h, -3 * h * h, 54, 13 * h, 156, -22 * h, -13 * h,
      -3 * h * h, -22 * h, 4 * h * h;
  me *= b.rhoA * h / 420.0;
  for (int e = 0; e < elements; ++e) {
    const int g[4] = {2 * e - 2, 2 * e - 1, 2 * e, 2 * e + 1};  // global DOF (negative: clamped)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c)
        if (g[r] >= 0 && g[c] >= 0) {
          K(g[r], g[c]) += ke(r, c);
          M(g[r], g[c]) += me(r, c);
        }
  }
  for (const auto& p : masses) {
    const int node = static_cast<int>(std::lround(p.position / h));
    EXPECT_NEAR(node * h, p.position, 1e-12) << "FE reference needs masses on nodes";
    M(2 * node - 2, 2 * node - 2) += p.mass;
  }
  // Solve M v = (1 / omega^2) K v: the lowest frequencies are then the largest
  // eigenvalues, accurate relative to the spectrum's top (K v = omega^2 M v would
  // lose them to the condition number of K, ~ (L / h)^4).
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(M, K);
  const Eigen::VectorXd flex = es.eigenvalues();
  Eigen::VectorXd omega(count);
  for (int i = 0; i < count; ++i) omega(i) = 1.0 / std::sqrt(flex(n - 1 - i));
  return omega;
}

// Richardson extrapolation of the FE frequencies from n and 2n elements: the
// Hermite-cubic eigenvalue error is O(h^4), so (16 w^2(2n) - w^2(n)) / 15 is
// O(h^6). (Fine meshes are not an option: the dense eigen-solve loses digits as
// cond(K) ~ n^4.)
Eigen::VectorXd fe_richardson(const BeamProperties& b, const std::vector<PointMass>& masses, int n, int count) {
  const Eigen::VectorXd w1 = fe_omegas(b, masses, n, count), w2 = fe_omegas(b, masses, 2 * n, count);
  return ((16.0 * w2.array().square() - w1.array().square()) / 15.0).sqrt().matrix();
}

// ---------------------------------------------------------------------------
// Frequencies
// ---------------------------------------------------------------------------

TEST(ModalBeam, BareCantileverRootsMatchClassicalValues) {
  const ModalBeam mb = ModalBeam::build(kUnit, {}, 30);
  EXPECT_EQ(mb.method(), ModalMethod::kAnalyticTipMass);
  // Classical roots of 1 + cos z cosh z = 0 (e.g. Blevins 1979, Table 8-1).
  const double ref[4] = {1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349};
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(mb.beta()(i), ref[i], 1e-9) << "mode " << i;
  // Asymptotics: z_i = (2i - 1) pi / 2 + O(e^{-z_i}) (i 1-based).
  for (int i = 5; i <= 30; ++i) {
    const double asym = (2 * i - 1) * kPi / 2;
    EXPECT_LT(std::abs(mb.beta()(i - 1) - asym), 4.0 * std::exp(-asym) + 1e-13) << "mode " << i;
  }
  for (int i = 1; i < 30; ++i) EXPECT_GT(mb.omega()(i), mb.omega()(i - 1));
  // omega = beta^2 sqrt(EI / rhoA), frequencies_hz = omega / 2 pi.
  EXPECT_NEAR(mb.omega()(0), std::pow(1.8751040687, 2), 1e-8);
  EXPECT_NEAR(mb.frequencies_hz()(0), mb.omega()(0) / (2 * kPi), 1e-15);
}

TEST(ModalBeam, TipMassFirstRootMatchesPublishedTableAndFiniteElements) {
  // First root lambda_1 = beta_1 L of the tip-mass cantilever, as tabulated for
  // the clamped-free beam with an end mass (Laura, Pombo & Susemihl, "A note on
  // the vibrations of a clamped-free beam with a mass at the free end", J. Sound
  // Vib. 37(2), 1974): mu = 0.2 -> 1.61640, 0.5 -> 1.41996, 1 -> 1.24792. The
  // table entries were not re-read from the paper here; they are confirmed by
  // the FE model of this file (independent method, 5e-8) below.
  const std::vector<std::pair<double, double>> table = {{0.2, 1.61640}, {0.5, 1.41996}, {1.0, 1.24792}};
  for (const auto& [mu, ref] : table) {
    const ModalBeam mb = ModalBeam::build(kUnit, {{1.0, mu}}, 3);
    EXPECT_NEAR(mb.beta()(0), ref, 5e-6) << "mu = " << mu;
  }
  for (double mu : {0.2, 0.5, 1.0, 2.0, 5.0, 100.0}) {
    const ModalBeam mb = ModalBeam::build(kUnit, {{1.0, mu}}, 4);
    const Eigen::VectorXd fe = fe_omegas(kUnit, {{1.0, mu}}, 160, 4);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(mb.omega()(i) / fe(i), 1.0, 5e-8) << "mu = " << mu << " mode " << i;
  }
}

TEST(ModalBeam, TipMassRootsSatisfyTheFrequencyEquationForLargeMassRatios) {
  for (double mu : {0.0, 1e-9, 0.01, 1.0, 100.0, 1000.0}) {
    const ModalBeam mb = ModalBeam::build(kUnit, {{1.0, mu}}, 30);
    for (int i = 0; i < 30; ++i) {
      const double z = mb.beta()(i);
      // Equation divided by cosh z, evaluated independently here; derivative scale ~ (1 + mu z).
      const double f = 1.0 / std::cosh(z) + std::cos(z) + mu * z * (std::cos(z) * std::tanh(z) - std::sin(z));
      EXPECT_LT(std::abs(f), 1e-12 * (1.0 + mu * z) * (1.0 + z)) << "mu " << mu << " mode " << i;
      if (i > 0) {
        EXPECT_GT(z, mb.beta()(i - 1));
      }
    }
  }
}

TEST(ModalBeam, PaperLoadFrequencies) {
  // docs/paper-corrections.md C8: 1.416 and 8.876 Hz bare; about 0.472 and 6.393 Hz with 1 kg at the tip.
  const ModalBeam bare = ModalBeam::build(kPaperLoad, {}, 2);
  EXPECT_NEAR(bare.frequencies_hz()(0), 1.416, 5e-4);
  EXPECT_NEAR(bare.frequencies_hz()(1), 8.876, 5e-4);
  const ModalBeam tip = ModalBeam::build(kPaperLoad, {{2.5, 1.0}}, 2);
  EXPECT_NEAR(tip.frequencies_hz()(0), 0.472, 5e-4);
  EXPECT_NEAR(tip.frequencies_hz()(1), 6.393, 5e-4);
}

// ---------------------------------------------------------------------------
// Orthogonality and normalisation
// ---------------------------------------------------------------------------

void expect_orthonormal(const ModalBeam& mb, double tol, const std::string& what) {
  const int m = mb.modes();
  const Eigen::MatrixXd mass_err = mb.modal_mass() - Eigen::MatrixXd::Identity(m, m);
  EXPECT_LT(mass_err.cwiseAbs().maxCoeff(), tol) << what;
  const double EI = mb.properties().EI;
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) {
      const double scale = std::sqrt(mb.omega()(i) * mb.omega()(j)) / EI;  // sqrt(d_ii d_jj)
      const double expect = i == j ? mb.omega()(i) * mb.omega()(i) / EI : 0.0;
      EXPECT_NEAR(mb.curvature_integrals()(i, j) / scale, expect / scale, tol) << what << " d(" << i << "," << j << ")";
    }
  EXPECT_LT((mb.modal_stiffness() - EI * mb.curvature_integrals()).norm(), 1e-12 * mb.modal_stiffness().norm());
}

TEST(ModalBeam, MassAndStiffnessOrthogonalityUpToMode20) {
  for (double mu : {0.0, 1.0, 100.0, 1000.0}) {
    const ModalBeam mb = ModalBeam::build(kPaperLoad, {{kPaperLoad.length, mu * 0.205 * 2.5}}, 20);
    expect_orthonormal(mb, 1e-10, "tip mu = " + std::to_string(mu));
  }
  const ModalBeam general =
      ModalBeam::build(kPaperLoad, {{0.7, 0.3}, {1.6, 2.0}, {2.5, 1.0}}, 20, ModalMethod::kTransferMatrix);
  expect_orthonormal(general, 1e-10, "three masses");
}

TEST(ModalBeam, ShapesAreNormalisedWithPositiveTipAndClampedAtZero) {
  const ModalBeam mb = ModalBeam::build(kPaperLoad, {{1.1, 0.4}, {2.5, 1.0}}, 8);
  for (int i = 0; i < mb.modes(); ++i) {
    EXPECT_GT(mb.shape(i, 2.5), 0.0) << i;
    EXPECT_NEAR(mb.shape(i, 0.0), 0.0, 1e-12) << i;
    EXPECT_NEAR(mb.shape(i, 0.0, 1), 0.0, 1e-10 * mb.beta()(i)) << i;
    EXPECT_NEAR(mb.shape(i, 2.5, 2), 0.0, 1e-9 * std::pow(mb.beta()(i), 2)) << i;
  }
  // Derivatives against central finite differences (h = 1e-5 m, error O(h^2)).
  const double h = 1e-5;
  for (int i = 0; i < mb.modes(); ++i)
    for (double x : {0.3, 0.9, 1.7, 2.2})
      for (int d = 0; d < 3; ++d) {
        const double fd = (mb.shape(i, x + h, d) - mb.shape(i, x - h, d)) / (2 * h);
        const double scale = std::pow(mb.beta()(i), d + 1);
        EXPECT_NEAR(fd / scale, mb.shape(i, x, d + 1) / scale, 1e-5) << "mode " << i << " x " << x << " d " << d;
      }
  // shape_row equals shape.
  const Eigen::VectorXd row = mb.shape_row(1.3, 2);
  for (int i = 0; i < mb.modes(); ++i) EXPECT_DOUBLE_EQ(row(i), mb.shape(i, 1.3, 2));
}

TEST(ModalBeam, BareShapesMatchClassicalFormAndStayBoundedAt30Modes) {
  const BeamProperties b = kPaperLoad;
  const double L = b.length, norm = 1.0 / std::sqrt(b.rhoA * L);
  const ModalBeam mb = ModalBeam::build(b, {}, 30);
  // Classical form (e.g. Blevins 1979): phi = C [cosh - cos - sigma (sinh - sin)](beta x),
  // sigma = (cosh + cos) / (sinh + sin)(beta L), with |phi(L)| = 2 C for the
  // normalisation rhoA int phi^2 = 1 and C = 1 / sqrt(rhoA L). Naive form is fine for beta L < 12.
  for (int i = 0; i < 4; ++i) {
    const double z = mb.beta()(i) * L;
    const double sigma = (std::cosh(z) + std::cos(z)) / (std::sinh(z) + std::sin(z));
    const double sign = (std::cosh(z) - std::cos(z) - sigma * (std::sinh(z) - std::sin(z))) > 0 ? 1.0 : -1.0;
    for (double x = 0.0; x <= L; x += L / 16) {
      const double t = mb.beta()(i) * x;
      const double ref = sign * norm * (std::cosh(t) - std::cos(t) - sigma * (std::sinh(t) - std::sin(t)));
      EXPECT_NEAR(mb.shape(i, x), ref, 1e-9 * norm) << "mode " << i << " x " << x;
    }
  }
  for (int i = 0; i < 30; ++i) EXPECT_NEAR(mb.shape(i, L), 2.0 * norm, 1e-9 * norm) << "mode " << i;
  // Large beta x: every shape and derivative finite and bounded (no overflow or cancellation).
  for (double mu : {0.0, 1000.0}) {
    const ModalBeam m30 = ModalBeam::build(b, {{L, mu * b.rhoA * L}}, 30);
    for (int i = 0; i < 30; ++i)
      for (int k = 0; k <= 200; ++k)
        for (int d = 0; d < 4; ++d) {
          // Derivatives scale as beta^d, but no faster than the static 1/L^d of a heavy-tip mode 0.
          const double v = m30.shape(i, L * k / 200, d) / std::pow(std::max(m30.beta()(i), 1.0 / L), d);
          ASSERT_TRUE(std::isfinite(v));
          EXPECT_LT(std::abs(v), 3.0 * norm) << "mu " << mu << " mode " << i << " d " << d;
        }
  }
}

TEST(ModalBeam, ShearJumpAtInteriorMass) {
  // EI (phi'''(x+) - phi'''(x-)) = m omega^2 phi(x) at a point mass.
  const double xk = 1.2, mk = 0.8;
  const ModalBeam mb = ModalBeam::build(kPaperLoad, {{xk, mk}}, 5);
  for (int i = 0; i < 5; ++i) {
    const double right = mb.shape(i, xk, 3);
    const double left = mb.shape(i, std::nextafter(xk, 0.0), 3);
    const double jump = kPaperLoad.EI * (right - left);
    const double expect = mk * mb.omega()(i) * mb.omega()(i) * mb.shape(i, xk);
    EXPECT_NEAR(jump, expect, 1e-8 * kPaperLoad.EI * std::pow(mb.beta()(i), 3)) << i;
  }
}

// ---------------------------------------------------------------------------
// Transfer-matrix method against the analytic tip-mass case and FE
// ---------------------------------------------------------------------------

TEST(ModalBeam, TransferMatrixAgreesWithAnalyticTipMass) {
  for (double tip : {0.0, 0.25, 1.0, 20.0}) {
    std::vector<PointMass> pm;
    if (tip > 0) pm.push_back({2.5, tip});
    const ModalBeam an = ModalBeam::build(kPaperLoad, pm, 5, ModalMethod::kAnalyticTipMass);
    // A negligible interior mass forces two segments (a different linear system).
    auto pm2 = pm;
    pm2.push_back({0.93, 1e-12});
    const ModalBeam tm = ModalBeam::build(kPaperLoad, pm2, 5);
    EXPECT_EQ(tm.method(), ModalMethod::kTransferMatrix);
    const ModalBeam tm1 = ModalBeam::build(kPaperLoad, pm, 5, ModalMethod::kTransferMatrix);
    for (int i = 0; i < 5; ++i) {
      EXPECT_NEAR(tm.omega()(i) / an.omega()(i), 1.0, 1e-10) << "tip " << tip << " mode " << i;
      EXPECT_NEAR(tm1.omega()(i) / an.omega()(i), 1.0, 1e-12) << "tip " << tip << " mode " << i;
      for (double x = 0.0; x <= 2.5; x += 0.125)
        for (int d = 0; d < 4; ++d) {
          const double scale = std::pow(an.beta()(i), d) / std::sqrt(0.205 * 2.5);
          EXPECT_NEAR(tm.shape(i, x, d) / scale, an.shape(i, x, d) / scale, 1e-8) << "x " << x << " d " << d;
          EXPECT_NEAR(tm1.shape(i, x, d) / scale, an.shape(i, x, d) / scale, 1e-9) << "x " << x << " d " << d;
        }
    }
  }
}

TEST(ModalBeam, SeveralInteriorMassesMatchFiniteElements) {
  const BeamProperties b = kPaperLoad;
  const std::vector<PointMass> pm = {{0.625, 0.3}, {1.25, 1.5}, {2.5, 1.0}};  // on the element grids
  const ModalBeam mb = ModalBeam::build(b, pm, 6);
  EXPECT_EQ(mb.method(), ModalMethod::kTransferMatrix);
  const Eigen::VectorXd fe20 = fe_omegas(b, pm, 20, 6), fe40 = fe_omegas(b, pm, 40, 6);
  const Eigen::VectorXd rich = fe_richardson(b, pm, 40, 6);
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(mb.omega()(i) / rich(i), 1.0, 1e-8) << i;
    // Rayleigh-Ritz: the FE frequencies are upper bounds, improving with the mesh
    // (up to the dense solver's round-off, ~1e-10 relative here).
    const double slack = 1e-9 * mb.omega()(i);
    EXPECT_GE(fe20(i), mb.omega()(i) - slack) << i;
    EXPECT_GE(fe40(i), mb.omega()(i) - slack) << i;
    EXPECT_LE(fe40(i) - mb.omega()(i), fe20(i) - mb.omega()(i) + slack) << i;
  }
}

TEST(ModalBeam, HeavyMassesCloseTogetherStillFindEveryMode) {
  // Heavy interior masses produce closely spaced roots; the FE model counts them.
  const BeamProperties b{1.0, 1.0, 1.0};
  const std::vector<PointMass> pm = {{0.25, 50.0}, {0.5, 50.0}, {0.75, 50.0}, {1.0, 50.0}};
  const ModalBeam mb = ModalBeam::build(b, pm, 10);
  const Eigen::VectorXd rich = fe_richardson(b, pm, 80, 10);
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(mb.omega()(i) / rich(i), 1.0, 1e-7) << i;
  expect_orthonormal(mb, 1e-10, "heavy masses");
}

TEST(ModalBeam, RandomMassLayoutsAreOrthonormalAndMatchFiniteElements) {
  // Fixed seed; 1..4 masses of 0.01..20 kg at random grid positions (grid L/40,
  // so the FE reference can place them on nodes).
  std::mt19937 gen(20261212);
  std::uniform_int_distribution<int> count(1, 4), node(1, 40);
  std::uniform_real_distribution<double> logm(std::log(0.01), std::log(20.0));
  for (int trial = 0; trial < 12; ++trial) {
    std::vector<PointMass> pm;
    const int k = count(gen);
    for (int j = 0; j < k; ++j) pm.push_back({kPaperLoad.length * node(gen) / 40.0, std::exp(logm(gen))});
    const ModalBeam mb = ModalBeam::build(kPaperLoad, pm, 16);
    expect_orthonormal(mb, 1e-9, "trial " + std::to_string(trial));
    const Eigen::VectorXd rich = fe_richardson(kPaperLoad, pm, 40, 5);
    for (int i = 0; i < 5; ++i) EXPECT_NEAR(mb.omega()(i) / rich(i), 1.0, 1e-7) << "trial " << trial << " mode " << i;
  }
}

// ---------------------------------------------------------------------------
// Static flexibility and moments
// ---------------------------------------------------------------------------

TEST(ModalBeam, ModalStaticTipDeflectionConvergesToPL3Over3EI) {
  const double P = 2.0, L = kPaperLoad.length, EI = kPaperLoad.EI;
  const double exact = P * L * L * L / (3 * EI);
  for (const auto& pm : {std::vector<PointMass>{}, std::vector<PointMass>{{2.5, 1.0}},
                         std::vector<PointMass>{{0.8, 0.5}, {1.9, 2.0}, {2.5, 1.0}}}) {
    const ModalBeam mb = ModalBeam::build(kPaperLoad, pm, 30);
    double sum = 0.0, prev_err = 1e300;
    for (int i = 0; i < 30; ++i) {
      sum += std::pow(mb.shape(i, L), 2) * P / std::pow(mb.omega()(i), 2);
      const double err = std::abs(sum - exact);
      EXPECT_LE(err, prev_err * (1 + 1e-12)) << "mode " << i;
      prev_err = err;
    }
    EXPECT_NEAR(sum / exact, 1.0, 2e-5) << "masses " << pm.size();
  }
}

TEST(ModalBeam, MassMomentsMatchClosedFormsAndClampIdentities) {
  const std::vector<PointMass> pm = {{0.8, 0.5}, {2.5, 1.0}};
  const ModalBeam mb = ModalBeam::build(kPaperLoad, pm, 8);
  const double rA = 0.205, L = 2.5;
  const MassMoments& mo = mb.moments();
  EXPECT_NEAR(mo.mass, rA * L + 1.5, 1e-14);
  EXPECT_NEAR(mo.first, rA * L * L / 2 + 0.5 * 0.8 + 1.0 * 2.5, 1e-13);
  EXPECT_NEAR(mo.second, rA * L * L * L / 3 + 0.5 * 0.64 + 1.0 * 6.25, 1e-13);
  // Integrating EI phi'''' = omega^2 mu phi over (0, L]: a_i = -EI phi_i'''(0) / omega_i^2,
  // and after one integration by parts b_i = EI phi_i''(0) / omega_i^2.
  for (int i = 0; i < 8; ++i) {
    const double w2 = std::pow(mb.omega()(i), 2);
    EXPECT_NEAR(mo.phi(i), -kPaperLoad.EI * mb.shape(i, 0.0, 3) / w2, 1e-10) << i;
    EXPECT_NEAR(mo.x_phi(i), kPaperLoad.EI * mb.shape(i, 0.0, 2) / w2, 1e-10) << i;
  }
  const ModalBeam none = ModalBeam::build(kPaperLoad, {}, 0);
  EXPECT_EQ(none.modes(), 0);
  EXPECT_NEAR(none.moments().mass, rA * L, 1e-15);
  EXPECT_EQ(none.moments().phi.size(), 0);
}

// ---------------------------------------------------------------------------
// Recovery of the modal coordinates
// ---------------------------------------------------------------------------

TEST(ModalRecovery, RoundTrip) {
  const ModalBeam mb = ModalBeam::build(kPaperLoad, {{2.5, 1.0}}, 4);
  const ModalRecovery rec(mb, {0.6, 1.3, 1.9, 2.5});
  std::mt19937 gen(42);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd delta(4);
    for (int i = 0; i < 4; ++i) delta(i) = u(gen);
    Eigen::VectorXd w(4);
    int j = 0;
    for (double x : {0.6, 1.3, 1.9, 2.5}) {
      w(j) = 0.0;
      for (int i = 0; i < 4; ++i) w(j) += mb.shape(i, x) * delta(i);
      ++j;
    }
    EXPECT_LT((rec.recover(w) - delta).norm(), 1e-12);
  }
  EXPECT_GT(rec.condition_number(), 1.0);
  EXPECT_EQ(rec.matrix().rows(), 4);
  EXPECT_THROW(rec.recover(Eigen::VectorXd::Zero(3)), NumericalError);
}

TEST(ModalRecovery, SingularOrBadPointsAreRejectedWithTheirValues) {
  const ModalBeam mb = ModalBeam::build(kPaperLoad, {{2.5, 1.0}}, 3);
  try {
    ModalRecovery(mb, {1.0, 1.0, 2.5});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("{1, 1, 2.5}"), HasSubstr("condition")));
  }
  EXPECT_THROW(ModalRecovery(mb, {1.0, 2.5}), InputError);
  try {
    ModalRecovery(mb, {1.0, 2.0, 3.0});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("point 3 m"));
  }
}

// ---------------------------------------------------------------------------
// Bad input
// ---------------------------------------------------------------------------

void expect_input_error(const std::function<void()>& f, const std::vector<std::string>& parts) {
  try {
    f();
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    for (const auto& p : parts) EXPECT_THAT(e.what(), HasSubstr(p));
  }
}

TEST(ModalBeam, BadInputThrowsNamingArgumentAndValue) {
  expect_input_error([] { ModalBeam::build({0.0, 1.0, 1.0}, {}, 3); }, {"length", "= 0"});
  expect_input_error([] { ModalBeam::build({1.0, -2.0, 1.0}, {}, 3); }, {"EI", "-2"});
  expect_input_error([] { ModalBeam::build({1.0, 1.0, std::nan("")}, {}, 3); }, {"rhoA", "nan"});
  expect_input_error([] { ModalBeam::build(kUnit, {{0.0, 1.0}}, 3); }, {"masses[0].position", "= 0"});
  expect_input_error([] { ModalBeam::build(kUnit, {{0.5, 1.0}, {1.5, 1.0}}, 3); },
                     {"masses[1].position", "1.5", "(0, L = 1]"});
  expect_input_error([] { ModalBeam::build(kUnit, {{0.5, -1.0}}, 3); }, {"masses[0].mass", "-1"});
  expect_input_error([] { ModalBeam::build(kUnit, {}, -1); }, {"modes = -1", "0..30"});
  expect_input_error([] { ModalBeam::build(kUnit, {}, 31); }, {"modes = 31"});
  expect_input_error([] { ModalBeam::build(kUnit, {{0.5, 1.0}}, 3, ModalMethod::kAnalyticTipMass); },
                     {"kAnalyticTipMass", "0.5"});
  const ModalBeam mb = ModalBeam::build(kUnit, {}, 3);
  expect_input_error([&] { (void)mb.shape(0, 1.5); }, {"x = 1.5"});
  expect_input_error([&] { (void)mb.shape(3, 0.5); }, {"i = 3"});
  expect_input_error([&] { (void)mb.shape(0, 0.5, 4); }, {"derivative = 4"});
  Eigen::VectorXd small(2);
  EXPECT_THROW(mb.shape_row(0.5, small, 0), NumericalError);
}

}  // namespace
}  // namespace magmas
