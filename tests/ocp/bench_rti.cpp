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
#include <memory>
#include <string>
#include <vector>

#include "magmas/io/system_file.hpp"
#include "magmas/ocp/rti_mpc.hpp"
#include "magmas/ocp/static_equilibrium.hpp"
#include "magmas/qp/ocp_qp_riccati.hpp"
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

/// The paper's system with binding bounds, the RTI's settings at `rate`, and the states a
/// closed-loop run with the pulse passes through at the ticks.
struct Setup {
  io::SystemFile file;
  SystemConfig cfg;
  std::unique_ptr<MagmasModel> model;
  std::unique_ptr<control::EightShapedTrajectory> reference;
  ocp::RtiSettings rs;
  TickStates states;
  std::string error;
  explicit Setup(double rate)
      : file(io::load_system_file(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml")),
        cfg(file.system) {
    reference = std::make_unique<control::EightShapedTrajectory>(file.gains.nominal_pose);
    {
      const MagmasModel m0 = MagmasModel::build(cfg);
      const ocp::StaticEquilibrium eq = ocp::static_equilibrium(
          m0, control::arm_inverse_kinematics(m0, (*reference)(0.0).pose, file.gains.elbow));
      const double ff = eq.u.tail(2).norm();
      cfg.aerial_robots[0].thrust_min = ff - 1.0;
      cfg.aerial_robots[0].thrust_max = ff + 1.0;
    }
    model = std::make_unique<MagmasModel>(MagmasModel::build(cfg));
    rs.rate = rate;
    rs.elbow = file.gains.elbow;
    states.period = 1.0 / rate;
    ocp::RtiMpc loop(*model, file.gains, *reference, rs);
    sim::SimulationOptions so;
    so.duration = 2.0;
    so.pulses.push_back({model->load_length(), Eigen::Vector2d(5.0, 15.0), 0.3, 0.05});
    sim::Simulator sim(*model, so);
    const sim::SimulationResult r =
        sim.run(studies::paper_initial_state(*model, (*reference)(0.0), 1), loop, &states);
    if (!r.ok()) error = r.message;
  }
};

void BM_RtiTick(benchmark::State& state) {
  const double rate = static_cast<double>(state.range(0));
  Setup su(rate);
  if (!su.error.empty()) state.SkipWithError(su.error.c_str());
  const MagmasModel& model = *su.model;
  const auto& file = su.file;
  const auto& reference = *su.reference;
  const ocp::RtiSettings& rs = su.rs;
  TickStates& states = su.states;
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

/// The two structure-exploiting QP solvers on the RTI's own QPs (the ticks of the run at
/// 100 Hz): range 0 = 0, condensing with Riccati feedback, preparation (condense, factor,
/// working set) + feedback; 1, its feedback alone; 2, the Riccati interior point (no
/// preparation to split off: its factorisations depend on the iterate).
void BM_RtiQpSolvers(benchmark::State& state) {
  Setup su(100.0);
  if (!su.error.empty()) state.SkipWithError(su.error.c_str());
  ocp::RtiMpc rti(*su.model, su.file.gains, *su.reference, su.rs);
  rti.initialise(su.states.t[0], su.states.x[0]);
  std::vector<ocp::OcpQp> qps;
  std::vector<std::vector<ocp::QpConstraint>> guesses;
  for (std::size_t j = 1; j < su.states.t.size(); ++j) {
    rti.prepare(su.states.t[j]);
    rti.feedback(su.states.x[j]);
    qps.push_back(rti.qp());  // with its x0, the measured deviation from the prediction
    guesses.emplace_back();
  }
  // The working set each QP was prepared with: the previous QP's active set.
  ocp::CondensedOcpQp cq;
  ocp::OcpQpSolution sol;
  for (std::size_t j = 0; j < qps.size(); ++j) {
    if (j > 0) guesses[j] = cq.dense_result().active;
    cq.prepare(qps[j], &guesses[j]);
    cq.feedback(qps[j].x0, sol);
  }
  const int mode = static_cast<int>(state.range(0));
  ocp::OcpQpIpmWorkspace ws(qps[0]);
  long it = 0, n = 0, failed = 0;
  std::size_t j = 0;
  for (auto _ : state) {
    const ocp::OcpQp& qp = qps[j];
    if (mode == 2) {
      ocp::solve_ocp_qp_riccati(qp, {}, ws, sol);
    } else {
      if (mode == 1) state.PauseTiming();
      cq.prepare(qp, &guesses[j]);
      if (mode == 1) state.ResumeTiming();
      cq.feedback(qp.x0, sol);
    }
    it += sol.iterations;
    failed += sol.ok() ? 0 : 1;
    ++n;
    j = (j + 1) % qps.size();
  }
  state.counters["iterations"] = static_cast<double>(it) / static_cast<double>(n);
  state.counters["failed"] = static_cast<double>(failed);
  state.SetLabel(mode == 0 ? "condensing: preparation + feedback" : mode == 1 ? "condensing: feedback only"
                                                                              : "Riccati interior point");
}
BENCHMARK(BM_RtiQpSolvers)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

}  // namespace
