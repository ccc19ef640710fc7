// Controllability on a battery of systems (m = 1..20 modes, EI x 100 and / 10, 1-3 robots, a
// robot on a node): the PBH rank, Theorem 1 and the Gramian agree, and the LQR (19) solves.
// Independent values: Theorem 1's conditions (closed form for one robot), the Krylov rank of
// small well-scaled systems, a repeated frequency constructed by hand.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <string>

#include "magmas/control/controllability.hpp"
#include "magmas/control/linear_system.hpp"
#include "magmas/control/magmas_controllers.hpp"
#include "magmas/control/riccati.hpp"
#include "magmas/model/magmas_model.hpp"
#include "support/control_battery.hpp"

namespace mc = magmas::control;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

using magmas::test::node_at_robot;
using magmas::test::paper_with;

// Rank of the Krylov matrix of a small, well-scaled system by SVD (the textbook definition).
int krylov_rank(const MatrixXd& A, const MatrixXd& B) {
  const auto n = A.rows(), k = B.cols();
  MatrixXd C(n, n * k);
  C.leftCols(k) = B;
  for (Eigen::Index j = 1; j < n; ++j) C.middleCols(j * k, k) = A * C.middleCols((j - 1) * k, k);
  Eigen::JacobiSVD<MatrixXd> svd(C);
  svd.setThreshold(1e-10);
  return static_cast<int>(svd.rank());
}

}  // namespace

TEST(ControllabilityBattery, RankTheoremAndGramianAgreeFromOneToTwentyModes) {
  for (double ei : {1.0, 100.0, 0.1})
    for (int m : {1, 2, 3, 5, 8, 10, 15, 20}) {
      const auto cfg = paper_with(m, ei);
      const auto rep = mc::analyse_controllability(cfg, {0.0});
      const std::string at = "m = " + std::to_string(m) + ", EI x " + std::to_string(ei);
      EXPECT_TRUE(rep.design.satisfied && rep.control.satisfied && rep.physical.satisfied) << at;
      EXPECT_EQ(rep.rank, 2 * m) << at;  // was 14 of 16 at m = 8, 16 of 20 at m = 10
      EXPECT_TRUE(rep.controllable) << at;
      EXPECT_TRUE(rep.gramian_positive_definite) << at << ": " << rep.gramian_energy_min_eig << " vs "
                                                 << rep.gramian_reference_max_eig;
      EXPECT_TRUE(mc::is_stabilisable(rep.dynamics.F, rep.dynamics.G, false)) << at;
    }
}

TEST(ControllabilityBattery, RobotOnANodeLosesExactlyThatModeAtAnyModeCount) {
  // The bare beam's last node of mode 2 lies near 0.78 L for every number of modes kept.
  for (int m : {2, 3, 8, 10, 20}) {
    const auto cfg0 = paper_with(m);
    auto cfg = cfg0;
    cfg.aerial_robots[0].position = node_at_robot(cfg0, 1, 0.6 * cfg0.load.length, 0.9 * cfg0.load.length);
    const auto rep = mc::analyse_controllability(cfg, {0.0});
    const std::string at = "m = " + std::to_string(m);
    EXPECT_FALSE(rep.design.satisfied) << at;
    EXPECT_EQ(rep.rank, 2 * m - 2) << at;  // mode 2's two states, no more
    EXPECT_FALSE(rep.controllable) << at;
    EXPECT_FALSE(rep.gramian_positive_definite) << at;
    EXPECT_FALSE(mc::is_stabilisable(rep.dynamics.F, rep.dynamics.G, false)) << at;
    // A second robot off the node restores controllability (Theorem 1 with several robots).
    auto two = cfg;
    two.aerial_robots.push_back(two.aerial_robots[0]);
    two.aerial_robots[1].position = cfg0.load.length;
    const auto rep2 = mc::analyse_controllability(two, {0.0});
    EXPECT_EQ(rep2.rank, 2 * m) << at;
    EXPECT_TRUE(rep2.gramian_positive_definite) << at;
  }
}

TEST(ControllabilityBattery, ThreeRobotsAndARightAngle) {
  auto cfg = paper_with(10);
  cfg.aerial_robots.push_back(cfg.aerial_robots[0]);
  cfg.aerial_robots.push_back(cfg.aerial_robots[0]);
  cfg.aerial_robots[0].position = 1.0;
  cfg.aerial_robots[1].position = 1.8;
  cfg.aerial_robots[2].position = 2.5;
  const auto ok = mc::analyse_controllability(cfg, {0.0});
  EXPECT_EQ(ok.rank, 20);
  EXPECT_TRUE(ok.gramian_positive_definite);
  // Every thrust along the load (control condition fails for all): nothing is controllable.
  const auto none = mc::analyse_controllability(cfg, {std::acos(0.0)});
  EXPECT_FALSE(none.control.satisfied);
  EXPECT_EQ(none.rank, 0);
  EXPECT_FALSE(none.gramian_positive_definite);
}

TEST(ControllabilityBattery, PbhRankEqualsKrylovRankOnWellScaledSystems) {
  std::mt19937 rng(12);
  std::normal_distribution<double> N;
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 2 + trial % 5, k = 1 + trial % 2;
    MatrixXd A(n, n), B(n, k);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) A(i, j) = N(rng);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < k; ++j) B(i, j) = N(rng);
    if (trial % 3 == 0) {
      // Make it uncontrollable: B in an A-invariant subspace (span of the first column's orbit
      // under a block-triangular A).
      A.bottomLeftCorner(n - 1, 1).setZero();
      B.bottomRows(n - 1).setZero();
    }
    int lost = 0;
    for (const auto& e : mc::pbh_test(A, B, 1e-9 * B.norm())) lost += std::min(e.uncontrollable, e.multiplicity);
    EXPECT_EQ(n - lost, krylov_rank(A, B)) << "trial " << trial;
  }
}

TEST(ControllabilityBattery, RepeatedFrequencyNeedsAsManyInputsAsItsMultiplicity) {
  // Two identical undamped oscillators (omega = 3 rad/s) and one input acting on both: the
  // Krylov matrix has rank 2, so does the PBH count; with two independent inputs rank 4.
  MatrixXd A = MatrixXd::Zero(4, 4);
  A(0, 1) = 1, A(1, 0) = -9, A(2, 3) = 1, A(3, 2) = -9;
  MatrixXd b(4, 1);
  b << 0, 1, 0, 2;
  int lost = 0;
  for (const auto& e : mc::pbh_test(A, b, 1e-9 * b.norm())) {
    EXPECT_EQ(e.multiplicity, 2);
    lost += std::min(e.uncontrollable, e.multiplicity);
  }
  EXPECT_EQ(4 - lost, 2);
  EXPECT_EQ(krylov_rank(A, b), 2);
  MatrixXd B2(4, 2);
  B2 << 0, 0, 1, 0, 0, 0, 0, 1;
  lost = 0;
  for (const auto& e : mc::pbh_test(A, B2, 1e-9 * B2.norm())) lost += std::min(e.uncontrollable, e.multiplicity);
  EXPECT_EQ(lost, 0);
}

TEST(ControllabilityBattery, BalancingIsAnExactSimilarity) {
  auto cfg = paper_with(10);
  const auto rep = mc::analyse_controllability(cfg, {0.0});
  const MatrixXd& F = rep.dynamics.F;
  const auto bal = mc::balance(F);
  // D^-1 F D reproduces the balanced matrix exactly (powers of two).
  EXPECT_EQ((bal.d.cwiseInverse().asDiagonal() * F * bal.d.asDiagonal() - bal.A).cwiseAbs().maxCoeff(), 0.0);
  for (Eigen::Index i = 0; i < bal.d.size(); ++i) EXPECT_EQ(std::exp2(std::round(std::log2(bal.d(i)))), bal.d(i));
  // Each mode's block becomes +-omega_i within a factor of 2 (was +-omega_i^2 and 1).
  const VectorXd w = mc::beam_of(cfg).omega();
  for (int i = 0; i < 10; ++i) {
    const double a = std::abs(bal.A(i, 10 + i)), c = std::abs(bal.A(10 + i, i));
    EXPECT_LE(std::max(a, c) / std::min(a, c), 4.0 + 1e-12) << i;
    EXPECT_NEAR(std::sqrt(a * c), w(i), 1e-9 * w(i)) << i;
  }
}

TEST(ControllabilityBattery, VibrationLqrSolvesUpToTwentyModes) {
  for (int m : {2, 10, 20}) {
    auto cfg = paper_with(m);
    cfg.load.damping_ratio.assign(static_cast<std::size_t>(m), 0.01);
    const auto model = magmas::MagmasModel::build(cfg);
    const auto lq = mc::vibration_lqr(model, magmas::control::ControlGains{});  // failed at m = 10 ("not stabilisable")
    ASSERT_TRUE(lq.ok()) << "m = " << m << ": " << lq.message;
    EXPECT_LT(lq.residual, 1e-8) << "m = " << m;
    EXPECT_LT(lq.closed_loop_eigenvalues.real().maxCoeff(), 0.0) << "m = " << m;
    // Undamped as in the paper (every mode on the imaginary axis): still stabilisable.
    const auto und = mc::vibration_lqr(magmas::MagmasModel::build(paper_with(m)), magmas::control::ControlGains{});
    EXPECT_TRUE(und.ok()) << "m = " << m << " undamped: " << und.message;
  }
}
