// Linear MPC (magmas/qp/linear_mpc.hpp): the box-QP solver against a second
// method (projected gradient to convergence) and its KKT conditions; the MPC
// against the discrete LQR (equal without active bounds), bounds in closed
// loop, the value of MPC over saturated LQR when bounds bind, warm starts.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "magmas/control/controllability.hpp"
#include "magmas/control/linear_system.hpp"
#include "magmas/core/error.hpp"
#include "magmas/model/system_config.hpp"
#include "magmas/model/magmas_model.hpp"
#include "magmas/qp/linear_mpc.hpp"
#include "mpc_test_support.hpp"

namespace {

using magmas::ocp::LinearMpc;
using magmas::ocp::LinearMpcSettings;
using magmas::ocp::solve_box_qp;

constexpr double kInf = std::numeric_limits<double>::infinity();

Eigen::MatrixXd random_spd(int n, std::mt19937& rng) {
  std::normal_distribution<double> N01;
  Eigen::MatrixXd A(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = N01(rng);
  return A * A.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
}

/// Projected gradient with step 1/L, many iterations: slow, simple, independent.
Eigen::VectorXd projected_gradient(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                                   const Eigen::VectorXd& hi) {
  const double L = H.selfadjointView<Eigen::Lower>().eigenvalues().maxCoeff();
  Eigen::VectorXd z = Eigen::VectorXd::Zero(g.size()).cwiseMax(lo).cwiseMin(hi);
  for (int it = 0; it < 200000; ++it) z = (z - (H * z + g) / L).cwiseMax(lo).cwiseMin(hi);
  return z;
}

TEST(BoxQp, MatchesProjectedGradientAndSatisfiesKkt) {
  std::mt19937 rng(42);
  std::normal_distribution<double> N01;
  for (int n : {1, 3, 8, 20}) {
    for (int trial = 0; trial < 5; ++trial) {
      const Eigen::MatrixXd H = random_spd(n, rng);
      Eigen::VectorXd g(n), lo(n), hi(n);
      for (int i = 0; i < n; ++i) {
        g(i) = 3.0 * N01(rng);
        lo(i) = -0.5 - std::abs(N01(rng));
        hi(i) = 0.5 + std::abs(N01(rng));
      }
      if (trial == 4) lo(0) = hi(0) = 0.2;  // a fixed variable
      const auto r = solve_box_qp(H, g, lo, hi, Eigen::VectorXd::Zero(n));
      ASSERT_TRUE(r.ok()) << r.message;
      const Eigen::VectorXd ref = projected_gradient(H, g, lo, hi);
      EXPECT_LT((r.z - ref).lpNorm<Eigen::Infinity>(), 1e-6) << "n " << n << " trial " << trial;
      // KKT: feasible; gradient zero on free variables, signed on active ones.
      const Eigen::VectorXd grad = H * r.z + g;
      for (int i = 0; i < n; ++i) {
        ASSERT_GE(r.z(i), lo(i));
        ASSERT_LE(r.z(i), hi(i));
        if (lo(i) == hi(i)) continue;
        if (r.z(i) > lo(i) && r.z(i) < hi(i)) EXPECT_NEAR(grad(i), 0.0, 1e-8);
        else if (r.z(i) == lo(i)) EXPECT_GE(grad(i), -1e-8);
        else EXPECT_LE(grad(i), 1e-8);
      }
    }
  }
}

TEST(BoxQp, WarmStartAtTheSolutionTakesNoActiveSetChange) {
  std::mt19937 rng(3);
  const Eigen::MatrixXd H = random_spd(10, rng);
  const Eigen::VectorXd g = Eigen::VectorXd::LinSpaced(10, -5.0, 5.0);
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(10, -0.3), hi = Eigen::VectorXd::Constant(10, 0.3);
  const auto cold = solve_box_qp(H, g, lo, hi, Eigen::VectorXd::Zero(10));
  ASSERT_TRUE(cold.ok());
  const auto warm = solve_box_qp(H, g, lo, hi, cold.z);
  ASSERT_TRUE(warm.ok());
  EXPECT_LE(warm.iterations, 1);
  EXPECT_GT(cold.iterations, warm.iterations);
  EXPECT_LT((warm.z - cold.z).norm(), 1e-10);
}

TEST(BoxQp, BadInputThrows) {
  const Eigen::MatrixXd H = Eigen::MatrixXd::Identity(2, 2);
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(2);
  EXPECT_THROW(solve_box_qp(H, Eigen::VectorXd::Zero(3), z, z, z), magmas::NumericalError);
  EXPECT_THROW(solve_box_qp(H, z, Eigen::Vector2d(1.0, 0.0), Eigen::Vector2d(0.0, 0.0), z), magmas::NumericalError);
  EXPECT_THROW(solve_box_qp(H, Eigen::Vector2d(NAN, 0.0), z, Eigen::Vector2d(1.0, 1.0), z), magmas::NumericalError);
}

using magmas::test::VibrationPlant;

TEST(LinearMpc, UnconstrainedEqualsDiscreteLqr) {
  const VibrationPlant p(0.01);
  LinearMpc mpc(p.A, p.B, p.Q, p.R, LinearMpcSettings{50, 200});
  std::mt19937 rng(11);
  std::normal_distribution<double> N01;
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(1, -kInf), hi = Eigen::VectorXd::Constant(1, kInf);
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::VectorXd x0(4);
    for (int i = 0; i < 4; ++i) x0(i) = 0.1 * N01(rng);
    const auto s = mpc.step(x0, lo, hi);
    ASSERT_TRUE(s.ok()) << s.message;
    const Eigen::VectorXd u_lqr = -mpc.lqr_gain() * x0;
    EXPECT_NEAR(s.u0(0), u_lqr(0), 1e-6 * (1.0 + std::abs(u_lqr(0))));
    // The optimal cost of the infinite-horizon problem is x0^T P x0.
    EXPECT_NEAR(s.objective, x0.dot(mpc.terminal_cost() * x0), 1e-8 * (1.0 + s.objective));
  }
}

/// Closed loop on the linear plant from a large deflection: total cost and the
/// largest |u| of MPC and of saturated LQR.
struct LoopResult {
  double cost = 0.0, max_u = 0.0;
  long iterations = 0;
};
LoopResult closed_loop(const VibrationPlant& p, LinearMpc* mpc, bool warm, double bound, const Eigen::VectorXd& x0) {
  LoopResult r;
  Eigen::VectorXd x = x0;
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(1, -bound), hi = Eigen::VectorXd::Constant(1, bound);
  LinearMpc lqr_only(p.A, p.B, p.Q, p.R, LinearMpcSettings{1, 10});
  for (int i = 0; i < 600; ++i) {
    Eigen::VectorXd u;
    if (mpc) {
      if (!warm) mpc->reset_warm_start();
      const auto s = mpc->step(x, lo, hi);
      EXPECT_TRUE(s.ok()) << s.message;
      r.iterations += s.iterations;
      u = s.u0;
    } else {
      u = (-lqr_only.lqr_gain() * x).cwiseMax(lo).cwiseMin(hi);
    }
    r.max_u = std::max(r.max_u, u.cwiseAbs().maxCoeff());
    r.cost += p.stage(x, u);
    x = p.A * x + p.B * u;
  }
  return r;
}

TEST(LinearMpc, BindingBoundsHoldAndMpcBeatsSaturatedLqr) {
  const VibrationPlant p(0.01);
  LinearMpc mpc(p.A, p.B, p.Q, p.R, LinearMpcSettings{50, 400});
  Eigen::VectorXd x0(4);
  x0 << 0.6, -0.4, 0.05, 0.01;  // a pulse-like kick in the modal velocities
  const double bound = 1.0;     // N: binds (the LQR asks for more)
  const LoopResult lqr = closed_loop(p, nullptr, false, bound, x0);
  const LoopResult m = closed_loop(p, &mpc, true, bound, x0);
  const Eigen::VectorXd u_first = -mpc.lqr_gain() * x0;
  ASSERT_GT(std::abs(u_first(0)), 2.0 * bound) << "the bound must bind for this test to mean anything";
  EXPECT_LE(m.max_u, bound + 1e-12);
  EXPECT_LE(lqr.max_u, bound + 1e-12);
  EXPECT_LT(m.cost, lqr.cost);
  std::printf("closed-loop cost: MPC %.6g, saturated LQR %.6g (%.2f %% lower)\n", m.cost, lqr.cost,
              100.0 * (1.0 - m.cost / lqr.cost));
}

TEST(LinearMpc, WarmStartLowersTheIterationCount) {
  const VibrationPlant p(0.01);
  LinearMpc mpc(p.A, p.B, p.Q, p.R, LinearMpcSettings{50, 400});
  Eigen::VectorXd x0(4);
  x0 << 0.6, -0.4, 0.05, 0.01;
  const LoopResult cold = closed_loop(p, &mpc, false, 1.0, x0);
  mpc.reset_warm_start();
  const LoopResult warm = closed_loop(p, &mpc, true, 1.0, x0);
  EXPECT_LT(warm.iterations, cold.iterations / 2);
  EXPECT_NEAR(warm.cost, cold.cost, 1e-6 * cold.cost);
}

TEST(LinearMpc, BadSizesThrow) {
  const VibrationPlant p(0.01);
  EXPECT_THROW(LinearMpc(p.A, p.B, p.Q.topLeftCorner(2, 2), p.R), magmas::NumericalError);
  EXPECT_THROW(LinearMpc(p.A, p.B, p.Q, p.R, LinearMpcSettings{0, 10}), magmas::NumericalError);
  LinearMpc mpc(p.A, p.B, p.Q, p.R);
  EXPECT_THROW(mpc.step(Eigen::VectorXd::Zero(3), Eigen::VectorXd::Zero(1), Eigen::VectorXd::Zero(1)),
               magmas::NumericalError);
}

}  // namespace
