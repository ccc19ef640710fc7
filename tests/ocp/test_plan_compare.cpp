// `magmas plan --compare` (studies/plan_compare.hpp) on systems the paper's
// controllers cannot track: refused before any solve, with the reason; and a
// two-robot plan compared closed loop (the shipped experiments/configs/two_robots.yaml).
#include <gtest/gtest.h>

#include <string>

#include "../support/model_factory.hpp"
#include "magmas/core/error.hpp"
#include "magmas/io/system_file.hpp"
#include "magmas/io/task_file.hpp"
#include "studies/plan_compare.hpp"
#include "test_collocation_support.hpp"

namespace magmas::studies {
namespace {

using ocp::test::expect_input_error;

TEST(PlanCompareSizes, UnsupportedSystemsAreRefusedWithTheReason) {
  struct Case {
    int n, m, k;
    const char* reason;
  };
  for (const Case& c : {Case{2, 2, 1, "n >= 3"}, Case{1, 2, 1, "n >= 3"}, Case{3, 0, 1, "m >= 1"},
                        Case{3, 2, 0, "k >= 1"}}) {
    const SystemConfig cfg = testing::factory_system(c.n, c.m, c.k);
    const MagmasModel model = MagmasModel::build(cfg);
    const ValidationError why = plan_compare_support(model);
    ASSERT_TRUE(why.has_value()) << cfg.source;
    EXPECT_NE(why->find(c.reason), std::string::npos) << *why;
    EXPECT_NE(why->find("n = " + std::to_string(c.n) + ", m = " + std::to_string(c.m)), std::string::npos) << *why;
    // run_plan_compare refuses before solving (a task the solver would take seconds on).
    const std::string yaml = std::string("intervals: 50\nhorizon: {final_time: 3.0}\n") +
                             (c.n >= 3 ? "initial: {tip: [3.0, 0.2, 0.0]}\n" : "initial: {tip: [3.0, 0.2]}\n") +
                             "target: {tip: [3.0, 0.7]}\n";
    const ocp::PlanTask task = io::parse_task(yaml, cfg, "compare.yaml");
    PlanCompareOptions o;
    const std::string msg = expect_input_error([&] { run_plan_compare(cfg, task, o); });
    EXPECT_NE(msg.find(c.reason), std::string::npos) << msg;
  }
  EXPECT_FALSE(plan_compare_support(MagmasModel::build(testing::factory_system(3, 2, 2))).has_value());
}

TEST(PlanCompareSizes, TwoRobotPlanIsTrackedClosedLoop) {
  const SystemConfig cfg =
      io::load_system(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/two_robots.yaml");
  ASSERT_EQ(cfg.k(), 2);
  ocp::PlanTask task = io::load_task(std::string(MAGMAS_SOURCE_DIR) + "/experiments/tasks/rest_to_rest.yaml", cfg);
  task.grid.intervals = 20;
  PlanCompareOptions o;
  o.settle_time = 1.0;
  o.figures = false;
  const PlanCompareResult r = run_plan_compare(cfg, task, o);
  ASSERT_TRUE(r.plan.solution.success) << r.plan.diagnosis;
  ASSERT_EQ(r.plan.peak_thrust_per_robot.size(), 2);
  for (int j = 0; j < 2; ++j) EXPECT_LE(r.plan.peak_thrust_per_robot(j), task.thrust_max(j) * (1 + 1e-6));
  for (const ApproachRun* a : {&r.paper, &r.reference_only, &r.optimal}) {
    EXPECT_EQ(a->status, "success") << a->name;
    EXPECT_LT(a->final_tip_error, 5e-3) << a->name;
    // One peak per robot, each within its limit, the largest the overall peak; both robots carry load.
    ASSERT_EQ(a->peak_thrust_per_robot.size(), 2u) << a->name;
    EXPECT_DOUBLE_EQ(std::max(a->peak_thrust_per_robot[0], a->peak_thrust_per_robot[1]), a->peak_thrust);
    for (int j = 0; j < 2; ++j) {
      EXPECT_GT(a->peak_thrust_per_robot[j], 1.0) << a->name << ", robot " << j + 1;
      EXPECT_LE(a->peak_thrust_per_robot[j], cfg.aerial_robots[j].thrust_max * (1 + 1e-12));
    }
  }
  EXPECT_NE(plan_compare_markdown(r, o).find("peak thrust (N) per robot"), std::string::npos);
  // The plan's thrust fed forward leaves less residual vibration than the paper's way.
  EXPECT_LT(r.optimal.residual_rms_tip_deflection, r.paper.residual_rms_tip_deflection);
}

TEST(PlanCompareSizes, FourLinkPlanIsTrackedClosedLoop) {
  // n = 4 (redundant for the pose): the plan of the size-generic planner tracked by the
  // paper's controllers generalised to n >= 3.
  const SystemConfig cfg = testing::factory_system(4, 2, 1);
  const ocp::PlanTask task = io::parse_task(
      "intervals: 20\nhorizon: {final_time: 3.0}\ninitial: {tip: [3.0, 0.2, 0.0]}\n"
      "target: {tip: [3.0, 0.7, 0.0], tip_deflection: 0.0}\nbounds: {joint_velocity: 3.0, torque: 200.0}\n",
      cfg, "four.yaml");
  PlanCompareOptions o;
  o.settle_time = 1.0;
  o.figures = false;
  const PlanCompareResult r = run_plan_compare(cfg, task, o);
  ASSERT_TRUE(r.plan.solution.success) << r.plan.diagnosis;
  for (const ApproachRun* a : {&r.paper, &r.reference_only, &r.optimal}) {
    EXPECT_EQ(a->status, "success") << a->name;
    EXPECT_LT(a->final_tip_error, 5e-3) << a->name;
  }
  EXPECT_LT(r.optimal.residual_rms_tip_deflection, r.paper.residual_rms_tip_deflection);
}

}  // namespace
}  // namespace magmas::studies
