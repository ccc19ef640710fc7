// Controllability of (16) against Lemma 1's closed form, Theorem 1's failure points and the Gramian.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <boost/math/tools/roots.hpp>
#include <cmath>
#include <numbers>
#include <random>

#include "magmas/control/controllability.hpp"
#include "magmas/control/riccati.hpp"
#include "magmas/core/error.hpp"

namespace mc = magmas::control;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

// phi_2 at the robot's own position, the beam built with the robot's mass there:
// a robot "at a node of mode 2" is a zero of this function.
double phi2_at_robot(const magmas::SystemConfig& base, double x) {
  auto c = base;
  c.aerial_robots[0].position = x;
  return mc::beam_of(c).shape(1, x);
}

double node_of_mode2(const magmas::SystemConfig& c) {
  const double L = c.load.length;
  double a = 0.3 * L, b = 0.99 * L;
  EXPECT_LT(phi2_at_robot(c, a) * phi2_at_robot(c, b), 0.0) << "no sign change of phi_2 in the bracket";
  boost::uintmax_t iters = 100;
  const auto r = boost::math::tools::toms748_solve([&](double x) { return phi2_at_robot(c, x); }, a, b,
                                                   boost::math::tools::eps_tolerance<double>(50), iters);
  return 0.5 * (r.first + r.second);
}

}  // namespace

TEST(Controllability, PaperConfigurationIsControllable) {
  const auto cfg = magmas::paper_system();
  const auto rep = mc::analyse_controllability(cfg, {0.0});
  EXPECT_EQ(rep.modes, 2);
  EXPECT_EQ(rep.rank, 4);
  EXPECT_TRUE(rep.controllable);
  EXPECT_TRUE(rep.design.satisfied);
  EXPECT_TRUE(rep.control.satisfied);
  EXPECT_TRUE(rep.physical.satisfied);
  EXPECT_DOUBLE_EQ(rep.control.value, 1.0);
  EXPECT_TRUE(std::isfinite(rep.condition_number));
  EXPECT_TRUE(rep.gramian_positive_definite);
  EXPECT_GT(rep.gramian_min_eig, 0.0);
  // Default horizon: 3 periods of mode 1 (about 0.472 Hz with the 1 kg robot at the tip, docs/paper-corrections.md C8).
  EXPECT_NEAR(rep.horizon, 3.0 / 0.472, 0.02);
  // (16)'s structure: F = [0, -Kbar; I, 0], G = [bbar; 0], bbar = Phi(L)^T (M_delta = I).
  const auto& d = rep.dynamics;
  EXPECT_LT(d.F.topLeftCorner(2, 2).norm(), 1e-15);
  EXPECT_LT((d.F.bottomLeftCorner(2, 2) - MatrixXd::Identity(2, 2)).norm(), 1e-15);
  EXPECT_LT(d.G.bottomRows(2).norm(), 1e-15);
  const auto beam = mc::beam_of(cfg);
  EXPECT_LT((d.Bbar.col(0) - beam.shape_row(2.5)).norm(), 1e-9);
  EXPECT_NEAR(d.Kbar(0, 0), std::pow(beam.omega()(0), 2), 1e-8 * d.Kbar(0, 0));
  EXPECT_NEAR(d.Kbar(1, 1), std::pow(beam.omega()(1), 2), 1e-8 * d.Kbar(1, 1));
}

TEST(Controllability, DetCsEqualsVandermondeAndDetCIsItsSquare) {
  std::mt19937 g(42);
  std::uniform_real_distribution<double> pos(0.05, 1.0), ang(-1.4, 1.4);
  for (int modes : {2, 3, 4}) {
    auto cfg = magmas::paper_system();
    cfg.load.modes = modes;
    cfg.load.damping_ratio.assign(modes, 0.0);
    for (int trial = 0; trial < 5; ++trial) {
      cfg.aerial_robots[0].position = pos(g) * cfg.load.length;
      const auto rep = mc::analyse_controllability(cfg, {ang(g)});
      const double det = rep.det_Cs(0), v = rep.det_Cs_vandermonde(0);
      EXPECT_NEAR(det, v, 1e-9 * std::abs(v)) << "m = " << modes;
      // Corrected C (docs/paper-corrections.md C11) is a column permutation of blkdiag(C_s, +-C_s): |det C| = det(C_s)^2.
      const double detC = rep.controllability_matrix.fullPivLu().determinant();
      EXPECT_NEAR(std::abs(detC), det * det, 1e-8 * det * det) << "m = " << modes;
      EXPECT_EQ(rep.controllable, rep.design.satisfied && rep.control.satisfied && rep.physical.satisfied);
    }
  }
}

TEST(Controllability, ControlConditionFailsAtRightAngle) {
  const auto cfg = magmas::paper_system();
  const auto rep = mc::analyse_controllability(cfg, {std::numbers::pi / 2});
  EXPECT_FALSE(rep.control.satisfied);
  EXPECT_LT(rep.control.value, 1e-15);
  EXPECT_TRUE(rep.design.satisfied);
  EXPECT_LT(rep.rank, 4);
  EXPECT_FALSE(rep.controllable);
  EXPECT_FALSE(rep.gramian_positive_definite);
  EXPECT_TRUE(std::isinf(rep.condition_number));
  // Slightly off the right angle: weak but present actuation, still controllable.
  const auto near = mc::analyse_controllability(cfg, {std::numbers::pi / 2 - 1e-3});
  EXPECT_TRUE(near.controllable);
  EXPECT_TRUE(near.gramian_positive_definite);
}

TEST(Controllability, DesignConditionFailsAtANodeOfMode2) {
  auto cfg = magmas::paper_system();
  const double x = node_of_mode2(cfg);
  EXPECT_GT(x, 0.5 * cfg.load.length);
  EXPECT_LT(x, cfg.load.length);
  cfg.aerial_robots[0].position = x;
  const auto rep = mc::analyse_controllability(cfg, {0.0});
  EXPECT_FALSE(rep.design.satisfied);
  EXPECT_LT(rep.design.value, 1e-10);
  EXPECT_TRUE(rep.control.satisfied);
  EXPECT_TRUE(rep.physical.satisfied);
  EXPECT_EQ(rep.rank, 2);  // mode 1 (2 states) stays controllable, mode 2 (2 states) is lost
  EXPECT_FALSE(rep.gramian_positive_definite);
  const auto paper = mc::analyse_controllability(magmas::paper_system(), {0.0});
  EXPECT_LT(std::abs(rep.det_Cs(0)), 1e-10 * std::abs(paper.det_Cs(0)));
  // Independent check: PBH says (F, G) is not even stabilisable (undamped mode 2 unreachable).
  EXPECT_FALSE(mc::is_stabilisable(rep.dynamics.F, rep.dynamics.G, false, 1e-9));
  EXPECT_TRUE(mc::is_stabilisable(paper.dynamics.F, paper.dynamics.G, false, 1e-9));
}

TEST(Controllability, PhysicalConditionValueIsRelativeFrequencyGap) {
  const auto cfg = magmas::paper_system();
  const auto rep = mc::analyse_controllability(cfg, {0.0});
  const auto w = mc::beam_of(cfg).omega();
  EXPECT_NEAR(rep.physical.value, (w(1) * w(1) - w(0) * w(0)) / (w(1) * w(1)), 1e-9);
}

TEST(Controllability, GramianPositiveDefiniteIffControllableOverASweep) {
  const auto cfg = magmas::paper_system();
  const double node = node_of_mode2(cfg);
  VectorXd positions(4), thetas(3);
  positions << 0.5, node, 2.0, 2.5;
  thetas << 0.0, 1.0, std::numbers::pi / 2;
  const auto s = mc::sweep_controllability(cfg, 0, positions, thetas);
  ASSERT_EQ(s.rank.rows(), 4);
  ASSERT_EQ(s.rank.cols(), 3);
  for (int p = 0; p < 4; ++p)
    for (int t = 0; t < 3; ++t) {
      const bool expect = p != 1 && t != 2;
      EXPECT_EQ(s.rank(p, t) == 4, expect) << p << "," << t;
      EXPECT_EQ(std::isfinite(s.condition_number(p, t)), expect) << p << "," << t;
      // Recompute the point alone: the sweep must agree with a direct analysis.
      auto c = cfg;
      c.aerial_robots[0].position = positions(p);
      const auto rep = mc::analyse_controllability(c, {thetas(t)});
      EXPECT_EQ(rep.gramian_positive_definite, expect) << p << "," << t;
      EXPECT_EQ(rep.rank, s.rank(p, t));
      EXPECT_DOUBLE_EQ(rep.gramian_min_eig, s.gramian_min_eig(p, t));
    }
  // cos^2 scaling of the single-input Gramian: W(theta) = cos^2(theta) W(0).
  EXPECT_NEAR(s.gramian_min_eig(3, 1), std::pow(std::cos(1.0), 2) * s.gramian_min_eig(3, 0),
              1e-8 * s.gramian_min_eig(3, 0));
}

TEST(Controllability, DampingEntersTopLeftAndKeepsRank) {
  const auto cfg = magmas::paper_system();
  mc::ControllabilityOptions o;
  o.damping_ratio = VectorXd::Constant(2, 0.02);
  const auto rep = mc::analyse_controllability(cfg, {0.3}, o);
  const auto w = mc::beam_of(cfg).omega();
  EXPECT_NEAR(rep.dynamics.F(0, 0), -2 * 0.02 * w(0), 1e-12);
  EXPECT_NEAR(rep.dynamics.F(1, 1), -2 * 0.02 * w(1), 1e-12);
  EXPECT_TRUE(rep.controllable);
  EXPECT_TRUE(rep.gramian_positive_definite);
  // With damping the pair is still LQR-solvable, giving the paper's eq. (19) gain (u = -K x).
  const auto lq = mc::lqr(rep.dynamics.F, rep.dynamics.G, MatrixXd::Identity(4, 4), MatrixXd::Identity(1, 1));
  EXPECT_TRUE(lq.ok()) << lq.message;
}

TEST(Controllability, TwoRobotsOneAtANodeStillControllable) {
  auto cfg = magmas::paper_system();
  cfg.aerial_robots.push_back(cfg.aerial_robots[0]);
  cfg.aerial_robots[0].position = 1.2;  // sorted by position
  const auto rep = mc::analyse_controllability(cfg, {std::numbers::pi / 2, 0.0});
  EXPECT_EQ(rep.inputs, 2);
  EXPECT_EQ(rep.controllability_matrix.cols(), 8);
  EXPECT_TRUE(rep.controllable);  // robot 2 at the tip actuates every mode
  EXPECT_TRUE(rep.control.satisfied);
  EXPECT_EQ(rep.det_Cs.size(), 2);
  EXPECT_LT(std::abs(rep.det_Cs(0)), 1e-15);  // robot 1's thrust is along the load
}

TEST(Controllability, BadInputThrowsNamingTheValue) {
  const auto cfg = magmas::paper_system();
  const auto beam = mc::beam_of(cfg);
  try {
    mc::linearised_deflection_dynamics(beam, {{3.0, 0.0}});
    FAIL() << "no throw";
  } catch (const magmas::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(mc::linearised_deflection_dynamics(beam, {}), magmas::InputError);
  EXPECT_THROW(mc::linearised_deflection_dynamics(beam, {{1.0, std::nan("")}}), magmas::InputError);
  EXPECT_THROW(mc::linearised_deflection_dynamics(beam, {{1.0, 0.0}}, VectorXd::Ones(3)), magmas::InputError);
  EXPECT_THROW(mc::analyse_controllability(cfg, {0.0, 1.0, 2.0}), magmas::InputError);
  auto none = cfg;
  none.aerial_robots.clear();
  EXPECT_THROW(mc::analyse_controllability(none, {0.0}), magmas::InputError);
  VectorXd bad(1);
  bad << -1.0;
  EXPECT_THROW(mc::sweep_controllability(cfg, 0, bad, VectorXd::Zero(1)), magmas::InputError);
}
