// experiments/pipeline.sh --small end to end in a temporary directory: the shipped tap records
// -> identify (load.yaml) -> attach --robots 2 --load (system.yaml) -> plan -> bench lqr-vs-mpc;
// every file it promises exists and parses. And: it stops at the first failing step with that
// step's exit code.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "magmas/io/load_file.hpp"
#include "magmas/io/system_file.hpp"
#include "cli/cli_temp.hpp"
#include "support/cli_run.hpp"

namespace {

using ScriptRun = magmas::test::CliRun;

/// experiments/pipeline.sh ARGS, stdout and stderr merged.
ScriptRun pipeline(const std::string& args) {
  return magmas::test::run_shell("bash " + std::string(MAGMAS_SOURCE_DIR) + "/experiments/pipeline.sh " + args + " 2>&1");
}

// The temporary directories go when every test passed (one environment for the executable).
const auto* const kCleanUp = ::testing::AddGlobalTestEnvironment(new magmas::test::CliTempCleanUp);

std::string fresh_dir(const std::string& name) { return magmas::test::fresh_cli_dir(name); }

std::string text_of(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

nlohmann::json json_of(const std::string& path) {
  try {
    return nlohmann::json::parse(text_of(path));
  } catch (const std::exception& e) {
    ADD_FAILURE() << path << ": " << e.what();
    return nullptr;
  }
}

}  // namespace

TEST(Pipeline, SmallRunFromRecordsToController) {
  const std::string out = fresh_dir("small");
  const ScriptRun r = pipeline("--small --robots 2 --magmas " + std::string(MAGMAS_CLI) + " --out " + out);

  // 1. identify: a load file that loads, with the shipped records' beam (EI 51.3, rhoA 0.205).
  ASSERT_TRUE(std::filesystem::exists(out + "/identify/load.yaml")) << r.out;
  const auto load = magmas::io::load_load_file(out + "/identify/load.yaml");
  EXPECT_NEAR(load.EI, 51.3, 1e-3 * 51.3);
  EXPECT_NEAR(load.rhoA, 0.205, 1e-3 * 0.205);
  ASSERT_TRUE(load.identification.has_value());
  EXPECT_EQ(load.identification->sources.size(), 2u);  // both shipped records

  // 2. attach: the paper's system with the identified load and 2 robots.
  ASSERT_TRUE(std::filesystem::exists(out + "/attach/system.yaml")) << r.out;
  const auto system = magmas::io::load_system_file(out + "/attach/system.yaml");
  EXPECT_EQ(system.system.k(), 2);
  EXPECT_EQ(system.system.load.EI, load.EI);
  EXPECT_EQ(system.system.load.rhoA, load.rhoA);
  const auto attach = json_of(out + "/attach/attach.json");
  EXPECT_EQ(attach["load_file"], out + "/identify/load.yaml");
  const std::string summary = text_of(out + "/summary.md");
  EXPECT_NE(summary.find("| identify | 0 |"), std::string::npos) << summary;
  EXPECT_NE(summary.find("| attach | 0 |"), std::string::npos) << summary;

  // 3.-4. plan and bench on the attached system (k = 2: needs the planner and the benchmark
  // for k != 1).
  EXPECT_EQ(r.code, 0) << r.out;
  ASSERT_TRUE(std::filesystem::exists(out + "/plan/solution.json")) << r.out;
  const auto plan = json_of(out + "/plan/solution.json");
  EXPECT_EQ(plan["config"], out + "/attach/system.yaml");
  EXPECT_NE(plan["outcome"], "failure") << plan.dump(2);
  ASSERT_TRUE(std::filesystem::exists(out + "/bench/results.json")) << r.out;
  const auto bench = json_of(out + "/bench/results.json");
  ASSERT_FALSE(bench["runs"].empty());
  for (const auto& run : bench["runs"]) EXPECT_EQ(run["status"], "success") << run.dump();
  EXPECT_NE(summary.find("| bench | 0 |"), std::string::npos) << summary;
  EXPECT_NE(r.out.find("pipeline: done"), std::string::npos) << r.out;
}

TEST(Pipeline, StopsAtTheFirstFailingStepWithItsExitCode) {
  const std::string out = fresh_dir("failing");
  const ScriptRun r = pipeline("--small --length 0 --magmas " + std::string(MAGMAS_CLI) + " --out " + out);
  EXPECT_EQ(r.code, 2) << r.out;  // identify: bad input
  EXPECT_NE(r.out.find("[1/4] identify FAILED (exit code 2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--length"), std::string::npos) << r.out;  // identify's own message
  EXPECT_FALSE(std::filesystem::exists(out + "/attach")) << r.out;
  EXPECT_NE(text_of(out + "/summary.md").find("| identify | 2 |"), std::string::npos);
  const ScriptRun no_binary = pipeline("--small --magmas /nonexistent/magmas --out " + out);
  EXPECT_EQ(no_binary.code, 2);
  EXPECT_NE(no_binary.out.find("--magmas: '/nonexistent/magmas' is not an executable"), std::string::npos)
      << no_binary.out;
}

TEST(PlacementStudy, SmallRunPlansThreeSetUpsAndBenchesTheTwoRobotSystem) {
  // experiments/placement_study.sh --small: (a) the paper's robot at the tip, (b) one robot at
  // the attach optimum, (c) two robots at the attach optimum, each planned and tracked closed
  // loop; the four controllers on (c). Every table it collects is there.
  const std::string out = fresh_dir("placement");
  const ScriptRun r = magmas::test::run_shell("bash " + std::string(MAGMAS_SOURCE_DIR) +
                                              "/experiments/placement_study.sh --small --magmas " +
                                              std::string(MAGMAS_CLI) + " --out " + out + " 2>&1");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto one = magmas::io::load_system_file(out + "/attach1/system.yaml");
  ASSERT_EQ(one.system.k(), 1);
  EXPECT_LT(one.system.aerial_robots[0].position, one.system.load.length - 0.5);  // not the tip
  for (const char* d : {"a_tip", "b_one_optimum", "c_two_optimum"}) {
    const auto c = json_of(out + "/" + d + "/compare/compare.json");
    for (const char* run : {"paper", "plan"}) EXPECT_EQ(c["runs"][run]["status"], "success") << d << " " << run;
  }
  EXPECT_EQ(json_of(out + "/c_two_optimum/compare/compare.json")["runs"]["plan"]["peak_thrust_per_robot_n"].size(), 2u);
  const auto bench = json_of(out + "/c_bench/results.json");
  ASSERT_EQ(bench["runs"].size(), 4u);  // lqr, dlqr, mpc, nmpc on the pulse scenario
  const std::string summary = text_of(out + "/summary.md");
  for (const char* h : {"## a_tip", "## b_one_optimum", "## c_two_optimum", "## LQR / MPC / NMPC on (c)"})
    EXPECT_NE(summary.find(h), std::string::npos) << h << "\n" << summary;
}
