// One linear-MPC step (N = 50, m = 2, k = 1) on the paper's vibration dynamics
// (16) at 100 Hz: target <= 1 ms median, stretch 100 us. Release:
//   ./bench_mpc --benchmark_min_time=0.2
#include <benchmark/benchmark.h>

#include <limits>
#include <string>
#include <vector>

#include "magmas/control/controllability.hpp"
#include "magmas/control/linear_system.hpp"
#include "magmas/model/system_config.hpp"
#include "magmas/model/magmas_model.hpp"
#include "magmas/qp/dense_qp.hpp"
#include "magmas/qp/linear_mpc.hpp"
#include "magmas/ocp/qp_ipopt.hpp"
#include "mpc_test_support.hpp"

namespace {

void BM_LinearMpcStep(benchmark::State& state) {
  const magmas::test::VibrationPlant p(0.01);
  magmas::ocp::LinearMpc mpc(p.A, p.B, p.Q, p.R, {static_cast<int>(state.range(0)), 400});
  const double bound = static_cast<double>(state.range(1));
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(1, -bound), hi = Eigen::VectorXd::Constant(1, bound);
  Eigen::VectorXd x(4);
  x << 0.6, -0.4, 0.05, 0.01;
  const Eigen::VectorXd x0 = x;
  long it = 0, steps = 0;
  for (auto _ : state) {
    const auto s = mpc.step(x, lo, hi);
    x = p.A * x + p.B * s.u0;
    it += s.iterations;
    if (++steps % 300 == 0) x = x0;  // keep the bounds binding part of the time
    benchmark::DoNotOptimize(x.data());
  }
  state.counters["qp_iterations_per_step"] = static_cast<double>(it) / static_cast<double>(steps);
}
BENCHMARK(BM_LinearMpcStep)->Args({50, 1})->Args({50, 1000})->Args({100, 1})->Unit(benchmark::kMicrosecond);

// The same condensed QP (N = 50, bound 1 N: binding) solved by Ipopt, the
// reference solver (constant Jacobian/Hessian, MUMPS): the measurement behind
// our own active-set solver. Ipopt cannot warm-start an interior point
// usefully, so each solve starts from U = 0, as the cold active-set solve does.
void BM_BoxQpIpoptVsActiveSet(benchmark::State& state) {
  const magmas::test::VibrationPlant p(0.01);
  const int N = 50;
  magmas::ocp::LinearMpc free_mpc(p.A, p.B, p.Q, p.R, {N, 400});
  Eigen::VectorXd x0(4);
  x0 << 0.6, -0.4, 0.05, 0.01;
  const Eigen::VectorXd inf = Eigen::VectorXd::Constant(1, std::numeric_limits<double>::infinity());
  free_mpc.step(x0, -inf, inf);
  const Eigen::MatrixXd H = free_mpc.hessian();
  const Eigen::VectorXd g = -(H * free_mpc.plan());
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(N, -1.0), hi = Eigen::VectorXd::Constant(N, 1.0);
  const Eigen::VectorXd z0 = Eigen::VectorXd::Zero(N);
  const bool ipopt = state.range(0) == 1;
  long it = 0, n = 0;
  for (auto _ : state) {
    const auto r = ipopt ? magmas::ocp::solve_box_qp_ipopt(H, g, lo, hi, z0) : magmas::ocp::solve_box_qp(H, g, lo, hi, z0);
    it += r.iterations;
    ++n;
    benchmark::DoNotOptimize(r.z.data());
  }
  state.counters["iterations"] = static_cast<double>(it) / static_cast<double>(n);
  state.SetLabel(ipopt ? "Ipopt (MUMPS, constant derivatives)" : "solve_box_qp (active set, cold)");
}
BENCHMARK(BM_BoxQpIpoptVsActiveSet)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace

namespace {

/// The MPC with thrust rate limits (20 N/s: 0.2 N per 10 ms step) and the soft
/// tip-deflection bound (|w(L)| <= 30 mm: it binds after the kick, and the
/// slacks are used where -+1 N cannot meet it): the general QP, n = 100
/// (50 slacks + 50 moves), 149 rows.
magmas::ocp::LinearMpcSettings general_settings(bool soft = true) {
  magmas::ocp::LinearMpcSettings s;
  s.horizon = 50;
  s.rate_limit = 20.0;
  s.dt = 0.01;
  if (soft) s.output_max = 0.03;
  return s;
}

/// One step in closed loop on the linear plant (as BM_LinearMpcStep), warm
/// (range 0 = 1: the shifted active set) or cold (0: only s >= 0); range 1 = 1:
/// rate limit + soft bound (n = 100, 149 rows), 0: rate limit only (n = 50, 49 rows).
void BM_LinearMpcGeneralStep(benchmark::State& state) {
  const magmas::test::VibrationPlant p(0.01);
  const bool soft = state.range(1) == 1;
  magmas::ocp::LinearMpc mpc(p.A, p.B, p.Q, p.R, general_settings(soft), p.C);
  const bool warm = state.range(0) == 1;
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(1, -1.0), hi = Eigen::VectorXd::Constant(1, 1.0);
  Eigen::VectorXd x(4);
  x << 0.6, -0.4, 0.05, 0.01;
  const Eigen::VectorXd x0 = x;
  long it = 0, steps = 0, failures = 0;
  for (auto _ : state) {
    if (!warm) mpc.reset_warm_start();
    const auto s = mpc.step(x, lo, hi);
    x = p.A * x + p.B * s.u0;
    it += s.iterations;
    failures += s.ok() ? 0 : 1;
    if (++steps % 300 == 0) {
      x = x0;
      mpc.set_previous_move(Eigen::VectorXd::Zero(1));
    }
    benchmark::DoNotOptimize(x.data());
  }
  state.counters["qp_iterations_per_step"] = static_cast<double>(it) / static_cast<double>(steps);
  state.counters["failures"] = static_cast<double>(failures);
  state.SetLabel(std::string(soft ? "rate limit + soft tip bound" : "rate limit only") + (warm ? ", warm" : ", cold"));
}
BENCHMARK(BM_LinearMpcGeneralStep)->Args({1, 1})->Args({0, 1})->Args({1, 0})->Args({0, 0})->Unit(benchmark::kMicrosecond);

/// The general QP of the first (hardest) step after the kick, by Ipopt and by
/// solve_dense_qp cold (H factored once, as in the MPC).
void BM_GeneralQpIpoptVsDualActiveSet(benchmark::State& state) {
  const magmas::test::VibrationPlant p(0.01);
  magmas::ocp::LinearMpc mpc(p.A, p.B, p.Q, p.R, general_settings(), p.C);
  Eigen::VectorXd x0(4);
  x0 << 0.6, -0.4, 0.05, 0.01;
  mpc.step(x0, Eigen::VectorXd::Constant(1, -1.0), Eigen::VectorXd::Constant(1, 1.0));
  const Eigen::MatrixXd& H = mpc.general_hessian().matrix();
  const Eigen::VectorXd z0 = Eigen::VectorXd::Zero(H.rows());
  const bool ipopt = state.range(0) == 1;
  magmas::ocp::DenseQpWorkspace ws;
  magmas::ocp::DenseQpResult r;
  const std::vector<magmas::ocp::QpConstraint> slacks = [&] {
    std::vector<magmas::ocp::QpConstraint> v;
    for (int i = 0; i < 50; ++i) v.push_back({i, false});
    return v;
  }();
  magmas::ocp::DenseQpOptions o;
  o.warm_start = &slacks;
  long it = 0, n = 0;
  for (auto _ : state) {
    if (ipopt) {
      r = magmas::ocp::solve_dense_qp_ipopt(H, mpc.general_gradient(), mpc.general_lower(), mpc.general_upper(),
                                            mpc.general_rows(), mpc.general_row_lower(), mpc.general_row_upper(), z0);
    } else {
      magmas::ocp::solve_dense_qp(mpc.general_hessian(), mpc.general_gradient(), mpc.general_lower(),
                                  mpc.general_upper(), mpc.general_rows(), mpc.general_row_lower(),
                                  mpc.general_row_upper(), o, ws, r);
    }
    it += r.iterations;
    ++n;
    benchmark::DoNotOptimize(r.z.data());
  }
  state.counters["iterations"] = static_cast<double>(it) / static_cast<double>(n);
  state.SetLabel(ipopt ? "Ipopt (MUMPS, constant derivatives)" : "solve_dense_qp (dual active set, cold)");
}
BENCHMARK(BM_GeneralQpIpoptVsDualActiveSet)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace
