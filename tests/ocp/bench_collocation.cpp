// Benchmark of the MAGMaS planner (Release): the shipped task
// experiments/tasks/rest_to_rest.yaml at N = 25, 50, 100, 200 intervals with
//   exact   : exact AD Jacobian and exact AD Hessian of the Lagrangian (default),
//   lbfgs   : exact AD Jacobian, Ipopt's limited-memory Hessian,
//   fd      : central finite differences of the point function for both
//             (NumDiffPointFunction), the baseline.
// Counters: iterations, time per iteration (ms), success (1/0).
// Run: build-*/tests/ocp/bench_collocation --benchmark_min_time=0.05
#include <benchmark/benchmark.h>

#include <string>

#include "magmas/config/yaml_config.hpp"
#include "magmas/ocp/magmas_plan.hpp"

namespace {

using namespace magmas;

enum Mode { kExact = 0, kLbfgs = 1, kFd = 2 };

void BM_RestToRest(benchmark::State& state) {
  const int N = static_cast<int>(state.range(0));
  const Mode mode = static_cast<Mode>(state.range(1));
  const SystemConfig cfg = config::load_system(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  const MagmasModel model = MagmasModel::build(cfg);
  ocp::PlanTask task = ocp::load_task(std::string(MAGMAS_SOURCE_DIR) + "/experiments/tasks/rest_to_rest.yaml", cfg);
  task.intervals = N;
  task.solver.exact_hessian = mode != kLbfgs;
  task.solver.max_iterations = mode == kLbfgs ? 300 : 200;
  ocp::TranscribedTask tt = ocp::transcribe(model, task);
  std::unique_ptr<ocp::PointFunction> fd;
  if (mode == kFd) fd = std::make_unique<ocp::NumDiffPointFunction>(tt.point_function->clone());
  const ocp::PointFunction& f = mode == kFd ? *fd : *tt.point_function;
  ocp::CollocationResult r;
  for (auto _ : state) {
    r = ocp::solve_collocation(tt.problem, f, tt.guess, task.solver);
    benchmark::DoNotOptimize(r.objective);
  }
  state.counters["iterations"] = r.iterations;
  state.counters["ms_per_iteration"] = 1e3 * r.solve_time_s / std::max(1, r.iterations);
  state.counters["success"] = r.success ? 1 : 0;
  state.SetLabel(mode == kExact ? "exact" : mode == kLbfgs ? "limited-memory" : "finite-difference");
}

BENCHMARK(BM_RestToRest)
    ->ArgsProduct({{25, 50, 100, 200}, {kExact, kLbfgs, kFd}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

/// Per-point cost of the AD kernels (n = 3, m = 2, k = 1: nz = 15, nf = 16).
void BM_PointFunction(benchmark::State& state) {
  const SystemConfig cfg = config::load_system(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  const MagmasModel model = MagmasModel::build(cfg);
  auto pf = ocp::make_magmas_point_function(model, ocp::PlanWeights{}, Eigen::VectorXd::Constant(3, 200.0),
                                            Eigen::VectorXd::Constant(1, 29.4), Eigen::Vector2d(0.0, 12.0));
  Eigen::VectorXd z = Eigen::VectorXd::Constant(15, 0.1), F(16), w = Eigen::VectorXd::Ones(16);
  Eigen::MatrixXd J(16, 15), H(15, 15);
  const int what = static_cast<int>(state.range(0));
  for (auto _ : state) {
    if (what == 0) pf->eval(z.data(), F.data());
    if (what == 1) pf->jacobian(z.data(), F.data(), J.data());
    if (what == 2) pf->hessian(z.data(), w.data(), F.data(), J.data(), H.data());
    benchmark::DoNotOptimize(F.data());
  }
  state.SetLabel(what == 0 ? "value" : what == 1 ? "value+jacobian (AD1)" : "value+jacobian+hessian (AD2)");
}
BENCHMARK(BM_PointFunction)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

}  // namespace
