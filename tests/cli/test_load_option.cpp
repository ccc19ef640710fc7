// One path from a record to a controller, end to end through the `magmas` executable:
// `identify --out` writes a load.yaml that reads back as the fit; `--load` on every verb that
// takes --config replaces the load (and says so, `load_file` in --json); a bad load file exits
// 2 naming the file and the key; `attach --out` writes a system.yaml that every verb loads.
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

using magmas::test::CliRun;
using magmas::test::paper_yaml;
using nlohmann::json;

CliRun run(const std::string& args, bool merge_stderr = true) { return magmas::test::run_cli(args, merge_stderr); }

std::string temp_dir(const std::string& name) {
  const std::string dir = magmas::test::fresh_cli_dir(name);
  std::filesystem::create_directories(dir);
  return dir;
}

std::string write(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

std::string data(const std::string& file) { return std::string(MAGMAS_SOURCE_DIR) + "/experiments/data/" + file; }

// A load unlike the paper's (EI and rhoA x 1.2, 0.9; 3 damping ratios for the paper's 2 modes).
const char* kLoad =
    "load:\n  length: 2.6\n  EI: 61.56\n  rhoA: 0.1845\n  modes: 3\n  damping_ratio: [0.011, 0.022, 0.033]\n"
    "  clamp_angle: 0.7\n";

}  // namespace

TEST(CliLoad, IdentifiedLoadYamlReadsBackAsTheFit) {
  const std::string out = temp_dir("identify");
  const CliRun r = run("identify --length 2.5 --data " + data("tap_tip0.5kg.csv") + " --tip-mass 0.5 --data " +
                           data("tap_tip1kg.csv") + " --tip-mass 1 --bootstrap 5 --no-figures --json --out " + out,
                       false);
  ASSERT_EQ(r.code, 0) << r.out;
  const json j = json::parse(r.out);
  const auto f = magmas::io::load_load_file(out + "/load.yaml");
  EXPECT_EQ(f.length, 2.5);
  EXPECT_EQ(f.EI, j["EI"].get<double>());  // exactly: both carry every digit
  EXPECT_EQ(f.rhoA, j["rhoA"].get<double>());
  ASSERT_EQ(f.damping_ratio.size(), 2u);  // --modes 2 (default)
  // The damping ratios are the records' weighted means: between the two records' values.
  for (std::size_t i = 0; i < 2; ++i) {
    const double a = j["records"][0]["peaks"][i]["damping_ratio"].get<double>();
    const double b = j["records"][1]["peaks"][i]["damping_ratio"].get<double>();
    EXPECT_GE(f.damping_ratio[i], std::min(a, b)) << i;
    EXPECT_LE(f.damping_ratio[i], std::max(a, b)) << i;
  }
  ASSERT_TRUE(f.identification.has_value());
  EXPECT_EQ(f.identification->EI_sigma, j["EI_sigma"].get<double>());
  EXPECT_EQ(f.identification->rhoA_sigma, j["rhoA_sigma"].get<double>());
  EXPECT_EQ(f.identification->correlation, j["correlation"].get<double>());
  EXPECT_EQ(f.identification->status, "ok");
  ASSERT_EQ(f.identification->sources.size(), 2u);
  EXPECT_EQ(f.identification->sources[1].file, data("tap_tip1kg.csv"));
  EXPECT_EQ(f.identification->sources[1].tip_mass, 1.0);
  // It applies to the paper's config: the identified EI, rhoA in `modes --json`.
  const CliRun m = run("modes --load " + out + "/load.yaml --json", false);
  ASSERT_EQ(m.code, 0) << m.out;
  EXPECT_EQ(json::parse(m.out)["EI"].get<double>(), f.EI);
}

TEST(CliLoad, FailedFitWritesNoLoadYaml) {
  const std::string out = temp_dir("identify_failed");
  write(out + "/load.yaml", kLoad);  // an earlier run's
  write(out + "/.magmas-output", "magmas identify\n");  // published by it (studies/output_folder.hpp)
  const CliRun r = run("identify --length 2.5 --frequencies 1e-9,1e9 --tip-mass 1 --out " + out);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_FALSE(std::filesystem::exists(out + "/load.yaml")) << r.out;
  EXPECT_TRUE(std::filesystem::exists(out + "/identify.json"));
  const CliRun bare = run("identify --length 2.5 --frequencies 1.44,8.98 --out " + out);  // not identifiable
  EXPECT_EQ(bare.code, 0) << bare.out;
  EXPECT_FALSE(std::filesystem::exists(out + "/load.yaml"));
}

TEST(CliLoad, EveryVerbWithConfigTakesLoadAndSaysSo) {
  const std::string dir = temp_dir("verbs");
  const std::string load = write(dir + "/load.yaml", kLoad);
  const std::string out = dir + "/out";
  // Each verb that takes --config, with small sizes; its --json must carry load_file.
  const std::vector<std::string> verbs{
      "modes",
      "dynamics",
      "simulate --duration 0.01 --out " + out,
      "controllability",
      "attach --robots 1 --evaluations 60 --no-figures",
      "paper --duration 0.05 --no-figures --out " + out,
      "plan --task " + std::string(MAGMAS_SOURCE_DIR) + "/experiments/tasks/rest_to_rest.yaml --intervals 4 "
      "--no-figure --out " + out,
      "bench lqr-vs-mpc --duration 0.05 --scenarios tracking --controllers lqr --no-figures --out " + out};
  for (const auto& verb : verbs) {
    SCOPED_TRACE(verb);
    const CliRun help = run(verb.substr(0, verb.find(" --")) + " --help");
    EXPECT_NE(help.out.find("--load"), std::string::npos) << help.out;
    const CliRun with = run(verb + " --load " + load + " --json", false);
    // plan may fail to converge in 4 intervals on this load (exit 1); its JSON is printed either way.
    ASSERT_TRUE(with.code == 0 || (with.code == 1 && verb.rfind("plan", 0) == 0)) << with.code << with.out;
    const json j = json::parse(with.out);
    EXPECT_EQ(j["load_file"], load);
    const CliRun without = run(verb + " --json", false);
    ASSERT_TRUE(without.code == 0 || (without.code == 1 && verb.rfind("plan", 0) == 0)) << without.out;
    EXPECT_TRUE(json::parse(without.out)["load_file"].is_null());
    const CliRun human = run(verb + " --load " + load, false);
    EXPECT_NE(human.out.find("load from " + load + " (--load): length 2.6 m, EI 61.56 N m^2, rhoA 0.1845 kg/m, "
                             "damping_ratio [0.011, 0.022]; modes (2) and clamp_angle (0 rad) from " +
                             paper_yaml()),
              std::string::npos)
        << human.out;
  }
}

TEST(CliLoad, LoadReplacesTheFourFieldsKeepsModesAndClampAngle) {
  const std::string dir = temp_dir("fields");
  const std::string load = write(dir + "/load.yaml", kLoad);
  const CliRun r = run("modes --load " + load + " --json", false);
  ASSERT_EQ(r.code, 0) << r.out;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["length"].get<double>(), 2.6);
  EXPECT_EQ(j["EI"].get<double>(), 61.56);
  EXPECT_EQ(j["rhoA"].get<double>(), 0.1845);
  EXPECT_EQ(j["frequencies_hz"].size(), 2u);  // the config's 2 modes, not the file's 3
  // The clamp angle stays the config's 0: the end effector and the load tip at q = 0 lie on
  // the x axis (the file's 0.7 rad would lift the tip by 2.6 sin 0.7 = 1.67 m).
  const CliRun d = run("dynamics --load " + load + " --json", false);
  ASSERT_EQ(d.code, 0) << d.out;
  const json jd = json::parse(d.out);
  EXPECT_NEAR(jd["tip_position"][0].get<double>(), 1.2 + 2.6, 1e-9);
  EXPECT_NEAR(jd["tip_position"][1].get<double>(), 0.0, 1e-9);
  // The damping ratios: D = diag(2 zeta_i omega_i) of the first 2 of the file's 3.
  const double w1 = 2 * M_PI * j["frequencies_hz"][0].get<double>();
  EXPECT_NEAR(jd["damping"][3][3].get<double>(), 2 * 0.011 * w1, 1e-9 * w1);
}

TEST(CliLoad, BadLoadFileExitsTwoNamingFileAndKey) {
  const std::string dir = temp_dir("bad");
  struct Case {
    std::string name, text, expected;
  };
  const std::vector<Case> cases{
      {"missing", "load:\n  length: 2.5\n  EI: 51.3\n  damping_ratio: 0.01\n", "missing required key `rhoA`"},
      {"negative", "load:\n  length: 2.5\n  EI: -51.3\n  rhoA: 0.205\n  damping_ratio: 0.01\n",
       ":3: key `load.EI`: expected a positive number, found '-51.3'"},
      {"unknown", "load:\n  length: 2.5\n  EI: 51.3\n  rhoa: 0.205\n  damping_ratio: 0.01\n",
       ":4: key `load.rhoa`: unknown key `rhoa` (did you mean `rhoA`?)"},
      {"few_damping", "load:\n  length: 2.5\n  EI: 51.3\n  rhoA: 0.205\n  damping_ratio: [0.01]\n  modes: 1\n",
       "key `load.damping_ratio`: 1 damping ratio(s) [0.01] for the 2 modes of"}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = write(dir + "/" + c.name + ".yaml", c.text);
    for (const std::string verb : {"modes", "attach --robots 2", "plan --task x.yaml", "bench lqr-vs-mpc"}) {
      const CliRun r = run(verb + " --load " + path);
      EXPECT_EQ(r.code, 2) << verb << ": " << r.out;
      EXPECT_NE(r.out.find(path), std::string::npos) << verb << ": " << r.out;
      EXPECT_NE(r.out.find(c.expected), std::string::npos) << verb << ": " << r.out;
    }
  }
  const CliRun missing = run("dynamics --load " + dir + "/none.yaml");
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.out.find(dir + "/none.yaml: cannot open the load file"), std::string::npos) << missing.out;
  const CliRun both = run("modes --load " + dir + "/none.yaml --EI 3");
  EXPECT_EQ(both.code, 2);
  EXPECT_NE(both.out.find("--config/--load cannot be combined with --EI"), std::string::npos) << both.out;
}

TEST(CliAttachSystem, SystemYamlIsTheInputWithTheRobotsAtTheOptimum) {
  const std::string dir = temp_dir("attach");
  // A config with gains and torque limits of its own, and the load of a load file.
  std::ifstream in(paper_yaml());
  std::string config((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  config += "control:\n  Ke: [300, 310, 90]\n  lqr_r_thrust: 0.002\n  elbow: -1\n";
  config.replace(config.find("  links:"), 8, "  torque_limit: [150, 100, 50]\n  links:");
  const std::string config_path = write(dir + "/config.yaml", config);
  const std::string load = write(dir + "/load.yaml", kLoad);
  const CliRun r = run("attach --config " + config_path + " --load " + load +
                           " --robots 2 --masses 0.8,1.2 --evaluations 200 --no-figures --json --out " + dir + "/out",
                       false);
  ASSERT_EQ(r.code, 0) << r.out;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["system_file"], dir + "/out/system.yaml");
  EXPECT_EQ(j["load_file"], load);
  const auto input = magmas::io::load_system_file(config_path, load);
  const auto s = magmas::io::load_system_file(dir + "/out/system.yaml");
  ASSERT_EQ(s.system.k(), 2);
  for (int r_ = 0; r_ < 2; ++r_) {
    EXPECT_EQ(s.system.aerial_robots[r_].position, j["positions"][r_].get<double>()) << r_;
    EXPECT_EQ(s.system.aerial_robots[r_].mass, r_ == 0 ? 0.8 : 1.2) << r_;
    EXPECT_EQ(s.system.aerial_robots[r_].thrust_max, 3 * s.system.aerial_robots[r_].mass * 9.81) << r_;
  }
  // Everything else is the input's: the identified load, the arm, the gains.
  EXPECT_EQ(s.system.load.EI, 61.56);
  EXPECT_EQ(s.system.load.length, 2.6);
  EXPECT_EQ(s.system.load.modes, input.system.load.modes);
  EXPECT_EQ(s.system.load.damping_ratio, input.system.load.damping_ratio);
  EXPECT_EQ(s.system.torque_limit, input.system.torque_limit);
  EXPECT_EQ(s.system.links[2].inertia, input.system.links[2].inertia);
  EXPECT_EQ(s.gains.Ke, input.gains.Ke);
  EXPECT_EQ(s.gains.lqr_r_thrust, 0.002);
  EXPECT_EQ(s.gains.elbow, -1);
  EXPECT_EQ(s.gains.De, input.gains.De);
  // Every verb loads it: the modal model with the robots where attach put them.
  const CliRun m = run("modes --config " + dir + "/out/system.yaml --json", false);
  ASSERT_EQ(m.code, 0) << m.out;
  const json jm = json::parse(m.out);
  ASSERT_EQ(jm["masses"].size(), 2u);
  EXPECT_EQ(jm["masses"][1]["position"].get<double>(), j["positions"][1].get<double>());
  const CliRun c = run("controllability --config " + dir + "/out/system.yaml --json", false);
  ASSERT_EQ(c.code, 0) << c.out;
  EXPECT_EQ(json::parse(c.out)["rank"].get<int>(), 4);  // the optimum satisfies Theorem 1
}

TEST(CliAttachSystem, ConfigRobotsKeepTheirThrustLimits) {
  const std::string dir = temp_dir("attach_limits");
  std::ifstream in(paper_yaml());
  std::string config((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  config.replace(config.find("{mass: 1.0, position: 2.5}"), 26,
                 "{mass: 1.0, position: 2.5, thrust_min: 1, thrust_max: 12}");
  const std::string config_path = write(dir + "/config.yaml", config);
  const CliRun r = run("attach --config " + config_path + " --robots 2 --evaluations 100 --no-figures --out " + dir +
                       "/out");  // not `dir`: it holds the config, and a run replaces its --out whole
  ASSERT_EQ(r.code, 0) << r.out;
  const auto s = magmas::io::load_system_file(dir + "/out/system.yaml");
  ASSERT_EQ(s.system.k(), 2);
  for (const auto& robot : s.system.aerial_robots) {
    EXPECT_EQ(robot.mass, 1.0);
    EXPECT_EQ(robot.thrust_min, 1.0);
    EXPECT_EQ(robot.thrust_max, 12.0);
  }
}
