// `magmas identify` end to end: the JSON contract on the shipped records (EI, rhoA
// recovered, sigma, per-record frequencies), the non-identifiable bare beam (null EI and
// rhoA, the ratio), the paper's case with rhoA known, the files of --out, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "magmas/identification/free_decay.hpp"
#include "magmas/identification/vibration_record.hpp"
#include "magmas/io/record_file.hpp"
#include "studies/identify_study.hpp"
#include "support/cli_run.hpp"

using magmas::test::run_cli;

namespace {

std::string data(const std::string& file) { return std::string(MAGMAS_SOURCE_DIR) + "/experiments/data/" + file; }

}  // namespace

TEST(IdentifyCli, ShippedRecordsJson) {
  const auto out = (std::filesystem::temp_directory_path() / "magmas_identify_cli").string();
  std::filesystem::remove_all(out);
  const auto r = run_cli("identify --length 2.5 --data " + data("tap_tip0.5kg.csv") + " --tip-mass 0.5 --data " +
                             data("tap_tip1kg.csv") + " --tip-mass 1 --json --no-figures --out " + out,
                         false);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j["identifiable"].get<bool>());
  EXPECT_NEAR(j["EI"].get<double>(), 51.3, 1e-3 * 51.3);  // the simulated beam (experiments/data/README.md)
  EXPECT_NEAR(j["rhoA"].get<double>(), 0.205, 1e-3 * 0.205);
  EXPECT_GT(j["EI_sigma"].get<double>(), 0.0);
  EXPECT_GT(j["rhoA_sigma"].get<double>(), 0.0);
  EXPECT_NEAR(j["ratio_EI_over_rhoA"].get<double>(), j["EI"].get<double>() / j["rhoA"].get<double>(), 1e-9);
  ASSERT_EQ(j["records"].size(), 2u);
  EXPECT_NEAR(j["records"][1]["frequencies_hz"][0].get<double>(), 0.472, 0.002);  // docs/paper-corrections.md C8: 1 kg at the tip
  EXPECT_NEAR(j["records"][1]["frequencies_hz"][1].get<double>(), 6.393, 0.01);
  EXPECT_TRUE(std::filesystem::exists(out + "/identify.json"));
  std::ifstream yaml(out + "/load.yaml");
  const std::string text((std::istreambuf_iterator<char>(yaml)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("load:\n  length: 2.5\n  EI: 51.29"), std::string::npos) << text;
  EXPECT_NE(text.find("damping_ratio: ["), std::string::npos) << text;
  std::filesystem::remove_all(out);
}

TEST(IdentifyCli, BareBeamIsReportedAsNotIdentifiable) {
  const auto r = run_cli("identify --length 2.5 --frequencies 1.44,8.98 --json", false);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["identifiable"].get<bool>());
  EXPECT_TRUE(j["EI"].is_null());
  EXPECT_TRUE(j["rhoA"].is_null());
  // omega_i = (beta_i L)^2 sqrt(EI / (rhoA L^4)): the first mode alone would give
  // EI/rhoA = (2 pi 1.44 L^2 / 1.8751^2)^2 = 258.7, the second (beta L = 4.6941) 256.1;
  // both (sigma 0.01 Hz each, the second dominates) 256.2.
  EXPECT_NEAR(j["ratio_EI_over_rhoA"].get<double>(), 256.2, 0.5);
  const auto human = run_cli("identify --length 2.5 --frequencies 1.44,8.98");
  EXPECT_NE(human.out.find("NOT identifiable"), std::string::npos) << human.out;
  EXPECT_NE(human.out.find("docs/paper-corrections.md C10"), std::string::npos) << human.out;
}

TEST(IdentifyCli, PaperFrequenciesWithKnownRhoAGiveEI) {
  const auto r = run_cli("identify --length 2.5 --frequencies 1.44,8.98 --rhoA 0.205 --json", false);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j["identifiable"].get<bool>());
  EXPECT_NEAR(j["EI"].get<double>(), 52.52, 0.05);  // = 256.2 x 0.205
  EXPECT_NEAR(j["rhoA"].get<double>(), 0.205, 1e-3 * 0.205);
}

TEST(IdentifyCli, BadInputNamesTheFlagOrFile) {
  const auto path = (std::filesystem::temp_directory_path() / "magmas_identify_bad.csv").string();
  {
    std::ofstream f(path);
    f << "time,tip\n0,1\n0.01,nan\n";
  }
  auto r = run_cli("identify --length 2.5 --data " + path);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find(path + ":3: column 2 ('tip'): 'nan'"), std::string::npos) << r.out;
  std::filesystem::remove(path);
  r = run_cli("identify --length 2.5 --data " + data("tap_tip1kg.csv") + " --tip-mass 1 --tip-mass 2");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("--tip-mass: 2 value(s) for 1 configuration(s)"), std::string::npos) << r.out;
  r = run_cli("identify --frequencies 1.44");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("--length"), std::string::npos) << r.out;
  r = run_cli("identify --length 2.5 --frequencies 1.44,x");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("--frequencies #1: item 2 is 'x'"), std::string::npos) << r.out;
}

namespace {

/// A simulated tap test of the paper's load (1 kg at the tip) written as CSV.
std::string write_record(const std::string& name, int modes, double duration, double rate, double second_tap_at = 0.0) {
  using namespace magmas::identification;
  FreeDecaySpec s;
  s.beam = {2.5, 51.3, 0.205};
  s.masses = {{2.5, 1.0}};
  s.modes = modes;
  s.damping_ratio = {0.01};
  s.tap_position = 1.75;
  s.sensors = {{2.5, SensorKind::kDeflection}, {0.25, SensorKind::kCurvature}};
  s.duration = duration;
  s.sample_rate = rate;
  s.noise_relative = 0.02;
  VibrationRecord rec = simulate_free_decay(s, name);
  if (second_tap_at > 0.0) {
    s.duration = duration - second_tap_at;
    s.noise_relative = 0.0;
    const VibrationRecord late = simulate_free_decay(s);
    rec.signals.bottomRows(late.samples()) += late.signals.topRows(late.samples());
  }
  const auto path = (std::filesystem::temp_directory_path() / name).string();
  magmas::io::write_vibration_csv(rec, path, 8);
  return path;
}

}  // namespace

TEST(IdentifyCli, StatusOkOnTheShippedRecords) {
  const auto r = run_cli("identify --length 2.5 --data " + data("tap_tip0.5kg.csv") + " --tip-mass 0.5 --data " +
                             data("tap_tip1kg.csv") + " --tip-mass 1 --json",
                         false);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "ok") << j["warning"];
  EXPECT_TRUE(j["warnings"].empty());
  EXPECT_EQ(j["records"][0]["bootstrap_replicas"].get<int>(), 30);
}

TEST(IdentifyCli, FailedFitExitsOneAndSaysWhy) {
  // Frequencies no beam with this tip mass can have: the fit runs into the model's
  // limits and does not converge.
  const auto r = run_cli("identify --length 2.5 --frequencies 1e-9,1e9 --tip-mass 1 --json", false);
  EXPECT_EQ(r.code, 1) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "failed");
  EXPECT_NE(j["message"].get<std::string>().find("the fit failed"), std::string::npos) << j["message"];
  EXPECT_TRUE(j["EI"].is_null());
  const auto human = run_cli("identify --length 2.5 --frequencies 1e-9,1e9 --tip-mass 1");
  EXPECT_EQ(human.code, 1);
  EXPECT_NE(human.out.find("The fit FAILED"), std::string::npos) << human.out;
}

TEST(IdentifyCli, SecondTapIsNamedInTheWarnings) {
  const auto path = write_record("magmas_identify_two_taps.csv", 4, 25.0, 200.0, 9.0);
  const auto r = run_cli("identify --length 2.5 --data " + path + " --tip-mass 1 --rhoA 0.205 --json", false);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  // Each tap starts a free decay (a configuration); the part before the second tap is too
  // short for 5 periods of mode 1 (10.6 s): one free decay, from just after 9 s, and a note.
  ASSERT_EQ(j["inputs"][0]["excitation_times_s"].size(), 1u);
  EXPECT_NEAR(j["inputs"][0]["excitation_times_s"][0].get<double>(), 9.0, 1.5);
  ASSERT_EQ(j["records"].size(), 1u);
  EXPECT_GE(j["records"][0]["analysed_from_s"].get<double>(), 9.0);
  ASSERT_EQ(j["inputs"][0]["windows"].size(), 2u);
  EXPECT_FALSE(j["inputs"][0]["windows"][0]["used"].get<bool>());
  EXPECT_NE(j["notes"][0].get<std::string>().find("1 tap(s) found (t = 9."), std::string::npos) << j["notes"];
  // EI within 3 sigma of the simulated 51.3 (rhoA known).
  EXPECT_LT(std::abs(j["EI"].get<double>() - 51.3), 3 * j["EI_sigma"].get<double>()) << j["EI"] << " " << j["EI_sigma"];
  std::filesystem::remove(path);
}

TEST(IdentifyCli, ModeAboveNyquistIsCalledAliasing) {
  // 5 Hz sampling (an anti-aliased record: the modes above fs/2 are filtered out, so
  // only mode 1 is in it): mode 2 of the beam (>= 6.27 x f1 = 2.96 Hz) is above fs/2.
  const auto path = write_record("magmas_identify_alias.csv", 1, 60.0, 5.0);
  auto r = run_cli("identify --length 2.5 --data " + path + " --tip-mass 1 --modes 2");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("found 1 peak(s)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("above fs/2 = 2.5 Hz: the mode is aliased; sample at >= "), std::string::npos) << r.out;
  std::filesystem::remove(path);
  // A band cut by --max-frequency: say which value reaches the mode.
  const auto path2 = write_record("magmas_identify_band.csv", 1, 60.0, 50.0);
  r = run_cli("identify --length 2.5 --data " + path2 + " --tip-mass 1 --modes 2 --max-frequency 2.5");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("raise --max-frequency above 2.9"), std::string::npos) << r.out;
  std::filesystem::remove(path2);
}

// ---- A robot's log (experiments/data/robot_log.csv, studies::write_robot_log_example).

TEST(IdentifyCli, RobotLogIdentifiesWithoutHandEditingAndAgreesWithTheCleanedData) {
  const auto dir = std::filesystem::temp_directory_path() / "magmas_identify_log";
  std::filesystem::create_directories(dir);
  const std::string log = (dir / "robot_log.csv").string(), clean = (dir / "clean.csv").string();
  magmas::studies::write_robot_log_example(log, clean);
  {  // the shipped file is this generator's output
    std::ifstream a(log), b(data("robot_log.csv"));
    const std::string ta((std::istreambuf_iterator<char>(a)), {}), tb((std::istreambuf_iterator<char>(b)), {});
    EXPECT_TRUE(ta == tb) << "experiments/data/robot_log.csv differs from write_robot_log_example: regenerate it";
  }
  const auto truth = magmas::studies::robot_log_example();
  const std::string common = " --length 0.52 --beam-mass " + std::to_string(truth.beam.rhoA * truth.beam.length) + " --json";
  const auto r = run_cli("identify --data " + log + " --time-unit ms --columns 'tau_J[2], tau_J[4], 21'" + common, false);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  // The warnings of the reading: the dropped samples bridged, the long dropout splitting the log.
  EXPECT_EQ(j["status"], "warning");
  const std::string w = j["warning"].get<std::string>();
  EXPECT_NE(w.find("29 irregular time step(s)"), std::string::npos) << w;
  EXPECT_NE(w.find("the largest 0.005 s"), std::string::npos) << w;
  EXPECT_NE(w.find("11.601 s"), std::string::npos) << w;
  EXPECT_NE(w.find("split into 2 segments"), std::string::npos) << w;
  // Three taps, three free decays (configurations), windows in the JSON.
  const auto& in = j["inputs"][0];
  EXPECT_EQ(in["time_column"], "time_ms");
  ASSERT_EQ(in["columns"].size(), 3u);
  EXPECT_EQ(in["columns"][2], "tau_J[6]");
  ASSERT_EQ(j["records"].size(), 3u);
  const double t0 = 1234.567;  // the counter's first stamp, s
  for (std::size_t k = 0; k < 3; ++k) {
    // From just after the tap (the third: the first short-time hop reaching the tap's energy).
    EXPECT_GT(j["records"][k]["analysed_from_s"].get<double>(), t0 + truth.taps_s[k] - 0.05) << k;
    EXPECT_LT(j["records"][k]["analysed_from_s"].get<double>(), t0 + truth.taps_s[k] + 1.0) << k;
  }
  // EI of the simulated strip within 2 sigma (a fixed seed: one draw; measured 0.0 sigma).
  const double ei = j["EI"].get<double>(), sigma = j["EI_sigma"].get<double>();
  EXPECT_LT(std::abs(ei - truth.beam.EI), 2.0 * sigma) << ei << " +- " << sigma << " vs " << truth.beam.EI;
  EXPECT_LT(sigma, 2e-3 * truth.beam.EI);
  // Each free decay's frequencies refined by the time-domain fit (default auto: these decays are
  // under 10 s): the method per peak,
  // the spectrum's own values kept beside it; with --time-fit off the spectrum's, EI within 2 sigma too.
  for (const auto& rec : j["records"]) {
    ASSERT_TRUE(rec["time_fit"].is_object()) << rec;
    const std::string method = rec["time_fit"]["accepted"].get<bool>() ? "time_fit" : "spectrum";
    for (const auto& p : rec["peaks"]) {
      EXPECT_EQ(p["method"], method) << rec["time_fit"]["message"];
      EXPECT_GT(p["frequency_sigma_hz"].get<double>(), 0.0);
      EXPECT_TRUE(p.contains("spectrum_frequency_hz"));
    }
  }
  EXPECT_EQ(j["records"][0]["peaks"][0]["method"], "time_fit") << j["records"][0]["time_fit"]["message"];
  const auto off = run_cli("identify --data " + log + " --time-unit ms --columns 'tau_J[2], tau_J[4], 21' --time-fit off" +
                           common, false);
  ASSERT_EQ(off.code, 0) << off.out;
  const auto jo = nlohmann::json::parse(off.out);
  EXPECT_EQ(jo["records"][0]["peaks"][0]["method"], "spectrum");
  EXPECT_TRUE(jo["records"][0]["time_fit"].is_null());
  EXPECT_LT(std::abs(jo["EI"].get<double>() - truth.beam.EI), 2.0 * jo["EI_sigma"].get<double>());
  // The same first free decay cleaned by hand (uniform, no dropped sample, three columns):
  // its frequencies agree with the log's first window within the combined 1-sigma x 2.
  const auto c = run_cli("identify --data " + clean + common, false);
  ASSERT_EQ(c.code, 0) << c.out;
  const auto jc = nlohmann::json::parse(c.out);
  EXPECT_EQ(jc["status"], "ok") << jc["warning"];
  for (int m = 0; m < 2; ++m) {
    const double a = j["records"][0]["frequencies_hz"][m].get<double>(), b = jc["records"][0]["frequencies_hz"][m].get<double>();
    const double sa = j["records"][0]["frequency_sigma_hz"][m].get<double>(), sb = jc["records"][0]["frequency_sigma_hz"][m].get<double>();
    EXPECT_LT(std::abs(a - b), 2.0 * std::hypot(sa, sb)) << "mode " << m + 1 << ": " << a << " vs " << b;
  }
  // All columns (no --columns): the constant, flag and counter columns skipped with a note.
  const auto all = run_cli("identify --data " + log + " --time-unit ms" + common, false);
  ASSERT_EQ(all.code, 0) << all.out;
  const auto ja = nlohmann::json::parse(all.out);
  EXPECT_EQ(ja["inputs"][0]["skipped_columns"].size(), 3u);
  EXPECT_NE(ja["notes"][0].get<std::string>().find("'status' flag-like"), std::string::npos) << ja["notes"];
  EXPECT_LT(std::abs(ja["EI"].get<double>() - truth.beam.EI), 3.0 * ja["EI_sigma"].get<double>());
  std::filesystem::remove_all(dir);
}

TEST(IdentifyCli, LogReadingErrorsExitTwo) {
  const std::string log = data("robot_log.csv");
  // (arguments after --data LOG, the message expected)
  const std::vector<std::pair<std::string, std::string>> cases = {
      {" --time-unit ms --columns 'tau_J[3]'",
       "column 'tau_J[3]': the header has this name in columns 18, 40; choose one by its index"},
      {" --time-unit ms --columns 'tau_J[2],,tau_J[4]'", "--columns 'tau_J[2],,tau_J[4]': item 2 is empty"},
      {" --time-unit ms --columns ''", "--columns '': empty list"},
      {" --time-unit ms --time-fit maybe", "--time-fit 'maybe': expected auto, on or off"},
      {" --time-unit hours", "--time-unit 'hours'"},
      {" --time-column nope", "time column 'nope': no such column"}};
  for (const auto& [args, message] : cases) {
    const auto r = run_cli("identify --length 0.52 --data " + log + args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.out;
    EXPECT_NE(r.out.find(message), std::string::npos) << args << ": " << r.out;
  }
}

TEST(IdentifyCli, TooManyColumnsAreRefusedBeforeAnyWorkWithTheEstimate) {
  // 300 signal columns x 100 rows: refused (exit 2) naming the count, the estimate and --columns.
  const auto path = (std::filesystem::temp_directory_path() / "magmas_identify_wide.csv").string();
  {
    std::ofstream f(path);
    f << "time";
    for (int c = 0; c < 300; ++c) f << ",s" << c;
    f << "\n";
    for (int k = 0; k < 100; ++k) {
      f << 0.01 * k;
      for (int c = 0; c < 300; ++c) f << ',' << std::sin(0.3 * k + c) * std::exp(-0.01 * k);
      f << "\n";
    }
  }
  auto r = run_cli("identify --length 2.5 --data " + path);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("300 signal columns, at most 64 are analysed (these would take about "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--columns"), std::string::npos) << r.out;
  // With --columns only the chosen ones are read: no refusal (the record's own checks apply).
  r = run_cli("identify --length 2.5 --data " + path + " --columns s1,s2 --json", false);
  EXPECT_EQ(r.out.find("signal columns, at most"), std::string::npos) << r.out;
  std::filesystem::remove(path);
}
