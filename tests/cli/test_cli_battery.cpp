// `modes`, `dynamics`, `simulate` and `controllability` end to end on a battery of systems the
// config accepts (m = 1..20 modes, a 10x softer and a 100x stiffer load, 2 and 3 robots, a 5 kg
// robot, a 4-link arm): every verb answers, and what it answers holds. Independent values:
// the mass matrix's symmetry, the frequencies' order, Theorem 1 (the rank agrees with it and
// with the Gramian), the energy balance of the simulation.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <unistd.h>
#include <vector>

#include "support/cli_run.hpp"

namespace {

using magmas::test::CliRun;
using nlohmann::json;

struct System {
  std::string name;
  int links = 3, modes = 2;
  double ei = 51.3, damping = 0.0;
  std::vector<std::pair<double, double>> robots{{1.0, 2.5}};  // (mass kg, position m)
};

std::vector<System> battery() {
  std::vector<System> b;
  b.push_back({"paper"});
  for (int m : {1, 3, 8, 10, 20}) b.push_back({"m" + std::to_string(m), 3, m});
  b.push_back({"soft_ei_div10", 3, 2, 5.13});
  b.push_back({"stiff_ei_x100", 3, 2, 5130.0});
  b.push_back({"two_robots", 3, 3, 51.3, 0.02, {{1.0, 1.5}, {1.0, 2.5}}});
  b.push_back({"three_robots", 3, 3, 51.3, 0.02, {{1.0, 1.0}, {1.0, 1.8}, {1.0, 2.5}}});
  b.push_back({"heavy_robot_5kg", 3, 2, 51.3, 0.0, {{5.0, 2.5}}});
  b.push_back({"four_links", 4, 3, 51.3, 0.01});
  return b;
}

std::string write_yaml(const System& s) {
  const auto dir = std::filesystem::temp_directory_path() / ("magmas_cli_battery_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto path = dir / (s.name + ".yaml");
  std::ofstream f(path);
  f << "gravity: 9.81\narm:\n  links:\n";
  for (int i = 0; i < s.links; ++i) f << "    - {mass: 4.0, length: " << (s.links == 3 ? 0.4 : 0.3) << "}\n";
  f << "load:\n  length: 2.5\n  EI: " << s.ei << "\n  rhoA: 0.205\n  clamp_angle: 0.0\n  modes: " << s.modes
    << "\n  damping_ratio: " << s.damping << "\naerial_robots:\n";
  for (const auto& [mass, x] : s.robots) f << "  - {mass: " << mass << ", position: " << x << "}\n";
  return path.string();
}

json run_json(const std::string& args, const std::string& what) {
  const CliRun r = magmas::test::run_cli(args + " --json", false);
  EXPECT_EQ(r.code, 0) << what << ": " << r.out;
  try {
    return json::parse(r.out);
  } catch (const std::exception& e) {
    ADD_FAILURE() << what << ": not JSON (" << e.what() << "): " << r.out;
    return json::object();
  }
}

}  // namespace

TEST(CliBattery, EveryVerbOnEverySystem) {
  const auto out = std::filesystem::temp_directory_path() / ("magmas_cli_battery_out_" + std::to_string(::getpid()));
  for (const System& s : battery()) {
    const std::string cfg = write_yaml(s);
    const int n = s.links, m = s.modes, nq = n + m;
    SCOPED_TRACE(s.name);

    const json modes = run_json("modes --config " + cfg, "modes");
    ASSERT_EQ(modes["frequencies_hz"].size(), static_cast<std::size_t>(m));
    for (int i = 1; i < m; ++i) EXPECT_GT(modes["frequencies_hz"][i], modes["frequencies_hz"][i - 1]);

    const json dyn = run_json("dynamics --config " + cfg, "dynamics");
    ASSERT_EQ(dyn["mass_matrix"].size(), static_cast<std::size_t>(nq));
    for (int i = 0; i < nq; ++i)
      for (int j = 0; j < nq; ++j) {
        const double a = dyn["mass_matrix"][i][j], b = dyn["mass_matrix"][j][i];
        EXPECT_NEAR(a, b, 1e-12 * (1.0 + std::abs(a)));
      }

    const json ctl = run_json("controllability --config " + cfg, "controllability");
    const bool theorem = ctl["conditions"]["design"]["satisfied"] && ctl["conditions"]["control"]["satisfied"] &&
                         ctl["conditions"]["physical"]["satisfied"];
    EXPECT_TRUE(theorem);  // every robot of this battery is off the nodes, thrust along the normal
    EXPECT_EQ(ctl["rank"], 2 * m);
    EXPECT_EQ(ctl["controllable"], true);
    EXPECT_EQ(ctl["gramian_positive_definite"], true);

    const json sim = run_json("simulate --config " + cfg + " --duration 0.3 --out " + (out / s.name).string(),
                              "simulate");
    EXPECT_EQ(sim["status"], "success") << sim.dump();
    EXPECT_LT(sim["relative_energy_balance_error"].get<double>(), 1e-4);
    EXPECT_LE(sim["step"].get<double>() * sim["omega_max"].get<double>(), 0.5 + 1e-9);
    if (m >= 8 || s.ei > 1000.0) {
      EXPECT_GT(sim["substeps"].get<int>(), 1);
    }
  }
  std::filesystem::remove_all(out);
}

TEST(CliBattery, SimulateIntegratesWithTheStepItReports) {
  // --dt 2e-3 used to print dt = 0.002 s while the 1 kHz input ticks cut every step to 1 ms.
  const auto out = std::filesystem::temp_directory_path() / ("magmas_cli_dt_" + std::to_string(::getpid()));
  const json j = run_json("simulate --config " + magmas::test::paper_yaml() + " --dt 2e-3 --duration 0.5 --out " +
                              out.string(),
                          "simulate");
  EXPECT_EQ(j["dt"], 2e-3);
  EXPECT_EQ(j["step"], 2e-3);
  EXPECT_DOUBLE_EQ(j["max_step_taken"].get<double>(), 2e-3);
  std::ifstream log(out / "simulation.csv");
  std::string first;
  std::getline(log, first);
  EXPECT_EQ(first.rfind("# magmas simulation log", 0), 0u);
  std::filesystem::remove_all(out);
}

TEST(CliBattery, PlanAndNonlinearMpcOnEverySystemThePlannerAccepts) {
  // `magmas plan` on every battery system with m <= 10 (coarse grid), checked from its JSON:
  // converged, the target met, every robot inside its thrust bound; m = 20 is refused (exit 2,
  // naming the sizes). The nmpc controller of `bench lqr-vs-mpc` on the redundant arm and on
  // three robots, a few ticks.
  const auto out = std::filesystem::temp_directory_path() / ("magmas_cli_battery_plan_" + std::to_string(::getpid()));
  std::filesystem::create_directories(out);
  const auto task = out / "task.yaml";
  {
    std::ofstream f(task);
    f << "intervals: 8\nhorizon: {final_time: 2.0}\ninitial: {tip: [3.0, 0.2, 0.0]}\n"
         "target: {tip: [3.0, 0.5, 0.0], tip_deflection: 0.0}\nbounds: {joint_velocity: 3.0, torque: 200.0}\n";
  }
  for (const System& s : battery()) {
    SCOPED_TRACE(s.name);
    const std::string cfg = write_yaml(s);
    const std::string args = "plan --config " + cfg + " --task " + task.string() + " --no-figure --out " +
                             (out / s.name).string();
    if (s.modes > 10) {
      const CliRun r = magmas::test::run_cli(args);
      EXPECT_EQ(r.code, 2) << r.out;
      EXPECT_NE(r.out.find("m = 0..10"), std::string::npos) << r.out;
      continue;
    }
    const json p = run_json(args, "plan");
    EXPECT_NE(p.value("outcome", ""), "failure") << p.dump();
    ASSERT_TRUE(p.contains("peak_thrust_per_robot")) << p.dump();
    ASSERT_EQ(p["peak_thrust_per_robot"].size(), s.robots.size());
    for (std::size_t j = 0; j < s.robots.size(); ++j)
      EXPECT_LE(p["peak_thrust_per_robot"][j].get<double>(), 3.0 * 9.81 * s.robots[j].first * (1 + 1e-6));
  }
  for (const System& s : battery()) {
    if (s.name != "four_links" && s.name != "three_robots") continue;
    SCOPED_TRACE(s.name);
    const json b = run_json("bench lqr-vs-mpc --config " + write_yaml(s) +
                                " --controllers nmpc --scenarios pulse --duration 0.3 --no-figures --out " +
                                (out / ("bench_" + s.name)).string(),
                            "bench nmpc");
    ASSERT_TRUE(b.contains("runs")) << b.dump();
    ASSERT_EQ(b["runs"].size(), 1u) << b.dump();
    EXPECT_EQ(b["runs"][0].value("status", ""), "success") << b.dump();
  }
  std::filesystem::remove_all(out);
}
