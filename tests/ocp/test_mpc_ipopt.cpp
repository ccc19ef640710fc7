// solve_box_qp (our primal active set) against Ipopt (the reference
// solver, constant Jacobian/Hessian options): same solutions to 1e-6 on random
// SPD box QPs and on the condensed MPC QP of (16) with binding bounds.
#include <gtest/gtest.h>

#include <random>

#include "magmas/control/controllability.hpp"
#include "magmas/control/linear_system.hpp"
#include "magmas/model/system_config.hpp"
#include "magmas/model/magmas_model.hpp"
#include "magmas/qp/linear_mpc.hpp"
#include "magmas/ocp/qp_ipopt.hpp"
#include "mpc_test_support.hpp"

namespace {

using magmas::ocp::solve_box_qp;
using magmas::ocp::solve_box_qp_ipopt;

TEST(BoxQpIpopt, RandomQpsAgreeWithTheActiveSetSolution) {
  std::mt19937 rng(21);
  std::normal_distribution<double> N01;
  for (int trial = 0; trial < 5; ++trial) {
    const int n = 8 + 4 * trial;
    Eigen::MatrixXd A(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) A(i, j) = N01(rng);
    const Eigen::MatrixXd H = A * A.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
    Eigen::VectorXd g(n), lo(n), hi(n);
    for (int i = 0; i < n; ++i) {
      g(i) = 3.0 * N01(rng);
      lo(i) = -0.2 - 0.1 * std::abs(N01(rng));
      hi(i) = 0.2 + 0.1 * std::abs(N01(rng));
    }
    lo(0) = -std::numeric_limits<double>::infinity();  // one free side
    const auto a = solve_box_qp(H, g, lo, hi, Eigen::VectorXd::Zero(n));
    const auto b = solve_box_qp_ipopt(H, g, lo, hi, Eigen::VectorXd::Zero(n));
    ASSERT_TRUE(a.ok()) << a.message;
    ASSERT_TRUE(b.ok()) << b.message;
    ASSERT_GT(a.active, 0) << "bounds must bind for the comparison to mean anything";
    EXPECT_LT((a.z - b.z).lpNorm<Eigen::Infinity>(), 1e-6) << "trial " << trial;
    EXPECT_EQ(a.active, b.active) << "trial " << trial;
  }
}

TEST(BoxQpIpopt, MpcQpOfTheVibrationDynamicsAgrees) {
  const magmas::test::VibrationPlant p(0.01);
  magmas::ocp::LinearMpc mpc(p.A, p.B, p.Q, p.R, {50, 400});
  Eigen::VectorXd x0(4);
  x0 << 0.6, -0.4, 0.05, 0.01;
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(1, -1.0), hi = Eigen::VectorXd::Constant(1, 1.0);
  const auto s = mpc.step(x0, lo, hi);
  ASSERT_TRUE(s.ok()) << s.message;
  ASSERT_GT(s.active, 5);
  // The same QP min 1/2 U^T H U + g^T U: g from the unconstrained minimiser U_free = -H^-1 g
  // of an identical MPC without bounds.
  const Eigen::MatrixXd& H = mpc.hessian();
  const Eigen::VectorXd U = mpc.plan();
  magmas::ocp::LinearMpc free_mpc(p.A, p.B, p.Q, p.R, {50, 400});
  const Eigen::VectorXd inf = Eigen::VectorXd::Constant(1, std::numeric_limits<double>::infinity());
  ASSERT_TRUE(free_mpc.step(x0, -inf, inf).ok());
  const Eigen::VectorXd g = -(H * free_mpc.plan());
  const Eigen::VectorXd Lo = Eigen::VectorXd::Constant(50, -1.0), Hi = Eigen::VectorXd::Constant(50, 1.0);
  const auto b = solve_box_qp_ipopt(H, g, Lo, Hi, Eigen::VectorXd::Zero(50));
  ASSERT_TRUE(b.ok()) << b.message;
  EXPECT_LT((U - b.z).lpNorm<Eigen::Infinity>(), 1e-6);
  EXPECT_EQ(s.active, b.active);
}

TEST(BoxQpIpopt, BadInputThrows) {
  const Eigen::MatrixXd H = Eigen::MatrixXd::Identity(2, 2);
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(2);
  EXPECT_THROW(solve_box_qp_ipopt(H, Eigen::VectorXd::Zero(3), z, z, z), magmas::NumericalError);
  EXPECT_THROW(solve_box_qp_ipopt(H, z, Eigen::Vector2d(1.0, 0.0), z, z), magmas::NumericalError);
}

}  // namespace
