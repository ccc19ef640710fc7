// `magmas` refusing bad input (README "Errors" and "Limits"): every bad flag or file exits 2 with
// one line `magmas: error: ...` naming it, before any work starts (no output folder, no file);
// sizes above the documented limits are refused with the estimate unless --force is given;
// --help and --version still exit 0 with their text.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <unistd.h>

#include "support/cli_run.hpp"

namespace {

namespace fs = std::filesystem;
using magmas::test::CliRun;
using magmas::test::paper_yaml;

CliRun run(const std::string& args) { return magmas::test::run_cli(args, true); }

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("magmas_cli_errors_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string paper_text() {
  std::ifstream in(paper_yaml());
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// paper.yaml with `from` replaced by `to`, written to DIR/name.
std::string edited_paper(const fs::path& dir, const std::string& name, const std::string& from, const std::string& to) {
  std::string text = paper_text();
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  const std::string path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

std::size_t lines(const std::string& s) {
  std::size_t n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

/// Exit 2, one line starting `magmas: error: `, containing every one of `needles`.
void expect_refused(const std::string& args, std::initializer_list<const char*> needles) {
  SCOPED_TRACE(args);
  const CliRun r = run(args);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_EQ(lines(r.out), 1u) << r.out;
  EXPECT_EQ(r.out.rfind("magmas: error: ", 0), 0u) << r.out;
  for (const char* n : needles) EXPECT_NE(r.out.find(n), std::string::npos) << "'" << n << "' in: " << r.out;
}

TEST(CliErrors, ParseErrorsExitTwoWithOneLine) {
  // Before: CLI11's own codes (104 not a number, 109 unknown flag, 114 repeated, 106 missing) and two lines.
  const std::string c = " --config " + paper_yaml();
  expect_refused("simulate" + c + " --duration abc", {"--duration", "'abc'", "not a number"});
  expect_refused("simulate" + c + " --no-such-flag", {"--no-such-flag"});
  expect_refused("simulate" + c + " --duration 1 --duration 2", {"--duration"});
  expect_refused("attach" + c, {"--robots"});
  expect_refused("no-such-verb", {"no-such-verb"});
  expect_refused("", {"subcommand"});
  // --help and --version keep exit 0 and their text.
  const CliRun help = run("simulate --help");
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("--force"), std::string::npos) << help.out;
  const CliRun version = run("--version");
  EXPECT_EQ(version.code, 0);
  EXPECT_NE(version.out.find("magmas 0.1.0"), std::string::npos) << version.out;
}

TEST(CliErrors, NanNegativeZeroAndEmptyNeverMeanDefault) {
  const std::string c = " --config " + paper_yaml();
  // Before: nan slipped past `<= 0 means default` (paper: exit 1 vector::reserve; controllability: the
  // config's position used), an explicit 0 or '' meant the default, a trailing comma was dropped.
  expect_refused("paper" + c + " --duration nan --out ''", {"--duration", "'nan'", "> 0"});
  expect_refused("paper" + c + " --integrator euler --out ''", {"--integrator", "euler", "rk4", "semi-implicit"});
  expect_refused("simulate" + c + " --dt -1e-3", {"--dt", "'-1e-3'"});
  expect_refused("controllability" + c + " --position nan", {"--position", "'nan'"});
  expect_refused("controllability" + c + " --horizon 0", {"--horizon", "'0'"});
  expect_refused("controllability" + c + " --theta-ar-rel inf", {"--theta-ar-rel"});
  expect_refused("plan" + c + " --task x.yaml --intervals 0", {"--intervals", "'0'"});
  expect_refused("bench lqr-vs-mpc" + c + " --controllers '' --out ''", {"--controllers", "empty"});
  expect_refused("bench lqr-vs-mpc" + c + " --scenarios ',' --out ''", {"--scenarios", "empty item"});
  expect_refused("bench lqr-vs-mpc" + c + " --controllers lqr, --out ''", {"--controllers", "empty item"});
  expect_refused("simulate" + c + " --q0 ''", {"--q0", "empty"});
  expect_refused("simulate" + c + " --tau 1,2,3,", {"--tau", "empty item"});
  expect_refused("modes --EI nan --rhoA 1 --length 1", {"--EI", "'nan'"});
  // Before: identify's `0 means unknown` flags took nan and negative values as "not given".
  expect_refused("identify --length 2.5 --frequencies 1.4,9 --rhoA nan", {"--rhoA", "'nan'"});
  expect_refused("identify --length 2.5 --frequencies 1.4,9 --beam-mass nan", {"--beam-mass", "'nan'"});
  expect_refused("identify --length 2.5 --frequencies 1.4,9 --tip-position -1", {"--tip-position", "'-1'"});
  expect_refused("identify --length 2.5 --frequencies 1.4,9 --tip-mass -0.5", {"--tip-mass", "'-0.5'"});
  expect_refused("identify --length 2.5 --frequencies 1.4,9 --modes 0", {"--modes", "'0'"});
  expect_refused("simulate --config ''", {"--config", "empty"});
  // Before: "--evaluations: 18446744073709551615..." style numbers; now the value as typed.
  expect_refused("attach" + c + " --robots 1 --evaluations -1", {"--evaluations", "'-1'", "1..10000000"});
  expect_refused("attach" + c + " --robots 1 --modes 2.5", {"--modes", "not whole"});
}

TEST(CliErrors, AbsurdSizesAreRefusedBeforeTheWorkWithTheEstimate) {
  const fs::path dir = temp_dir("sizes");
  const std::string c = " --config " + paper_yaml();
  const auto t0 = std::chrono::steady_clock::now();
  // Before: a 1 GB simulation.csv.tmp in 10 s; 1e-300 / 1e300 / 1e9 never ended.
  const std::string out = (dir / "sim").string();
  expect_refused("simulate" + c + " --log-rate 1e12 --duration 0.01 --out " + out, {"--log-rate", "log rows", "TB", "--force"});
  expect_refused("simulate" + c + " --dt 1e-300 --duration 1 --out " + out, {"--dt", "even with --force"});
  expect_refused("simulate" + c + " --rate 1e300 --duration 1 --out " + out, {"--rate", "even with --force"});
  expect_refused("simulate" + c + " --duration 1e9 --out " + out, {"--duration", "of work", "--force"});
  expect_refused("simulate" + c + " --duration 1e10 --force --out " + out, {"--duration", "even with --force"});
  EXPECT_FALSE(fs::exists(out));  // refused before the output folder was made
  // Before: 10.3 GB after 60 s and growing.
  expect_refused("controllability" + c + " --sweep --sweep-positions 2147483647", {"--sweep-positions", "grid points", "--force"});
  expect_refused("paper" + c + " --duration 1e7 --out " + (dir / "paper").string(), {"--duration"});
  EXPECT_FALSE(fs::exists(dir / "paper"));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 20.0);
}

TEST(CliErrors, TooLargeSystemsAreRefusedWithTheEstimate) {
  const fs::path dir = temp_dir("large");
  std::string links;
  for (int i = 0; i < 60; ++i) links += "    - {mass: 1.0, length: 0.1}\n";
  std::string text = paper_text();
  const auto a = text.find("  links:");
  ASSERT_NE(a, std::string::npos);
  const auto b = text.find("load:", a);
  ASSERT_NE(b, std::string::npos);
  text.replace(a, b - a, "  links:\n" + links);
  const std::string path = (dir / "links.yaml").string();
  std::ofstream(path) << text;
  expect_refused("dynamics --config " + path, {"arm.links", "60 links", "limit is 50", "evaluation", "--force"});
  EXPECT_NE(run("dynamics --config " + path + " --force --json").code, 2);
}

TEST(CliErrors, FilesAreReadStrictly) {
  const fs::path dir = temp_dir("files");
  // Before: exit 1 "bad conversion" naming nothing.
  const std::string list_key = edited_paper(dir, "list_key.yaml", "gravity:", "[a, b]: 1\ngravity:");
  expect_refused("dynamics --config " + list_key, {"list_key.yaml:", "used as a key"});
  // Before: "found an empty document".
  expect_refused("dynamics --config " + dir.string(), {dir.string().c_str(), "is a directory"});
  expect_refused("dynamics --config " + paper_yaml() + " --load " + dir.string(), {"is a directory"});
  // Before: ModalBeam: root not bracketed (exit 1) or silently absurd.
  expect_refused("modes --config " + edited_paper(dir, "rhoA.yaml", "rhoA: 0.205", "rhoA: 1e308"),
                 {"rhoA.yaml", "load.rhoA", "infinite load mass"});
  expect_refused("modes --config " + edited_paper(dir, "rhoA300.yaml", "rhoA: 0.205", "rhoA: 1e300"),
                 {"rhoA300.yaml", "times the load's mass"});
  expect_refused("modes --config " + edited_paper(dir, "ei.yaml", "EI: 51.3", "EI: 1e308"), {"load.EI", "rad/s"});
  expect_refused("modes --config " + edited_paper(dir, "robot.yaml", "mass: 1.0, position: 2.5", "mass: 1e-17, position: 2.5"),
                 {"aerial_robots[0].mass", "times the load's mass"});
  // Two point masses at one position: refused like two robots at one position.
  expect_refused("modes --EI 51.3 --rhoA 0.205 --length 2.5 --mass 1:0.5 --mass 1:0.7",
                 {"--mass", "two point masses at one position"});
}

TEST(CliErrors, AFailedPlanSaysNoPlanOnce) {
  const fs::path dir = temp_dir("plan");
  const std::string task = (dir / "task.yaml").string();
  {
    std::ifstream in(std::string(MAGMAS_SOURCE_DIR) + "/experiments/tasks/rest_to_rest.yaml");
    std::string t{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    const auto at = t.find("max_iterations: 300");
    ASSERT_NE(at, std::string::npos);
    t.replace(at, 19, "max_iterations: 2");
    std::ofstream(task) << t;
  }
  const CliRun r = run("plan --config " + paper_yaml() + " --task " + task + " --no-figure --no-report --out " +
                       (dir / "out").string());
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("no plan"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("no plan: no plan"), std::string::npos) << r.out;
}

}  // namespace
