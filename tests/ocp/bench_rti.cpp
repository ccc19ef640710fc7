// Cost of one tick of the real-time iteration MPC (ocp/rti_mpc.hpp), Release, CPU time:
// the paper's system with thrust bounds lambda_ff(0) -+ 1 N (they bind after the pulse),
// N = 20 trapezoidal intervals over 1 s, replayed along the states of a closed-loop run
// with the benchmark's pulse (5, 15) N at 0.3 s for 50 ms. Per tick: preparation (shift,
// linearise, condense, factor), feedback (measurement to updated plan); counters give the
// median and p99 of each over the ticks (steady_clock), the QP's active-set changes per
// tick, and the preparation's breakdown.
// Arg: the RTI rate in Hz (100, 200, 500). Run: build-*/tests/ocp/bench_rti
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "magmas/io/system_file.hpp"
#include "magmas/ocp/rti_mpc.hpp"
#include "magmas/ocp/static_equilibrium.hpp"
#include "studies/paper_study.hpp"

namespace {

using namespace magmas;

struct TickStates final : sim::Observer {
  double period = 0.01, next = 0.0;
  std::vector<double> t;
  std::vector<sim::SimState> x;
  void on_tick(double time, const sim::SimState& s, const sim::Command&, const sim::Command&) override {
    if (time < next - 1e-9) return;
    t.push_back(time);
    x.push_back(s);
    next += period;
  }
};

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

void BM_RtiTick(benchmark::State& state) {
  const double rate = static_cast<double>(state.range(0));
  const io::SystemFile file = io::load_system_file(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  SystemConfig cfg = file.system;
  const control::EightShapedTrajectory reference(file.gains.nominal_pose);
  {
    const MagmasModel m0 = MagmasModel::build(cfg);
    const ocp::StaticEquilibrium eq = ocp::static_equilibrium(
        m0, control::arm_inverse_kinematics(m0, reference(0.0).pose, file.gains.elbow));
    const double ff = eq.u.tail(2).norm();
    cfg.aerial_robots[0].thrust_min = ff - 1.0;
    cfg.aerial_robots[0].thrust_max = ff + 1.0;
  }
  const MagmasModel model = MagmasModel::build(cfg);
  ocp::RtiSettings rs;
  rs.rate = rate;
  rs.elbow = file.gains.elbow;
  // The closed loop once, for the states the ticks see.
  TickStates states;
  states.period = 1.0 / rate;
  {
    ocp::RtiMpc loop(model, file.gains, reference, rs);
    sim::SimulationOptions so;
    so.duration = 2.0;
    so.pulses.push_back({model.load_length(), Eigen::Vector2d(5.0, 15.0), 0.3, 0.05});
    sim::Simulator sim(model, so);
    const sim::SimulationResult r = sim.run(studies::paper_initial_state(model, reference(0.0), 1), loop, &states);
    if (!r.ok()) state.SkipWithError(r.message.c_str());
  }
  ocp::RtiMpc rti(model, file.gains, reference, rs);
  rti.initialise(states.t[0], states.x[0]);
  std::vector<double> prep, feed, lin, build, cond;
  long qp_it = 0, ticks = 0;
  std::size_t j = 1;
  for (auto _ : state) {
    if (j == states.t.size()) {  // start over along the same run
      j = 1;
      rti.initialise(states.t[0], states.x[0]);
    }
    const auto t0 = std::chrono::steady_clock::now();
    rti.prepare(states.t[j]);
    const auto t1 = std::chrono::steady_clock::now();
    rti.feedback(states.x[j]);
    const auto t2 = std::chrono::steady_clock::now();
    prep.push_back(std::chrono::duration<double>(t1 - t0).count());
    feed.push_back(std::chrono::duration<double>(t2 - t1).count());
    lin.push_back(rti.preparation_times().linearise);
    build.push_back(rti.preparation_times().build_qp);
    cond.push_back(rti.preparation_times().condense);
    qp_it += rti.qp_solution().iterations;
    ++ticks;
    ++j;
  }
  state.counters["prep_med_us"] = 1e6 * quantile(prep, 0.5);
  state.counters["prep_p99_us"] = 1e6 * quantile(prep, 0.99);
  state.counters["feedback_med_us"] = 1e6 * quantile(feed, 0.5);
  state.counters["feedback_p99_us"] = 1e6 * quantile(feed, 0.99);
  state.counters["linearise_us"] = 1e6 * quantile(lin, 0.5);
  state.counters["build_qp_us"] = 1e6 * quantile(build, 0.5);
  state.counters["condense_us"] = 1e6 * quantile(cond, 0.5);
  state.counters["qp_it_per_tick"] = static_cast<double>(qp_it) / static_cast<double>(ticks);
  std::vector<double> tick(prep.size());
  for (std::size_t i = 0; i < tick.size(); ++i) tick[i] = prep[i] + feed[i];
  state.counters["tick_p99_us"] = 1e6 * quantile(tick, 0.99);
  state.counters["rtf"] = quantile(tick, 0.5) * rate;
}
BENCHMARK(BM_RtiTick)->Arg(100)->Arg(200)->Arg(500)->Unit(benchmark::kMicrosecond);

}  // namespace
