// Speed of the simulator: the paper system's 20 s free
// response with RK4 at 1 kHz (1 ms steps, controller at 1 kHz; target <= 20 ms) and with the
// semi-implicit scheme; the 20-mode load's 20 s free response (target <= 50 ms).
// Run in Release: build-*/tests/sim/bench_simulator.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "magmas/model/system_config.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/model/magmas_model.hpp"
#include "magmas/sim/simulator.hpp"

namespace {

using namespace magmas;
using namespace magmas::sim;

SimState swinging_start(const MagmasModel& model) {
  SimState s = SimState::zero(model);
  s.q << -1.2, 0.2, -0.1, 0.01, 0.0;  // arm below horizontal, load deflected
  return s;
}

void run_free_response(benchmark::State& state, IntegratorKind kind, bool log) {
  const MagmasModel model = MagmasModel::build(paper_system());
  SimulationOptions o;
  o.duration = 20.0;
  o.dt = 1e-3;
  o.control_rate = 1000.0;
  o.integrator = kind;
  if (log) {
    o.log_rate = 100.0;
    o.log_path = (std::filesystem::temp_directory_path() / "magmas_bench_sim.csv").string();
  }
  Simulator sim(model, o);
  ConstantInput zero(Command::zero(model));
  const SimState s0 = swinging_start(model);
  long steps = 0;
  for (auto _ : state) {
    const SimulationResult r = sim.run(s0, zero);
    if (!r.ok()) state.SkipWithError(r.message.c_str());
    steps = r.steps;
    benchmark::DoNotOptimize(r.final_state.q.data());
  }
  state.counters["steps"] = static_cast<double>(steps);
}

void BM_FreeResponse20s_Rk4_1kHz(benchmark::State& s) { run_free_response(s, IntegratorKind::kRk4, false); }
void BM_FreeResponse20s_Rk4_1kHz_Log100Hz(benchmark::State& s) { run_free_response(s, IntegratorKind::kRk4, true); }
void BM_FreeResponse20s_Adaptive(benchmark::State& s) { run_free_response(s, IntegratorKind::kAdaptive, false); }

void BM_FreeResponse20s_SemiImplicit_1kHz(benchmark::State& s) { run_free_response(s, IntegratorKind::kSemiImplicit, false); }

// The stiff case of issue 19: the paper's load with m = 20 modes (1 % damping), 20 s free
// response from the swinging start; target <= 50 ms with an energy-balance residual <= 1e-4
// of the energy (counter rel_energy_residual). RK4 substeps against omega_max (the old
// behaviour at dt = 1 ms was a blow-up); the semi-implicit scheme steps at dt.
void run_twenty_modes(benchmark::State& state, IntegratorKind kind, double dt) {
  SystemConfig c = paper_system();
  c.load.modes = 20;
  c.load.damping_ratio.assign(20, 0.01);
  const MagmasModel model = MagmasModel::build(c);
  SimulationOptions o;
  o.duration = 20.0;
  o.dt = dt;
  o.control_rate = 1.0 / dt;
  o.integrator = kind;
  Simulator sim(model, o);
  ConstantInput zero(Command::zero(model));
  SimState s0 = SimState::zero(model);
  s0.q.head(3) << -1.2, 0.2, -0.1;
  s0.q(3) = 0.01;
  SimulationResult r;
  for (auto _ : state) {
    r = sim.run(s0, zero);
    benchmark::DoNotOptimize(r.final_state.q.data());
  }
  if (!r.ok()) state.SkipWithError(r.message.c_str());
  state.counters["steps"] = static_cast<double>(r.steps);
  state.counters["rel_energy_residual"] = r.relative_energy_residual();
  state.counters["omega_max"] = r.omega_max;
}
void BM_TwentyModes20s_Rk4_1ms(benchmark::State& s) { run_twenty_modes(s, IntegratorKind::kRk4, 1e-3); }
void BM_TwentyModes20s_SemiImplicit_1ms(benchmark::State& s) { run_twenty_modes(s, IntegratorKind::kSemiImplicit, 1e-3); }
void BM_TwentyModes20s_SemiImplicit_2ms(benchmark::State& s) { run_twenty_modes(s, IntegratorKind::kSemiImplicit, 2e-3); }

BENCHMARK(BM_FreeResponse20s_Rk4_1kHz)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FreeResponse20s_SemiImplicit_1kHz)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TwentyModes20s_Rk4_1ms)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TwentyModes20s_SemiImplicit_1ms)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TwentyModes20s_SemiImplicit_2ms)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FreeResponse20s_Rk4_1kHz_Log100Hz)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FreeResponse20s_Adaptive)->Unit(benchmark::kMillisecond);

}  // namespace

namespace {

// One evaluation of the model's forward dynamics (the simulator's inner cost:
// RK4 at 1 kHz over 20 s makes 80,000 of them); the difference to
// BM_FreeResponse20s_Rk4_1kHz / 80,000 is the simulator's own overhead.
void BM_ForwardDynamicsOneEvaluation(benchmark::State& state) {
  const magmas::MagmasModel model = magmas::MagmasModel::build(magmas::paper_system());
  magmas::MagmasData<double> data(model);
  Eigen::VectorXd q(5), qd(5), u = Eigen::VectorXd::Zero(4), th = Eigen::VectorXd::Zero(1),
      f = Eigen::VectorXd::Zero(5);
  q << -1.2, 0.2, -0.1, 0.01, 0.0;
  qd << 0.1, -0.2, 0.3, 0.5, -0.1;
  for (auto _ : state) {
    magmas::forward_dynamics<double>(model, data, q, qd, u, th, f);
    benchmark::DoNotOptimize(data.qddot.data());
  }
}
BENCHMARK(BM_ForwardDynamicsOneEvaluation);

}  // namespace
