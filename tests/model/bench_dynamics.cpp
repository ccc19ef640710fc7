// Cost of the MAGMaS model algorithms for the paper's system (n = 3, m = 2,
// k = 1): one forward dynamics (target <= 0.2 us), M, C, g separately, and a
// Jacobian of the forward dynamics by Eigen::AutoDiffScalar; the forward dynamics
// with m = 2..30 modes by the structured solve and by the old dense Cholesky
// (forward_dynamics_dense; targets m = 10: <= 0.5 us, m = 30: <= 1 us).
// Run in Release: ./bench_dynamics --benchmark_min_time=0.2
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <random>
#include <unsupported/Eigen/AutoDiff>

#include "magmas/model/dynamics.hpp"

namespace {

struct Fixture {
  magmas::MagmasModel model = magmas::MagmasModel::build(magmas::paper_system());
  Eigen::VectorXd q, qd, u, th;
  Fixture() {
    q.resize(model.nq());
    qd.resize(model.nq());
    q << 0.3, -0.5, 0.2, 0.05, -0.01;
    qd << 0.2, 0.1, -0.3, 0.4, 0.2;
    u = Eigen::VectorXd::Constant(model.nu(), 1.5);
    th = Eigen::VectorXd::Constant(model.k(), 1.6);
  }
};

void BM_ForwardDynamics(benchmark::State& state) {
  Fixture f;
  magmas::MagmasData<double> d(f.model);
  for (auto _ : state) {
    magmas::forward_dynamics(f.model, d, f.q, f.qd, f.u, f.th);
    benchmark::DoNotOptimize(d.qddot.data());
    f.q(0) += 1e-12;  // defeat hoisting
  }
}
BENCHMARK(BM_ForwardDynamics);

// The paper's arm and robot with m modes (damping 1 %), state of the fixture padded with
// small modal coordinates: the structured solve against the old dense Cholesky of M.
magmas::MagmasModel model_with_modes(int m) {
  magmas::SystemConfig c = magmas::paper_system();
  c.load.modes = m;
  c.load.damping_ratio.assign(static_cast<std::size_t>(m), 0.01);
  return magmas::MagmasModel::build(c);
}

template <bool kDense>
void forward_dynamics_modes(benchmark::State& state) {
  const magmas::MagmasModel model = model_with_modes(static_cast<int>(state.range(0)));
  magmas::MagmasData<double> d(model);
  const int nq = model.nq();
  Eigen::VectorXd q(nq), qd(nq);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int i = 0; i < nq; ++i) {
    q(i) = (i < model.n() ? 0.5 : 0.01) * uni(rng);
    qd(i) = (i < model.n() ? 0.5 : 0.1) * uni(rng);
  }
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(model.nu(), 1.5), th = Eigen::VectorXd::Constant(model.k(), 1.6),
                        f = Eigen::VectorXd::Zero(nq);
  for (auto _ : state) {
    if constexpr (kDense)
      magmas::forward_dynamics_dense<double>(model, d, q, qd, u, th, f);
    else
      magmas::forward_dynamics<double>(model, d, q, qd, u, th, f);
    benchmark::DoNotOptimize(d.qddot.data());
    q(0) += 1e-12;
  }
  state.counters["P_diagonal"] = model.modal_block().diagonal ? 1.0 : 0.0;
  state.counters["P_offdiag"] = model.modal_block().max_offdiagonal;
}
void BM_ForwardDynamicsModes(benchmark::State& s) { forward_dynamics_modes<false>(s); }
void BM_ForwardDynamicsModesDense(benchmark::State& s) { forward_dynamics_modes<true>(s); }
BENCHMARK(BM_ForwardDynamicsModes)->Arg(2)->Arg(10)->Arg(20)->Arg(30);
BENCHMARK(BM_ForwardDynamicsModesDense)->Arg(2)->Arg(10)->Arg(20)->Arg(30);

void BM_MassMatrix(benchmark::State& state) {
  Fixture f;
  magmas::MagmasData<double> d(f.model);
  for (auto _ : state) {
    magmas::compute_mass_matrix(f.model, d, f.q);
    benchmark::DoNotOptimize(d.mass_matrix.data());
  }
}
BENCHMARK(BM_MassMatrix);

void BM_Coriolis(benchmark::State& state) {
  Fixture f;
  magmas::MagmasData<double> d(f.model);
  for (auto _ : state) {
    magmas::compute_coriolis(f.model, d, f.q, f.qd);
    benchmark::DoNotOptimize(d.coriolis.data());
  }
}
BENCHMARK(BM_Coriolis);

void BM_Gravity(benchmark::State& state) {
  Fixture f;
  magmas::MagmasData<double> d(f.model);
  for (auto _ : state) {
    magmas::compute_gravity(f.model, d, f.q);
    benchmark::DoNotOptimize(d.gravity.data());
  }
}
BENCHMARK(BM_Gravity);

// d qddot / d (q, qdot, u, theta_ar): 5 x 14 by forward-mode AutoDiffScalar.
void BM_ForwardDynamicsAutoDiffJacobian(benchmark::State& state) {
  using AD = Eigen::AutoDiffScalar<Eigen::VectorXd>;
  using VectorXad = Eigen::Matrix<AD, Eigen::Dynamic, 1>;
  Fixture f;
  magmas::MagmasData<AD> d(f.model);
  const int nq = f.model.nq(), nu = f.model.nu(), k = f.model.k(), nx = 2 * nq + nu + k;
  VectorXad q(nq), qd(nq), u(nu), th(k);
  auto seed = [nx](VectorXad& v, const Eigen::VectorXd& x, int offset) {
    for (int i = 0; i < v.size(); ++i) v(i) = AD(x(i), nx, offset + i);
  };
  Eigen::MatrixXd J(nq, nx);
  for (auto _ : state) {
    seed(q, f.q, 0);
    seed(qd, f.qd, nq);
    seed(u, f.u, 2 * nq);
    seed(th, f.th, 2 * nq + nu);
    magmas::forward_dynamics(f.model, d, q, qd, u, th);
    for (int r = 0; r < nq; ++r) J.row(r) = d.qddot(r).derivatives().transpose();
    benchmark::DoNotOptimize(J.data());
  }
}
BENCHMARK(BM_ForwardDynamicsAutoDiffJacobian);

}  // namespace
