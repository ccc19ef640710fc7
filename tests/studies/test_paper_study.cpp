// The paper's simulation study (Sec. V): its qualitative claims as numbers,
// and a regression of the metrics within stated tolerances.
//
// Claims (docs/paper-corrections.md C17): the proposed controller (1) damps the pulse responses at
// least 3x faster than the PD baseline (3); controller (2) (no vibration
// suppression) has the largest RMS tip deflection once the load is excited.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "magmas/io/system_file.hpp"
#include "studies/paper_study.hpp"

namespace {

using magmas::control::PaperController;
using magmas::studies::PaperStudyOptions;
using magmas::studies::PaperStudyResult;

const magmas::SystemConfig& paper_config() {
  static const magmas::SystemConfig cfg =
      magmas::io::load_system(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  return cfg;
}

/// One study shared by the tests (about 1 s in Release), no files.
const PaperStudyResult& study() {
  static const PaperStudyResult r = [] {
    PaperStudyOptions o;
    o.out_dir = "";
    o.figures = false;
    return magmas::studies::run_paper_study(paper_config(), o);
  }();
  return r;
}

TEST(PaperStudy, AllSixRunsSucceed) {
  ASSERT_EQ(study().runs.size(), 6u);
  for (const auto& run : study().runs) EXPECT_EQ(run.status, "success") << run.message;
}

TEST(PaperStudy, ProposedSettlesPulsesAtLeast3xFasterThanPd) {
  const auto& p = study().get(2, PaperController::kProposed);
  const auto& pd = study().get(2, PaperController::kPdBaseline);
  ASSERT_EQ(p.settling_time.size(), 2u);
  const std::vector<double> window{8.0, 14.0};  // pulse to next pulse / end of the 30 s run
  for (std::size_t i = 0; i < 2; ++i) {
    ASSERT_TRUE(p.settling_time[i].has_value()) << "pulse " << i;
    // An unsettled PD response is slower than its whole window: a lower bound.
    const double pd_time = pd.settling_time[i].value_or(window[i]);
    EXPECT_GE(pd_time, 3.0 * *p.settling_time[i]) << "pulse " << i;
    EXPECT_LT(*p.settling_time[i], 2.0);
  }
}

TEST(PaperStudy, FeedforwardOnlyHasTheLargestRmsDeflectionUnderPulses) {
  const double c1 = study().get(2, PaperController::kProposed).rms_tip_deflection;
  const double c2 = study().get(2, PaperController::kFeedforwardOnly).rms_tip_deflection;
  const double c3 = study().get(2, PaperController::kPdBaseline).rms_tip_deflection;
  EXPECT_GT(c2, c3);
  EXPECT_GT(c3, c1);
  // And the proposed controller has the smallest in tracking alone.
  EXPECT_LT(study().get(1, PaperController::kProposed).rms_tip_deflection,
            0.5 * std::min(study().get(1, PaperController::kFeedforwardOnly).rms_tip_deflection,
                           study().get(1, PaperController::kPdBaseline).rms_tip_deflection));
}

TEST(PaperStudy, SameManipulatorGainsTrackTheEndEffector) {
  // (12) tracks the end effector to well below a millimetre in scenario 1 for
  // both controllers that use it; the PD of [18] is worse but bounded.
  EXPECT_LT(study().get(1, PaperController::kProposed).rms_ee_position_error, 1e-3);
  EXPECT_LT(study().get(1, PaperController::kFeedforwardOnly).rms_ee_position_error, 1e-3);
  EXPECT_LT(study().get(1, PaperController::kPdBaseline).rms_ee_position_error, 2e-2);
}

// Regression of metrics.json's values (recorded 2026-12-16, RK4 1 kHz). The
// tolerance, 2 % relative, is far above integration and platform round-off
// (the study is deterministic) and well below any change of a controller.
TEST(PaperStudy, MetricsRegression) {
  struct Expected {
    int scenario;
    PaperController c;
    double rms_w, peak_w;
  };
  const Expected table[] = {
      {.scenario = 1, .c = PaperController::kProposed, .rms_w = 1.254e-3, .peak_w = 1.742e-3},
      {.scenario = 1, .c = PaperController::kFeedforwardOnly, .rms_w = 11.327e-3, .peak_w = 19.545e-3},
      {.scenario = 1, .c = PaperController::kPdBaseline, .rms_w = 12.227e-3, .peak_w = 28.976e-3},
      {.scenario = 2, .c = PaperController::kProposed, .rms_w = 2.610e-3, .peak_w = 18.705e-3},
      {.scenario = 2, .c = PaperController::kFeedforwardOnly, .rms_w = 185.709e-3, .peak_w = 358.873e-3},
      {.scenario = 2, .c = PaperController::kPdBaseline, .rms_w = 74.022e-3, .peak_w = 223.169e-3},
  };
  for (const auto& e : table) {
    const auto& r = study().get(e.scenario, e.c);
    EXPECT_NEAR(r.rms_tip_deflection, e.rms_w, 0.02 * e.rms_w) << e.scenario << " " << magmas::control::short_name(e.c);
    EXPECT_NEAR(r.peak_tip_deflection, e.peak_w, 0.02 * e.peak_w) << e.scenario << " " << magmas::control::short_name(e.c);
  }
}

TEST(PaperStudy, WritesLogsMetricsSummaryAndValidJson) {
  const std::string dir = (std::filesystem::temp_directory_path() / "magmas_test_paper_study").string();
  std::filesystem::remove_all(dir);
  PaperStudyOptions o;
  o.out_dir = dir;
  o.duration = 2.0;
  o.pulse_times = {1.0};
  o.figures = false;
  const auto r = magmas::studies::run_paper_study(paper_config(), o);
  for (const char* f : {"metrics.json", "summary.md", "scenario1_proposed.csv", "scenario2_pd.csv"})
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + f)) << f;
  std::ifstream in(dir + "/metrics.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_FALSE(j.dump().empty());
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos) << entry.path();
  std::filesystem::remove_all(dir);
}

TEST(PaperStudy, RejectsASystemTheControllersCannotUse) {
  magmas::SystemConfig cfg = paper_config();
  cfg.aerial_robots.clear();
  PaperStudyOptions o;
  o.out_dir = "";
  o.figures = false;
  EXPECT_THROW(magmas::studies::run_paper_study(cfg, o), magmas::InputError);
}

}  // namespace

namespace {

TEST(PaperStudy, ThreeLinkResultsAreThoseOfTheNonRedundantLaw) {
  // The generalisation of (12) to n >= 3 (J^+, null-space damping) keeps the
  // paper's 3-link arm on its J^-1 path: the metrics of the shipped config, as the
  // n = 3-only controller computed them (magmas paper --json before the change),
  // to round-off (bit-identical in practice).
  struct Expected {
    int scenario;
    PaperController c;
    double rms_w, rms_ee;
  };
  const Expected expected[] = {
      {1, PaperController::kProposed, 0.0012540196263200198, 2.3098695318547197e-05},
      {1, PaperController::kFeedforwardOnly, 0.011327257796429338, 2.30949197158873e-05},
      {1, PaperController::kPdBaseline, 0.012226789043435202, 0.005472524126094235},
      {2, PaperController::kProposed, 0.0026102661743737324, 0.00034519371871029585},
      {2, PaperController::kFeedforwardOnly, 0.18570941199538335, 0.0003546768870486603},
      {2, PaperController::kPdBaseline, 0.0740223398287844, 0.005609659762900547},
  };
  for (const Expected& e : expected) {
    const auto& r = study().get(e.scenario, e.c);
    EXPECT_NEAR(r.rms_tip_deflection, e.rms_w, 1e-12 * e.rms_w) << e.scenario << " " << magmas::control::short_name(e.c);
    EXPECT_NEAR(r.rms_ee_position_error, e.rms_ee, 1e-12 * e.rms_ee)
        << e.scenario << " " << magmas::control::short_name(e.c);
    EXPECT_EQ(r.peak_torque.size(), 3u);
  }
}

}  // namespace

namespace {

// Every number of metrics.json (but the wall times) as the base commit e4bdbc4 computed it (before
// the allocation-free controller step, the streaming observer and the fixed-size simulator path of
// README "Benchmarks"), to 1e-9 relative (absolute 1e-12 for values that are 0, 1e-9 J for the
// energy-balance residual, whose size is round-off): the faster path changes the order of a few
// floating-point operations, never the physics, so its results agree to round-off (measured:
// <= 1e-12 relative). A settling time of -1 is "not settled".
TEST(PaperStudy, FastPathReproducesTheBaseResultsToRoundOff) {
  struct Expected {
    int scenario;
    const char* controller;
    std::vector<double> scalars;  // rms w, peak w, rms e_ee, rms e_theta, rms e_tip
    std::vector<double> settling, pulse_peak, peak_thrust, min_thrust, peak_torque, thrust_sat, torque_sat;
    double energy_residual;
  };
  const Expected expected[] = {
      {1, "proposed", {0.001254019626320015, 0.0017421746898626817, 2.3098695318547932e-05, 1.0624567246450702e-05, 0.0012410435899527868}, {}, {}, {11.73817606632409}, {11.335673947577673}, {37.02456145294036, 35.53941272894722, 10.708084539340227}, {0.0}, {0.0, 0.0, 0.0}, -8.029132914089132e-13},
      {1, "feedforward", {0.011327257796428606, 0.019545285577088303, 2.3094919715891603e-05, 1.0494018772940611e-05, 0.011313713415690898}, {}, {}, {11.695364304259998}, {11.462271462099245}, {37.23957754031601, 35.98396079011439, 10.999871104355863}, {0.0}, {0.0, 0.0, 0.0}, 1.1013412404281553e-13},
      {1, "pd", {0.012226789043435262, 0.02897643108465773, 0.005472524126094269, 0.013839597278247778, 0.04236352339165442}, {}, {}, {11.696585446015233}, {11.418239537720057}, {37.342934569455544, 35.85386425474519, 11.132667700077803}, {0.0}, {0.0, 0.0, 0.0}, -1.779731917395111e-11},
      {2, "proposed", {0.0026102661743737177, 0.018705295800643125, 0.00034519371871029596, 5.933693088024376e-05, 0.0026698076301954624}, {1.138, 1.1170000000000009}, {0.019957603830544807, 0.01646938575000341}, {14.204794220116872}, {0.0}, {38.489573156793426, 36.826062114783404, 11.423914515611784}, {0.041000000000002146}, {0.0, 0.0, 0.0}, -2.057127801435854e-10},
      {2, "feedforward", {0.18570941199538488, 0.35887296749133635, 0.00035467688704866445, 0.0002888375276909583, 0.18573296440009973}, {-1.0, -1.0}, {0.23776630980817093, 0.34852582880210264}, {11.695364332708678}, {11.46059301579843}, {51.869895215704055, 51.91460903551517, 24.666954100956602}, {0.0}, {0.0, 0.0, 0.0}, -6.027583232537381e-08},
      {2, "pd", {0.07402233982878641, 0.22316852146556596, 0.005609659762900571, 0.022012420941817032, 0.12342189244740258}, {-1.0, -1.0}, {0.1698169256682315, 0.20692270510333455}, {11.713845133487215}, {11.361784293382781}, {40.98251222733723, 41.1284532675836, 15.937218788342859}, {0.0}, {0.0, 0.0, 0.0}, -2.795914610942418e-10},
  };
  auto near = [](const std::vector<double>& got, const std::vector<double>& want, const std::string& what) {
    ASSERT_EQ(got.size(), want.size()) << what;
    for (std::size_t i = 0; i < want.size(); ++i)
      EXPECT_NEAR(got[i], want[i], std::max(1e-9 * std::abs(want[i]), 1e-12)) << what << "[" << i << "]";
  };
  for (const Expected& e : expected) {
    const magmas::studies::RunMetrics* run = nullptr;
    for (const auto& r : study().runs)
      if (r.scenario == e.scenario && std::string(magmas::control::short_name(r.controller)) == e.controller) run = &r;
    ASSERT_NE(run, nullptr) << e.scenario << " " << e.controller;
    const std::string name = "scenario " + std::to_string(e.scenario) + " " + e.controller + ": ";
    EXPECT_EQ(run->status, "success") << name << run->message;
    near({run->rms_tip_deflection, run->peak_tip_deflection, run->rms_ee_position_error, run->rms_ee_angle_error,
          run->rms_tip_position_error},
         e.scalars, name + "rms w, peak w, rms e_ee, rms e_theta, rms e_tip");
    std::vector<double> settling;
    for (const auto& t : run->settling_time) settling.push_back(t.value_or(-1.0));
    near(settling, e.settling, name + "settling time");
    near(run->pulse_peak_response, e.pulse_peak, name + "pulse peak response");
    near(run->peak_thrust, e.peak_thrust, name + "peak thrust");
    near(run->min_thrust, e.min_thrust, name + "min thrust");
    near(run->peak_torque, e.peak_torque, name + "peak torque");
    near(run->thrust_saturation_time, e.thrust_sat, name + "thrust saturation time");
    near(run->torque_saturation_time, e.torque_sat, name + "torque saturation time");
    EXPECT_NEAR(run->energy_residual, e.energy_residual, 1e-9) << name << "energy residual";
  }
}

// `--integrator semi-implicit` (PaperStudyOptions::integrator): half the dynamics evaluations
// of RK4, second order. Its stated accuracy (README "The paper's study"): every metric within
// 5e-3 relative of RK4's (measured worst 4.1e-3, the 1e-5 rad RMS angle error of scenario 1; the
// tip deflections, pulse responses and thrusts within 4e-4), every run a success with an
// energy balance within 1e-6 of the energy scale. And it is another integrator: not RK4's numbers.
TEST(PaperStudy, SemiImplicitIntegratorIsWithinItsStatedAccuracyOfRk4) {
  PaperStudyOptions o;
  o.out_dir = "";
  o.figures = false;
  o.integrator = magmas::sim::IntegratorKind::kSemiImplicit;
  const PaperStudyResult si = magmas::studies::run_paper_study(paper_config(), o);
  ASSERT_EQ(si.runs.size(), study().runs.size());
  double worst = 0.0;
  auto close = [&](double got, double want, const std::string& what) {
    const double rel = std::abs(got - want) / std::max(std::abs(want), 1e-9);
    worst = std::max(worst, rel);
    EXPECT_LE(rel, 5e-3) << what << ": semi-implicit " << got << ", rk4 " << want;
  };
  auto close_all = [&](const std::vector<double>& got, const std::vector<double>& want, const std::string& what) {
    ASSERT_EQ(got.size(), want.size()) << what;
    for (std::size_t i = 0; i < want.size(); ++i) close(got[i], want[i], what + "[" + std::to_string(i) + "]");
  };
  for (std::size_t r = 0; r < si.runs.size(); ++r) {
    const auto& a = si.runs[r];
    const auto& b = study().runs[r];
    const std::string name = "scenario " + std::to_string(b.scenario) + " " + magmas::control::short_name(b.controller) + ": ";
    EXPECT_EQ(a.status, "success") << name << a.message;
    EXPECT_LE(std::abs(a.relative_energy_residual), 1e-6) << name;
    close(a.rms_tip_deflection, b.rms_tip_deflection, name + "rms w");
    close(a.peak_tip_deflection, b.peak_tip_deflection, name + "peak w");
    close(a.rms_ee_position_error, b.rms_ee_position_error, name + "rms e_ee");
    close(a.rms_ee_angle_error, b.rms_ee_angle_error, name + "rms e_theta");
    close(a.rms_tip_position_error, b.rms_tip_position_error, name + "rms e_tip");
    close_all(a.pulse_peak_response, b.pulse_peak_response, name + "pulse peak");
    close_all(a.peak_thrust, b.peak_thrust, name + "peak thrust");
    close_all(a.peak_torque, b.peak_torque, name + "peak torque");
    ASSERT_EQ(a.settling_time.size(), b.settling_time.size());
    for (std::size_t p = 0; p < b.settling_time.size(); ++p) {
      ASSERT_EQ(a.settling_time[p].has_value(), b.settling_time[p].has_value()) << name << "settling " << p;
      if (b.settling_time[p]) {
        EXPECT_NEAR(*a.settling_time[p], *b.settling_time[p], 2e-3) << name << "settling " << p;
      }
    }
  }
  EXPECT_GT(worst, 1e-6) << "the semi-implicit study reproduced RK4's numbers: is it RK4?";
}

}  // namespace
