// The stage-wise OCP QP (magmas/qp/ocp_qp.hpp) and its Riccati-based interior-point
// method (magmas/qp/ocp_qp_riccati.hpp) against independent solvers: Ipopt and the
// Goldfarb-Idnani method on the dense form of fixed-seed random stage-wise QPs (varying
// stage sizes, nx_0 = 0, nu_N = 0, rows, equality rows, active boxes), the closed-form
// LQR solution (DARE terminal cost), the KKT residual (and that it catches a perturbed
// solution); bad sizes, NaN data, a non-convex stage and infeasible bounds.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "allocation_counter.hpp"
#include "magmas/control/riccati.hpp"
#include "magmas/core/error.hpp"
#include "magmas/ocp/qp_ipopt.hpp"
#include "magmas/qp/dense_qp.hpp"
#include "magmas/qp/ocp_qp.hpp"
#include "magmas/qp/ocp_qp_condensing.hpp"
#include "magmas/qp/ocp_qp_riccati.hpp"
#include "support/test_helpers.hpp"

namespace {

using magmas::ocp::OcpQp;
using magmas::ocp::OcpQpIpmOptions;
using magmas::ocp::OcpQpIpmWorkspace;
using magmas::ocp::OcpQpSolution;
using magmas::ocp::OcpQpStage;
using magmas::ocp::QpStatus;

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Shape {
  std::vector<int> nx, nu, ng;  ///< per stage 0..N
  bool equality_row = false;    ///< one row of stage 1 (or the first with ng > 0) an equality
  bool state_boxes = true;
  unsigned seed = 1;
};

using magmas::testing::randn;

/// A convex stage-wise QP, feasible by construction (the bounds placed around a simulated
/// trajectory), with a strong linear term so that bounds bind; some bound sides infinite.
/// Every stage Hessian [Q S^T; S R] is positive definite (so is the dense H).
OcpQp random_ocp_qp(const Shape& sh) {
  std::mt19937 rng(sh.seed);
  std::uniform_real_distribution<double> U01(0.0, 1.0);
  const int N = static_cast<int>(sh.nx.size()) - 1;
  OcpQp qp;
  qp.stages.resize(static_cast<std::size_t>(N) + 1);
  qp.x0 = randn(sh.nx[0], 1, rng);
  Eigen::VectorXd xbar = qp.x0;
  bool equality_done = !sh.equality_row;
  for (int i = 0; i <= N; ++i) {
    OcpQpStage& s = qp.stages[static_cast<std::size_t>(i)];
    const int nx = sh.nx[static_cast<std::size_t>(i)], nu = sh.nu[static_cast<std::size_t>(i)],
              ng = sh.ng[static_cast<std::size_t>(i)];
    const Eigen::MatrixXd M = randn(nx + nu, nx + nu, rng);
    const Eigen::MatrixXd Hs = 0.3 * M * M.transpose() + 0.2 * Eigen::MatrixXd::Identity(nx + nu, nx + nu);
    s.Q = Hs.topLeftCorner(nx, nx);
    s.S = Hs.bottomLeftCorner(nu, nx);
    s.R = Hs.bottomRightCorner(nu, nu);
    s.q = 3.0 * randn(nx, 1, rng);
    s.r = 3.0 * randn(nu, 1, rng);
    const Eigen::VectorXd ubar = 0.5 * randn(nu, 1, rng);
    auto box = [&](const Eigen::VectorXd& c, Eigen::VectorXd& lo, Eigen::VectorXd& hi, bool finite) {
      const auto n = static_cast<int>(c.size());
      lo.resize(n);
      hi.resize(n);
      for (int j = 0; j < n; ++j) {
        lo(j) = c(j) - 0.1 - 0.5 * U01(rng);
        hi(j) = c(j) + 0.1 + 0.5 * U01(rng);
        const double t = U01(rng);
        if (!finite || t < 0.15) lo(j) = -kInf;
        if (!finite || (t >= 0.15 && t < 0.3)) hi(j) = kInf;
      }
    };
    box(ubar, s.lbu, s.ubu, true);
    if (i > 0) box(xbar, s.lbx, s.ubx, sh.state_boxes);
    s.C = randn(ng, nx, rng);
    s.D = randn(ng, nu, rng);
    box(s.C * xbar + s.D * ubar, s.lg, s.ug, true);
    if (!equality_done && ng > 0 && i > 0) {
      s.lg(0) = s.ug(0) = (s.C * xbar + s.D * ubar)(0);
      equality_done = true;
    }
    if (i < N) {
      const int nx1 = sh.nx[static_cast<std::size_t>(i) + 1];
      s.A = 0.6 * randn(nx1, nx, rng) / std::sqrt(std::max(nx, 1));
      s.B = 0.6 * randn(nx1, nu, rng);
      s.b = 0.2 * randn(nx1, 1, rng);
      xbar = s.A * xbar + s.B * ubar + s.b;
    }
  }
  return qp;
}

/// The per-stage solution of a dense solve (z, y_bounds, y_rows of to_dense's form).
OcpQpSolution from_dense_result(const OcpQp& qp, const magmas::ocp::DenseQpResult& r) {
  OcpQpSolution s;
  s.status = r.status;
  magmas::ocp::from_dense(qp, r.z, s.x, s.u);
  const int N = qp.horizon();
  int k = 0, row = 0;
  for (int i = 0; i <= N; ++i) {
    const auto& st = qp.stages[static_cast<std::size_t>(i)];
    if (i == 0) {
      s.y_x.push_back(Eigen::VectorXd::Zero(st.nx()));
    } else {
      s.y_x.push_back(r.y_bounds.segment(k, st.nx()));
      k += st.nx();
    }
    s.y_u.push_back(r.y_bounds.segment(k, st.nu()));
    k += st.nu();
    if (i < N) {
      const int nx1 = qp.stages[static_cast<std::size_t>(i) + 1].nx();
      s.pi.push_back(r.y_rows.segment(row, nx1));
      row += nx1;
    }
    s.y_g.push_back(r.y_rows.segment(row, st.ng()));
    row += st.ng();
  }
  return s;
}

Eigen::VectorXd stack(const std::vector<Eigen::VectorXd>& a, const std::vector<Eigen::VectorXd>& b, bool skip_first_a) {
  Eigen::Index n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) n += (i == 0 && skip_first_a ? 0 : a[i].size()) + b[i].size();
  Eigen::VectorXd w(n);
  Eigen::Index k = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!(i == 0 && skip_first_a)) {
      w.segment(k, a[i].size()) = a[i];
      k += a[i].size();
    }
    w.segment(k, b[i].size()) = b[i];
    k += b[i].size();
  }
  return w;
}

/// w = [u_0; x_1; u_1; ...] of a solution.
Eigen::VectorXd primal(const OcpQpSolution& s) {
  return stack(s.x, s.u, true);
}

/// All multipliers stacked: y_x, y_u per stage, y_g, pi.
Eigen::VectorXd duals(const OcpQpSolution& s) {
  const Eigen::VectorXd a = stack(s.y_x, s.y_u, false);
  Eigen::Index n = a.size();
  for (const auto& g : s.y_g) n += g.size();
  for (const auto& p : s.pi) n += p.size();
  Eigen::VectorXd d(n);
  d.head(a.size()) = a;
  Eigen::Index k = a.size();
  for (const auto& g : s.y_g) {
    d.segment(k, g.size()) = g;
    k += g.size();
  }
  for (const auto& p : s.pi) {
    d.segment(k, p.size()) = p;
    k += p.size();
  }
  return d;
}

/// One bound side's activity: +1 active (|y| > 1e-7 and within 1e-8 of the bound), -1
/// inactive; `strict` when clearly one or the other (|y| > 1e-3 at the bound, or |y| < 1e-9
/// and 1e-4 away), the ones whose activity is compared.
struct Activity {
  std::string name;
  bool active = false, strict = false;
};

std::vector<Activity> activities(const OcpQp& qp, const OcpQpSolution& s) {
  std::vector<Activity> out;
  auto add = [&](const std::string& name, double v, double y, double lo, double hi) {
    for (int side = 0; side < 2; ++side) {
      const double b = side == 0 ? lo : hi;
      if (!std::isfinite(b)) continue;
      const double ys = side == 0 ? std::max(y, 0.0) : std::max(-y, 0.0);
      const double dist = std::abs(v - b);
      Activity a{name + (side == 0 ? " lower" : " upper"), ys > 1e-7 && dist < 1e-8, false};
      a.strict = (ys > 1e-3 && dist < 1e-8) || (ys < 1e-9 && dist > 1e-4);
      out.push_back(a);
    }
  };
  for (int i = 0; i <= qp.horizon(); ++i) {
    const auto si = static_cast<std::size_t>(i);
    const auto& st = qp.stages[si];
    const std::string at = "stage " + std::to_string(i) + " ";
    for (int j = 0; j < st.nu(); ++j) add(at + "u" + std::to_string(j), s.u[si](j), s.y_u[si](j), st.lbu(j), st.ubu(j));
    if (i > 0)
      for (int j = 0; j < st.nx(); ++j)
        add(at + "x" + std::to_string(j), s.x[si](j), s.y_x[si](j), st.lbx(j), st.ubx(j));
    const Eigen::VectorXd gv = st.C * s.x[si] + st.D * s.u[si];
    for (int j = 0; j < st.ng(); ++j) add(at + "g" + std::to_string(j), gv(j), s.y_g[si](j), st.lg(j), st.ug(j));
  }
  return out;
}

bool all_finite(const OcpQpSolution& s) {
  for (const auto* v : {&s.x, &s.u, &s.pi, &s.y_x, &s.y_u, &s.y_g})
    for (const auto& e : *v)
      if (!e.allFinite()) return false;
  return std::isfinite(s.objective);
}

/// The comparison of one shape: IPM against Ipopt (and Goldfarb-Idnani) on to_dense.
void compare_with_dense(const Shape& sh) {
  SCOPED_TRACE("seed " + std::to_string(sh.seed) + ", N = " + std::to_string(sh.nx.size() - 1));
  const OcpQp qp = random_ocp_qp(sh);
  ASSERT_FALSE(qp.validate()) << *qp.validate();
  OcpQpIpmOptions o;
  o.tolerance = 1e-9;
  o.complementarity_tolerance = 1e-13;
  o.max_iterations = 100;
  const OcpQpSolution ipm = magmas::ocp::solve_ocp_qp_riccati(qp, o);
  ASSERT_EQ(ipm.status, QpStatus::kSolved) << ipm.message;
  ASSERT_TRUE(all_finite(ipm));

  const auto d = magmas::ocp::to_dense(qp);
  const auto ref_r = magmas::ocp::solve_dense_qp_ipopt(d.H, d.g, d.lo, d.hi, d.A, d.bl, d.bu,
                                                       Eigen::VectorXd::Zero(d.g.size()), 1e-10);
  ASSERT_EQ(ref_r.status, QpStatus::kSolved) << ref_r.message;
  const OcpQpSolution ref = from_dense_result(qp, ref_r);

  const Eigen::VectorXd w = primal(ipm), wr = primal(ref);
  ASSERT_EQ(w.size(), d.g.size());
  EXPECT_LE((w - wr).lpNorm<Eigen::Infinity>(), 1e-6 * (1.0 + wr.lpNorm<Eigen::Infinity>()));
  const Eigen::VectorXd y = duals(ipm), yr = duals(ref);
  EXPECT_LE((y - yr).lpNorm<Eigen::Infinity>(), 1e-5 * (1.0 + yr.lpNorm<Eigen::Infinity>()));
  EXPECT_NEAR(ipm.objective, 0.5 * wr.dot(d.H * wr) + d.g.dot(wr) + d.constant, 1e-6 * (1.0 + std::abs(ipm.objective)));

  // Active sets: the strictly complementary constraints of the reference.
  const auto a = activities(qp, ipm), ar = activities(qp, ref);
  ASSERT_EQ(a.size(), ar.size());
  int n_active = 0, n_compared = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (!ar[k].strict) continue;
    ++n_compared;
    n_active += ar[k].active ? 1 : 0;
    EXPECT_EQ(a[k].active, ar[k].active) << ar[k].name;
  }
  EXPECT_GT(n_active, 0) << "no active constraint: the QP does not test the bounds";
  EXPECT_GT(n_compared, static_cast<int>(a.size()) / 2);

  // KKT residual: small at both solutions (the reference checks the residual's signs), large when perturbed.
  EXPECT_LT(magmas::ocp::ocp_qp_kkt_residual(qp, ipm), 1e-7);
  EXPECT_LT(magmas::ocp::ocp_qp_kkt_residual(qp, ref), 1e-7);
  const double scale = magmas::ocp::ocp_qp_data_scale(qp);
  OcpQpSolution bad = ipm;
  bad.x[1](0) += 0.1 * scale;
  EXPECT_GT(magmas::ocp::ocp_qp_kkt_residual(qp, bad), 1e-3);
  bad = ipm;
  bad.pi[0](0) += 0.1 * scale;
  EXPECT_GT(magmas::ocp::ocp_qp_kkt_residual(qp, bad), 1e-3);
  bad = ipm;
  bad.y_u[0](0) = bad.y_u[0](0) > 0 ? -0.1 * scale : 0.1 * scale;
  EXPECT_GT(magmas::ocp::ocp_qp_kkt_residual(qp, bad), 1e-3);

  // The default options (tolerance 1e-8 for the complementarity too): an active side with
  // multiplier lambda is then s ~ 1e-8 / lambda from its bound, so the solution agrees to
  // about 1e-6 only (measured up to 2.6e-6 relative); the KKT residual is small.
  const OcpQpSolution fast = magmas::ocp::solve_ocp_qp_riccati(qp);
  ASSERT_EQ(fast.status, QpStatus::kSolved) << fast.message;
  EXPECT_LE((primal(fast) - wr).lpNorm<Eigen::Infinity>(), 1e-5 * (1.0 + wr.lpNorm<Eigen::Infinity>()));
  EXPECT_LT(magmas::ocp::ocp_qp_kkt_residual(qp, fast), 1e-7);

  // Condensing with Riccati feedback (ocp_qp_condensing.hpp), cold, then warm-started
  // with its own active set: the same solution, multipliers and active set, and the
  // right working set needs no active-set change.
  magmas::ocp::CondensedOcpQp condensed;
  const OcpQpSolution cs = condensed.solve(qp);
  ASSERT_EQ(cs.status, QpStatus::kSolved) << cs.message;
  EXPECT_LE((primal(cs) - wr).lpNorm<Eigen::Infinity>(), 1e-6 * (1.0 + wr.lpNorm<Eigen::Infinity>()));
  EXPECT_LE((duals(cs) - yr).lpNorm<Eigen::Infinity>(), 1e-5 * (1.0 + yr.lpNorm<Eigen::Infinity>()));
  EXPECT_LT(magmas::ocp::ocp_qp_kkt_residual(qp, cs), 1e-7);
  const auto ac = activities(qp, cs);
  for (std::size_t k = 0; k < ac.size(); ++k)
    if (ar[k].strict) {
      EXPECT_EQ(ac[k].active, ar[k].active) << "condensed: " << ar[k].name;
    }
  const std::vector<magmas::ocp::QpConstraint> guess = condensed.dense_result().active;
  const OcpQpSolution warm = condensed.solve(qp, &guess);
  ASSERT_EQ(warm.status, QpStatus::kSolved) << warm.message;
  EXPECT_EQ(warm.iterations, 0);
  EXPECT_LE((primal(warm) - primal(cs)).lpNorm<Eigen::Infinity>(), 1e-9 * (1.0 + wr.lpNorm<Eigen::Infinity>()));

  // Goldfarb-Idnani on the (positive definite) dense H.
  const auto gi = magmas::ocp::solve_dense_qp(d.H, d.g, d.lo, d.hi, d.A, d.bl, d.bu);
  ASSERT_EQ(gi.status, QpStatus::kSolved) << gi.message;
  EXPECT_LE((w - gi.z).lpNorm<Eigen::Infinity>(), 1e-6 * (1.0 + gi.z.lpNorm<Eigen::Infinity>()));
}

std::vector<int> constant(int n, int v) { return std::vector<int>(static_cast<std::size_t>(n), v); }

TEST(OcpQpRiccati, MatchesIpoptBoxesOnly) {
  for (unsigned seed = 1; seed <= 8; ++seed) compare_with_dense({constant(6, 3), constant(6, 2), constant(6, 0), false, true, seed});
}

TEST(OcpQpRiccati, MatchesIpoptWithRows) {
  for (unsigned seed = 11; seed <= 18; ++seed)
    compare_with_dense({constant(9, 4), constant(9, 2), constant(9, 2), false, true, seed});
}

TEST(OcpQpRiccati, MatchesIpoptVaryingSizesNoInitialStateNoFinalInput) {
  for (unsigned seed = 21; seed <= 28; ++seed)
    compare_with_dense({{0, 3, 4, 2, 5, 3, 4}, {2, 3, 1, 2, 3, 2, 0}, {1, 0, 2, 1, 0, 1, 1}, false, true, seed});
}

TEST(OcpQpRiccati, MatchesIpoptWithEqualityRow) {
  for (unsigned seed = 31; seed <= 38; ++seed)
    compare_with_dense({{3, 3, 4, 4, 3, 3}, {2, 2, 2, 1, 2, 0}, {1, 2, 1, 1, 2, 1}, true, true, seed});
}

TEST(OcpQpRiccati, MatchesIpoptLongerHorizonInputBoxesOnly) {
  for (unsigned seed = 41; seed <= 44; ++seed)
    compare_with_dense({constant(21, 6), constant(21, 3), constant(21, 1), false, false, seed});
}

TEST(OcpQpRiccati, MatchesIpoptOnTheMpcShape) {
  // The nonlinear MPC's QP sizes (bench_ocp_qp): N = 20, nx = 15, nu = 5, one row per stage.
  compare_with_dense({constant(21, 15), constant(21, 5), constant(21, 1), false, false, 91});
}

TEST(OcpQpRiccati, WorkspaceReuseGivesTheSameSolution) {
  const OcpQp a = random_ocp_qp({constant(8, 4), constant(8, 2), constant(8, 1), false, true, 51});
  OcpQp b = a;
  for (auto& s : b.stages) s.q *= -0.5;  // same sizes and finite bounds, other solution
  OcpQpIpmWorkspace ws(a);
  OcpQpSolution sa, sb;
  magmas::ocp::solve_ocp_qp_riccati(a, {}, ws, sa);
  magmas::ocp::solve_ocp_qp_riccati(b, {}, ws, sb);
  ASSERT_TRUE(sa.ok()) << sa.message;
  ASSERT_TRUE(sb.ok()) << sb.message;
  const OcpQpSolution fresh = magmas::ocp::solve_ocp_qp_riccati(b);
  EXPECT_EQ((primal(sb) - primal(fresh)).lpNorm<Eigen::Infinity>(), 0.0);
  EXPECT_EQ(sb.iterations, fresh.iterations);
  EXPECT_GT((primal(sa) - primal(sb)).lpNorm<Eigen::Infinity>(), 1e-3);
}

TEST(OcpQpRiccati, ReusedWorkspaceAndSolutionDoNotAllocate) {
  const OcpQp a = random_ocp_qp({{0, 3, 4, 2, 5, 3, 4}, {2, 3, 1, 2, 3, 2, 0}, {1, 0, 2, 1, 0, 1, 1}, true, true, 52});
  OcpQp b = a;
  for (auto& s : b.stages) s.r *= 0.7;
  OcpQpIpmWorkspace ws(a);
  OcpQpSolution sol;
  magmas::ocp::solve_ocp_qp_riccati(a, {}, ws, sol);
  ASSERT_TRUE(sol.ok()) << sol.message;
  const long before = magmas::test::allocation_count();
  magmas::ocp::solve_ocp_qp_riccati(b, {}, ws, sol);
  const long allocations = magmas::test::allocation_count() - before;
  ASSERT_TRUE(sol.ok()) << sol.message;
  EXPECT_EQ(allocations, 0);
}

TEST(OcpQpRiccati, UnconstrainedLqrWithDareTerminalCostIsTheLqrFeedback) {
  std::mt19937 rng(61);
  const int nx = 4, nu = 2, N = 40;
  const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(nx, nx) + 0.3 * randn(nx, nx, rng);
  const Eigen::MatrixXd B = randn(nx, nu, rng);
  const Eigen::MatrixXd M = randn(nx, nx, rng);
  const Eigen::MatrixXd Q = M * M.transpose() + 0.1 * Eigen::MatrixXd::Identity(nx, nx);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(nu, nu) * 0.5;
  const auto lqr = magmas::control::dlqr(A, B, Q, R);
  ASSERT_EQ(lqr.status, magmas::control::RiccatiStatus::kSuccess) << lqr.message;
  OcpQp qp;
  qp.x0 = randn(nx, 1, rng);
  for (int i = 0; i <= N; ++i) {
    OcpQpStage s;
    const int m = i < N ? nu : 0;
    s.Q = i < N ? Q : lqr.P;
    s.R = R.topLeftCorner(m, m);
    s.S = Eigen::MatrixXd::Zero(m, nx);
    s.q = Eigen::VectorXd::Zero(nx);
    s.r = Eigen::VectorXd::Zero(m);
    s.lbx = Eigen::VectorXd::Constant(nx, -kInf);
    s.ubx = Eigen::VectorXd::Constant(nx, kInf);
    s.lbu = Eigen::VectorXd::Constant(m, -kInf);
    s.ubu = Eigen::VectorXd::Constant(m, kInf);
    s.C.resize(0, nx);
    s.D.resize(0, m);
    if (i < N) {
      s.A = A;
      s.B = B;
      s.b = Eigen::VectorXd::Zero(nx);
    }
    qp.stages.push_back(s);
  }
  const OcpQpSolution sol = magmas::ocp::solve_ocp_qp_riccati(qp);
  ASSERT_TRUE(sol.ok()) << sol.message;
  EXPECT_EQ(sol.iterations, 1);  // no inequalities: one Newton step solves the LQ problem
  const double sx = 1.0 + qp.x0.lpNorm<Eigen::Infinity>();
  for (int i = 0; i < N; i += 13) {
    const Eigen::VectorXd u = -lqr.K * sol.x[static_cast<std::size_t>(i)];
    EXPECT_LE((sol.u[static_cast<std::size_t>(i)] - u).lpNorm<Eigen::Infinity>(), 1e-8 * sx) << "stage " << i;
  }
  // The cost is the DARE value 1/2 x0^T P x0; the costate of x_1 is P x_1.
  EXPECT_NEAR(sol.objective, 0.5 * qp.x0.dot(lqr.P * qp.x0), 1e-8 * (1.0 + sol.objective));
  EXPECT_LE((sol.pi[0] - lqr.P * sol.x[1]).lpNorm<Eigen::Infinity>(), 1e-7 * sx);
  EXPECT_LT(magmas::ocp::ocp_qp_kkt_residual(qp, sol), 1e-10);
}

TEST(OcpQpValidate, NamesTheStageAndTheMatrix) {
  const OcpQp good = random_ocp_qp({constant(5, 3), constant(5, 2), constant(5, 1), false, true, 71});
  EXPECT_FALSE(good.validate());
  EXPECT_EQ(good.total_inputs(), 10);
  EXPECT_EQ(good.total_states(), 12);
  auto expect_message = [&](OcpQp qp, const std::vector<std::string>& words) {
    const auto e = qp.validate();
    ASSERT_TRUE(e);
    for (const auto& w : words) EXPECT_NE(e->find(w), std::string::npos) << *e << " lacks '" << w << "'";
    EXPECT_THROW(magmas::ocp::solve_ocp_qp_riccati(qp), magmas::InputError);
  };
  OcpQp q = good;
  q.stages[2].B.resize(3, 3);
  expect_message(q, {"stage 2", "B", "3x3", "3x2"});
  q = good;
  q.stages[1].S.resize(2, 2);
  expect_message(q, {"stage 1", "S", "2x2"});
  q = good;
  q.stages[3].lg.resize(2);
  expect_message(q, {"stage 3", "C"});
  q = good;
  q.stages[4].A = Eigen::MatrixXd::Identity(3, 3);
  expect_message(q, {"stage 4", "last"});
  q = good;
  q.x0.resize(2);
  expect_message(q, {"x0"});
  q = good;
  q.stages[2].Q(0, 1) = std::nan("");
  expect_message(q, {"stage 2", "Q"});
  q = good;
  q.stages[3].ubu(0) = std::nan("");
  expect_message(q, {"stage 3", "ubu"});
  q = good;
  q.stages[1].q(0) = kInf;
  expect_message(q, {"stage 1", "q"});
}

TEST(OcpQpRiccati, NonFiniteOrNonConvexOrInfeasibleIsNeverSolved) {
  const OcpQp good = random_ocp_qp({constant(5, 3), constant(5, 2), constant(5, 1), false, true, 81});
  // Overflowing data (finite, so it validates): a failure or a finite solution.
  OcpQp q = good;
  q.stages[2].Q *= 1e300;
  q.stages[1].r *= 1e300;
  OcpQpSolution s = magmas::ocp::solve_ocp_qp_riccati(q);
  if (s.ok()) EXPECT_TRUE(all_finite(s));
  else EXPECT_FALSE(s.message.empty());
  // A negative definite R with no input bounds: Cholesky fails.
  q = good;
  q.stages[2].R = -1e3 * Eigen::MatrixXd::Identity(2, 2);
  q.stages[2].S.setZero();
  q.stages[2].D.setZero();
  q.stages[2].lbu.setConstant(-kInf);
  q.stages[2].ubu.setConstant(kInf);
  s = magmas::ocp::solve_ocp_qp_riccati(q);
  EXPECT_EQ(s.status, QpStatus::kNotConvex);
  EXPECT_NE(s.message.find("stage 2"), std::string::npos) << s.message;
  // Crossed bounds.
  q = good;
  q.stages[1].lbu(0) = 1.0;
  q.stages[1].ubu(0) = 0.0;
  s = magmas::ocp::solve_ocp_qp_riccati(q);
  EXPECT_EQ(s.status, QpStatus::kInfeasible);
  EXPECT_NE(s.message.find("stage 1"), std::string::npos) << s.message;
  // Consistent boxes that the dynamics cannot meet: x_1 = A x0 + B u_0 + b with u_0 in
  // [0, 0] and x_1 bounded away from that point.
  q = good;
  q.stages[0].lbu.setZero();
  q.stages[0].ubu.setZero();
  const Eigen::VectorXd x1 = q.stages[0].A * q.x0 + q.stages[0].b;
  q.stages[1].lbx = x1.array() + 1.0;
  q.stages[1].ubx = x1.array() + 2.0;
  s = magmas::ocp::solve_ocp_qp_riccati(q);
  EXPECT_EQ(s.status, QpStatus::kInfeasible) << s.message;
  EXPECT_NE(s.message.find("diverge"), std::string::npos) << s.message;
  EXPECT_LE(s.iterations, OcpQpIpmOptions{}.max_iterations);
  // Options.
  OcpQpIpmOptions o;
  o.tolerance = std::nan("");
  EXPECT_TRUE(o.validate());
  EXPECT_THROW(magmas::ocp::solve_ocp_qp_riccati(good, o), magmas::InputError);
  o = {};
  o.max_iterations = 0;
  EXPECT_TRUE(o.validate());
  // Too few iterations: kMaxIterations with the residual in the message.
  o.max_iterations = 2;
  s = magmas::ocp::solve_ocp_qp_riccati(good, o);
  EXPECT_EQ(s.status, QpStatus::kMaxIterations);
  EXPECT_NE(s.message.find("stationarity"), std::string::npos) << s.message;
}

}  // namespace
