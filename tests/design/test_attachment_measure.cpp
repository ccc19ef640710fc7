// Tests of the attachment measure (magmas/control/attachment_measure.hpp) against
// values computed without it: the classical cantilever closed forms (bare and with a
// tip mass, docs/paper-corrections.md C7), a Rayleigh-Ritz solution in the bare modes (a second method
// for interior masses), the PBH condition, and the long-horizon Gramian limit.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <boost/math/quadrature/gauss.hpp>
#include <boost/math/tools/toms748_solve.hpp>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "magmas/beam/modal_beam.hpp"
#include "magmas/control/attachment_measure.hpp"
#include "magmas/core/error.hpp"
#include "design_test_support.hpp"

namespace {

using magmas::design_test::expect_input_error;
using magmas::BeamProperties;
using magmas::InputError;
using magmas::ModalBeam;
using magmas::PointMass;
using namespace magmas::control;

using magmas::design_test::kPaperLoad;

double solve(const auto& f, double a, double b) {
  std::uintmax_t iters = 200;
  const auto r = boost::math::tools::toms748_solve(f, a, b, boost::math::tools::eps_tolerance<double>(52), iters);
  return 0.5 * (r.first + r.second);
}

// Classical cantilever with a tip mass m (m = 0: bare), written out here so the
// test does not go through ModalBeam: the i-th root (0-based) bL of
//   1 + cos bL cosh bL + mu bL (cos bL sinh bL - sin bL cosh bL) = 0,  mu = m / (rhoA L)
// (divided by cosh bL to stay bounded), and the shape
//   phi(x) = c [cosh bx - cos bx - s (sinh bx - sin bx)],  s = (cosh bL + cos bL) / (sinh bL + sin bL)
// (phi''(L) = 0), c from rhoA int phi^2 + m phi(L)^2 = 1, sign phi(L) > 0.
struct ClosedFormMode {
  double beta = 0.0, s = 0.0, c = 0.0;
  double raw(double x) const {
    const double b = beta * x;
    return std::cosh(b) - std::cos(b) - s * (std::sinh(b) - std::sin(b));
  }
  double operator()(double x) const { return c * raw(x); }
};

ClosedFormMode closed_form_mode(const BeamProperties& p, double tip_mass, int i) {
  const double mu = tip_mass / (p.rhoA * p.length);
  auto f = [mu](double z) {
    return 1.0 / std::cosh(z) + std::cos(z) + mu * z * (std::cos(z) * std::tanh(z) - std::sin(z));
  };
  // Roots lie in ((i + 1/2) pi - pi/2, (i + 1/2) pi + pi/2) for every mu >= 0; scan to be safe.
  int found = -1;
  double z = 1e-6, fz = f(z), root = 0.0;
  for (double zb = 0.01; zb < 40.0; zb += 0.01) {
    const double fb = f(zb);
    if (fz * fb < 0.0 && ++found == i) {
      root = solve(f, z, zb);
      break;
    }
    z = zb;
    fz = fb;
  }
  EXPECT_EQ(found, i) << "closed-form root " << i << " not bracketed";
  ClosedFormMode m;
  m.beta = root / p.length;
  const double bL = root;
  m.s = (std::cosh(bL) + std::cos(bL)) / (std::sinh(bL) + std::sin(bL));
  const double integral = boost::math::quadrature::gauss<double, 40>::integrate(
      [&](double x) { return m.raw(x) * m.raw(x); }, 0.0, p.length);
  const double tip = m.raw(p.length);
  m.c = 1.0 / std::sqrt(p.rhoA * integral + tip_mass * tip * tip);
  if (tip < 0.0) m.c = -m.c;
  return m;
}

// ---------------------------------------------------------------------------
// Theorem 1's design condition: the measure vanishes at a node of a mode.

TEST(AttachmentMeasure, VanishesAtTheModeTwoNodeForOneRobot) {
  // The bare cantilever's mode-2 node (classically x = 0.7834 L), from the closed form.
  const ClosedFormMode bare2 = closed_form_mode(kPaperLoad, 0.0, 1);
  const double node = solve([&](double x) { return bare2.raw(x); }, 0.5 * kPaperLoad.length, 0.95 * kPaperLoad.length);
  EXPECT_NEAR(node / kPaperLoad.length, 0.7834, 1e-4);

  // A 1 kg robot there: mode 2 cannot be actuated (its gain is zero to rounding),
  // mode 1 can, and the measure is the mode-2 gain.
  const auto at_node = evaluate_attachment(kPaperLoad, {{node, 1.0}}, 2);
  const double peak = evaluate_attachment(kPaperLoad, {{kPaperLoad.length, 1.0}}, 2).mode_gains.maxCoeff();
  EXPECT_LT(at_node.measure, 1e-20 * peak);
  EXPECT_EQ(at_node.worst_mode, 1);
  EXPECT_GT(at_node.mode_gains(0), 0.1 * peak);
  // A mass at a node leaves that mode unchanged: the loaded beam's mode-2
  // frequency is the bare one (omega = (bL)^2 sqrt(EI / (rhoA L^4))).
  const double omega2_bare = std::pow(bare2.beta, 2) * std::sqrt(kPaperLoad.EI / kPaperLoad.rhoA);
  EXPECT_NEAR(at_node.beam.omega()(1), omega2_bare, 1e-9 * omega2_bare);

  // Away from the node (5 cm either side) the measure is clearly positive.
  EXPECT_GT(attachment_measure(kPaperLoad, {{node - 0.05, 1.0}}, 2), 1e-4);
  EXPECT_GT(attachment_measure(kPaperLoad, {{node + 0.05, 1.0}}, 2), 1e-4);

  // attachment_nodes finds it (for any robot mass: the fixed point is the bare node).
  for (double mass : {0.2, 1.0, 3.0}) {
    const auto nodes = attachment_nodes(kPaperLoad, mass, 2, 1, 0.05, kPaperLoad.length);
    ASSERT_EQ(nodes.size(), 1u) << "mass " << mass;
    EXPECT_NEAR(nodes[0], node, 1e-9 * kPaperLoad.length) << "mass " << mass;
  }
  // Mode 1 has no node on (0, L].
  EXPECT_TRUE(attachment_nodes(kPaperLoad, 1.0, 2, 0, 0.05, kPaperLoad.length).empty());
}

TEST(AttachmentMeasure, ModeThreeNodesAndSeveralRobotsFollowPbh) {
  // Mode 3 (index 2) of the bare cantilever has nodes at 0.5035 L and 0.8677 L.
  const ClosedFormMode bare3 = closed_form_mode(kPaperLoad, 0.0, 2);
  const double L = kPaperLoad.length;
  const double n1 = solve([&](double x) { return bare3.raw(x); }, 0.4 * L, 0.6 * L);
  const double n2 = solve([&](double x) { return bare3.raw(x); }, 0.8 * L, 0.95 * L);
  EXPECT_NEAR(n1 / L, 0.5035, 1e-4);
  EXPECT_NEAR(n2 / L, 0.8677, 1e-4);
  const auto nodes = attachment_nodes(kPaperLoad, 0.5, 3, 2, 0.05, L);
  ASSERT_EQ(nodes.size(), 2u);
  EXPECT_NEAR(nodes[0], n1, 1e-9 * L);
  EXPECT_NEAR(nodes[1], n2, 1e-9 * L);

  // Two robots, both on mode-3 nodes: (16) is uncontrollable (PBH) and the measure is 0.
  const auto both = evaluate_attachment(kPaperLoad, {{n1, 0.5}, {n2, 0.5}}, 3);
  EXPECT_LT(both.measure, 1e-20);
  EXPECT_EQ(both.worst_mode, 2);
  // One of them moved off its node: every mode is actuated again.
  EXPECT_GT(attachment_measure(kPaperLoad, {{n1, 0.5}, {L, 0.5}}, 3), 1e-3);
}

// ---------------------------------------------------------------------------
// The robots' masses enter the modes.

TEST(AttachmentMeasure, TipRobotUsesTheLoadedModesNotTheBareOnes) {
  // One robot at the tip: g_i = phi_i(L)^2 of the tip-mass cantilever (closed form).
  const double L = kPaperLoad.length;
  for (double mass : {0.3, 1.0, 2.5}) {
    const auto e = evaluate_attachment(kPaperLoad, {{L, mass}}, 3);
    for (int i = 0; i < 3; ++i) {
      const ClosedFormMode loaded = closed_form_mode(kPaperLoad, mass, i);
      const ClosedFormMode bare = closed_form_mode(kPaperLoad, 0.0, i);
      const double expected = loaded(L) * loaded(L);
      EXPECT_NEAR(e.mode_gains(i), expected, 1e-9 * expected) << "mass " << mass << " mode " << i;
      // With bare-beam shapes the gain would be far off (bare: phi_i(L)^2 = 4 / (rhoA L)).
      EXPECT_NEAR(bare(L) * bare(L), 4.0 / (kPaperLoad.rhoA * L), 1e-9 * 4.0 / (kPaperLoad.rhoA * L));
      EXPECT_GT(std::abs(e.mode_gains(i) - bare(L) * bare(L)), 0.2 * bare(L) * bare(L)) << "mass " << mass;
    }
  }
  // docs/paper-corrections.md C8: the paper's load with the 1 kg robot at the tip, 0.472 and 6.393 Hz (bare: 1.416, 8.876).
  const auto e = evaluate_attachment(kPaperLoad, {{L, 1.0}}, 2);
  EXPECT_NEAR(e.beam.frequencies_hz()(0), 0.472, 1e-3);
  EXPECT_NEAR(e.beam.frequencies_hz()(1), 6.393, 1e-3);
}

TEST(AttachmentMeasure, InteriorRobotsAgreeWithRayleighRitzInBareModes) {
  // Second method: Rayleigh-Ritz for the loaded beam in the basis of N = 30 bare modes,
  //   K v = omega^2 M v,  K = diag(omega_b^2),  M = I + sum_r m_r Phi_b(x_r)^T Phi_b(x_r),
  // v^T M v = 1, phi_i(x_r) = Phi_b(x_r) v_i. It converges from above like N^-3
  // (at N = 30: omega to ~1e-5, gains to ~2e-5 relative for mode 2).
  const std::vector<PointMass> robots{{0.9, 0.8}, {1.7, 1.3}};
  const int m = 2, N = 30;
  const auto e = evaluate_attachment(kPaperLoad, robots, m);
  const ModalBeam bare = ModalBeam::build(kPaperLoad, {}, N);
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(N, N);
  for (const auto& r : robots) {
    const Eigen::VectorXd row = bare.shape_row(r.position);
    M += r.mass * row * row.transpose();
  }
  const Eigen::MatrixXd K = bare.omega().cwiseAbs2().asDiagonal();
  const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> ritz(K, M);  // v^T M v = 1
  for (int i = 0; i < m; ++i) {
    const double omega_ritz = std::sqrt(ritz.eigenvalues()(i));
    EXPECT_NEAR(e.beam.omega()(i), omega_ritz, 3e-5 * omega_ritz) << "mode " << i;
    double gain = 0.0;
    for (const auto& r : robots) gain += std::pow(bare.shape_row(r.position).dot(ritz.eigenvectors().col(i)), 2);
    EXPECT_NEAR(e.mode_gains(i), gain, 1e-4 * gain) << "mode " << i;
    // The bare modes alone would give a different measure: the masses matter.
    double bare_gain = 0.0;
    for (const auto& r : robots) bare_gain += std::pow(bare.shape(i, r.position), 2);
    EXPECT_GT(std::abs(e.mode_gains(i) - bare_gain), 0.05 * bare_gain) << "mode " << i;
    // And the masses lower every frequency (Rayleigh).
    EXPECT_LT(e.beam.omega()(i), bare.omega()(i));
  }
  EXPECT_DOUBLE_EQ(e.measure, e.mode_gains.minCoeff());
}

// ---------------------------------------------------------------------------
// The Gramian variant tends to the worst-mode gain for long horizons.

TEST(AttachmentMeasure, GramianMeasureTendsToWorstModeGain) {
  const std::vector<PointMass> robots{{1.3, 1.0}, {2.5, 0.7}};
  const double mu = attachment_measure(kPaperLoad, robots, 2);
  AttachmentMeasureOptions g;
  g.kind = AttachmentMeasureKind::kGramianMinEigenvalue;
  const double T0 = default_attachment_horizon(kPaperLoad, robots, 2);
  // Three periods of mode 1 with all 1.7 kg at the tip (closed form).
  const ClosedFormMode tip = closed_form_mode(kPaperLoad, 1.7, 0);
  const double omega_tip = std::pow(tip.beta, 2) * std::sqrt(kPaperLoad.EI / kPaperLoad.rhoA);
  EXPECT_NEAR(T0, 3.0 * 2.0 * M_PI / omega_tip, 1e-9 * T0);
  double previous_error = 1e300;
  for (double periods : {10.0, 100.0, 1000.0}) {
    g.horizon = T0 * periods / 3.0;
    const auto e = evaluate_attachment(kPaperLoad, robots, 2, g);
    EXPECT_DOUBLE_EQ(e.horizon, g.horizon);
    const double error = std::abs(e.measure - mu);
    EXPECT_LT(error, previous_error) << periods << " periods";
    previous_error = error;
  }
  EXPECT_LT(previous_error, 1e-2 * mu);  // O(1 / (omega T))
  // At a node the Gramian is singular too.
  const auto nodes = attachment_nodes(kPaperLoad, 1.0, 2, 1, 0.1, 2.5);
  ASSERT_EQ(nodes.size(), 1u);
  g.horizon = 0.0;
  EXPECT_LT(attachment_measure(kPaperLoad, {{nodes[0], 1.0}}, 2, g), 1e-12);
}

// ---------------------------------------------------------------------------
// Bad input: InputError naming the quantity, never a crash or a NaN.

TEST(AttachmentMeasure, BadInputIsAnInputError) {
  expect_input_error([] { attachment_measure(kPaperLoad, {}, 2); }, "no aerial robots");
  expect_input_error([] { attachment_measure(kPaperLoad, {{1.0, 1.0}}, 0); }, "modes = 0");
  expect_input_error([] { attachment_measure(kPaperLoad, {{0.0, 1.0}}, 2); }, "robot 1 at x = 0");
  expect_input_error([] { attachment_measure(kPaperLoad, {{1.0, 1.0}, {2.6, 1.0}}, 2); }, "robot 2 at x = 2.6");
  expect_input_error([] { attachment_measure(kPaperLoad, {{1.0, -1.0}}, 2); }, "robot 1 mass = -1");
  expect_input_error([] { attachment_measure(kPaperLoad, {{1.0, std::nan("")}}, 2); }, "mass = nan");
  expect_input_error([] { attachment_measure(kPaperLoad, {{std::nan(""), 1.0}}, 2); }, "x = nan");
  AttachmentMeasureOptions g;
  g.kind = AttachmentMeasureKind::kGramianMinEigenvalue;
  g.horizon = std::nan("");
  expect_input_error([&] { attachment_measure(kPaperLoad, {{1.0, 1.0}}, 2, g); }, "horizon = nan");
  g.horizon = INFINITY;
  expect_input_error([&] { attachment_measure(kPaperLoad, {{1.0, 1.0}}, 2, g); }, "horizon = inf");
  expect_input_error([] { attachment_nodes(kPaperLoad, 1.0, 2, 2, 0.1, 2.5); }, "mode index 2");
  expect_input_error([] { attachment_nodes(kPaperLoad, 1.0, 2, 0, 1.0, 0.5); }, "range [1, 0.5]");
  expect_input_error([] { attachment_nodes(kPaperLoad, 1.0, 2, 0, 0.1, 2.5, 1); }, "samples = 1");
}

}  // namespace
