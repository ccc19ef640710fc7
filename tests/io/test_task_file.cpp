// The task file (magmas/io/task_file.hpp) for systems of k aerial robots: thrust
// bounds as a scalar (every robot) or a list (one per robot), the errors naming the
// key, the value and the expected size, and initial.tip as [x, y] or [x, y, angle].
#include <gtest/gtest.h>

#include <string>

#include "../support/model_factory.hpp"
#include "magmas/core/error.hpp"
#include "magmas/io/task_file.hpp"

namespace magmas::io {
namespace {

constexpr const char* kHead = "horizon: {final_time: 3}\ninitial: {tip: [3, 0.2, 0]}\ntarget: {tip: [3, 0.7]}\n";

std::string error_of(const std::string& yaml, const SystemConfig& cfg) {
  try {
    parse_task(yaml, cfg, "robots.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected InputError for\n" << yaml;
  return "";
}

TEST(TaskFile, ThrustBoundsDefaultToEachRobotsConfig) {
  SystemConfig cfg = testing::factory_system(3, 2, 2);
  cfg.aerial_robots[0].thrust_max = 20.0;
  cfg.aerial_robots[1].thrust_min = 1.0;
  const ocp::PlanTask t = parse_task(kHead, cfg);
  ASSERT_EQ(t.thrust_max.size(), 2);
  EXPECT_DOUBLE_EQ(t.thrust_max(0), 20.0);
  EXPECT_DOUBLE_EQ(t.thrust_max(1), cfg.aerial_robots[1].thrust_max);
  EXPECT_DOUBLE_EQ(t.thrust_min(0), 0.0);
  EXPECT_DOUBLE_EQ(t.thrust_min(1), 1.0);
}

TEST(TaskFile, ThrustBoundsAsAListOrAScalar) {
  const SystemConfig cfg = testing::factory_system(3, 2, 3);
  ocp::PlanTask t = parse_task(std::string(kHead) + "bounds: {thrust_max: [20, 25, 15], thrust_min: [0, 1, 2]}\n", cfg);
  ASSERT_EQ(t.thrust_max.size(), 3);
  EXPECT_DOUBLE_EQ(t.thrust_max(0), 20.0);
  EXPECT_DOUBLE_EQ(t.thrust_max(1), 25.0);
  EXPECT_DOUBLE_EQ(t.thrust_max(2), 15.0);
  EXPECT_DOUBLE_EQ(t.thrust_min(2), 2.0);
  t = parse_task(std::string(kHead) + "bounds: {thrust_max: 18, thrust_min: 0.5}\n", cfg);
  for (int j = 0; j < 3; ++j) {
    EXPECT_DOUBLE_EQ(t.thrust_max(j), 18.0);
    EXPECT_DOUBLE_EQ(t.thrust_min(j), 0.5);
  }
  // k = 1: the schema is unchanged (a scalar, or a list of one).
  const SystemConfig one = testing::factory_system(3, 2, 1);
  EXPECT_DOUBLE_EQ(parse_task(std::string(kHead) + "bounds: {thrust_max: 12}\n", one).thrust_max(0), 12.0);
  EXPECT_DOUBLE_EQ(parse_task(std::string(kHead) + "bounds: {thrust_max: [12]}\n", one).thrust_max(0), 12.0);
}

TEST(TaskFile, ThrustListOfTheWrongSizeNamesKeyValueAndSize) {
  const SystemConfig cfg = testing::factory_system(3, 2, 2);
  std::string m = error_of(std::string(kHead) + "bounds: {thrust_max: [20, 25, 15]}\n", cfg);
  EXPECT_NE(m.find("robots.yaml"), std::string::npos) << m;
  EXPECT_NE(m.find("bounds.thrust_max"), std::string::npos) << m;
  EXPECT_NE(m.find("2 values (one per aerial robot)"), std::string::npos) << m;
  EXPECT_NE(m.find("found 3 values"), std::string::npos) << m;
  EXPECT_NE(m.find("15"), std::string::npos) << m;  // the value as written
  m = error_of(std::string(kHead) + "bounds: {thrust_min: []}\n", cfg);
  EXPECT_NE(m.find("bounds.thrust_min"), std::string::npos) << m;
  // Above a robot's own limit: names the robot and its config key.
  m = error_of(std::string(kHead) + "bounds: {thrust_max: [20, 100]}\n", cfg);
  EXPECT_NE(m.find("bounds.thrust_max"), std::string::npos) << m;
  EXPECT_NE(m.find("aerial robot 2"), std::string::npos) << m;
  EXPECT_NE(m.find("aerial_robots[1].thrust_max"), std::string::npos) << m;
  // thrust_min not below thrust_max, per robot.
  m = error_of(std::string(kHead) + "bounds: {thrust_max: [20, 10], thrust_min: [1, 12]}\n", cfg);
  EXPECT_NE(m.find("bounds.thrust_min"), std::string::npos) << m;
  // Non-positive thrust_max.
  m = error_of(std::string(kHead) + "bounds: {thrust_max: [20, -1]}\n", cfg);
  EXPECT_NE(m.find("bounds.thrust_max"), std::string::npos) << m;
  EXPECT_NE(m.find("positive"), std::string::npos) << m;
}

TEST(TaskFile, ThrustBoundsWithoutRobotsAreErrors) {
  const SystemConfig cfg = testing::factory_system(3, 2, 0);
  EXPECT_EQ(parse_task(kHead, cfg).thrust_max.size(), 0);
  const std::string m = error_of(std::string(kHead) + "bounds: {thrust_max: 20}\n", cfg);
  EXPECT_NE(m.find("bounds.thrust_max"), std::string::npos) << m;
  EXPECT_NE(m.find("no aerial robot"), std::string::npos) << m;
}

TEST(TaskFile, InitialTipWithOrWithoutAngle) {
  const SystemConfig cfg = testing::factory_system(2, 2, 1);
  ocp::PlanTask t = parse_task("horizon: {final_time: 3}\ninitial: {tip: [3, 0.2]}\ntarget: {tip: [3, 0.7]}\n", cfg);
  EXPECT_FALSE(t.initial_tip_has_angle);
  EXPECT_DOUBLE_EQ(t.initial_tip(0), 3.0);
  EXPECT_DOUBLE_EQ(t.initial_tip(1), 0.2);
  EXPECT_FALSE(t.target_tip_angle.has_value());
  t = parse_task("horizon: {final_time: 3}\ninitial: {tip: [3, 0.2, 0.1]}\ntarget: {tip: [3, 0.7]}\n", cfg);
  EXPECT_TRUE(t.initial_tip_has_angle);
  EXPECT_DOUBLE_EQ(t.initial_tip(2), 0.1);
  const std::string m = error_of("horizon: {final_time: 3}\ninitial: {tip: [3]}\ntarget: {tip: [3, 0.7]}\n", cfg);
  EXPECT_NE(m.find("initial.tip"), std::string::npos) << m;
  EXPECT_NE(m.find("[x, y] or [x, y, angle]"), std::string::npos) << m;
}

TEST(TaskFile, InitialTipAndJointAnglesTogetherAreRefusedNamingBoth) {
  // Before: the joint angles silently won.
  const SystemConfig cfg = testing::factory_system(2, 2, 1);
  const std::string m = error_of(
      "horizon: {final_time: 3}\ninitial: {tip: [3, 0.2], joint_angles: [0.1, 0.2]}\ntarget: {tip: [3, 0.7]}\n", cfg);
  EXPECT_NE(m.find("initial.tip"), std::string::npos) << m;
  EXPECT_NE(m.find("initial.joint_angles"), std::string::npos) << m;
}

TEST(TaskFile, AListAsAKeyNamesTheLine) {
  // Before: YAML::BadConversion "bad conversion" (exit 1), no place.
  const SystemConfig cfg = testing::factory_system(2, 2, 1);
  const std::string m = error_of(std::string(kHead) + "[a, b]: 1\n", cfg);
  EXPECT_NE(m.find("robots.yaml:4:"), std::string::npos) << m;
  EXPECT_NE(m.find("used as a key"), std::string::npos) << m;
}

}  // namespace
}  // namespace magmas::io
