// `magmas` verbs end to end: the JSON contract of `dynamics` checked against
// the library (an independent path: parse, build, evaluate), exit codes and
// error messages naming the key, flag or file.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "magmas/model/dynamics.hpp"
#include "support/cli_run.hpp"

namespace {

using magmas::test::CliRun;
using magmas::test::paper_yaml;

CliRun run(const std::string& args, bool merge_stderr = true) { return magmas::test::run_cli(args, merge_stderr); }

TEST(Cli, EveryVerbHasHelp) {
  for (const char* verb :
       {"modes", "dynamics", "simulate", "controllability", "paper", "identify", "attach", "plan", "bench lqr-vs-mpc"}) {
    const CliRun r = run(std::string(verb) + " --help");
    EXPECT_EQ(r.code, 0) << verb;
    EXPECT_NE(r.out.find("--json"), std::string::npos) << verb << ": " << r.out;
  }
}

TEST(Cli, BenchLqrVsMpcJsonAndBadNames) {
  // 0.5 s of the tip-bound scenario (no pulse yet) for mpc and nmpc: the JSON contract.
  const CliRun r = run("bench lqr-vs-mpc --config " + paper_yaml() +
                           " --scenarios tip-bound --controllers mpc,nmpc --duration 0.5 --no-figures --out '' --json",
                       false);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["runs"].size(), 2u);
  for (const auto& run : j["runs"]) {
    EXPECT_EQ(run["status"], "success") << run.dump();
    for (const char* key : {"rms_tip_deflection_m", "solve_time_median_s", "missed_deadlines", "real_time_factor",
                            "peak_torque_nm", "time_above_tip_bound_s"})
      EXPECT_TRUE(run.contains(key)) << key;
  }
  EXPECT_EQ(j["runs"][1]["controller"], "nmpc");
  EXPECT_EQ(j["runs"][1]["solves"], 10);  // 0.5 s at 20 Hz
  const CliRun bad = run("bench lqr-vs-mpc --config " + paper_yaml() + " --controllers ilqr --out ''");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("unknown controller 'ilqr'"), std::string::npos) << bad.out;
  EXPECT_NE(bad.out.find("nmpc"), std::string::npos) << bad.out;  // the valid names are listed
}

TEST(Cli, BenchRunsTheRealTimeIterationAtEveryRate) {
  // 0.5 s of the pulse scenario's opening (the pulse comes later) for rti at 100, 200 and 500 Hz.
  for (int rate : {100, 200, 500}) {
    SCOPED_TRACE("rate " + std::to_string(rate));
    const CliRun r = run("bench lqr-vs-mpc --config " + paper_yaml() + " --scenarios tracking --controllers rti " +
                             "--rti-rate " + std::to_string(rate) + " --duration 0.5 --no-figures --out '' --json",
                         false);
    ASSERT_EQ(r.code, 0) << r.out;
    const auto j = nlohmann::json::parse(r.out);
    ASSERT_EQ(j["runs"].size(), 1u);
    const auto& run0 = j["runs"][0];
    EXPECT_EQ(run0["status"], "success") << run0.dump();
    EXPECT_EQ(run0["controller"], "rti");
    EXPECT_EQ(run0["law_rate_hz"], rate);
    EXPECT_EQ(run0["solves"], rate / 2 - 1);  // the start-up tick is not counted
    EXPECT_GT(run0["preparation_time_median_s"].get<double>(), 0.0);
    EXPECT_GT(run0["feedback_time_median_s"].get<double>(), 0.0);
    EXPECT_EQ(run0["qp_failures"], 0);
  }
  const CliRun bad = run("bench lqr-vs-mpc --config " + paper_yaml() + " --controllers rti --rti-rate 0 --out ''");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("--rti-rate: '0'"), std::string::npos) << bad.out;
}

TEST(Cli, DynamicsJsonMatchesTheLibrary) {
  const CliRun r = run("dynamics --config " + paper_yaml() + " --q 0.3,-0.5,0.2,0.01,0.002 --qd 0.1,0.2,0,0.3,0 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"mass_matrix", "coriolis", "gravity", "stiffness", "kinetic_energy", "potential_gravity",
                          "potential_elastic", "tip_position"})
    ASSERT_TRUE(j.contains(key)) << key;
  const magmas::MagmasModel model = magmas::MagmasModel::build(magmas::paper_system());
  Eigen::VectorXd q(5), qd(5);
  q << 0.3, -0.5, 0.2, 0.01, 0.002;
  qd << 0.1, 0.2, 0.0, 0.3, 0.0;
  magmas::MagmasData<double> d(model);
  magmas::compute_mass_matrix<double>(model, d, q);
  for (int r_ = 0; r_ < 5; ++r_)
    for (int c = 0; c < 5; ++c) EXPECT_NEAR(j["mass_matrix"][r_][c].get<double>(), d.mass_matrix(r_, c), 1e-9);
  magmas::compute_coriolis<double>(model, d, q, qd);
  magmas::compute_gravity<double>(model, d, q);
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(j["coriolis"][i].get<double>(), d.coriolis(i), 1e-9);
    EXPECT_NEAR(j["gravity"][i].get<double>(), d.gravity(i), 1e-9);
  }
  EXPECT_NEAR(j["stiffness"][3][3].get<double>(), model.stiffness_diag()(0), 1e-9);
  EXPECT_EQ(j["stiffness"].size(), 5u);
  const Eigen::Vector2d tip = magmas::load_point_position<double>(model, d, q, model.load_length());
  EXPECT_NEAR(j["tip_position"][0].get<double>(), tip(0), 1e-9);
  EXPECT_NEAR(j["tip_position"][1].get<double>(), tip(1), 1e-9);
}

TEST(Cli, WrongVectorSizeNamesTheFlag) {
  const CliRun r = run("dynamics --config " + paper_yaml() + " --q 0.1,0.2");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("--q"), std::string::npos) << r.out;
}

TEST(Cli, BadConfigNamesTheKeyAndValue) {
  const std::string path = (std::filesystem::temp_directory_path() / "magmas_test_cli_bad.yaml").string();
  {
    std::ifstream in(paper_yaml());
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    text.replace(text.find("EI: 51.3"), 8, "EI: -1.0");
    std::ofstream(path) << text;
  }
  const CliRun r = run("dynamics --config " + path);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("load.EI"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("-1"), std::string::npos) << r.out;
  std::filesystem::remove(path);
}

TEST(Cli, ControllabilityJsonHasTheoremConditions) {
  const CliRun r = run("controllability --config " + paper_yaml() + " --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["rank"].get<int>(), 4);
  for (const char* c : {"design", "control", "physical"}) EXPECT_TRUE(j["conditions"][c].contains("value")) << c;
  EXPECT_GT(j["gramian_min_eig"].get<double>(), 0.0);
}

}  // namespace
