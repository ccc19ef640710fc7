// The comparison study (experiments/studies/plan_compare.hpp) on the shipped
// rest-to-rest task: the optimal plan, tracked by the paper's controllers, leaves
// less residual vibration than the paper's minimum-jerk rigid reference.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "magmas/core/error.hpp"
#include "magmas/io/system_file.hpp"
#include "magmas/io/task_file.hpp"
#include "studies/plan_compare.hpp"

namespace magmas::studies {
namespace {

TEST(PlanCompare, PlanLeavesLessResidualVibrationThanThePapersWay) {
  const SystemConfig cfg = io::load_system(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  ocp::PlanTask task = io::load_task(std::string(MAGMAS_SOURCE_DIR) + "/experiments/tasks/rest_to_rest.yaml", cfg);
  task.grid.intervals = 25;  // small and fast; the claim holds at every N of the benchmark
  PlanCompareOptions o;  // no out_dir: nothing written
  const PlanCompareResult r = run_plan_compare(cfg, task, o);
  ASSERT_TRUE(r.plan.solution.success) << r.plan.solution.status;
  ASSERT_EQ(r.paper.status, "success");
  ASSERT_EQ(r.optimal.status, "success");
  // Both runs cover [0, T + 2 s] at the controller rate.
  EXPECT_NEAR(r.paper.t.back(), r.final_time + o.settle_time, 2.0 / o.control_rate);
  EXPECT_EQ(r.paper.t.size(), r.optimal.t.size());
  // Both reach the target (the controllers hold the final reference).
  EXPECT_LT(r.paper.final_tip_error, 5e-3);
  EXPECT_LT(r.optimal.final_tip_error, 5e-3);
  // The claim, as a number: the plan's residual vibration is at least 3x smaller.
  EXPECT_GT(r.paper.residual_rms_tip_deflection, 3.0 * r.optimal.residual_rms_tip_deflection)
      << "paper " << r.paper.residual_rms_tip_deflection << " m, plan " << r.optimal.residual_rms_tip_deflection;
  EXPECT_GT(r.paper.residual_peak_tip_deflection, r.optimal.residual_peak_tip_deflection);
  // Metrics are consistent with the traces: peak >= RMS, efforts positive.
  for (const ApproachRun* a : {&r.paper, &r.optimal}) {
    EXPECT_GE(a->residual_peak_tip_deflection, a->residual_rms_tip_deflection);
    EXPECT_GT(a->torque_effort, 0.0);
    EXPECT_GT(a->thrust_effort, 0.0);
    EXPECT_GT(a->peak_thrust, 0.0);
  }
  const std::string md = plan_compare_markdown(r, o);
  EXPECT_NE(md.find("| paper |"), std::string::npos);
  EXPECT_NE(md.find("| plan |"), std::string::npos);
}

TEST(PlanCompare, BadOptionsAreInputErrors) {
  const SystemConfig cfg = io::load_system(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  const ocp::PlanTask task =
      io::load_task(std::string(MAGMAS_SOURCE_DIR) + "/experiments/tasks/rest_to_rest.yaml", cfg);
  PlanCompareOptions o;
  o.settle_time = -1.0;
  try {
    run_plan_compare(cfg, task, o);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("settle_time"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace magmas::studies
