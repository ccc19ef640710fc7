// The SLICOT layer (magmas/control/slicot.hpp) against closed forms and independent solves:
// scalar CARE/DARE, a 2x2 CARE with a known solution, Lyapunov by a Kronecker solve, the
// staircase of a system with a known uncontrollable part, INFO codes turned into statuses.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <unsupported/Eigen/KroneckerProduct>

#include "magmas/control/slicot.hpp"
#include "magmas/core/error.hpp"

namespace sl = magmas::control::slicot;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {
MatrixXd scalar(double v) { return MatrixXd::Constant(1, 1, v); }
}  // namespace

TEST(Slicot, Sb02odScalarCareAndDareClosedForms) {
  for (double a : {-3.0, 0.0, 2.0}) {
    const double b = 0.7, q = 2.5, r = 0.3;
    const double p = r * (a + std::sqrt(a * a + b * b * q / r)) / (b * b);  // 2ap - b^2p^2/r + q = 0
    const auto s = sl::sb02od(false, scalar(a), scalar(b), scalar(q), scalar(r));
    ASSERT_TRUE(s.outcome.ok()) << s.outcome.message;
    EXPECT_EQ(s.outcome.routine, "SB02OD");
    EXPECT_NEAR(s.X(0, 0), p, 1e-13 * p);
    // Closed loop a - b^2 p / r = -sqrt(a^2 + b^2 q / r).
    EXPECT_NEAR(s.closed_loop_eigenvalues(0).real(), -std::sqrt(a * a + b * b * q / r), 1e-12);
    EXPECT_GT(s.rcond, 0.0);
  }
  for (double a : {0.0, 0.5, 1.0, 3.0}) {
    const double b = 1.3, q = 0.7, r = 2.0;
    const double bq = r - a * a * r - q * b * b;
    const double p = (-bq + std::sqrt(bq * bq + 4 * b * b * q * r)) / (2 * b * b);
    const auto s = sl::sb02od(true, scalar(a), scalar(b), scalar(q), scalar(r));
    ASSERT_TRUE(s.outcome.ok()) << s.outcome.message;
    EXPECT_NEAR(s.X(0, 0), p, 1e-12 * p) << "a = " << a;
    EXPECT_LT(std::abs(s.closed_loop_eigenvalues(0)), 1.0);
  }
}

TEST(Slicot, Sb02odDoubleIntegrator) {
  // x'' = u, Q = I, R = 1: X = [sqrt3 1; 1 sqrt3] (Anderson & Moore).
  MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  const auto s = sl::sb02od(false, A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  ASSERT_TRUE(s.outcome.ok());
  MatrixXd X(2, 2);
  X << std::sqrt(3.0), 1, 1, std::sqrt(3.0);
  EXPECT_LT((s.X - X).norm(), 1e-13);
}

TEST(Slicot, Sb02odReportsNoStabilisingSolutionAsAStatus) {
  // An unstable mode that B does not reach: no stabilising solution, SB02OD's INFO > 0.
  const auto s = sl::sb02od(false, scalar(1.0), scalar(0.0), scalar(1.0), scalar(1.0));
  EXPECT_FALSE(s.outcome.ok());
  EXPECT_GT(s.outcome.info, 0);
  EXPECT_EQ(s.X.size(), 0);
  EXPECT_NE(s.outcome.message.find("SB02OD"), std::string::npos) << s.outcome.message;
  EXPECT_EQ(s.outcome.status, sl::Status::kSingularSolution);  // INFO = 6: U11 singular
  EXPECT_STREQ(sl::to_string(s.outcome.status), "singular_solution");
  // Eigenvalues ON the axis are not always caught by SB02OD (undamped oscillator, B = 0: INFO = 0
  // with the closed loop on the axis), which is why lqr() checks the closed loop itself.
  MatrixXd A(2, 2);
  A << 0, 1, -1, 0;
  const auto o = sl::sb02od(false, A, MatrixXd::Zero(2, 1), MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  if (o.outcome.ok()) {
    EXPECT_GT(o.closed_loop_eigenvalues.real().maxCoeff(), -1e-6);
  }
  EXPECT_THROW(sl::sb02od(false, A, MatrixXd::Zero(3, 1), MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1)),
               magmas::NumericalError);
}

TEST(Slicot, Sb03mdMatchesKroneckerSolve) {
  std::mt19937 g(5);
  std::normal_distribution<double> N;
  for (int n : {1, 2, 5, 9})
    for (bool discrete : {false, true}) {
      MatrixXd A(n, n), M(n, n);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) A(i, j) = N(g), M(i, j) = N(g);
      const double shift = Eigen::EigenSolver<MatrixXd>(A).eigenvalues().real().maxCoeff() + 0.5;
      if (discrete) A /= 1.1 * Eigen::EigenSolver<MatrixXd>(A).eigenvalues().cwiseAbs().maxCoeff();
      else A -= shift * MatrixXd::Identity(n, n);
      const MatrixXd C = M * M.transpose();
      const auto s = sl::sb03md(discrete, A, C, true);
      ASSERT_TRUE(s.outcome.ok()) << s.outcome.message;
      // vec(A^T X + X A) = (I kron A^T + A^T kron I) vec X;  vec(A^T X A - X) = (A^T kron A^T - I) vec X.
      const MatrixXd I = MatrixXd::Identity(n, n);
      const MatrixXd L = discrete ? MatrixXd(Eigen::kroneckerProduct(A.transpose(), A.transpose())) -
                                        MatrixXd::Identity(n * n, n * n)
                                  : MatrixXd(Eigen::kroneckerProduct(I, A.transpose()) +
                                             Eigen::kroneckerProduct(A.transpose(), I));
      const VectorXd x = L.fullPivLu().solve(s.scale * Eigen::Map<const VectorXd>(C.data(), n * n));
      EXPECT_LT((Eigen::Map<const VectorXd>(s.X.data(), n * n) - x).norm(), 1e-10 * x.norm()) << n << discrete;
      EXPECT_GT(s.sep, 0.0);
      EXPECT_LT(s.ferr, 1e-8);
      EXPECT_EQ(s.eigenvalues.size(), n);
    }
}

TEST(Slicot, Ab01ndStaircaseOfAKnownUncontrollablePart) {
  // Two decoupled oscillators, the input reaching only the first: ncont = 2. A random
  // orthogonal change of coordinates leaves the order of the controllable part unchanged.
  MatrixXd A = MatrixXd::Zero(4, 4), B = MatrixXd::Zero(4, 1);
  A(0, 1) = 1;
  A(1, 0) = -1;
  A(2, 3) = 2;
  A(3, 2) = -2;
  B(1) = 1;
  std::mt19937 g(9);
  std::normal_distribution<double> N;
  MatrixXd M(4, 4);
  for (int i = 0; i < 16; ++i) M(i) = N(g);
  const MatrixXd U = Eigen::HouseholderQR<MatrixXd>(M).householderQ();
  const auto s = sl::ab01nd(U * A * U.transpose(), U * B, 1e-10);
  ASSERT_TRUE(s.outcome.ok());
  EXPECT_EQ(s.ncont, 2);
  EXPECT_EQ(s.indcon, 2);
  ASSERT_EQ(s.blocks.size(), 2u);
  EXPECT_EQ(s.blocks[0] + s.blocks[1], 2);
  // Z is orthogonal and Z^T A Z, Z^T B are the returned matrices; the uncontrollable block is zero.
  EXPECT_LT((s.Z.transpose() * s.Z - MatrixXd::Identity(4, 4)).norm(), 1e-13);
  EXPECT_LT((s.Z.transpose() * U * A * U.transpose() * s.Z - s.A).norm(), 1e-12);
  EXPECT_LT((s.Z.transpose() * U * B - s.B).norm(), 1e-12);
  EXPECT_LT(s.A.bottomLeftCorner(2, 2).norm(), 1e-12);
  // Reaching the second oscillator too: controllable.
  B(3) = 1;
  EXPECT_EQ(sl::ab01nd(A, B, 1e-10).ncont, 4);
  EXPECT_EQ(sl::ab01nd(A, MatrixXd::Zero(4, 1)).ncont, 0);
}
