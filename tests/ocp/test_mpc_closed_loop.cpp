// The vibration-law hook of the paper's controller 1 and linear MPC on the
// FULL nonlinear model (experiments/studies/lqr_vs_mpc.hpp): the hook with the
// LQR law reproduces the built-in (19); MPC's thrust stays within the bounds;
// with binding bounds MPC beats saturated LQR on the pulse scenario; the
// benchmark harness runs and writes its files.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "magmas/core/error.hpp"
#include "magmas/io/system_file.hpp"
#include "magmas/qp/linear_mpc.hpp"
#include "magmas/qp/sampled_vibration_law.hpp"
#include "studies/gnuplot.hpp"
#include "studies/lqr_vs_mpc.hpp"
#include "studies/paper_study.hpp"

namespace {

using magmas::control::PaperController;
using magmas::control::PaperMagmasController;

const magmas::io::SystemFile& paper_file() {
  static const magmas::io::SystemFile file =
      magmas::io::load_system_file(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  return file;
}
const magmas::SystemConfig& paper_config() { return paper_file().system; }
const magmas::control::ControlGains& paper_gains() { return paper_file().gains; }

/// Short benchmark shared by the tests: pulses at 1 s and 3 s, 5 s runs, no files.
const magmas::studies::LqrVsMpcResult& short_bench() {
  static const magmas::studies::LqrVsMpcResult r = [] {
    magmas::studies::LqrVsMpcOptions o;
    o.out_dir = "";
    o.duration = 5.0;
    o.pulse_times = {1.0, 3.0};
    o.scenarios = {"pulse-bounded"};
    o.controllers = {"lqr", "dlqr", "mpc"};  // nmpc: test_mpc_nonlinear.cpp and below
    return magmas::studies::run_lqr_vs_mpc(paper_config(), o);
  }();
  return r;
}

/// Final state of a 2 s closed loop (pulse at 0.5 s) of controller 1, with or without a law.
Eigen::VectorXd closed_loop_end(magmas::ocp::SampledVibrationLaw* law) {
  const magmas::MagmasModel model = magmas::MagmasModel::build(paper_config());
  const magmas::control::EightShapedTrajectory reference(paper_gains().nominal_pose);
  PaperMagmasController ctrl(model, paper_gains(), PaperController::kProposed, reference);
  if (law) ctrl.set_vibration_law(law->as_law());
  magmas::sim::SimulationOptions so;
  so.duration = 2.0;
  so.pulses.push_back({model.load_length(), Eigen::Vector2d(5.0, 15.0), 0.5, 0.05});
  magmas::sim::Simulator sim(model, so);
  const auto r = sim.run(magmas::studies::paper_initial_state(model, reference(0.0), 1), ctrl);
  EXPECT_TRUE(r.ok()) << r.message;
  Eigen::VectorXd out(r.final_state.q.size() * 2);
  out << r.final_state.q, r.final_state.qdot;
  return out;
}

TEST(VibrationLawHook, LqrLawAtTheControlRateReproducesTheBuiltInLaw) {
  const magmas::MagmasModel model = magmas::MagmasModel::build(paper_config());
  magmas::ocp::SampledVibrationLaw law(model, paper_gains(),
                                       {magmas::ocp::SampledLawSettings::Kind::kLqr, 1000.0, 50, 200, 0});
  const Eigen::VectorXd a = closed_loop_end(nullptr), b = closed_loop_end(&law);
  EXPECT_LT((a - b).lpNorm<Eigen::Infinity>(), 1e-9 * (1.0 + a.lpNorm<Eigen::Infinity>()));
  EXPECT_EQ(law.solve_seconds().size(), 2000u);  // ticks at 0, 1 ms, ..., 1.999 s
  // And the gain is the built-in one.
  PaperMagmasController ctrl(model, paper_gains(), PaperController::kProposed,
                             magmas::control::EightShapedTrajectory(paper_gains().nominal_pose));
  EXPECT_LT((law.gain() - ctrl.lqr_gain()).norm(), 1e-12 * ctrl.lqr_gain().norm());
}

TEST(VibrationLawHook, OnlyController1TakesALaw) {
  const magmas::MagmasModel model = magmas::MagmasModel::build(paper_config());
  PaperMagmasController pd(model, paper_gains(), PaperController::kPdBaseline,
                           magmas::control::EightShapedTrajectory(paper_gains().nominal_pose));
  magmas::ocp::SampledVibrationLaw law(model, paper_gains(), {});
  EXPECT_THROW(pd.set_vibration_law(law.as_law()), magmas::InputError);
  EXPECT_THROW(magmas::ocp::SampledVibrationLaw(model, paper_gains(),
                                                {magmas::ocp::SampledLawSettings::Kind::kMpc, 0.0, 50, 200, 0}),
               magmas::InputError);
}

TEST(MpcClosedLoop, ThrustBoundsHoldOnTheFullModel) {
  const auto& r = short_bench();
  const auto& mpc = r.get("pulse-bounded", "mpc");
  const auto& lqr = r.get("pulse-bounded", "lqr");
  ASSERT_EQ(mpc.status, "success") << mpc.message;
  ASSERT_EQ(lqr.status, "success") << lqr.message;
  // The bounds bind: saturated LQR commands thrusts outside them (one robot).
  ASSERT_EQ(lqr.bound_violation_ticks.size(), 1u);
  ASSERT_GT(lqr.bound_violation_ticks[0], 10);
  // MPC never does, and its applied thrust stays inside.
  ASSERT_EQ(mpc.bound_violation_ticks.size(), 1u);
  EXPECT_EQ(mpc.bound_violation_ticks[0], 0);
  ASSERT_EQ(r.thrust_lo.size(), 1u);
  EXPECT_GE(mpc.thrust_min[0], r.thrust_lo[0] - 1e-12);
  EXPECT_LE(mpc.thrust_max[0], r.thrust_hi[0] + 1e-12);
  EXPECT_EQ(mpc.qp_failures, 0);
  EXPECT_EQ(mpc.solves, 500);  // 100 Hz over [0, 5) s
}

TEST(MpcClosedLoop, MpcBeatsSaturatedLqrOnThePulseScenarioWithBindingBounds) {
  const auto& r = short_bench();
  const auto& mpc = r.get("pulse-bounded", "mpc");
  const auto& lqr = r.get("pulse-bounded", "lqr");
  const auto& dlqr = r.get("pulse-bounded", "dlqr");
  std::printf("pulse-bounded: RMS w(L) MPC %.4f mm, LQR %.4f mm, discrete LQR %.4f mm; cost of (19) MPC %.6g, "
              "LQR %.6g, discrete LQR %.6g\n",
              1e3 * mpc.rms_tip_deflection, 1e3 * lqr.rms_tip_deflection, 1e3 * dlqr.rms_tip_deflection, mpc.lqr_cost,
              lqr.lqr_cost, dlqr.lqr_cost);
  // What MPC optimises, the cost of (19) on the plant, is lower than saturated LQR's at the same rate
  // and than the paper's LQR at 10x the rate.
  // Measured (5 s, pulses at 1 and 3 s, bounds -+1 N): MPC 0.4450, discrete LQR 0.4628 (-3.9 %),
  // LQR at 1 kHz 0.4496 (-1.0 %). The RMS tip deflection is NOT lower (65.6 vs 62.5 mm): MPC
  // minimises the energy cost, not w(L) (README, "Benchmark LQR vs MPC").
  EXPECT_LT(mpc.lqr_cost, 0.97 * dlqr.lqr_cost);
  EXPECT_LT(mpc.lqr_cost, 0.995 * lqr.lqr_cost);
}

TEST(MpcClosedLoop, RateLimitAndSoftTipBoundArePlannedFor) {
  // 5 s, pulses at 1 and 3 s, nominal thrust bounds; every law's command is
  // rate-limited by the harness (20 N/s) in rate-limited, and mpc alone knows
  // the soft bound |w(L)| <= 15 mm in tip-bound.
  magmas::studies::LqrVsMpcOptions o;
  o.out_dir = "";
  o.duration = 5.0;
  o.pulse_times = {1.0, 3.0};
  o.scenarios = {"rate-limited", "tip-bound"};
  o.controllers = {"lqr", "mpc"};
  const auto r = magmas::studies::run_lqr_vs_mpc(paper_config(), o);
  const auto& rl_lqr = r.get("rate-limited", "lqr");
  const auto& rl_mpc = r.get("rate-limited", "mpc");
  const auto& tb_lqr = r.get("tip-bound", "lqr");
  const auto& tb_mpc = r.get("tip-bound", "mpc");
  std::printf("rate-limited: clipped lqr %.3f s, mpc %.3f s; RMS w %.3f / %.3f mm\n", rl_lqr.rate_clipped_time,
              rl_mpc.rate_clipped_time, 1e3 * rl_lqr.rms_tip_deflection, 1e3 * rl_mpc.rms_tip_deflection);
  std::printf("tip-bound: above 15 mm lqr %.3f s, mpc %.3f s; peak %.3f / %.3f mm; mpc slack %.3f mm\n",
              tb_lqr.time_above_tip_bound, tb_mpc.time_above_tip_bound, 1e3 * tb_lqr.peak_tip_deflection,
              1e3 * tb_mpc.peak_tip_deflection, 1e3 * tb_mpc.max_slack);
  EXPECT_EQ(rl_mpc.status, "success") << rl_mpc.message;
  EXPECT_EQ(tb_mpc.status, "success") << tb_mpc.message;
  // Rate-limited, the saturated LQR's loop loses its phase and the load's swing grows (it
  // blows up at 22 s in the 30 s benchmark); MPC, which plans the ramps, stays bounded.
  // Measured: RMS w(L) 437 vs 36.7 mm. (Both are clipped by the actuator a similar time:
  // MPC's 0.2 N move steps at its 100 Hz ticks become 10 ms ramps.)
  EXPECT_LT(rl_mpc.rms_tip_deflection, 0.2 * rl_lqr.rms_tip_deflection);
  EXPECT_LT(tb_mpc.time_above_tip_bound, 0.5 * tb_lqr.time_above_tip_bound);  // measured 0.088 vs 0.254 s
  EXPECT_LT(tb_mpc.peak_tip_deflection, tb_lqr.peak_tip_deflection);
  EXPECT_GT(tb_mpc.max_slack, 0.0);  // the pulse makes the bound unmeetable for a while: the slack is used
}

TEST(LqrVsMpcHarness, RunsAndWritesItsFiles) {
  const std::string dir = (std::filesystem::temp_directory_path() / "magmas_test_lqr_vs_mpc").string();
  std::filesystem::remove_all(dir);
  magmas::studies::LqrVsMpcOptions o;
  o.out_dir = dir;
  o.duration = 1.5;
  o.pulse_times = {0.5};
  o.scenarios = {"pulse", "mode3", "noise", "delay"};
  o.controllers = {"lqr", "dlqr", "mpc"};
  o.figures = magmas::studies::gnuplot_available();
  const auto r = magmas::studies::run_lqr_vs_mpc(paper_config(), o);
  ASSERT_EQ(r.runs.size(), 12u);
  for (const auto& run : r.runs) EXPECT_EQ(run.status, "success") << run.scenario << " " << run.controller;
  std::ifstream f(dir + "/results.json");
  ASSERT_TRUE(f.good());
  const auto j = nlohmann::json::parse(f);
  EXPECT_EQ(j["runs"].size(), 12u);
  EXPECT_TRUE(std::filesystem::exists(dir + "/summary.md"));
  if (o.figures) {
    EXPECT_TRUE(std::filesystem::exists(dir + "/pulse.png"));
  }
  std::filesystem::remove_all(dir);
}

TEST(LqrVsMpcHarness, NonlinearMpcRunsInTheHarnessWithDelay) {
  magmas::studies::LqrVsMpcOptions o;
  o.out_dir = "";
  o.duration = 0.6;
  o.pulse_times = {0.2};
  o.nmpc.rate = 25.0;
  o.scenarios = {"delay"};
  o.controllers = {"nmpc"};
  const auto r = magmas::studies::run_lqr_vs_mpc(paper_config(), o);
  ASSERT_EQ(r.runs.size(), 1u);
  const auto& run = r.runs[0];
  EXPECT_EQ(run.status, "success") << run.message;
  EXPECT_EQ(run.solves, 15);  // 0.6 s at 25 Hz
  EXPECT_GT(run.real_time_factor, 0.0);
  EXPECT_GT(run.qp_iterations_mean, 0.0);
  ASSERT_EQ(run.bound_violation_time.size(), 1u);
  EXPECT_EQ(run.bound_violation_time[0], 0.0);  // the NMPC clamps to the bounds it plans with
}

TEST(LqrVsMpcHarness, UnknownNamesAreInputErrors) {
  magmas::studies::LqrVsMpcOptions o;
  o.out_dir = "";
  o.scenarios = {"pulse-bounded", "typo"};
  EXPECT_THROW(magmas::studies::run_lqr_vs_mpc(paper_config(), o), magmas::InputError);
  o.scenarios = {};
  o.controllers = {"ilqr"};
  EXPECT_THROW(magmas::studies::run_lqr_vs_mpc(paper_config(), o), magmas::InputError);
}

}  // namespace
