// `magmas paper` and `magmas bench lqr-vs-mpc` on a battery of systems the
// config accepts (1, 2 and 3 robots, 1 and 3 modes, a stiff and a soft load,
// a 5 kg robot), short runs with a pulse at 1 s. Checked against independent
// values: per-robot thrust extremes and bound-violation times recomputed from
// the simulator's own CSV log, the feedforward at t = 0 against the static
// equilibrium it must satisfy (zero tip deflection, least norm), settling
// against analytic signals; and the CLI on a 3-robot load (exit codes, JSON
// shapes).
#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "support/csv_log.hpp"
#include "magmas/control/magmas_controllers.hpp"
#include "magmas/core/error.hpp"
#include "magmas/model/dynamics.hpp"
#include "studies/gnuplot.hpp"
#include "studies/lqr_vs_mpc.hpp"
#include "studies/paper_study.hpp"
#include "support/cli_run.hpp"

namespace {

namespace fs = std::filesystem;
using magmas::SystemConfig;

struct NamedSystem {
  std::string name;
  SystemConfig config;
};
/// GoogleTest prints the name instead of the bytes.
void PrintTo(const NamedSystem& s, std::ostream* os) { *os << s.name; }

SystemConfig with_robots(SystemConfig c, const std::vector<double>& positions, double mass = 1.0) {
  c.aerial_robots.clear();
  for (double x : positions) c.aerial_robots.push_back({mass, x, 0.0, 3.0 * mass * 9.81});
  return c;
}

SystemConfig with_modes(SystemConfig c, int m) {
  c.load.modes = m;
  c.load.damping_ratio.assign(static_cast<std::size_t>(m), 0.0);
  return c;
}

/// The battery; every system is valid for the paper's controllers (n = 3).
std::vector<NamedSystem> battery() {
  const SystemConfig paper = magmas::paper_system();
  std::vector<NamedSystem> out;
  out.push_back({"k1_tip", paper});
  out.push_back({"k2_1.5_2.5", with_robots(paper, {1.5, 2.5})});
  out.push_back({"k3_1.0_1.8_2.5", with_robots(paper, {1.0, 1.8, 2.5})});
  out.push_back({"m1", with_modes(paper, 1)});
  out.push_back({"m3_k2", with_modes(with_robots(paper, {1.5, 2.5}), 3)});
  {
    SystemConfig c = paper;
    c.load.EI *= 100.0;
    out.push_back({"ei_x100", c});
  }
  {
    SystemConfig c = paper;
    c.load.EI /= 10.0;
    out.push_back({"ei_div10", c});
  }
  out.push_back({"robot_5kg", with_robots(paper, {2.5}, 5.0)});
  for (auto& s : out) s.config.source = s.name;
  return out;
}

using magmas::test::Csv;
using magmas::test::read_csv;

std::string temp_dir(const std::string& name) {
  const std::string dir = (fs::temp_directory_path() / ("magmas_test_battery_" + name)).string();
  fs::remove_all(dir);
  return dir;
}

/// The feedforward lambda at the paper's initial state must hold the tip
/// undeflected, c (B_d lambda - g_d) = 0 with c = Phi(L)^T K^-1, with the least
/// norm (lambda parallel to (c B_d)^T): checked from the model's gravity and
/// input matrix, not through the controller.
void expect_static_feedforward(const SystemConfig& cfg, const std::vector<double>& lambda) {
  const magmas::MagmasModel model = magmas::MagmasModel::build(cfg);
  const magmas::control::ControlGains gains;  // the studies' default gains
  const magmas::control::EightShapedTrajectory reference(gains.nominal_pose);
  const magmas::sim::SimState x0 = magmas::studies::paper_initial_state(model, reference(0.0), gains.elbow);
  magmas::MagmasData<double> d(model);
  magmas::compute_gravity(model, d, x0.q);
  magmas::compute_input_matrix(model, d, x0.q, x0.theta_ar);
  const int n = model.n(), m = model.m(), k = model.k();
  ASSERT_EQ(lambda.size(), static_cast<std::size_t>(k));
  Eigen::VectorXd c = model.phi_tip().cwiseQuotient(model.stiffness_diag());
  const Eigen::MatrixXd Bd = d.input_matrix.block(n, n, m, k);
  const Eigen::VectorXd gd = d.gravity.tail(m);
  const Eigen::RowVectorXd cB = c.transpose() * Bd;
  const Eigen::VectorXd lam = Eigen::Map<const Eigen::VectorXd>(lambda.data(), k);
  EXPECT_NEAR(cB.dot(lam), c.dot(gd), 1e-9 * std::abs(c.dot(gd)));
  const Eigen::VectorXd along = cB.transpose() * (cB.dot(lam) / cB.squaredNorm());
  EXPECT_LT((lam - along).norm(), 1e-9 * lam.norm());
}

TEST(StudySettling, ARunEndingBeforeTheResponseSettlesIsNotSettled) {
  // Undamped unit response sin(2 pi t) after a pulse at 1 s; the run ends at 3 s,
  // the next pulse (5 s) is after the end. A window running to the next pulse
  // would see the last exceedance (~3 s) more than a second before its end and
  // report the 2 s left in the run as a settling time.
  std::vector<double> t, w, base;
  for (int i = 0; i < 3000; ++i) {
    t.push_back(1e-3 * i);
    base.push_back(0.0);
    w.push_back(t.back() >= 1.0 ? std::sin(2.0 * M_PI * t.back()) : 0.0);
  }
  std::vector<double> peaks;
  std::vector<bool> applied;
  const auto s = magmas::studies::settling_times(t, w, base, {1.0, 5.0}, 3.0, 0.05, true, &peaks, &applied);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_FALSE(s[0].has_value());
  EXPECT_FALSE(s[1].has_value());
  ASSERT_EQ(applied.size(), 2u);
  EXPECT_TRUE(applied[0]);
  EXPECT_FALSE(applied[1]);
  EXPECT_NEAR(peaks[0], 1.0, 1e-6);
  EXPECT_EQ(magmas::studies::settling_text(s[0], applied[0]), "not settled");
  EXPECT_EQ(magmas::studies::settling_text(s[1], applied[1]), "not applied");
}

TEST(StudySettling, ADecayingResponseSettlesAtItsEnvelopeTime) {
  // dw = exp(-5 (t - 1)) cos(40 pi (t - 1)) after 1 s, a 10 s run: the last time
  // |dw| > 5 % of its peak 1 is just before the envelope crosses 0.05, ln(20)/5 s.
  std::vector<double> t, w, base;
  for (int i = 0; i < 10000; ++i) {
    const double ti = 1e-3 * i, tau = ti - 1.0;
    t.push_back(ti);
    base.push_back(0.01 * std::sin(ti));  // a common part the difference removes
    w.push_back(base.back() + (tau >= 0.0 ? std::exp(-5.0 * tau) * std::cos(40.0 * M_PI * tau) : 0.0));
  }
  std::vector<bool> applied;
  const auto s = magmas::studies::settling_times(t, w, base, {1.0}, 10.0, 0.05, true, nullptr, &applied);
  ASSERT_TRUE(s[0].has_value());
  EXPECT_LE(*s[0], std::log(20.0) / 5.0);
  EXPECT_GT(*s[0], std::log(20.0) / 5.0 - 0.026);  // within a half period (25 ms) of the envelope
  EXPECT_TRUE(applied[0]);
}

/// One test per system of the battery.
class Battery : public ::testing::TestWithParam<NamedSystem> {};
std::string system_name(const ::testing::TestParamInfo<NamedSystem>& info) {
  std::string name = info.param.name;
  for (char& ch : name)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return name;
}

TEST_P(Battery, PaperPerRobotThrustMatchesTheSimulatorLog) {
  {
    const NamedSystem& sys = GetParam();
    const std::string dir = temp_dir("paper_" + sys.name);
    magmas::studies::PaperStudyOptions o;
    o.out_dir = dir;
    o.duration = 2.0;
    o.pulse_times = {1.0};
    o.log_rate = 1000.0;  // one row per control tick: the log sees every applied thrust
    o.figures = false;
    const auto r = magmas::studies::run_paper_study(sys.config, o);
    const std::size_t k = sys.config.aerial_robots.size();
    ASSERT_EQ(r.runs.size(), 6u);
    for (const auto& m : r.runs) {
      SCOPED_TRACE(m.log_file);
      EXPECT_EQ(m.status, "success") << m.message;
      ASSERT_EQ(m.peak_thrust.size(), k);
      ASSERT_EQ(m.min_thrust.size(), k);
      ASSERT_EQ(m.thrust_saturation_time.size(), k);
      const Csv log = read_csv(m.log_file);
      ASSERT_GT(log.rows.size(), 1000u);
      for (std::size_t j = 0; j < k; ++j) {
        const std::string col = "thrust" + std::to_string(j + 1);
        EXPECT_NEAR(m.peak_thrust[j], log.max(col), 1e-9 * (1.0 + log.max(col))) << col;
        EXPECT_NEAR(m.min_thrust[j], log.min(col), 1e-9 * (1.0 + std::abs(log.min(col)))) << col;
      }
    }
    // metrics.json carries one value per robot.
    std::ifstream in(dir + "/metrics.json");
    const auto j = nlohmann::json::parse(in);
    for (const auto& run : j["runs"]) {
      EXPECT_EQ(run["peak_thrust_n"].size(), k);
      EXPECT_EQ(run["min_thrust_n"].size(), k);
      EXPECT_EQ(run["thrust_saturation_time_s"].size(), k);
    }
    std::ifstream md(dir + "/summary.md");
    const std::string summary((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
    EXPECT_NE(summary.find("thrust " + std::to_string(k) + " (N)"), std::string::npos);
    fs::remove_all(dir);
  }
}

// `--integrator semi-implicit` on every system of the battery (stiff and soft loads, 1-3 modes,
// 1-3 robots, a heavy robot): every run a success, and the tip-deflection and tracking metrics
// near RK4's. Second order at 1 ms: its error grows as (omega_max dt)^2, so the stiff load
// (EI x 100) is the worst case. Measured worst relative differences (README "The paper's study"):
// 6e-4 .. 9e-4 on every system but the stiff one, 2.5e-2 on it.
TEST_P(Battery, PaperSemiImplicitStudyAgreesWithRk4) {
  const NamedSystem& sys = GetParam();
  magmas::studies::PaperStudyOptions o;
  o.out_dir = "";
  o.duration = 2.0;
  o.pulse_times = {1.0};
  o.figures = false;
  const auto rk4 = magmas::studies::run_paper_study(sys.config, o);
  o.integrator = magmas::sim::IntegratorKind::kSemiImplicit;
  const auto si = magmas::studies::run_paper_study(sys.config, o);
  ASSERT_EQ(si.runs.size(), rk4.runs.size());
  const double tolerance = sys.name == "ei_x100" ? 3e-2 : 2e-3;
  double worst = 0.0;
  for (std::size_t r = 0; r < si.runs.size(); ++r) {
    const auto& a = si.runs[r];
    const auto& b = rk4.runs[r];
    SCOPED_TRACE("scenario " + std::to_string(b.scenario) + " " + magmas::control::short_name(b.controller));
    EXPECT_EQ(a.status, "success") << a.message;
    for (const auto& [got, want] : {std::pair{a.rms_tip_deflection, b.rms_tip_deflection},
                                    std::pair{a.peak_tip_deflection, b.peak_tip_deflection},
                                    std::pair{a.rms_ee_position_error, b.rms_ee_position_error},
                                    std::pair{a.rms_tip_position_error, b.rms_tip_position_error}}) {
      const double rel = std::abs(got - want) / std::max(std::abs(want), 1e-9);
      worst = std::max(worst, rel);
      EXPECT_LE(rel, tolerance) << "semi-implicit " << got << ", rk4 " << want;
    }
  }
  RecordProperty("worst_relative_difference", std::to_string(worst));
}

TEST(PaperStudyBattery, ThreeRobotsReportEachRobotsPeakNotRobot1s) {
  // Robots at 1.0, 1.8, 2.5 m: the robots carry different loads, so robot 1's
  // peak is not the others': a single "max thrust" would hide them.
  const auto sys = battery()[2];
  magmas::studies::PaperStudyOptions o;
  o.out_dir = "";
  o.duration = 2.0;
  o.pulse_times = {1.0};
  const auto r = magmas::studies::run_paper_study(sys.config, o);
  const auto& m = r.get(2, magmas::control::PaperController::kProposed);
  ASSERT_EQ(m.peak_thrust.size(), 3u);
  EXPECT_GT(std::abs(m.peak_thrust[2] - m.peak_thrust[0]), 0.1);
}

TEST(PaperStudyBattery, ThrustFigureHasOnePanelPerRobot) {
  if (!magmas::studies::gnuplot_available()) GTEST_SKIP() << "gnuplot is not installed";
  const auto sys = battery()[2];
  const std::string dir = temp_dir("paper_figures");
  magmas::studies::PaperStudyOptions o;
  o.out_dir = dir;
  o.duration = 1.0;
  o.pulse_times = {0.5};
  magmas::studies::run_paper_study(sys.config, o);
  EXPECT_TRUE(fs::exists(dir + "/thrust.png"));
  std::ifstream gp(dir + "/thrust.png.gp");
  const std::string script((std::istreambuf_iterator<char>(gp)), std::istreambuf_iterator<char>());
  for (int j = 1; j <= 3; ++j) EXPECT_NE(script.find("robot " + std::to_string(j) + " at"), std::string::npos) << j;
  EXPECT_NE(script.find("u 1:4"), std::string::npos);  // robot 3's column
  std::ifstream dat(dir + "/thrust_s2_proposed.dat");
  std::string header, row;
  std::getline(dat, header);
  std::getline(dat, row);
  std::stringstream ss(row);
  int columns = 0;
  for (double v; ss >> v;) ++columns;
  EXPECT_EQ(columns, 4);  // t and one thrust per robot
  fs::remove_all(dir);
}

TEST(PaperStudyBattery, RunEndingBeforeSettlingAndPulsesAfterTheEnd) {
  // Pulses at 1 s and 5 s in a 3 s run: controller 2 (no damping at all) has not
  // settled when the run ends, and the second pulse was never applied.
  magmas::studies::PaperStudyOptions o;
  o.out_dir = "";
  o.duration = 3.0;
  o.pulse_times = {1.0, 5.0};
  const auto r = magmas::studies::run_paper_study(magmas::paper_system(), o);
  for (auto c : {magmas::control::PaperController::kProposed, magmas::control::PaperController::kFeedforwardOnly,
                 magmas::control::PaperController::kPdBaseline}) {
    const auto& m = r.get(2, c);
    ASSERT_EQ(m.settling_time.size(), 2u);
    ASSERT_EQ(m.pulse_applied.size(), 2u);
    EXPECT_TRUE(m.pulse_applied[0]);
    EXPECT_FALSE(m.pulse_applied[1]);
    EXPECT_FALSE(m.settling_time[1].has_value());
  }
  EXPECT_FALSE(r.get(2, magmas::control::PaperController::kFeedforwardOnly).settling_time[0].has_value());
}

/// bench lqr-vs-mpc on one system: a bounded and the tip-bound scenario, 2 s, a pulse at 1 s, logs on.
magmas::studies::LqrVsMpcResult short_bench(const SystemConfig& cfg, const std::string& dir) {
  magmas::studies::LqrVsMpcOptions o;
  o.out_dir = dir;
  o.duration = 2.0;
  o.pulse_times = {1.0};
  o.scenarios = {"pulse-bounded", "tip-bound"};
  o.controllers = {"lqr", "mpc"};
  o.figures = false;
  o.logs = true;
  return magmas::studies::run_lqr_vs_mpc(cfg, o);
}

TEST_P(Battery, BenchBandsContainEachRobotsOwnFeedforwardAndMetricsArePerRobot) {
  {
    const NamedSystem& sys = GetParam();
    const std::string dir = temp_dir("bench_" + sys.name);
    const auto r = short_bench(sys.config, dir);
    const std::size_t k = sys.config.aerial_robots.size();
    ASSERT_EQ(r.lambda_ff0.size(), k);
    ASSERT_EQ(r.thrust_lo.size(), k);
    ASSERT_EQ(r.thrust_hi.size(), k);
    expect_static_feedforward(sys.config, r.lambda_ff0);
    for (std::size_t j = 0; j < k; ++j) {
      EXPECT_LE(r.thrust_lo[j], r.lambda_ff0[j]) << "robot " << j + 1;
      EXPECT_GE(r.thrust_hi[j], r.lambda_ff0[j]) << "robot " << j + 1;
      EXPECT_LT(r.thrust_hi[j] - r.thrust_lo[j], 2.0 + 1e-12);
    }
    ASSERT_EQ(r.runs.size(), 4u);
    for (const auto& m : r.runs) {
      SCOPED_TRACE(m.scenario + " " + m.controller);
      EXPECT_EQ(m.status, "success") << m.message;
      ASSERT_EQ(m.thrust_min.size(), k);
      ASSERT_EQ(m.thrust_max.size(), k);
      ASSERT_EQ(m.bound_violation_time.size(), k);
      ASSERT_EQ(m.rms_effort.size(), k);
      double e2 = 0.0;
      for (double e : m.rms_effort) e2 += e * e;
      EXPECT_NEAR(m.rms_effort_total, std::sqrt(e2), 1e-12 * (1.0 + m.rms_effort_total));
      // Recomputed from the simulator's log (one row per tick): the applied
      // thrust's range, and the time the command lay outside the robot's limits.
      const Csv log = read_csv(m.log_file);
      const bool bounded = m.scenario == "pulse-bounded";
      for (std::size_t j = 0; j < k; ++j) {
        const std::string col = "thrust" + std::to_string(j + 1), cmd = "thrust_cmd" + std::to_string(j + 1);
        EXPECT_NEAR(m.thrust_max[j], log.max(col), 1e-9 * (1.0 + log.max(col))) << col;
        EXPECT_NEAR(m.thrust_min[j], log.min(col), 1e-9 * (1.0 + std::abs(log.min(col)))) << col;
        const double lo = bounded ? r.thrust_lo[j] : sys.config.aerial_robots[j].thrust_min;
        const double hi = bounded ? r.thrust_hi[j] : sys.config.aerial_robots[j].thrust_max;
        // The log's 12 significant digits: a command on a bound may print just past it.
        const double tol = 1e-10 * (1.0 + hi);
        long outside = 0;
        const std::size_t ci = static_cast<std::size_t>(log.col(cmd));
        for (std::size_t i = 0; i + 1 < log.rows.size(); ++i)  // the last row repeats the final time's command
          outside += (log.rows[i][ci] < lo - tol || log.rows[i][ci] > hi + tol);
        EXPECT_EQ(m.bound_violation_ticks[j], outside) << col;
        // At t = 0 the robot holds its own feedforward: in the band, at most the margin away.
        const double lambda0 = log.rows[0][static_cast<std::size_t>(log.col(col))];
        EXPECT_GE(lambda0, lo - 1e-12) << col;
        EXPECT_LE(lambda0, hi + 1e-12) << col;
        if (m.controller == "mpc" && bounded) {
          EXPECT_GE(m.thrust_min[j], r.thrust_lo[j] - 1e-9) << col;
          EXPECT_LE(m.thrust_max[j], r.thrust_hi[j] + 1e-9) << col;
          EXPECT_EQ(m.bound_violation_ticks[j], 0) << col;
        }
      }
    }
    fs::remove_all(dir);
  }
}

INSTANTIATE_TEST_SUITE_P(Systems, Battery, ::testing::ValuesIn(battery()), system_name);

TEST(LqrVsMpcBattery, TwoRobotsHoldTheLoadUnderBindingBounds) {
  // Robots at 1.5 and 2.5 m: robot 1's band given to robot 2 would lie far below
  // robot 2's feedforward and let the load sag from t = 0 (705 mm RMS w(L) over
  // 30 s). Before the pulse (t < 1 s) the bounded run must track as the unbounded one does.
  const auto sys = battery()[1];
  magmas::studies::LqrVsMpcOptions o;
  o.out_dir = "";
  o.duration = 1.0;
  o.pulse_times = {1.0};
  o.scenarios = {"pulse", "pulse-bounded"};
  o.controllers = {"mpc"};
  const auto r = magmas::studies::run_lqr_vs_mpc(sys.config, o);
  const auto& free = r.get("pulse", "mpc");
  const auto& bounded = r.get("pulse-bounded", "mpc");
  std::printf("k = 2, first second: RMS w(L) free %.3f mm, bounded %.3f mm; lambda_ff0 %.3f / %.3f N\n",
              1e3 * free.rms_tip_deflection, 1e3 * bounded.rms_tip_deflection, r.lambda_ff0[0], r.lambda_ff0[1]);
  EXPECT_LT(bounded.rms_tip_deflection, 2.0 * free.rms_tip_deflection + 1e-3);
  EXPECT_GT(std::abs(r.lambda_ff0[1] - r.lambda_ff0[0]), 2.0);  // the bands differ
}

TEST(LqrVsMpcBattery, FeedforwardOutsideTheRobotsLimitsIsAnInputErrorNamingIt) {
  SystemConfig cfg = battery()[1].config;
  cfg.aerial_robots[1].thrust_max = 5.0;  // below robot 2's feedforward
  magmas::studies::LqrVsMpcOptions o;
  o.out_dir = "";
  o.duration = 0.2;
  o.scenarios = {"pulse-bounded"};
  o.controllers = {"lqr"};
  try {
    magmas::studies::run_lqr_vs_mpc(cfg, o);
    ADD_FAILURE() << "no error";
  } catch (const magmas::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("aerial_robots[1]"), std::string::npos) << msg;
    EXPECT_NE(msg.find("thrust_max"), std::string::npos) << msg;
    EXPECT_NE(msg.find("5"), std::string::npos) << msg;
  }
  o.scenarios = {"pulse"};  // unbounded scenarios do not need the band
  EXPECT_NO_THROW(magmas::studies::run_lqr_vs_mpc(cfg, o));
}

/// A YAML copy of paper.yaml with the robots replaced.
std::string write_yaml(const std::string& name, const std::string& robots) {
  std::ifstream in(magmas::test::paper_yaml());
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string line = "  - {mass: 1.0, position: 2.5}\n";
  const std::size_t at = text.find(line);
  EXPECT_NE(at, std::string::npos);
  text.replace(at, line.size(), robots);
  const std::string path = (fs::temp_directory_path() / ("magmas_test_battery_" + name + ".yaml")).string();
  std::ofstream(path) << text;
  return path;
}

TEST(StudyCli, ThreeRobotMpcTipBoundRunsAndReportsPerRobot) {
  const std::string yaml = write_yaml("k3", "  - {mass: 1.0, position: 1.0}\n  - {mass: 1.0, position: 1.8}\n"
                                            "  - {mass: 1.0, position: 2.5}\n");
  // The command of the heap overflow: 3 robots, mpc, tip-bound (a soft-bound QP with nu = 3).
  const auto r = magmas::test::run_cli("bench lqr-vs-mpc --config " + yaml +
                                           " --controllers mpc --scenarios tip-bound --duration 2 --no-figures "
                                           "--out '' --json",
                                       false);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["runs"].size(), 1u);
  EXPECT_EQ(j["runs"][0]["status"], "success");
  EXPECT_EQ(j["runs"][0]["thrust_max_n"].size(), 3u);
  EXPECT_EQ(j["runs"][0]["bound_violation_time_s"].size(), 3u);
  EXPECT_EQ(j["lambda_ff0_n"].size(), 3u);
  // paper: one max-thrust column per robot, and pulses after the end of a 2 s run are "not applied".
  const auto p = magmas::test::run_cli("paper --config " + yaml + " --duration 2 --no-figures --out ''", false);
  ASSERT_EQ(p.code, 0) << p.out;
  EXPECT_NE(p.out.find("max thrust 3"), std::string::npos) << p.out;
  EXPECT_NE(p.out.find("not applied"), std::string::npos) << p.out;
  EXPECT_EQ(p.out.find("settled"), std::string::npos) << p.out;  // nothing can be said to have settled
  fs::remove(yaml);
}

TEST(StudyCli, PaperShortRunReportsNotSettledNotTheTimeLeft) {
  // `magmas paper --duration 10`: pulse 1 at 8 s, pulse 2 at 16 s after the end.
  // Controller 2 (undamped) has not settled by 10 s: not the 2 s left in the run.
  const auto p = magmas::test::run_cli("paper --config " + magmas::test::paper_yaml() +
                                           " --duration 10 --no-figures --out '' --json",
                                       false);
  ASSERT_EQ(p.code, 0) << p.out;
  const auto j = nlohmann::json::parse(p.out);
  for (const auto& run : j["runs"]) {
    if (run["scenario"] != 2) continue;
    EXPECT_TRUE(run["settling_time_s"][1].is_null()) << run.dump();
    EXPECT_EQ(run["pulse_applied"][1], false) << run.dump();
    if (run["controller"] == "feedforward") {
      EXPECT_TRUE(run["settling_time_s"][0].is_null()) << run.dump();
    }
  }
}

}  // namespace

namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(StudySummaries, RunsThatDidNotSucceedAreFlaggedInTheHumanSummary) {
  // A 50 kN tip pulse at 0.5 s blows the simulation up: the summaries must say
  // that those runs' metrics are not trustworthy, not only metrics.json.
  const std::string dir = temp_dir("failed_runs");
  magmas::studies::PaperStudyOptions o;
  o.out_dir = dir + "/paper";
  o.duration = 1.5;
  o.pulse_times = {0.5};
  o.pulse_force = Eigen::Vector2d(0.0, 5e4);
  o.figures = false;
  const auto r = magmas::studies::run_paper_study(magmas::paper_system(), o);
  std::size_t failed = 0;
  for (const auto& m : r.runs) failed += m.status == "success" ? 0 : 1;
  ASSERT_GT(failed, 0u) << "the pulse must break the runs for this test to mean anything";
  const std::string md = read_text(o.out_dir + "/summary.md");
  EXPECT_NE(md.find(magmas::studies::failed_runs_warning(failed, r.runs.size())), std::string::npos) << md;
  EXPECT_NE(md.find("not trustworthy"), std::string::npos);

  magmas::studies::LqrVsMpcOptions b;
  b.out_dir = dir + "/bench";
  b.duration = 1.5;
  b.pulse_times = {0.5};
  b.pulse_force_y = 5e4;
  b.scenarios = {"pulse"};
  b.controllers = {"lqr"};
  b.figures = false;
  const auto rb = magmas::studies::run_lqr_vs_mpc(magmas::paper_system(), b);
  ASSERT_NE(rb.runs[0].status, "success");
  const std::string mdb = read_text(b.out_dir + "/summary.md");
  EXPECT_NE(mdb.find(magmas::studies::failed_runs_warning(1, 1)), std::string::npos) << mdb;
  EXPECT_NE(mdb.find("**" + rb.runs[0].status + "**"), std::string::npos) << mdb;
  fs::remove_all(dir);
}

}  // namespace
