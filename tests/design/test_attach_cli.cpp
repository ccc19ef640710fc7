// `magmas attach` end to end: the JSON contract checked against the library
// (design_attachment on the same problem), the figures, exit codes and errors
// naming the flag or quantity.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "design_test_support.hpp"
#include "support/cli_run.hpp"
#include "magmas/design/attachment_design.hpp"

namespace {

using magmas::test::CliRun;
using magmas::test::paper_yaml;

CliRun run(const std::string& args, bool merge_stderr = true) { return magmas::test::run_cli("attach " + args, merge_stderr); }

magmas::design::AttachmentProblem cli_default_problem(int k) {
  magmas::design::AttachmentProblem p;  // the verb's defaults on paper.yaml
  p.beam = magmas::design_test::kPaperLoad;
  p.modes = 2;
  p.masses.assign(k, 1.0);
  p.x_min = 0.25;
  p.min_spacing = 0.3;
  return p;
}

TEST(AttachCli, JsonMatchesTheLibrary) {
  for (int k : {1, 2}) {
    const CliRun r = run("--config " + paper_yaml() + " --robots " + std::to_string(k) + " --json", false);
    ASSERT_EQ(r.code, 0) << r.out;
    const auto j = nlohmann::json::parse(r.out);
    const auto d = magmas::design::design_attachment(cli_default_problem(k));
    ASSERT_EQ(j["positions"].size(), static_cast<std::size_t>(k));
    for (int i = 0; i < k; ++i) EXPECT_DOUBLE_EQ(j["positions"][i].get<double>(), d.positions[i]);
    EXPECT_DOUBLE_EQ(j["measure"].get<double>(), d.measure);
    EXPECT_EQ(j["evaluations"].get<int>(), d.evaluations);
    EXPECT_EQ(j["algorithm"].get<std::string>(), d.algorithm);
    for (const char* c : {"design", "control", "physical"}) {
      ASSERT_TRUE(j["conditions"].contains(c)) << c;
      EXPECT_TRUE(j["conditions"][c]["value"].is_number()) << c;
      EXPECT_TRUE(j["conditions"][c]["satisfied"].get<bool>()) << c;
    }
    EXPECT_DOUBLE_EQ(j["conditions"]["design"]["value"].get<double>(), d.design.value);
    EXPECT_TRUE(j["controllable"].get<bool>());
    EXPECT_EQ(j["status"].get<std::string>(), "success");
  }
}

TEST(AttachCli, HumanOutputProgressAndMasses) {
  const CliRun r = run("--config " + paper_yaml() + " --robots 2 --masses 0.5,1.5 --fix-tip");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("magmas attach: search done"), std::string::npos) << r.out;  // progress (stderr)
  EXPECT_NE(r.out.find("last robot fixed at the tip"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Theorem 1 at the optimum"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("2.500000"), std::string::npos) << r.out;  // the tip robot
  EXPECT_NE(r.out.find("rank C = 4 of 4 -> controllable"), std::string::npos) << r.out;
}

TEST(AttachCli, FiguresAndJsonFile) {
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) GTEST_SKIP() << "gnuplot not installed";
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("magmas_attach_cli_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const CliRun r1 = run("--config " + paper_yaml() + " --robots 1 --profile-samples 60 --out " + dir.string());
  ASSERT_EQ(r1.code, 0) << r1.out;
  EXPECT_GT(fs::file_size(dir / "attach_measure.png"), 1000u);
  const CliRun r2 = run("--config " + paper_yaml() + " --robots 2 --map-samples 20 --out " + dir.string());
  ASSERT_EQ(r2.code, 0) << r2.out;
  EXPECT_GT(fs::file_size(dir / "attach_map.png"), 1000u);
  // attach.json is the last run's, complete.
  std::ifstream in(dir / "attach.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["robots"].get<int>(), 2);
  EXPECT_EQ(j["files"].size(), 5u);  // system.yaml, the map data, PNG, gnuplot script, attach.json
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();  // no temporaries left
  fs::remove_all(dir);
}

TEST(AttachCli, ErrorsNameTheFlagOrQuantity) {
  const std::string cfg = "--config " + paper_yaml();
  struct Case {
    std::string args, needle;
  };
  for (const Case& c : {Case{cfg + " --robots 3 --masses 1,2", "--masses: 2 values ('1,2'), expected 1 or 3"},
                        Case{cfg + " --robots 2 --masses 1,x", "--masses: item 2 is 'x'"},
                        Case{cfg + " --robots 3 --min-spacing 1.2", "do not fit"},
                        Case{cfg + " --robots 1 --x-min 3", "x_min = 3 m, expected in (0, L = 2.5 m]"},
                        Case{cfg + " --robots 1 --measure best", "--measure: 'best', expected gain or gramian"},
                        Case{cfg + " --robots 1 --global STOGO", "global algorithm 'STOGO'"},
                        Case{"--config /nonexistent.yaml --robots 1", "/nonexistent.yaml"}}) {
    const CliRun r = run(c.args);
    EXPECT_EQ(r.code, 2) << c.args << ": " << r.out;
    EXPECT_NE(r.out.find(c.needle), std::string::npos) << c.args << ": " << r.out;
  }
  const CliRun none = run(cfg);  // --robots is required
  EXPECT_NE(none.code, 0);
  EXPECT_NE(none.out.find("--robots"), std::string::npos) << none.out;
}

}  // namespace
