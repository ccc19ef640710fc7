// One linear-MPC step (N = 50, m = 2, k = 1) on the paper's vibration dynamics
// (16) at 100 Hz: target <= 1 ms median, stretch 100 us. Release:
//   ./bench_mpc --benchmark_min_time=0.2
#include <benchmark/benchmark.h>

#include <limits>

#include "magmas/control/controllability.hpp"
#include "magmas/control/linear_system.hpp"
#include "magmas/core/system_config.hpp"
#include "magmas/model/magmas_model.hpp"
#include "magmas/ocp/linear_mpc.hpp"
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
