// solve_dense_qp (Goldfarb-Idnani dual active set, magmas/qp/dense_qp.hpp)
// against independent values: Ipopt on random feasible QPs (z and active set),
// the KKT conditions recomputed here, solve_box_qp on box-only problems, the
// KKT linear system of an equality-constrained QP, cold against warm starts;
// infeasible sets and bad input.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <random>
#include <set>
#include <utility>

#include "magmas/core/error.hpp"
#include "magmas/qp/dense_qp.hpp"
#include "magmas/qp/box_qp.hpp"
#include "magmas/ocp/qp_ipopt.hpp"

namespace {

using magmas::ocp::DenseQpOptions;
using magmas::ocp::DenseQpResult;
using magmas::ocp::QpConstraint;
using magmas::ocp::QpStatus;
using magmas::ocp::solve_dense_qp;
using magmas::ocp::solve_dense_qp_ipopt;

constexpr double kInf = std::numeric_limits<double>::infinity();

struct RandomQp {
  Eigen::MatrixXd H, A;
  Eigen::VectorXd g, lo, hi, bl, bu;
};

/// A strictly convex QP that is feasible by construction (the bounds are
/// placed around a random point), with a strong linear term so that many
/// constraints bind; some bounds and row sides infinite.
RandomQp random_qp(int n, int m, std::mt19937& rng) {
  std::normal_distribution<double> N01;
  std::uniform_real_distribution<double> U01(0.0, 1.0);
  RandomQp p;
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) M(i, j) = N01(rng);
  p.H = M * M.transpose() + 0.5 * Eigen::MatrixXd::Identity(n, n);
  p.A.resize(m, n);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j) p.A(i, j) = N01(rng);
  Eigen::VectorXd zf(n);
  for (int i = 0; i < n; ++i) zf(i) = 0.3 * N01(rng);
  p.g.resize(n);
  for (int i = 0; i < n; ++i) p.g(i) = 10.0 * N01(rng);
  p.lo = zf.array() - 0.2 - U01(rng);
  p.hi = zf.array() + 0.2 + U01(rng);
  for (int i = 0; i < n; ++i) {
    const double c = U01(rng);
    if (c < 0.15) p.lo(i) = -kInf;
    else if (c < 0.3) p.hi(i) = kInf;
  }
  const Eigen::VectorXd Az = p.A * zf;
  p.bl.resize(m);
  p.bu.resize(m);
  for (int j = 0; j < m; ++j) {
    p.bl(j) = Az(j) - 0.1 - U01(rng);
    p.bu(j) = Az(j) + 0.1 + U01(rng);
    const double c = U01(rng);
    if (c < 0.25) p.bl(j) = -kInf;
    else if (c < 0.5) p.bu(j) = kInf;
  }
  return p;
}

std::set<std::pair<int, bool>> as_set(const std::vector<QpConstraint>& a) {
  std::set<std::pair<int, bool>> s;
  for (const auto& c : a) s.insert({c.index, c.upper});
  return s;
}

/// KKT conditions of the QP at (z, y), checked from the problem's data only.
void expect_kkt(const RandomQp& p, const DenseQpResult& r, double tol) {
  const Eigen::Index n = p.g.size(), m = p.bl.size();
  const Eigen::VectorXd Az = p.A * r.z;
  const double scale = 1.0 + r.z.lpNorm<Eigen::Infinity>();
  for (Eigen::Index i = 0; i < n; ++i) {
    EXPECT_GE(r.z(i), p.lo(i) - tol * scale) << "bound " << i;
    EXPECT_LE(r.z(i), p.hi(i) + tol * scale) << "bound " << i;
    // Sign and complementarity: y > 0 only at lo, y < 0 only at hi.
    if (r.y_bounds(i) > tol) {
      EXPECT_NEAR(r.z(i), p.lo(i), tol * scale) << "bound " << i;
    }
    if (r.y_bounds(i) < -tol) {
      EXPECT_NEAR(r.z(i), p.hi(i), tol * scale) << "bound " << i;
    }
  }
  for (Eigen::Index j = 0; j < m; ++j) {
    const double s = tol * scale * (1.0 + p.A.row(j).norm());
    EXPECT_GE(Az(j), p.bl(j) - s) << "row " << j;
    EXPECT_LE(Az(j), p.bu(j) + s) << "row " << j;
    if (r.y_rows(j) > tol) {
      EXPECT_NEAR(Az(j), p.bl(j), s) << "row " << j;
    }
    if (r.y_rows(j) < -tol) {
      EXPECT_NEAR(Az(j), p.bu(j), s) << "row " << j;
    }
  }
  // Stationarity: H z + g = y_bounds + A^T y_rows.
  const Eigen::VectorXd res = p.H * r.z + p.g - r.y_bounds - p.A.transpose() * r.y_rows;
  EXPECT_LT(res.lpNorm<Eigen::Infinity>(), tol * (1.0 + p.g.lpNorm<Eigen::Infinity>()));
}

TEST(DenseQp, RandomQpsAgreeWithIpoptAndSatisfyKkt) {
  std::mt19937 rng(2026);
  int binding_rows = 0;
  for (const auto& [n, m] : std::vector<std::pair<int, int>>{{4, 3}, {10, 6}, {20, 15}, {30, 40}}) {
    for (int trial = 0; trial < 3; ++trial) {
      const RandomQp p = random_qp(n, m, rng);
      const DenseQpResult a = solve_dense_qp(p.H, p.g, p.lo, p.hi, p.A, p.bl, p.bu);
      ASSERT_TRUE(a.ok()) << a.message;
      const DenseQpResult b =
          solve_dense_qp_ipopt(p.H, p.g, p.lo, p.hi, p.A, p.bl, p.bu, Eigen::VectorXd::Zero(n), 1e-12);
      ASSERT_TRUE(b.ok()) << b.message;
      EXPECT_LT((a.z - b.z).lpNorm<Eigen::Infinity>(), 1e-6) << "n " << n << " trial " << trial;
      EXPECT_EQ(as_set(a.active), as_set(b.active)) << "n " << n << " trial " << trial;
      EXPECT_LT((a.y_rows - b.y_rows).lpNorm<Eigen::Infinity>(), 1e-5 * (1.0 + a.y_rows.lpNorm<Eigen::Infinity>()));
      EXPECT_LT((a.y_bounds - b.y_bounds).lpNorm<Eigen::Infinity>(),
                1e-5 * (1.0 + a.y_bounds.lpNorm<Eigen::Infinity>()));
      EXPECT_NEAR(a.objective, b.objective, 1e-8 * (1.0 + std::abs(a.objective)));
      expect_kkt(p, a, 1e-9);
      for (const auto& c : a.active) binding_rows += c.index >= n ? 1 : 0;
    }
  }
  EXPECT_GT(binding_rows, 20) << "general rows must bind for the comparison to mean anything";
}

TEST(DenseQp, BoxOnlyProblemsAgreeWithTheBoxSolver) {
  std::mt19937 rng(5);
  for (int n : {1, 6, 25}) {
    RandomQp p = random_qp(n, 0, rng);
    const DenseQpResult a = solve_dense_qp(p.H, p.g, p.lo, p.hi, p.A, p.bl, p.bu);
    const auto b = magmas::ocp::solve_box_qp(p.H, p.g, p.lo, p.hi, Eigen::VectorXd::Zero(n));
    ASSERT_TRUE(a.ok()) << a.message;
    ASSERT_TRUE(b.ok()) << b.message;
    EXPECT_LT((a.z - b.z).lpNorm<Eigen::Infinity>(), 1e-9);
    EXPECT_EQ(static_cast<int>(a.active.size()), b.active);
    expect_kkt(p, a, 1e-9);
  }
}

TEST(DenseQp, EqualitiesMatchTheKktLinearSystem) {
  // min 1/2 z'Hz + g'z s.t. E z = e (two rows with bl = bu, one fixed variable):
  // [H E'; E 0] [z; -y] = [-g; e], with wide inactive inequalities around.
  std::mt19937 rng(9);
  const int n = 7;
  RandomQp p = random_qp(n, 2, rng);
  p.lo.setConstant(-1e3);
  p.hi.setConstant(1e3);
  p.lo(3) = p.hi(3) = 0.25;
  p.bl(0) = p.bu(0) = 0.5;
  p.bl(1) = p.bu(1) = -0.3;
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(3, n);
  E.topRows(2) = p.A;
  E(2, 3) = 1.0;
  const Eigen::Vector3d e(0.5, -0.3, 0.25);
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + 3, n + 3);
  K.topLeftCorner(n, n) = p.H;
  K.topRightCorner(n, 3) = E.transpose();
  K.bottomLeftCorner(3, n) = E;
  Eigen::VectorXd rhs(n + 3);
  rhs << -p.g, e;
  const Eigen::VectorXd sol = K.fullPivLu().solve(rhs);
  const DenseQpResult a = solve_dense_qp(p.H, p.g, p.lo, p.hi, p.A, p.bl, p.bu);
  ASSERT_TRUE(a.ok()) << a.message;
  EXPECT_LT((a.z - sol.head(n)).lpNorm<Eigen::Infinity>(), 1e-10);
  // y = -(the KKT system's multiplier block).
  EXPECT_NEAR(a.y_rows(0), -sol(n), 1e-8);
  EXPECT_NEAR(a.y_rows(1), -sol(n + 1), 1e-8);
  EXPECT_NEAR(a.y_bounds(3), -sol(n + 2), 1e-8);
  EXPECT_EQ(a.active.size(), 3u);
}

TEST(DenseQp, WarmStartsGiveTheColdSolutionAndTheRightOneIsCheap) {
  std::mt19937 rng(77);
  const RandomQp p = random_qp(20, 15, rng);
  const DenseQpResult cold = solve_dense_qp(p.H, p.g, p.lo, p.hi, p.A, p.bl, p.bu);
  ASSERT_TRUE(cold.ok()) << cold.message;
  ASSERT_GT(cold.active.size(), 4u);
  // The exact active set: no change needed.
  DenseQpOptions o;
  o.warm_start = &cold.active;
  const DenseQpResult exact = solve_dense_qp(p.H, p.g, p.lo, p.hi, p.A, p.bl, p.bu, o);
  ASSERT_TRUE(exact.ok()) << exact.message;
  EXPECT_EQ(exact.iterations, 0);
  EXPECT_LT(cold.iterations, 0 + static_cast<int>(cold.active.size()) + 100);
  EXPECT_LT((exact.z - cold.z).lpNorm<Eigen::Infinity>(), 1e-10);
  // A wrong guess (random constraints, both sides, out-of-range and infinite entries): same solution.
  std::uniform_int_distribution<int> pick(-3, 20 + 15 + 3);
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<QpConstraint> guess;
    for (int k = 0; k < 25; ++k) guess.push_back({pick(rng), k % 2 == 0});
    o.warm_start = &guess;
    const DenseQpResult w = solve_dense_qp(p.H, p.g, p.lo, p.hi, p.A, p.bl, p.bu, o);
    ASSERT_TRUE(w.ok()) << w.message;
    EXPECT_LT((w.z - cold.z).lpNorm<Eigen::Infinity>(), 1e-9) << "trial " << trial;
    EXPECT_EQ(as_set(w.active), as_set(cold.active)) << "trial " << trial;
  }
}

TEST(DenseQp, ReusedWorkspaceAndDuplicateRows) {
  std::mt19937 rng(13);
  RandomQp p = random_qp(12, 8, rng);
  const DenseQpResult ref = solve_dense_qp(p.H, p.g, p.lo, p.hi, p.A, p.bl, p.bu);
  ASSERT_TRUE(ref.ok());
  // Every row twice: linearly dependent normals, the same solution.
  RandomQp d = p;
  d.A.resize(16, 12);
  d.A << p.A, p.A;
  d.bl.resize(16);
  d.bl << p.bl, p.bl;
  d.bu.resize(16);
  d.bu << p.bu, p.bu;
  const magmas::ocp::DenseQpHessian Hf(p.H);
  magmas::ocp::DenseQpWorkspace ws;
  DenseQpResult r;
  for (int rep = 0; rep < 2; ++rep) {
    solve_dense_qp(Hf, d.g, d.lo, d.hi, d.A, d.bl, d.bu, {}, ws, r);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_LT((r.z - ref.z).lpNorm<Eigen::Infinity>(), 1e-9);
    solve_dense_qp(Hf, p.g, p.lo, p.hi, p.A, p.bl, p.bu, {}, ws, r);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_LT((r.z - ref.z).lpNorm<Eigen::Infinity>(), 1e-12);
  }
}

TEST(DenseQp, InfeasibleSetsAreReported) {
  const Eigen::MatrixXd H = Eigen::MatrixXd::Identity(2, 2);
  const Eigen::VectorXd g = Eigen::Vector2d(1.0, -1.0);
  const Eigen::VectorXd lo = Eigen::Vector2d(0.0, 0.0), hi = Eigen::Vector2d(1.0, 1.0);
  // z1 + z2 >= 3 in the unit box.
  Eigen::MatrixXd A(1, 2);
  A << 1.0, 1.0;
  const Eigen::VectorXd bl = Eigen::VectorXd::Constant(1, 3.0), bu = Eigen::VectorXd::Constant(1, kInf);
  const DenseQpResult a = solve_dense_qp(H, g, lo, hi, A, bl, bu);
  EXPECT_EQ(a.status, QpStatus::kInfeasible);
  EXPECT_NE(a.message.find("infeasible"), std::string::npos) << a.message;
  EXPECT_TRUE(a.z.allFinite());
  // Two contradicting rows, no box.
  Eigen::MatrixXd A2(2, 2);
  A2 << 1.0, 2.0, -1.0, -2.0;
  const Eigen::VectorXd none = Eigen::Vector2d(-kInf, -kInf), nohi = Eigen::Vector2d(kInf, kInf);
  const DenseQpResult b =
      solve_dense_qp(H, g, none, nohi, A2, Eigen::Vector2d(1.0, 1.0), Eigen::Vector2d(kInf, kInf));
  EXPECT_EQ(b.status, QpStatus::kInfeasible) << b.message;
  // Inconsistent equalities, lo > hi, a zero row outside its range.
  const DenseQpResult c = solve_dense_qp(H, g, none, nohi, A2, Eigen::Vector2d(1.0, 1.0), Eigen::Vector2d(1.0, 1.0));
  EXPECT_EQ(c.status, QpStatus::kInfeasible) << c.message;
  const DenseQpResult d = solve_dense_qp(H, g, hi, lo, A, bl, bu);
  EXPECT_EQ(d.status, QpStatus::kInfeasible);
  EXPECT_NE(d.message.find("bound 0"), std::string::npos) << d.message;
  const DenseQpResult e = solve_dense_qp(H, g, lo, hi, Eigen::MatrixXd::Zero(1, 2), bl, bu);
  EXPECT_EQ(e.status, QpStatus::kInfeasible);
  EXPECT_NE(e.message.find("row 0"), std::string::npos) << e.message;
  // The reference solver does not report success either.
  EXPECT_FALSE(solve_dense_qp_ipopt(H, g, lo, hi, A, bl, bu, Eigen::Vector2d(0.5, 0.5)).ok());
}

TEST(DenseQp, BadInputThrows) {
  const Eigen::MatrixXd H = Eigen::MatrixXd::Identity(2, 2);
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(2), one = Eigen::VectorXd::Ones(2);
  const Eigen::MatrixXd A = Eigen::MatrixXd::Ones(1, 2);
  const Eigen::VectorXd b = Eigen::VectorXd::Zero(1);
  using magmas::NumericalError;
  EXPECT_THROW(solve_dense_qp(H, Eigen::VectorXd::Zero(3), z, one, A, b, b), NumericalError);
  EXPECT_THROW(solve_dense_qp(H, z, z, one, Eigen::MatrixXd::Ones(1, 3), b, b), NumericalError);
  EXPECT_THROW(solve_dense_qp(H, z, z, one, A, Eigen::VectorXd::Zero(2), b), NumericalError);
  EXPECT_THROW(solve_dense_qp(H, Eigen::Vector2d(NAN, 0.0), z, one, A, b, b), NumericalError);
  EXPECT_THROW(solve_dense_qp(H, z, Eigen::Vector2d(NAN, 0.0), one, A, b, b), NumericalError);
  EXPECT_THROW(solve_dense_qp(H, z, z, one, A, Eigen::VectorXd::Constant(1, kInf), Eigen::VectorXd::Constant(1, kInf)),
               NumericalError);
  Eigen::MatrixXd indefinite = H;
  indefinite(1, 1) = -1.0;
  EXPECT_THROW(solve_dense_qp(indefinite, z, z, one, A, b, b), NumericalError);
  Eigen::MatrixXd nonsym = H;
  nonsym(0, 1) = 0.5;
  EXPECT_THROW(magmas::ocp::DenseQpHessian{nonsym}, NumericalError);
  EXPECT_THROW(magmas::ocp::DenseQpHessian{Eigen::MatrixXd::Ones(2, 3)}, NumericalError);
  EXPECT_THROW(solve_dense_qp_ipopt(H, z, z, one, A, Eigen::VectorXd::Zero(2), b, z), NumericalError);
}

}  // namespace
