// `magmas identify` end to end: the JSON contract on the shipped records (EI, rhoA
// recovered, sigma, per-record frequencies), the non-identifiable bare beam (null EI and
// rhoA, the ratio), the paper's case with rhoA known, the files of --out, bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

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
  EXPECT_NEAR(j["records"][1]["frequencies_hz"][0].get<double>(), 0.472, 0.002);  // ERRATA 8: 1 kg at the tip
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
  EXPECT_NE(human.out.find("ERRATA 10"), std::string::npos) << human.out;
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
