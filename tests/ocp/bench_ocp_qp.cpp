// The stage-wise OCP QP shaped like the nonlinear MPC's (N = 20 stages; nx = 15: a state of
// 10 and the previous input of 5; nu = 5; one general row per stage; box bounds on u of
// which about 20 % bind): the Riccati interior-point method (workspace reused) against
// Ipopt and Goldfarb-Idnani on the same QP's dense form. Release:
//   ./bench_ocp_qp --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

#include <cmath>
#include <limits>
#include <random>

#include "magmas/ocp/qp_ipopt.hpp"
#include "magmas/qp/dense_qp.hpp"
#include "magmas/qp/ocp_qp.hpp"
#include "magmas/qp/ocp_qp_riccati.hpp"
#include "support/test_helpers.hpp"

namespace {

using magmas::ocp::OcpQp;
using magmas::ocp::OcpQpStage;

constexpr double kInf = std::numeric_limits<double>::infinity();

using magmas::testing::randn;

/// The QP without bounds on u first; then about 20 % of the u entries get a bound that cuts
/// into that solution (they bind), the others a bound 1 beyond it. The row C x + D u <= ug
/// sits 0.5 beyond the unconstrained value.
OcpQp mpc_shaped_qp(unsigned seed) {
  const int N = 20, nq = 10, nu = 5, nx = nq + nu;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U01(0.0, 1.0);
  OcpQp qp;
  qp.x0 = randn(nx, 1, rng);
  // x = (q, u_prev): q+ = Aq q + Bq u, u_prev+ = u.
  const Eigen::MatrixXd Aq = Eigen::MatrixXd::Identity(nq, nq) + 0.05 * randn(nq, nq, rng);
  const Eigen::MatrixXd Bq = 0.1 * randn(nq, nu, rng);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(nx, nx), B = Eigen::MatrixXd::Zero(nx, nu);
  A.topLeftCorner(nq, nq) = Aq;
  B.topRows(nq) = Bq;
  B.bottomRows(nu).setIdentity();
  for (int i = 0; i <= N; ++i) {
    OcpQpStage s;
    const Eigen::MatrixXd M = randn(nq, nq, rng);
    s.Q = Eigen::MatrixXd::Zero(nx, nx);
    s.Q.topLeftCorner(nq, nq) = 0.1 * M * M.transpose() + Eigen::MatrixXd::Identity(nq, nq);
    s.Q.bottomRightCorner(nu, nu) = 0.1 * Eigen::MatrixXd::Identity(nu, nu);  // rate penalty (u - u_prev)
    const int m = nu;
    s.R = 0.2 * Eigen::MatrixXd::Identity(m, m);
    s.S = Eigen::MatrixXd::Zero(m, nx);
    s.S.rightCols(nu) = -0.1 * Eigen::MatrixXd::Identity(nu, nu);
    s.q = randn(nx, 1, rng);
    s.r = randn(m, 1, rng);
    s.lbx = Eigen::VectorXd::Constant(nx, -kInf);
    s.ubx = Eigen::VectorXd::Constant(nx, kInf);
    s.lbu = Eigen::VectorXd::Constant(m, -kInf);
    s.ubu = Eigen::VectorXd::Constant(m, kInf);
    s.C = randn(1, nx, rng);
    s.D = randn(1, m, rng);
    s.lg = Eigen::VectorXd::Constant(1, -kInf);
    s.ug = Eigen::VectorXd::Constant(1, kInf);
    if (i < N) {
      s.A = A;
      s.B = B;
      s.b = 0.1 * randn(nx, 1, rng);
    }
    qp.stages.push_back(s);
  }
  const auto free = magmas::ocp::solve_ocp_qp_riccati(qp);
  for (int i = 0; i <= N; ++i) {
    auto& s = qp.stages[static_cast<std::size_t>(i)];
    const Eigen::VectorXd& u = free.u[static_cast<std::size_t>(i)];
    for (int j = 0; j < nu; ++j) {
      const double cut = U01(rng) < 0.2 ? -0.3 * (1.0 + std::abs(u(j))) : 1.0;
      s.lbu(j) = -std::abs(u(j)) - 1.0;
      s.ubu(j) = std::abs(u(j)) + 1.0;
      if (u(j) >= 0.0) s.ubu(j) = u(j) + cut;
      else s.lbu(j) = u(j) - cut;
    }
    s.ug(0) = (s.C * free.x[static_cast<std::size_t>(i)] + s.D * u)(0) + 0.5;
  }
  return qp;
}

double active_fraction(const OcpQp& qp, const magmas::ocp::OcpQpSolution& s) {
  int act = 0, n = 0;
  for (std::size_t i = 0; i < qp.stages.size(); ++i)
    for (int j = 0; j < qp.stages[i].nu(); ++j, ++n)
      if (std::abs(s.y_u[i](j)) > 1e-7) ++act;
  return static_cast<double>(act) / static_cast<double>(n);
}

void BM_OcpQpRiccatiIpm(benchmark::State& state) {
  const OcpQp qp = mpc_shaped_qp(1);
  magmas::ocp::OcpQpIpmWorkspace ws(qp);
  magmas::ocp::OcpQpSolution sol;
  magmas::ocp::OcpQpIpmOptions o;
  // The two solvers solve the same QP (objectives to 1e-6).
  const auto d = magmas::ocp::to_dense(qp);
  const auto ref = magmas::ocp::solve_dense_qp_ipopt(d.H, d.g, d.lo, d.hi, d.A, d.bl, d.bu,
                                                     Eigen::VectorXd::Zero(d.g.size()), 1e-10);
  magmas::ocp::solve_ocp_qp_riccati(qp, o, ws, sol);
  const double ref_objective = ref.objective + d.constant;
  if (!ref.ok() || !sol.ok() || std::abs(sol.objective - ref_objective) > 1e-6 * (1.0 + std::abs(ref_objective)))
    state.SkipWithError("the Riccati IPM and Ipopt disagree on the benchmark QP");
  long it = 0, n = 0;
  for (auto _ : state) {
    magmas::ocp::solve_ocp_qp_riccati(qp, o, ws, sol);
    if (!sol.ok()) state.SkipWithError(sol.message.c_str());
    it += sol.iterations;
    ++n;
    benchmark::DoNotOptimize(sol.u[0].data());
  }
  state.counters["iterations"] = static_cast<double>(it) / static_cast<double>(n);
  state.counters["active_u_fraction"] = active_fraction(qp, sol);
}
BENCHMARK(BM_OcpQpRiccatiIpm)->Unit(benchmark::kMicrosecond);

void BM_OcpQpIpoptDense(benchmark::State& state) {
  const OcpQp qp = mpc_shaped_qp(1);
  const auto d = magmas::ocp::to_dense(qp);
  const Eigen::VectorXd z0 = Eigen::VectorXd::Zero(d.g.size());
  long it = 0, n = 0;
  for (auto _ : state) {
    const auto r = magmas::ocp::solve_dense_qp_ipopt(d.H, d.g, d.lo, d.hi, d.A, d.bl, d.bu, z0, 1e-8);
    if (!r.ok()) state.SkipWithError(r.message.c_str());
    it += r.iterations;
    ++n;
    benchmark::DoNotOptimize(r.z.data());
  }
  state.counters["iterations"] = static_cast<double>(it) / static_cast<double>(n);
}
BENCHMARK(BM_OcpQpIpoptDense)->Unit(benchmark::kMicrosecond);

// Goldfarb-Idnani on the dense form (states kept as variables, dynamics as equality rows: not
// the condensed QP this method is meant for), factor of H included: for scale only.
void BM_OcpQpGoldfarbIdnaniDense(benchmark::State& state) {
  const OcpQp qp = mpc_shaped_qp(1);
  const auto d = magmas::ocp::to_dense(qp);
  long it = 0, n = 0;
  for (auto _ : state) {
    const auto r = magmas::ocp::solve_dense_qp(d.H, d.g, d.lo, d.hi, d.A, d.bl, d.bu);
    if (!r.ok()) state.SkipWithError(r.message.c_str());
    it += r.iterations;
    ++n;
    benchmark::DoNotOptimize(r.z.data());
  }
  state.counters["iterations"] = static_cast<double>(it) / static_cast<double>(n);
}
BENCHMARK(BM_OcpQpGoldfarbIdnaniDense)->Unit(benchmark::kMicrosecond);

}  // namespace
