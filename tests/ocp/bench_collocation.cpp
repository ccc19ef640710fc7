// Benchmark of the MAGMaS planner (Release): the shipped task
// experiments/tasks/rest_to_rest.yaml at N = 25, 50, 100, 200 (and 400, exact) intervals with
//   exact   : exact AD Jacobian and exact AD Hessian of the Lagrangian (default),
//   lbfgs   : exact AD Jacobian, Ipopt's limited-memory Hessian,
//   fd      : central finite differences of the point function for both
//             (NumDiffPointFunction: 2 nz evaluations for J, 2 nz^2 for the
//             Hessian of w^T F), the baseline. It keeps the per-point block
//             structure, so it is a STRONGER baseline than Ipopt's own
//             jacobian_approximation finite-difference-values (which perturbs
//             all P nz variables, P nz full constraint evaluations per Jacobian,
//             and has no FD Hessian: it forces limited memory).
// Counters: iterations, time per iteration (ms), success (1/0).
// Run: build-*/tests/ocp/bench_collocation --benchmark_min_time=0.05
#include <benchmark/benchmark.h>

#include <algorithm>
#include <string>
#include <vector>

#include "magmas/control/trajectory.hpp"
#include "magmas/io/system_file.hpp"
#include "magmas/io/task_file.hpp"
#include "magmas/ocp/magmas_plan.hpp"
#include "magmas/ocp/nonlinear_mpc.hpp"
#include "magmas/ocp/numdiff_point_function.hpp"
#include "../../ocp/src/magmas_point_functor.hpp"
#include "fixed_size_point_function.hpp"

namespace {

using namespace magmas;

// kExactMumpsAuto: exact, with the linear solver settings before issue 19 (MUMPS's own
// ordering choice, AMF here, and its automatic scaling), for the before/after rows.
enum Mode { kExact = 0, kLbfgs = 1, kFd = 2, kExactMumpsAuto = 3 };

void BM_RestToRest(benchmark::State& state) {
  const int N = static_cast<int>(state.range(0));
  const Mode mode = static_cast<Mode>(state.range(1));
  const SystemConfig cfg = io::load_system(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  const MagmasModel model = MagmasModel::build(cfg);
  ocp::PlanTask task = io::load_task(std::string(MAGMAS_SOURCE_DIR) + "/experiments/tasks/rest_to_rest.yaml", cfg);
  task.grid.intervals = N;
  task.solver.exact_hessian = mode != kLbfgs;
  if (mode == kExactMumpsAuto) {
    task.solver.mumps_ordering = "auto";
    task.solver.mumps_scaling = 77;
  }
  // Limited memory does not converge on this task: at N = 100 with a cap of 3000
  // it stopped after 1906 iterations (41 s) with Restoration_Failed. The cap of
  // 500 keeps the benchmark short; its `success` counter reports the outcome.
  task.solver.max_iterations = mode == kLbfgs ? 500 : 200;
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
  state.SetLabel(mode == kExact            ? "exact"
                 : mode == kLbfgs          ? "limited-memory"
                 : mode == kFd             ? "finite-difference"
                                           : "exact, MUMPS auto ordering + scaling (before issue 19)");
}

BENCHMARK(BM_RestToRest)
    ->ArgsProduct({{25, 50, 100, 200}, {kExact, kLbfgs, kFd}})
    ->Args({400, kExact})
    ->Args({100, kExactMumpsAuto})
    ->Args({400, kExactMumpsAuto})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

/// Per-point cost of the derivative kernels at the paper's size (n = 3, m = 2,
/// k = 1: nz = 15, nf = 25), the library's size-generic path (point_function.hpp):
/// 0 value, 1 value+Jacobian (tape + forward sweep), 2 + Hessian by the
/// second-order adjoint (the default), 3 + Hessian by nested forward AD,
/// 4 + Hessian by central differences (the FD baseline).
const char* const kPointLabels[] = {"value", "value+jacobian", "value+jacobian+hessian (second-order adjoint)",
                                    "value+jacobian+hessian (forward-over-forward)",
                                    "value+jacobian+hessian (central differences)"};

void run_point(benchmark::State& state, ocp::PointFunction& pf, int what) {
  const int nz = pf.nz(), nf = pf.nf();
  Eigen::VectorXd z = Eigen::VectorXd::Constant(nz, 0.1), F(nf), w = Eigen::VectorXd::Ones(nf);
  Eigen::MatrixXd J(nf, nz), H(nz, nz);
  for (auto _ : state) {
    if (what == 0) pf.eval(z.data(), F.data());
    if (what == 1) pf.jacobian(z.data(), F.data(), J.data());
    if (what >= 2) pf.hessian(z.data(), w.data(), F.data(), J.data(), H.data());
    benchmark::DoNotOptimize(F.data());
    benchmark::DoNotOptimize(H.data());
  }
  state.SetLabel(kPointLabels[what]);
}

void BM_PointFunction(benchmark::State& state) {
  const SystemConfig cfg = io::load_system(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  const MagmasModel model = MagmasModel::build(cfg);
  const int what = static_cast<int>(state.range(0));
  std::unique_ptr<ocp::PointFunction> pf = ocp::make_magmas_point_function(
      model, ocp::PlanWeights{}, Eigen::VectorXd::Constant(3, 200.0), Eigen::VectorXd::Constant(1, 29.4),
      Eigen::Vector2d(0.0, 12.0),
      what == 3 ? ocp::HessianMethod::kForwardOverForward : ocp::HessianMethod::kSecondOrderAdjoint);
  if (what == 4) pf = std::make_unique<ocp::NumDiffPointFunction>(std::move(pf));
  run_point(state, *pf, what);
}
BENCHMARK(BM_PointFunction)->DenseRange(0, 4)->Unit(benchmark::kMicrosecond);

/// The same at the paper's size with the kernels as they were before issue 14
/// (compile-time NZ = 15, NF = 25; fixed_size_point_function.hpp): 0 value,
/// 1 value+Jacobian (AD1 = AutoDiffScalar<Matrix<double, 15, 1>>), 2 + Hessian
/// (second-order adjoint, Matrix<double, 15, 1> tangents). The target of issue
/// 14: BM_PointFunction/2 <= 1.25 x BM_PointFunctionFixedSize/2.
void BM_PointFunctionFixedSize(benchmark::State& state) {
  const SystemConfig cfg = io::load_system(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  const auto model = std::make_shared<const MagmasModel>(MagmasModel::build(cfg));
  using AD1 = Eigen::AutoDiffScalar<Eigen::Matrix<double, 15, 1>>;
  using AD2 = Eigen::AutoDiffScalar<Eigen::Matrix<AD1, 15, 1>>;
  using Functor = ocp::detail::MagmasFunctor<double, AD1, AD2, ocp::AdjointScalar>;
  ocp::bench::FixedSizeAdPointFunction<Functor, 15, 25> pf(
      Functor(model, ocp::PlanWeights{}, Eigen::VectorXd::Constant(3, 200.0), Eigen::VectorXd::Constant(1, 29.4),
              Eigen::Vector2d(0.0, 12.0)),
      10);
  run_point(state, pf, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_PointFunctionFixedSize)->DenseRange(0, 2)->Unit(benchmark::kMicrosecond);

/// The size-generic path on larger systems (range: n, m, k), value+Jacobian+Hessian.
void BM_PointFunctionSizes(benchmark::State& state) {
  SystemConfig cfg = io::load_system(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  const int n = static_cast<int>(state.range(0)), m = static_cast<int>(state.range(1)),
            k = static_cast<int>(state.range(2));
  if (n != 3) {
    cfg.links.assign(static_cast<std::size_t>(n), {4.0, 1.2 / n, 0.6 / n, 4.0 * 1.44 / (12.0 * n * n)});
    cfg.torque_limit.clear();
  }
  cfg.load.modes = m;
  cfg.load.damping_ratio.assign(static_cast<std::size_t>(m), 0.01);
  const AerialRobotConfig robot = cfg.aerial_robots.at(0);
  cfg.aerial_robots.clear();
  for (int j = 0; j < k; ++j) {
    cfg.aerial_robots.push_back(robot);
    cfg.aerial_robots.back().position = cfg.load.length * (j + 1.0) / k;
  }
  const MagmasModel model = MagmasModel::build(cfg);
  auto pf = ocp::make_magmas_point_function(model, ocp::PlanWeights{}, Eigen::VectorXd::Constant(n, 200.0),
                                            Eigen::VectorXd::Constant(k, 29.4), Eigen::VectorXd::Zero(2 * k));
  run_point(state, *pf, 2);
  state.counters["nz"] = pf->nz();
}
BENCHMARK(BM_PointFunctionSizes)
    ->Args({3, 2, 1})->Args({3, 2, 2})->Args({4, 3, 2})->Args({4, 10, 4})->Args({6, 5, 3})
    ->Unit(benchmark::kMicrosecond);

}  // namespace

/// Nonlinear MPC (nonlinear_mpc.hpp) in closed loop on the paper's scenario 2
/// with thrust bounds lambda_ff(0) -+ 1 N: 2 s, a tip pulse at 0.5 s, ticks at
/// `rate` Hz (range 0), Hermite-Simpson N = 20 over 1 s. Counters per tick:
/// median and max solve time (ms), mean Ipopt iterations, the share of the
/// solve spent outside Ipopt (NLP set-up), and the real-time factor.
void BM_NmpcClosedLoop(benchmark::State& state) {
  const io::SystemFile file =
      io::load_system_file(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  const SystemConfig& cfg0 = file.system;
  const MagmasModel model0 = MagmasModel::build(cfg0);
  const control::EightShapedTrajectory reference(file.gains.nominal_pose);
  const Eigen::Vector3d theta0 = control::inverse_kinematics_3link(model0, reference(0.0).pose, file.gains.elbow);
  const double ff = ocp::static_equilibrium(model0, theta0).u.tail(2).norm();
  SystemConfig cfg = cfg0;
  for (auto& r : cfg.aerial_robots) r.thrust_min = ff - 1.0, r.thrust_max = ff + 1.0;
  const MagmasModel model = MagmasModel::build(cfg);
  ocp::NmpcSettings s;
  s.rate = static_cast<double>(state.range(0));
  std::vector<double> solve, outside;
  double iterations = 0.0;
  for (auto _ : state) {
    ocp::NonlinearMpc nmpc(model, file.gains, reference, s);
    sim::SimulationOptions so;
    so.duration = 2.0;
    so.pulses.push_back({model.load_length(), Eigen::Vector2d(5.0, 15.0), 0.5, 0.05});
    sim::Simulator sim(model, so);
    sim::SimState x0 = sim::SimState::zero(model);
    const ocp::StaticEquilibrium eq = ocp::static_equilibrium(model, theta0);
    x0.q = eq.q;
    x0.theta_ar.setConstant(reference(0.0).pose.z() + model.clamp_angle());
    const sim::SimulationResult r = sim.run(x0, nmpc);
    if (!r.ok()) state.SkipWithError(r.message.c_str());
    solve.clear();
    outside.clear();
    iterations = 0.0;
    for (std::size_t i = 1; i < nmpc.ticks().size(); ++i) {  // after the cold start
      const auto& t = nmpc.ticks()[i];
      solve.push_back(t.solve_seconds);
      outside.push_back(t.solve_seconds - t.ipopt_seconds);
      iterations += t.iterations;
    }
  }
  if (solve.empty()) return;
  const double n = static_cast<double>(solve.size());
  double total = 0.0, total_outside = 0.0;
  for (std::size_t i = 0; i < solve.size(); ++i) total += solve[i], total_outside += outside[i];
  std::nth_element(solve.begin(), solve.begin() + static_cast<std::ptrdiff_t>(solve.size() / 2), solve.end());
  const double median = solve[solve.size() / 2];
  state.counters["median_ms"] = 1e3 * median;
  state.counters["max_ms"] = 1e3 * *std::max_element(solve.begin(), solve.end());
  state.counters["iterations"] = iterations / n;
  state.counters["setup_share"] = total_outside / total;
  state.counters["rtf"] = median * s.rate;
}
BENCHMARK(BM_NmpcClosedLoop)->Arg(20)->Arg(50)->Unit(benchmark::kSecond)->Iterations(1);
