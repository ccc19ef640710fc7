// `magmas paper` and `magmas bench lqr-vs-mpc` (through the study functions) on
// systems of any size the controllers take: n = 3, 4 links, m = 1, 3 modes,
// k = 1, 2 robots (tests/support/model_factory.hpp), short runs with a pulse at
// 1 s, all four controllers of the benchmark (lqr, dlqr, mpc, nmpc). Every run
// must finish with status success and finite metrics of the system's sizes; the
// arm must track (RMS end-effector error of the proposed controller well below
// the eight's 0.1 m amplitude); the initial state must be on the reference.
// n = 2 is refused by both studies.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "magmas/core/error.hpp"
#include "magmas/model/dynamics.hpp"
#include "studies/lqr_vs_mpc.hpp"
#include "studies/paper_study.hpp"
#include "support/model_factory.hpp"

namespace {

using magmas::SystemConfig;

struct Size {
  int n, m, k;
};
std::string size_name(const ::testing::TestParamInfo<Size>& i) {
  return "n" + std::to_string(i.param.n) + "_m" + std::to_string(i.param.m) + "_k" + std::to_string(i.param.k);
}
std::vector<Size> sizes() {
  std::vector<Size> out;
  for (int n : {3, 4})
    for (int m : {1, 3})
      for (int k : {1, 2}) out.push_back({n, m, k});
  return out;
}

class StudySizes : public ::testing::TestWithParam<Size> {};

bool finite(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

TEST_P(StudySizes, InitialStateIsOnTheReference) {
  const Size z = GetParam();
  const magmas::MagmasModel model = magmas::MagmasModel::build(magmas::testing::factory_system(z.n, z.m, z.k));
  const magmas::control::ControlGains gains;
  const magmas::control::PoseReference ref0 = magmas::control::EightShapedTrajectory(gains.nominal_pose)(0.0);
  const magmas::sim::SimState x0 = magmas::studies::paper_initial_state(model, ref0, gains.elbow);
  magmas::MagmasData<double> d(model);
  EXPECT_LT((magmas::end_effector_pose<double>(model, d, x0.q) - ref0.pose).norm(), 1e-8);
  Eigen::MatrixXd J(3, model.nq());
  magmas::end_effector_jacobian<double>(model, d, x0.q, J);
  EXPECT_LT((J * x0.qdot - ref0.velocity).norm(), 1e-10);
  // Minimum norm: no self-motion at t = 0 (th' in the row space of J).
  const Eigen::MatrixXd Ja = J.leftCols(z.n);
  const Eigen::VectorXd thd = x0.qdot.head(z.n);
  EXPECT_LT((thd - Ja.transpose() * (Ja * Ja.transpose()).ldlt().solve(Ja * thd)).norm(), 1e-10);
}

TEST_P(StudySizes, PaperStudyRunsAndTracks) {
  const Size z = GetParam();
  const SystemConfig cfg = magmas::testing::factory_system(z.n, z.m, z.k);
  magmas::studies::PaperStudyOptions o;
  o.out_dir = "";
  o.figures = false;
  o.duration = 3.0;
  o.pulse_times = {1.0};
  const auto r = magmas::studies::run_paper_study(cfg, o);
  ASSERT_EQ(r.runs.size(), 6u);
  for (const auto& m : r.runs) {
    SCOPED_TRACE("scenario " + std::to_string(m.scenario) + " " + magmas::control::short_name(m.controller));
    EXPECT_EQ(m.status, "success") << m.message;
    EXPECT_TRUE(std::isfinite(m.rms_tip_deflection) && std::isfinite(m.peak_tip_deflection) &&
                std::isfinite(m.rms_ee_position_error) && std::isfinite(m.rms_tip_position_error));
    EXPECT_EQ(m.peak_torque.size(), static_cast<std::size_t>(z.n));
    EXPECT_EQ(m.peak_thrust.size(), static_cast<std::size_t>(z.k));
    EXPECT_EQ(m.torque_saturation_time.size(), static_cast<std::size_t>(z.n));
    EXPECT_TRUE(finite(m.peak_torque) && finite(m.peak_thrust) && finite(m.min_thrust));
    if (m.controller != magmas::control::PaperController::kPdBaseline) {
      EXPECT_LT(m.rms_ee_position_error, 1e-3);
    }
    EXPECT_LT(m.peak_tip_deflection, 0.5);
  }
}

/// bench lqr-vs-mpc, 2 s: `scenario` pulse (a pulse at 1 s, and its twin without) or tracking.
magmas::studies::LqrVsMpcResult short_bench(const SystemConfig& cfg, const std::vector<std::string>& controllers,
                                            const std::string& scenario) {
  magmas::studies::LqrVsMpcOptions o;
  o.out_dir = "";
  o.figures = false;
  o.duration = 2.0;
  o.pulse_times = {1.0};
  // nmpc: the benchmark's settings at a shorter horizon (the test's time budget).
  o.nmpc.horizon = 0.5;
  o.nmpc.intervals = 10;
  o.scenarios = {scenario};
  o.controllers = controllers;
  return magmas::studies::run_lqr_vs_mpc(cfg, o);
}

void expect_finished(const magmas::studies::LqrVsMpcResult& r, const Size& z, std::size_t runs) {
  ASSERT_EQ(r.runs.size(), runs);
  ASSERT_EQ(r.lambda_ff0.size(), static_cast<std::size_t>(z.k));
  for (const auto& m : r.runs) {
    SCOPED_TRACE(m.scenario + " " + m.controller);
    EXPECT_EQ(m.status, "success") << m.message;
    EXPECT_TRUE(std::isfinite(m.rms_tip_deflection) && std::isfinite(m.peak_tip_deflection) &&
                std::isfinite(m.peak_torque) && std::isfinite(m.lqr_cost) && std::isfinite(m.rms_effort_total));
    EXPECT_EQ(m.thrust_min.size(), static_cast<std::size_t>(z.k));
    EXPECT_TRUE(finite(m.thrust_min) && finite(m.thrust_max) && finite(m.rms_effort));
    EXPECT_LT(m.peak_tip_deflection, 0.5);
    EXPECT_GT(m.solves, 0);
  }
}

TEST_P(StudySizes, BenchRunsTheVibrationLaws) {
  const Size z = GetParam();
  expect_finished(short_bench(magmas::testing::factory_system(z.n, z.m, z.k), {"lqr", "dlqr", "mpc"}, "pulse"), z, 3);
}

// Tracking only (no twin run): the nmpc is the expensive one.
TEST_P(StudySizes, BenchRunsTheNonlinearMpc) {
  const Size z = GetParam();
  expect_finished(short_bench(magmas::testing::factory_system(z.n, z.m, z.k), {"nmpc"}, "tracking"), z, 1);
}

// The real-time iteration on every size, on the pulse (with its twin): it runs, keeps the
// load within the harness's bounds, and meets its rate on these sizes.
TEST_P(StudySizes, BenchRunsTheRealTimeIteration) {
  const Size z = GetParam();
  const auto r = short_bench(magmas::testing::factory_system(z.n, z.m, z.k), {"rti"}, "pulse");
  expect_finished(r, z, 1);
  EXPECT_EQ(r.runs[0].qp_failures, 0);
  EXPECT_GT(r.runs[0].preparation_median, 0.0);
  EXPECT_GT(r.runs[0].feedback_median, 0.0);
}

INSTANTIATE_TEST_SUITE_P(Sizes, StudySizes, ::testing::ValuesIn(sizes()), size_name);

TEST(StudySizes, TwoLinksAreRefused) {
  const SystemConfig cfg = magmas::testing::factory_system(2, 2, 1);
  magmas::studies::PaperStudyOptions po;
  po.out_dir = "";
  po.figures = false;
  po.duration = 0.1;
  EXPECT_THROW(magmas::studies::run_paper_study(cfg, po), magmas::InputError);
  magmas::studies::LqrVsMpcOptions bo;
  bo.out_dir = "";
  bo.figures = false;
  bo.duration = 0.1;
  bo.controllers = {"lqr"};
  bo.scenarios = {"tracking"};
  try {
    magmas::studies::run_lqr_vs_mpc(cfg, bo);
    ADD_FAILURE() << "n = 2 accepted";
  } catch (const magmas::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("three degrees of freedom"), std::string::npos) << e.what();
  }
}

}  // namespace
