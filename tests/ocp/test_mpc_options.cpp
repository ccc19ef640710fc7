// The optional constraints of the linear MPC (magmas/qp/linear_mpc.hpp): thrust
// rate limits and the soft tip-deflection bound, in closed loop on the linear
// plant of (16); the general QP of a step against the reference solver Ipopt;
// the general path without binding constraints equals the LQR; bad settings.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "magmas/core/error.hpp"
#include "magmas/model/system_config.hpp"
#include "magmas/model/magmas_model.hpp"
#include "magmas/qp/dense_qp.hpp"
#include "magmas/qp/linear_mpc.hpp"
#include "magmas/ocp/qp_ipopt.hpp"
#include "magmas/qp/sampled_vibration_law.hpp"
#include "mpc_test_support.hpp"

namespace {

using magmas::ocp::LinearMpc;
using magmas::ocp::LinearMpcSettings;
using magmas::test::VibrationPlant;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDt = 0.01;  // s, the MPC period of the tests

Eigen::VectorXd kick() {
  Eigen::VectorXd x0(4);
  x0 << 0.6, -0.4, 0.05, 0.01;  // a pulse-like kick in the modal velocities
  return x0;
}

/// Closed loop of an MPC on the linear plant: the applied moves, the tip
/// deflection w(L) = C x_k (k >= 1), the stage cost, slack and iteration totals.
struct Trace {
  std::vector<double> u, w;
  double cost = 0.0, max_slack = 0.0;
  long iterations = 0;
  int failures = 0, relaxed = 0;
  double max_abs(const std::vector<double>& v) const {
    double m = 0.0;
    for (double e : v) m = std::max(m, std::abs(e));
    return m;
  }
  double max_rate() const {  // max |u_k - u_{k-1}|, u_{-1} = 0
    double m = std::abs(u.front());
    for (std::size_t k = 1; k < u.size(); ++k) m = std::max(m, std::abs(u[k] - u[k - 1]));
    return m;
  }
};

Trace closed_loop(const VibrationPlant& p, LinearMpc& mpc, double bound, int steps, bool warm = true) {
  Trace t;
  Eigen::VectorXd x = kick();
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(1, -bound), hi = Eigen::VectorXd::Constant(1, bound);
  for (int k = 0; k < steps; ++k) {
    if (!warm) mpc.reset_warm_start();
    const auto s = mpc.step(x, lo, hi);
    if (!s.ok()) ++t.failures;
    EXPECT_TRUE(s.ok()) << s.message;
    EXPECT_TRUE(s.u0.allFinite());
    t.iterations += s.iterations;
    t.max_slack = std::max(t.max_slack, s.max_slack);
    t.relaxed += s.rate_relaxed ? 1 : 0;
    t.u.push_back(s.u0(0));
    t.cost += p.stage(x, s.u0);
    x = p.A * x + p.B * s.u0;
    t.w.push_back((p.C * x)(0));
  }
  return t;
}

LinearMpcSettings rate_limited(double rate) {
  LinearMpcSettings s;
  s.horizon = 50;
  s.max_iterations = 5000;
  s.rate_limit = rate;
  s.dt = kDt;
  return s;
}

TEST(MpcOptions, RateLimitHoldsInClosedLoop) {
  const VibrationPlant p(kDt);
  const double bound = 1.0, rate = 20.0;  // N, N/s: at most 0.2 N per 10 ms step
  LinearMpc free_rate(p.A, p.B, p.Q, p.R, LinearMpcSettings{50, 400});
  const Trace f = closed_loop(p, free_rate, bound, 300);
  LinearMpc mpc(p.A, p.B, p.Q, p.R, rate_limited(rate));
  ASSERT_TRUE(mpc.general_constraints());
  const Trace t = closed_loop(p, mpc, bound, 300);
  std::printf("rate limit %.0f N/s: max |du| %.6f N (box-only MPC %.4f N), cost %.6g (box-only %.6g), %ld iterations\n",
              rate, t.max_rate(), f.max_rate(), t.cost, f.cost, t.iterations);
  ASSERT_GT(f.max_rate(), 3.0 * rate * kDt) << "the limit must bind for this test to mean anything";
  EXPECT_LE(t.max_rate(), rate * kDt + 1e-9);
  EXPECT_LE(t.max_abs(t.u), bound + 1e-12);
  EXPECT_EQ(t.failures, 0);
  EXPECT_EQ(t.relaxed, 0);
  // The limit binds on many steps (bang-bang in the rate), and costs something.
  int at_limit = 0;
  for (std::size_t k = 1; k < t.u.size(); ++k) at_limit += std::abs(t.u[k] - t.u[k - 1]) > rate * kDt - 1e-9;
  EXPECT_GT(at_limit, 10);
  EXPECT_GT(t.cost, f.cost);
  // Warm starts (the shifted active set) lower the iteration count, same closed loop.
  LinearMpc cold_mpc(p.A, p.B, p.Q, p.R, rate_limited(rate));
  const Trace c = closed_loop(p, cold_mpc, bound, 300, false);
  std::printf("general QP iterations over 300 steps: warm %ld, cold %ld\n", t.iterations, c.iterations);
  EXPECT_LT(t.iterations, c.iterations / 2);
  EXPECT_NEAR(t.cost, c.cost, 1e-7 * c.cost);
}

TEST(MpcOptions, RateWindowOutsideTheBoxYieldsToTheBounds) {
  const VibrationPlant p(kDt);
  LinearMpc mpc(p.A, p.B, p.Q, p.R, rate_limited(10.0));
  mpc.set_previous_move(Eigen::VectorXd::Constant(1, 3.0));  // far above the new box
  const auto s = mpc.step(kick(), Eigen::VectorXd::Constant(1, -1.0), Eigen::VectorXd::Constant(1, 1.0));
  ASSERT_TRUE(s.ok()) << s.message;
  EXPECT_TRUE(s.rate_relaxed);
  EXPECT_DOUBLE_EQ(s.u0(0), 1.0);  // the box edge nearest to the window
  // The rest of the plan respects the rate from there.
  const Eigen::VectorXd& U = mpc.plan();
  for (int i = 1; i < U.size(); ++i) EXPECT_LE(std::abs(U(i) - U(i - 1)), 0.1 + 1e-9);
  // Horizon 1: no rate rows, only the window of u_0.
  LinearMpcSettings one = rate_limited(10.0);
  one.horizon = 1;
  LinearMpc short_mpc(p.A, p.B, p.Q, p.R, one);
  const Eigen::VectorXd inf = Eigen::VectorXd::Constant(1, kInf);
  const auto s1 = short_mpc.step(kick(), -inf, inf);
  ASSERT_TRUE(s1.ok()) << s1.message;
  EXPECT_LE(std::abs(s1.u0(0)), 0.1 + 1e-12);
  ASSERT_GT(std::abs((short_mpc.lqr_gain() * kick())(0)), 0.2) << "the window must bind";
}

TEST(MpcOptions, SoftTipBoundThatCanBeMetHolds) {
  const VibrationPlant p(kDt);
  const double bound = 20.0;  // N: enough authority to meet the tip bound (at 5 N the first swing cannot be cut)
  LinearMpc plain(p.A, p.B, p.Q, p.R, LinearMpcSettings{50, 400});
  const Trace f = closed_loop(p, plain, bound, 300);
  const double w_max = 0.7 * f.max_abs(f.w);
  LinearMpcSettings s{50, 400};
  s.output_max = w_max;
  LinearMpc mpc(p.A, p.B, p.Q, p.R, s, p.C);
  const Trace t = closed_loop(p, mpc, bound, 300);
  std::printf("soft tip bound %.4f mm: peak |w(L)| %.4f mm (unbounded MPC %.4f mm), max slack %.3g m, cost %.6g "
              "(unbounded %.6g)\n",
              1e3 * w_max, 1e3 * t.max_abs(t.w), 1e3 * f.max_abs(f.w), t.max_slack, t.cost, f.cost);
  EXPECT_LE(t.max_abs(t.w), w_max + 1e-8);
  EXPECT_LT(t.max_slack, 1e-9);  // exact penalty: no slack where the bound can be met
  EXPECT_LE(t.max_abs(t.u), bound + 1e-12);
  EXPECT_EQ(t.failures, 0);
  // The soft rows' multipliers stay below rho1 (why the penalty is exact): the
  // largest seen on the first, hardest step.
  LinearMpc first(p.A, p.B, p.Q, p.R, s, p.C);
  ASSERT_TRUE(first.step(kick(), Eigen::VectorXd::Constant(1, -bound), Eigen::VectorXd::Constant(1, bound)).ok());
  const double mult = first.general_result().y_rows.lpNorm<Eigen::Infinity>();
  std::printf("largest soft-row multiplier %.4g (rho1 = %.4g)\n", mult, s.soft_linear_weight);
  EXPECT_GT(mult, 0.0);
  EXPECT_LT(mult, s.soft_linear_weight);
}

TEST(MpcOptions, ImpossibleTipBoundUsesTheSlackAndNothingFails) {
  const VibrationPlant p(kDt);
  LinearMpcSettings s = rate_limited(50.0);
  s.output_max = 0.0;  // |w(L)| <= 0 cannot hold after the kick
  LinearMpc mpc(p.A, p.B, p.Q, p.R, s, p.C);
  const Trace t = closed_loop(p, mpc, 1.0, 200);
  EXPECT_GT(t.max_slack, 1e-3);
  EXPECT_EQ(t.failures, 0);
  EXPECT_LE(t.max_abs(t.u), 1.0 + 1e-12);
  EXPECT_LE(t.max_rate(), 50.0 * kDt + 1e-9);
  EXPECT_TRUE(mpc.slacks().allFinite());
  // It still damps the vibration: the tip deflection decays.
  EXPECT_LT(std::abs(t.w.back()), 0.05 * t.max_abs(t.w));
}

TEST(MpcOptions, LooseConstraintsOnTheGeneralPathEqualTheLqr) {
  const VibrationPlant p(kDt);
  LinearMpcSettings s = rate_limited(1e9);
  s.output_max = 10.0;  // m: never reached
  LinearMpc mpc(p.A, p.B, p.Q, p.R, s, p.C);
  ASSERT_TRUE(mpc.general_constraints());
  const Eigen::VectorXd inf = Eigen::VectorXd::Constant(1, kInf);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd x0 = 0.1 * (trial + 1) * kick();
    mpc.set_previous_move(-mpc.lqr_gain() * x0);  // keep the first rate window irrelevant
    const auto st = mpc.step(x0, -inf, inf);
    ASSERT_TRUE(st.ok()) << st.message;
    const Eigen::VectorXd u_lqr = -mpc.lqr_gain() * x0;
    EXPECT_NEAR(st.u0(0), u_lqr(0), 1e-6 * (1.0 + std::abs(u_lqr(0))));
    EXPECT_NEAR(st.objective, x0.dot(mpc.terminal_cost() * x0), 1e-8 * (1.0 + st.objective));
    EXPECT_EQ(st.max_slack, 0.0);
  }
}

/// The constraints of the MPC's general QP within 1e-9 (1 + |z|) of a finite bound at z.
std::set<std::pair<int, bool>> geometric_active(const LinearMpc& mpc, const Eigen::VectorXd& z, double rel = 1e-9) {
  std::set<std::pair<int, bool>> s;
  const double tol = rel * (1.0 + z.lpNorm<Eigen::Infinity>());
  const int n = static_cast<int>(z.size());
  auto near = [](double v, double b, double t) { return std::isfinite(b) && std::abs(v - b) <= t; };
  for (int i = 0; i < n; ++i) {
    if (near(z(i), mpc.general_lower()(i), tol)) s.insert({i, false});
    else if (near(z(i), mpc.general_upper()(i), tol)) s.insert({i, true});
  }
  const Eigen::VectorXd Az = mpc.general_rows() * z;
  for (int j = 0; j < Az.size(); ++j) {
    const double t = tol * (1.0 + mpc.general_rows().row(j).norm());
    if (near(Az(j), mpc.general_row_lower()(j), t)) s.insert({n + j, false});
    else if (near(Az(j), mpc.general_row_upper()(j), t)) s.insert({n + j, true});
  }
  return s;
}

/// The last general QP of `mpc` solved by the reference solver.
magmas::ocp::DenseQpResult ipopt_reference(const LinearMpc& mpc) {
  return magmas::ocp::solve_dense_qp_ipopt(mpc.general_hessian().matrix(), mpc.general_gradient(),
                                           mpc.general_lower(), mpc.general_upper(), mpc.general_rows(),
                                           mpc.general_row_lower(), mpc.general_row_upper(),
                                           Eigen::VectorXd::Zero(mpc.general_gradient().size()), 1e-12);
}

/// KKT conditions of the last general QP of `mpc`, from its data only: primal
/// feasibility, H z + g = y_b + A^T y_r (relative to |g|), signs and complementarity.
void expect_kkt(const LinearMpc& mpc) {
  const auto& r = mpc.general_result();
  const Eigen::VectorXd& z = r.z;
  const double tol = 1e-9 * (1.0 + z.lpNorm<Eigen::Infinity>());
  const Eigen::VectorXd Az = mpc.general_rows() * z;
  for (int i = 0; i < z.size(); ++i) {
    EXPECT_GE(z(i), mpc.general_lower()(i) - tol);
    EXPECT_LE(z(i), mpc.general_upper()(i) + tol);
    if (r.y_bounds(i) != 0.0) {
      EXPECT_NEAR(z(i), r.y_bounds(i) > 0 ? mpc.general_lower()(i) : mpc.general_upper()(i), tol) << i;
    }
  }
  for (int j = 0; j < Az.size(); ++j) {
    const double t = tol * (1.0 + mpc.general_rows().row(j).norm());
    EXPECT_GE(Az(j), mpc.general_row_lower()(j) - t);
    EXPECT_LE(Az(j), mpc.general_row_upper()(j) + t);
    if (r.y_rows(j) != 0.0) {
      EXPECT_NEAR(Az(j), r.y_rows(j) > 0 ? mpc.general_row_lower()(j) : mpc.general_row_upper()(j), t) << j;
    }
  }
  const Eigen::VectorXd res = mpc.general_hessian().matrix() * z + mpc.general_gradient() - r.y_bounds -
                              mpc.general_rows().transpose() * r.y_rows;
  EXPECT_LT(res.lpNorm<Eigen::Infinity>(), 1e-9 * (1.0 + mpc.general_gradient().lpNorm<Eigen::Infinity>()));
}

/// The constraints in one set only, with our multiplier (for a failure message).
std::string difference(const std::set<std::pair<int, bool>>& a, const std::set<std::pair<int, bool>>& b,
                       const Eigen::VectorXd& yb, const Eigen::VectorXd& yr, Eigen::Index n) {
  std::string out;
  auto y = [&](int i) { return i < n ? yb(i) : yr(i - n); };
  for (const auto& c : a)
    if (!b.count(c)) out += " ours only: " + std::to_string(c.first) + " (y " + std::to_string(y(c.first)) + ")";
  for (const auto& c : b)
    if (!a.count(c)) out += " Ipopt only: " + std::to_string(c.first);
  return out;
}

TEST(MpcOptions, GeneralQpOfAStepAgreesWithIpopt) {
  const VibrationPlant p(kDt);
  for (const bool soft : {false, true}) {
    LinearMpcSettings s = rate_limited(20.0);
    if (soft) s.output_max = 0.03;
    LinearMpc mpc(p.A, p.B, p.Q, p.R, s, p.C);
    // A few closed-loop steps first, so the warm-started solve is compared too.
    Eigen::VectorXd x = kick();
    const Eigen::VectorXd lo = Eigen::VectorXd::Constant(1, -1.0), hi = Eigen::VectorXd::Constant(1, 1.0);
    for (int k = 0; k < 4; ++k) {
      const auto st = mpc.step(x, lo, hi);
      ASSERT_TRUE(st.ok()) << st.message;
      if (k == 1 || k == 2) {  // Ipopt on the cold (0) and a warm (3) solve only: time under ASan
        x = p.A * x + p.B * st.u0;
        continue;
      }
      const auto& r = mpc.general_result();
      const auto b = ipopt_reference(mpc);
      ASSERT_TRUE(b.ok()) << b.message;
      EXPECT_LT((r.z - b.z).lpNorm<Eigen::Infinity>(), 1e-6) << "soft " << soft << " step " << k;
      // The MPC's QP is primal degenerate (a ramp at the rate limit that reaches a
      // thrust bound exactly meets both): compare the constraints that hold with
      // equality at each solution, by the same rule, and ours must be among them.
      const auto sa = geometric_active(mpc, r.z), sb = geometric_active(mpc, b.z);
      for (const auto& c : r.active) EXPECT_TRUE(sa.count({c.index, c.upper})) << c.index;
      EXPECT_GE(sa.size(), r.active.size());
      EXPECT_EQ(sa, sb) << "soft " << soft << " step " << k << ": " << difference(sa, sb, r.y_bounds, r.y_rows,
                                                                                 r.z.size());
      EXPECT_NEAR(r.objective, b.objective, 1e-8 * (1.0 + std::abs(r.objective)));
      expect_kkt(mpc);
      if (k == 0) {
        EXPECT_GT(r.active.size(), 10u);
      }
      x = p.A * x + p.B * st.u0;
    }
  }
}

TEST(MpcOptions, TwoInputsAgreeWithIpoptAndHoldTheRateLimitPerChannel) {
  // Two move channels (the second a robot that excites mode 2 with the opposite sign,
  // as one inboard of its node would), so that the warm start's shift by nu = 2 and
  // the per-channel rate rows are exercised.
  const VibrationPlant p(kDt);
  Eigen::MatrixXd B2(4, 2);
  B2.col(0) = p.B;
  B2.col(1) = 0.7 * p.B.cwiseProduct(Eigen::Vector4d(1.0, -1.0, 1.0, -1.0));
  const Eigen::MatrixXd R2 = p.R(0, 0) * Eigen::MatrixXd::Identity(2, 2);
  LinearMpcSettings s = rate_limited(20.0);
  s.horizon = 30;
  s.output_max = 0.04;
  LinearMpc mpc(p.A, B2, p.Q, R2, s, p.C);
  Eigen::VectorXd x = kick(), prev = Eigen::VectorXd::Zero(2);
  const Eigen::VectorXd lo = Eigen::Vector2d(-1.0, -0.5), hi = Eigen::Vector2d(1.0, 0.5);
  int total_iterations = 0;
  for (int k = 0; k < 40; ++k) {
    const auto st = mpc.step(x, lo, hi);
    ASSERT_TRUE(st.ok()) << st.message;
    EXPECT_LE((st.u0 - prev).lpNorm<Eigen::Infinity>(), 20.0 * kDt + 1e-9) << "step " << k;
    EXPECT_TRUE((st.u0.array() >= lo.array()).all() && (st.u0.array() <= hi.array()).all());
    if (k % 10 == 0) {
      const auto& r = mpc.general_result();
      const auto b = ipopt_reference(mpc);
      ASSERT_TRUE(b.ok()) << b.message;
      EXPECT_LT((r.z - b.z).lpNorm<Eigen::Infinity>(), 1e-6) << "step " << k;
      // Ipopt's point is within ~1e-7 of the rows whose multipliers are small next to
      // the slacks' (~1e6, which set its scaled tolerance): compare at 1e-6 for it.
      const auto sa = geometric_active(mpc, r.z), sb = geometric_active(mpc, b.z, 1e-6);
      EXPECT_EQ(sa, sb) << "step " << k << ": " << difference(sa, sb, r.y_bounds, r.y_rows, r.z.size());
      expect_kkt(mpc);
    }
    if (k > 0) total_iterations += st.iterations;
    prev = st.u0;
    x = p.A * x + B2 * st.u0;
  }
  std::printf("two inputs: %d warm active-set changes over 39 steps\n", total_iterations);
}

TEST(MpcOptions, ThreeInputsWithTheSoftBoundAloneHaveOnlySoftRows) {
  // Three move channels and the soft tip bound without a rate limit (the
  // tip-bound scenario on a 3-robot load): the QP has exactly the 2N soft rows,
  // c A^(i-1-j) B in the block of u_j of the rows of x_i, -+1 on slack i. Here
  // (N - 1) nu > 2N: rate rows, if any were written, would run past the 2N rows.
  const VibrationPlant p(kDt);
  Eigen::MatrixXd B3(4, 3);
  B3.col(0) = p.B;
  B3.col(1) = 0.7 * p.B.cwiseProduct(Eigen::Vector4d(1.0, -1.0, 1.0, -1.0));
  B3.col(2) = 0.4 * p.B;
  const Eigen::MatrixXd R3 = p.R(0, 0) * Eigen::MatrixXd::Identity(3, 3);
  LinearMpcSettings s;
  s.horizon = 20;
  s.output_max = 0.02;
  LinearMpc mpc(p.A, B3, p.Q, R3, s, p.C);
  ASSERT_TRUE(mpc.general_constraints());
  const int N = s.horizon, ns = N, nU = 3 * N;
  const Eigen::MatrixXd& A = mpc.general_rows();
  ASSERT_EQ(A.rows(), 2 * N);
  ASSERT_EQ(A.cols(), ns + nU);
  Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(2 * N, ns + nU);
  Eigen::MatrixXd Apow = Eigen::MatrixXd::Identity(4, 4);  // A^d
  for (int d = 0; d < N; ++d) {
    const Eigen::RowVectorXd cAB = p.C * Apow * B3;
    for (int j = 0; j + d < N; ++j) {  // x_{j+d+1} depends on u_j through c A^d B
      const int i = j + d + 1;
      expected.block(2 * (i - 1), ns + 3 * j, 1, 3) = cAB;
      expected.block(2 * (i - 1) + 1, ns + 3 * j, 1, 3) = cAB;
    }
    Apow = p.A * Apow;
  }
  for (int i = 1; i <= N; ++i) expected(2 * (i - 1), i - 1) = -1.0, expected(2 * (i - 1) + 1, i - 1) = 1.0;
  EXPECT_LT((A - expected).lpNorm<Eigen::Infinity>(), 1e-12 * (1.0 + expected.lpNorm<Eigen::Infinity>()));
  Eigen::VectorXd x = kick();
  const Eigen::VectorXd lo = Eigen::Vector3d::Constant(-1.0), hi = Eigen::Vector3d::Constant(1.0);
  for (int k = 0; k < 3; ++k) {
    const auto st = mpc.step(x, lo, hi);
    ASSERT_TRUE(st.ok()) << st.message;
    for (int i = 0; i < N; ++i) {
      EXPECT_EQ(mpc.general_row_lower()(2 * i), -kInf) << i;
      EXPECT_EQ(mpc.general_row_upper()(2 * i + 1), kInf) << i;
    }
    const auto b = ipopt_reference(mpc);
    ASSERT_TRUE(b.ok()) << b.message;
    EXPECT_LT((mpc.general_result().z - b.z).lpNorm<Eigen::Infinity>(), 1e-6) << "step " << k;
    expect_kkt(mpc);
    x = p.A * x + B3 * st.u0;
  }
}

TEST(MpcOptions, SampledLawPassesTheOptionsThrough) {
  // The law on the linear plant at 100 Hz (lambda_ff = 0, bounds -+1 N): the
  // applied thrust respects the rate limit between ticks, the tip bound holds.
  const magmas::MagmasModel model = magmas::MagmasModel::build(magmas::paper_system());
  const VibrationPlant p(kDt);
  const Eigen::VectorXd ff = Eigen::VectorXd::Zero(1), lo = Eigen::VectorXd::Constant(1, -20.0),
                        hi = Eigen::VectorXd::Constant(1, 20.0);
  struct Run {
    double max_rate = 0.0, max_w = 0.0, max_slack = 0.0;
    int failures = 0;
  };
  auto run = [&](const magmas::ocp::SampledLawSettings& ls) {
    magmas::ocp::SampledVibrationLaw law(model, magmas::control::ControlGains{}, ls);
    Eigen::VectorXd x = kick(), lambda(1);
    Run r;
    double prev = 0.0;
    for (int k = 0; k < 200; ++k) {
      law(k * kDt, x, ff, lo, hi, lambda);
      r.max_rate = std::max(r.max_rate, std::abs(lambda(0) - prev));
      prev = lambda(0);
      x = p.A * x + p.B * lambda;
      r.max_w = std::max(r.max_w, std::abs((p.C * x)(0)));
    }
    r.failures = law.failures();
    r.max_slack = law.max_slack();
    EXPECT_EQ(law.mpc()->general_constraints(), std::isfinite(ls.rate_limit) || std::isfinite(ls.tip_deflection_max));
    return r;
  };
  magmas::ocp::SampledLawSettings ls;
  ls.rate = 1.0 / kDt;
  const Run plain = run(ls);
  ls.rate_limit = 500.0;                       // N/s: 5 N per tick
  ls.tip_deflection_max = 0.8 * plain.max_w;  // met with this authority
  const Run limited = run(ls);
  std::printf("sampled law: max |d lambda| %.4f N per tick (unlimited %.4f), peak |w(L)| %.4f mm (unbounded %.4f)\n",
              limited.max_rate, plain.max_rate, 1e3 * limited.max_w, 1e3 * plain.max_w);
  ASSERT_GT(plain.max_rate, 2.0 * 5.0);
  EXPECT_EQ(limited.failures, 0);
  EXPECT_LE(limited.max_rate, 5.0 + 1e-9);
  EXPECT_LT(limited.max_slack, 1e-9);
  EXPECT_LE(limited.max_w, ls.tip_deflection_max + 1e-8);
}

TEST(MpcOptions, BadSettingsAreInputErrors) {
  const VibrationPlant p(kDt);
  using magmas::InputError;
  LinearMpcSettings s;
  s.rate_limit = -1.0;
  s.dt = kDt;
  EXPECT_THROW(LinearMpc(p.A, p.B, p.Q, p.R, s), InputError);
  s.rate_limit = NAN;
  EXPECT_THROW(LinearMpc(p.A, p.B, p.Q, p.R, s), InputError);
  s.rate_limit = 10.0;
  s.dt = 0.0;
  EXPECT_THROW(LinearMpc(p.A, p.B, p.Q, p.R, s), InputError);
  s = LinearMpcSettings{};
  s.output_max = 0.01;
  EXPECT_THROW(LinearMpc(p.A, p.B, p.Q, p.R, s), InputError);  // no output row
  EXPECT_THROW(LinearMpc(p.A, p.B, p.Q, p.R, s, Eigen::MatrixXd::Ones(1, 3)), InputError);
  s.soft_quadratic_weight = 0.0;
  EXPECT_THROW(LinearMpc(p.A, p.B, p.Q, p.R, s, p.C), InputError);
  try {
    s.soft_quadratic_weight = 1.0;
    s.output_max = -2.0;
    LinearMpc(p.A, p.B, p.Q, p.R, s, p.C);
    ADD_FAILURE() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("output_max = -2"), std::string::npos) << e.what();
  }
  const magmas::MagmasModel model = magmas::MagmasModel::build(magmas::paper_system());
  magmas::ocp::SampledLawSettings ls;
  ls.rate_limit = -3.0;
  EXPECT_THROW(magmas::ocp::SampledVibrationLaw(model, magmas::control::ControlGains{}, ls), InputError);
  ls.rate_limit = kInf;
  ls.tip_deflection_max = NAN;
  EXPECT_THROW(magmas::ocp::SampledVibrationLaw(model, magmas::control::ControlGains{}, ls), InputError);
  ls.tip_deflection_max = 0.01;
  ls.soft_quadratic_weight = -1.0;
  EXPECT_THROW(magmas::ocp::SampledVibrationLaw(model, magmas::control::ControlGains{}, ls), InputError);
}

}  // namespace
