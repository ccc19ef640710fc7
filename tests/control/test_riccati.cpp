// Riccati/LQR, Lyapunov, ZOH and Gramian against analytic cases, a second method and iterations.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <unsupported/Eigen/KroneckerProduct>

#include "magmas/control/linear_system.hpp"
#include "magmas/control/riccati.hpp"
#include "magmas/core/error.hpp"

namespace mc = magmas::control;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

MatrixXd random_matrix(std::mt19937& g, int r, int c) {
  std::normal_distribution<double> d(0.0, 1.0);
  MatrixXd M(r, c);
  for (int i = 0; i < r; ++i)
    for (int j = 0; j < c; ++j) M(i, j) = d(g);
  return M;
}

MatrixXd random_spd(std::mt19937& g, int n, double shift) {
  const MatrixXd M = random_matrix(g, n, n);
  return M * M.transpose() + shift * MatrixXd::Identity(n, n);
}

double max_real(const Eigen::VectorXcd& v) { return v.real().maxCoeff(); }

}  // namespace

TEST(Lqr, DoubleIntegratorKnownGain) {
  // x'' = u, Q = I, R = 1: P = [sqrt3 1; 1 sqrt3], K = [1, sqrt3] (Drake, Anderson & Moore).
  MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  for (int steps : {0, 3}) {  // SB02OD alone, and refined by Newton-Kleinman
    mc::RiccatiOptions o;
    o.refinement_steps = steps;
    const auto r = mc::lqr(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1), o);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_NEAR(r.K(0, 0), 1.0, 1e-12);
    EXPECT_NEAR(r.K(0, 1), std::sqrt(3.0), 1e-12);
    EXPECT_NEAR(r.P(0, 0), std::sqrt(3.0), 1e-12);
    EXPECT_NEAR(r.P(0, 1), 1.0, 1e-12);
    EXPECT_NEAR(r.P(1, 1), std::sqrt(3.0), 1e-12);
    EXPECT_LT(max_real(r.closed_loop_eigenvalues), 0.0);
  }
}

TEST(Lqr, ScalarClosedForm) {
  // 2 a p - b^2 p^2 / r + q = 0  =>  p = r (a + sqrt(a^2 + b^2 q / r)) / b^2.
  for (double a : {-3.0, 0.0, 2.0}) {
    const double b = 0.7, q = 2.5, rr = 0.3;
    const double p = rr * (a + std::sqrt(a * a + b * b * q / rr)) / (b * b);
    const auto r = mc::lqr(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b), MatrixXd::Constant(1, 1, q),
                           MatrixXd::Constant(1, 1, rr));
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_NEAR(r.P(0, 0), p, 1e-12 * p);
    EXPECT_NEAR(r.K(0, 0), b * p / rr, 1e-12 * p);
  }
}

TEST(Lqr, RandomSystemsResidualAndTwoMethodsAgree) {
  std::mt19937 g(20240611);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 2 + trial % 7, m = 1 + trial % 3;
    const MatrixXd A = random_matrix(g, n, n), B = random_matrix(g, n, m);
    const MatrixXd Q = random_spd(g, n, 0.1), R = random_spd(g, m, 0.5);
    mc::RiccatiOptions sign;
    const auto rs = mc::lqr(A, B, Q, R, sign);
    ASSERT_TRUE(rs.ok()) << "trial " << trial << ": " << rs.message;
    EXPECT_LT(rs.residual, 1e-12) << trial;
    EXPECT_LT(max_real(rs.closed_loop_eigenvalues), 0.0);
    // Independent: the residual recomputed here, not by the library.
    const MatrixXd P = rs.P;
    const MatrixXd res = A.transpose() * P + P * A - P * B * R.inverse() * B.transpose() * P + Q;
    const double terms = Q.norm() + 2 * (A.transpose() * P).norm() + (P * B * R.inverse() * B.transpose() * P).norm();
    EXPECT_LT(res.norm(), 1e-12 * terms) << trial;
    EXPECT_LT((P - P.transpose()).norm(), 1e-12 * P.norm());
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatrixXd>(P).eigenvalues()(0), 0.0);

    mc::RiccatiOptions raw;  // SB02OD without the refinement
    raw.refinement_steps = 0;
    const auto re = mc::lqr(A, B, Q, R, raw);
    ASSERT_TRUE(re.ok()) << trial << ": " << re.message;
    EXPECT_LT((re.P - P).norm(), 1e-9 * P.norm()) << trial;

    // Newton-Kleinman from the (stabilising) LQR gain of a different problem.
    const auto r0 = mc::lqr(A, B, MatrixXd::Identity(n, n), MatrixXd::Identity(m, m));
    ASSERT_TRUE(r0.ok());
    const auto rn = mc::newton_kleinman(A, B, Q, R, r0.K);
    ASSERT_TRUE(rn.ok()) << rn.message;
    EXPECT_LT((rn.P - P).norm(), 1e-9 * P.norm()) << trial;
    EXPECT_LT((rn.K - rs.K).norm(), 1e-8 * std::max(1.0, rs.K.norm())) << trial;
  }
}

TEST(Lqr, NotStabilisableIsAStatus) {
  MatrixXd A(2, 2), B(2, 1);
  A << 1, 0, 0, -1;  // the unstable mode 1 is not reached by B
  B << 0, 1;
  const auto r = mc::lqr(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  EXPECT_EQ(r.status, mc::RiccatiStatus::kNotStabilisable);
  EXPECT_NE(r.message.find("not stabilisable"), std::string::npos) << r.message;
  EXPECT_FALSE(mc::is_stabilisable(A, B, false));
  // The same structure with a stable uncontrollable mode is stabilisable and solved.
  A(0, 0) = -2.0;
  const auto r2 = mc::lqr(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  EXPECT_TRUE(r2.ok()) << r2.message;
  // Discrete: |2| > 1 uncontrollable.
  MatrixXd Ad(2, 2);
  Ad << 2, 0, 0, 0.5;
  EXPECT_EQ(mc::dlqr(Ad, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1)).status,
            mc::RiccatiStatus::kNotStabilisable);
}

TEST(Lqr, NoStabilisingSolutionWhenAnImaginaryModeIsUnobserved) {
  // Undamped oscillator with Q = 0: the optimum is u = 0, leaving the closed loop on the axis.
  MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, -1, 0;
  B << 0, 1;
  const auto r = mc::lqr(A, B, MatrixXd::Zero(2, 2), MatrixXd::Identity(1, 1));
  EXPECT_EQ(r.status, mc::RiccatiStatus::kNoStabilisingSolution) << r.message;
}

TEST(Lqr, MisuseThrows) {
  const MatrixXd A = MatrixXd::Identity(2, 2), B = MatrixXd::Ones(2, 1), Q = MatrixXd::Identity(2, 2);
  EXPECT_THROW(mc::lqr(A, B, Q, MatrixXd::Zero(1, 1)), magmas::NumericalError);  // R not PD
  EXPECT_THROW(mc::lqr(A, B, -Q, MatrixXd::Ones(1, 1)), magmas::NumericalError);  // Q not PSD
  EXPECT_THROW(mc::lqr(A, MatrixXd::Ones(3, 1), Q, MatrixXd::Ones(1, 1)), magmas::NumericalError);
  MatrixXd An = A;
  An(0, 1) = std::nan("");
  EXPECT_THROW(mc::dlqr(An, B, Q, MatrixXd::Ones(1, 1)), magmas::NumericalError);
  // Non-stabilising K0 is a status.
  EXPECT_EQ(mc::newton_kleinman(A, B, Q, MatrixXd::Ones(1, 1), MatrixXd::Zero(1, 2)).status,
            mc::RiccatiStatus::kNoStabilisingSolution);
}

TEST(Dlqr, AgreesWithRiccatiDifferenceIteration) {
  for (auto method : {mc::DareMethod::kDoubling, mc::DareMethod::kSchur}) {
  mc::RiccatiOptions o;
  o.dare_method = method;
  std::mt19937 g(7);
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 2 + trial % 6, m = 1 + trial % 2;
    const MatrixXd A = 0.8 * random_matrix(g, n, n), B = random_matrix(g, n, m);
    const MatrixXd Q = random_spd(g, n, 0.2), R = random_spd(g, m, 0.5);
    const auto r = mc::dlqr(A, B, Q, R, o);
    ASSERT_TRUE(r.ok()) << trial << ": " << r.message;
    EXPECT_LT(r.residual, 1e-12) << trial;
    // Value iteration P <- Q + A'PA - A'PB (R + B'PB)^-1 B'PA from P = 0 (converges for Q > 0).
    MatrixXd P = MatrixXd::Zero(n, n);
    for (int k = 0; k < 20000; ++k) {
      const MatrixXd S = R + B.transpose() * P * B;
      const MatrixXd Pn = Q + A.transpose() * P * A -
                          A.transpose() * P * B * S.inverse() * B.transpose() * P * A;
      const double d = (Pn - P).norm();
      P = 0.5 * (Pn + Pn.transpose());
      if (d < 1e-13 * P.norm()) break;
    }
    EXPECT_LT((P - r.P).norm(), 1e-9 * P.norm()) << trial;
    EXPECT_LT(r.closed_loop_eigenvalues.cwiseAbs().maxCoeff(), 1.0);
    const MatrixXd K = (R + B.transpose() * P * B).inverse() * B.transpose() * P * A;
    EXPECT_LT((K - r.K).norm(), 1e-8 * std::max(1.0, K.norm()));
  }
  }
}

TEST(Dlqr, ScalarClosedFormAndSingularA) {
  // x+ = a x + b u: p = q + a^2 p r / (r + b^2 p)  =>  b^2 p^2 + (r - a^2 r - q b^2) p - q r = 0.
  for (auto method : {mc::DareMethod::kDoubling, mc::DareMethod::kSchur})
    for (double a : {0.0, 0.5, 1.0, 3.0}) {
      mc::RiccatiOptions o;
      o.dare_method = method;
      const double b = 1.3, q = 0.7, rr = 2.0;
      const double bq = rr - a * a * rr - q * b * b;
      const double p = (-bq + std::sqrt(bq * bq + 4 * b * b * q * rr)) / (2 * b * b);
      const auto r = mc::dlqr(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b), MatrixXd::Constant(1, 1, q),
                              MatrixXd::Constant(1, 1, rr), o);
      ASSERT_TRUE(r.ok()) << r.message;
      EXPECT_NEAR(r.P(0, 0), p, 1e-12 * p) << "a = " << a;
    }
}

TEST(Lyapunov, MatchesKroneckerSolve) {
  std::mt19937 g(3);
  for (int n : {1, 3, 6}) {
    MatrixXd A = random_matrix(g, n, n);
    A -= (Eigen::EigenSolver<MatrixXd>(A).eigenvalues().real().maxCoeff() + 0.5) * MatrixXd::Identity(n, n);
    const MatrixXd C = random_spd(g, n, 0.1);
    const MatrixXd X = mc::solve_continuous_lyapunov(A, C);
    // vec(A^T X + X A) = (I kron A^T + A^T kron I) vec(X) = -vec(C).
    const MatrixXd I = MatrixXd::Identity(n, n);
    const MatrixXd L = Eigen::kroneckerProduct(I, A.transpose()) + Eigen::kroneckerProduct(A.transpose(), I);
    const VectorXd x = L.fullPivLu().solve(-Eigen::Map<const VectorXd>(C.data(), n * n));
    EXPECT_LT((Eigen::Map<const VectorXd>(X.data(), n * n) - x).norm(), 1e-10 * x.norm());
  }
  MatrixXd Osc(2, 2);
  Osc << 0, 1, -1, 0;
  EXPECT_THROW(mc::solve_continuous_lyapunov(Osc, MatrixXd::Identity(2, 2)), magmas::NumericalError);
}

TEST(LinearSystem, ZohOfDoubleIntegrator) {
  MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  const double dt = 0.37;
  const auto d = mc::zoh_discretise(A, B, dt);
  EXPECT_NEAR(d.Ad(0, 0), 1.0, 1e-15);
  EXPECT_NEAR(d.Ad(0, 1), dt, 1e-15);
  EXPECT_NEAR(d.Ad(1, 0), 0.0, 1e-15);
  EXPECT_NEAR(d.Bd(0, 0), dt * dt / 2, 1e-15);
  EXPECT_NEAR(d.Bd(1, 0), dt, 1e-15);
  // Scalar: Ad = e^{a dt}, Bd = b (e^{a dt} - 1) / a.
  const auto s = mc::zoh_discretise(MatrixXd::Constant(1, 1, -2.0), MatrixXd::Constant(1, 1, 3.0), dt);
  EXPECT_NEAR(s.Ad(0, 0), std::exp(-2 * dt), 1e-14);
  EXPECT_NEAR(s.Bd(0, 0), 3.0 * (std::exp(-2 * dt) - 1) / -2.0, 1e-14);
  EXPECT_THROW(mc::zoh_discretise(A, B, 0.0), magmas::NumericalError);
}

TEST(LinearSystem, GramianClosedForms) {
  MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  const double T = 1.7;
  const MatrixXd W = mc::finite_horizon_gramian(A, B, T);
  EXPECT_NEAR(W(0, 0), T * T * T / 3, 1e-13);
  EXPECT_NEAR(W(0, 1), T * T / 2, 1e-13);
  EXPECT_NEAR(W(1, 1), T, 1e-13);
  const double a = 0.8, b = 1.5;
  const MatrixXd w = mc::finite_horizon_gramian(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b), T);
  EXPECT_NEAR(w(0, 0), b * b * (std::exp(2 * a * T) - 1) / (2 * a), 1e-12 * w(0, 0));
  // Uncontrollable pair: singular Gramian.
  MatrixXd Au = MatrixXd::Identity(2, 2);
  const MatrixXd Wu = mc::finite_horizon_gramian(Au, B, T);
  EXPECT_NEAR(Eigen::SelfAdjointEigenSolver<MatrixXd>(Wu).eigenvalues()(0), 0.0, 1e-14);
}
