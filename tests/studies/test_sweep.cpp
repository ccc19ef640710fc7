// The robustness sweep (studies/sweep.hpp) as a library: spec validation, the counter-based
// case generator, the store's resume rules and the summary's statistics.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <unistd.h>

#include "magmas/core/error.hpp"
#include "studies/sweep.hpp"

namespace magmas::studies {
namespace {

const std::string kBase = std::string(MAGMAS_SOURCE_DIR) + "/experiments/sweeps";

std::string spec_text(const std::string& parameters, const std::string& extra = "cases: 40\n") {
  return "system: ../configs/paper.yaml\ncontrollers: [lqr, mpc]\nseed: 5\noptions: {duration: 2}\n" + extra +
         "parameters:\n" + parameters;
}

SweepSpec parse(const std::string& text) { return parse_sweep_spec(text, "spec.yaml", kBase); }

/// The message of the InputError `text` raises ("" if none).
std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string temp_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("magmas_sweep_" + std::to_string(::getpid()) + "_" + name);
  std::filesystem::remove_all(d);
  return d.string();
}

TEST(SweepSpec, TheShippedSpecsAreValid) {
  for (const char* name : {"robustness.yaml", "tiny.yaml", "bench40.yaml"}) {
    const SweepSpec s = load_sweep_spec(kBase + "/" + name);
    EXPECT_GT(s.cases, 0) << name;
    EXPECT_EQ(s.hash.size(), 16u);
  }
  const SweepSpec r = load_sweep_spec(kBase + "/robustness.yaml");
  EXPECT_GE(r.cases, 500);
  EXPECT_EQ(r.parameters.size(), sweep_parameter_names().size());
}

TEST(SweepSpec, ErrorsNameTheLineTheKeyAndTheExpectation) {
  // An unknown parameter, with a suggestion.
  std::string e = error_of(spec_text("  ei_scal: 1.0\n"));
  EXPECT_NE(e.find("spec.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("ei_scale"), std::string::npos) << e;
  // An unbounded normal on a bounded parameter.
  e = error_of(spec_text("  rhoa_scale: {distribution: normal, mean: 1, std: 0.1}\n"));
  EXPECT_NE(e.find("parameters.rhoa_scale"), std::string::npos) << e;
  EXPECT_NE(e.find("min and max"), std::string::npos) << e;
  // A support outside the valid range.
  e = error_of(spec_text("  ei_scale: {distribution: uniform, min: -0.5, max: 1.2}\n"));
  EXPECT_NE(e.find("parameters.ei_scale.min"), std::string::npos) << e;
  EXPECT_NE(e.find("(0, 100]"), std::string::npos) << e;
  // A robot shifted off the load (the paper's robot is at 1.5 m of a 1.5 m load).
  e = error_of(spec_text("  robot_position_shift: {distribution: uniform, min: -0.1, max: 0.1}\n"));
  EXPECT_NE(e.find("robot_position_shift"), std::string::npos) << e;
  EXPECT_NE(e.find("found '0.1'"), std::string::npos) << e;
  EXPECT_NE(e.find("(-2.5, 0]"), std::string::npos) << e;
  // min >= max, an unknown distribution, a non-integer delay, a distribution on delay.
  EXPECT_NE(error_of(spec_text("  ei_scale: {distribution: uniform, min: 1.1, max: 0.9}\n")).find("expected max > min"),
            std::string::npos);
  EXPECT_NE(error_of(spec_text("  ei_scale: {distribution: gamma, min: 1, max: 2}\n")).find("uniform, normal"),
            std::string::npos);
  EXPECT_NE(error_of(spec_text("  delay_steps: {values: [0, 0.5]}\n")).find("0 or 1"), std::string::npos);
  EXPECT_NE(error_of(spec_text("  delay_steps: {distribution: uniform, min: 0, max: 1}\n")).find("not a distribution"),
            std::string::npos);
  // Cases: missing, zero, too many, fractional; a grid with a distribution or with cases.
  EXPECT_NE(error_of(spec_text("  ei_scale: 1\n", "")).find("cases"), std::string::npos);
  EXPECT_NE(error_of(spec_text("  ei_scale: 1\n", "cases: 0\n")).find("1..1000000"), std::string::npos);
  EXPECT_NE(error_of(spec_text("  ei_scale: 1\n", "cases: 2000000\n")).find("1..1000000"), std::string::npos);
  EXPECT_NE(error_of(spec_text("  ei_scale: 1\n", "cases: 2.5\n")).find("whole number"), std::string::npos);
  EXPECT_NE(error_of(spec_text("  ei_scale: {distribution: uniform, min: 0.9, max: 1.1}\n", "grid: true\n"))
                .find("a grid takes"),
            std::string::npos);
  EXPECT_NE(error_of(spec_text("  ei_scale: 1\n", "grid: true\ncases: 3\n")).find("remove `cases`"), std::string::npos);
  // Controllers and scenarios: unknown (with a suggestion), listed twice, a subset larger than cases.
  EXPECT_NE(error_of("system: ../configs/paper.yaml\ncontrollers: [lqr, mcp]\ncases: 2\n").find("did you mean mpc"),
            std::string::npos);
  EXPECT_NE(error_of("system: ../configs/paper.yaml\ncontrollers: [lqr, lqr]\ncases: 2\n").find("twice"),
            std::string::npos);
  EXPECT_NE(error_of("system: ../configs/paper.yaml\ncontrollers: [{name: rti, cases: 5}]\ncases: 2\n")
                .find("controllers[0].cases"),
            std::string::npos);
  EXPECT_NE(error_of("system: ../configs/paper.yaml\nscenarios: [puls]\ncontrollers: [lqr]\ncases: 2\n")
                .find("did you mean pulse"),
            std::string::npos);
  // The system: missing file; a system the benchmark cannot run (no robot).
  EXPECT_NE(error_of("system: nowhere.yaml\ncontrollers: [lqr]\ncases: 2\n").find("no such system file"),
            std::string::npos);
  // Options are validated with their key's line.
  e = error_of("system: ../configs/paper.yaml\ncontrollers: [lqr]\ncases: 2\noptions: {duration: -1}\n");
  EXPECT_NE(e.find("spec.yaml:4: key `options`"), std::string::npos) << e;
  EXPECT_NE(e.find("duration = -1 s"), std::string::npos) << e;
  e = error_of("system: ../configs/paper.yaml\ncontrollers: [lqr]\ncases: 2\noptions: {durations: 3}\n");
  EXPECT_NE(e.find("did you mean"), std::string::npos) << e;
}

TEST(SweepSpec, TheHashFollowsTheMeaningNotTheText) {
  const SweepSpec a = parse(spec_text("  ei_scale: {distribution: uniform, min: 0.8, max: 1.2}\n"));
  const SweepSpec comment = parse("# a comment\n" + spec_text("  ei_scale: {distribution: uniform, max: 1.2, min: 0.8}\n"));
  EXPECT_EQ(a.hash, comment.hash);
  EXPECT_NE(a.hash, parse(spec_text("  ei_scale: {distribution: uniform, min: 0.8, max: 1.3}\n")).hash);
  EXPECT_NE(a.hash, parse(spec_text("  ei_scale: {distribution: uniform, min: 0.8, max: 1.2}\n", "cases: 41\n")).hash);
  // An inline system equal to the file's gives the same hash; another EI does not.
  std::ifstream in(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  std::string line, system = "system:\n";
  while (std::getline(in, line)) system += "  " + line + "\n";
  const std::string rest =
      "controllers: [lqr, mpc]\nseed: 5\noptions: {duration: 2}\ncases: 40\nparameters:\n  ei_scale: "
      "{distribution: uniform, min: 0.8, max: 1.2}\n";
  EXPECT_EQ(a.hash, parse(system + rest).hash);
  std::string stiffer = system;
  const auto at = stiffer.find("EI:");
  ASSERT_NE(at, std::string::npos);
  stiffer.replace(at, stiffer.find('\n', at) - at, "EI: 123.0");
  EXPECT_NE(a.hash, parse(stiffer + rest).hash);
}

TEST(SweepCases, AreAFunctionOfTheSeedAndTheIndexOnly) {
  const SweepSpec s = parse(spec_text(
      "  ei_scale: {distribution: uniform, min: 0.8, max: 1.2}\n"
      "  robot_mass_scale: {distribution: normal, mean: 1.0, std: 0.1, min: 0.85, max: 1.1}\n"
      "  delay_steps: {values: [0, 1]}\n"));
  std::map<std::string, double> forward, backward;
  const RunPerturbation a = sweep_case(s, 17, &forward);
  for (long i = 39; i >= 0; --i) sweep_case(s, i);
  const RunPerturbation b = sweep_case(s, 17, &backward);
  EXPECT_EQ(forward, backward);
  EXPECT_EQ(a.ei_scale, b.ei_scale);
  EXPECT_EQ(a.noise_seed, b.noise_seed);
  EXPECT_NE(sweep_case(s, 16).ei_scale, a.ei_scale);
  EXPECT_NE(sweep_case(s, 16).noise_seed, a.noise_seed);
  // Adding a parameter leaves the others' draws unchanged (one stream per parameter).
  const SweepSpec more = parse(spec_text(
      "  ei_scale: {distribution: uniform, min: 0.8, max: 1.2}\n"
      "  rhoa_scale: {distribution: uniform, min: 0.8, max: 1.2}\n"
      "  robot_mass_scale: {distribution: normal, mean: 1.0, std: 0.1, min: 0.85, max: 1.1}\n"
      "  delay_steps: {values: [0, 1]}\n"));
  EXPECT_EQ(sweep_case(more, 17).ei_scale, a.ei_scale);
  EXPECT_EQ(sweep_case(more, 17).robot_mass_scale, a.robot_mass_scale);
  EXPECT_THROW(sweep_case(s, 40), InputError);
  EXPECT_THROW(sweep_case(s, -1), InputError);
}

TEST(SweepCases, FollowTheirDistributions) {
  const SweepSpec s = parse(spec_text(
      "  ei_scale: {distribution: uniform, min: 0.8, max: 1.2}\n"
      "  robot_mass_scale: {distribution: normal, mean: 1.0, std: 0.1, min: 0.9, max: 1.3}\n"
      "  noise_deflection: {values: [0, 0.001, 0.002]}\n",
      "cases: 20000\n"));
  double sum_u = 0, sum_u2 = 0, sum_t = 0, lo_t = 1e9, hi_t = -1e9;
  std::map<double, long> picks;
  const long n = s.cases;
  for (long i = 0; i < n; ++i) {
    const RunPerturbation p = sweep_case(s, i);
    sum_u += p.ei_scale;
    sum_u2 += p.ei_scale * p.ei_scale;
    sum_t += p.robot_mass_scale;
    lo_t = std::min(lo_t, p.robot_mass_scale);
    hi_t = std::max(hi_t, p.robot_mass_scale);
    ++picks[p.noise_deflection];
  }
  // Uniform(0.8, 1.2): mean 1, variance 0.4^2 / 12; 4 standard errors.
  const double mean_u = sum_u / n, var_u = sum_u2 / n - mean_u * mean_u;
  EXPECT_NEAR(mean_u, 1.0, 4 * 0.1155 / std::sqrt(n));
  EXPECT_NEAR(var_u, 0.16 / 12, 0.16 / 12 * 0.05);
  // Normal(1, 0.1) truncated to [0.9, 1.3]: mean mu + sigma (phi(a) - phi(b)) / (Phi(b) - Phi(a)),
  // a = -1, b = 3.
  const auto phi = [](double x) { return std::exp(-0.5 * x * x) / std::sqrt(2 * M_PI); };
  const auto Phi = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
  const double mean_t = 1.0 + 0.1 * (phi(-1) - phi(3)) / (Phi(3) - Phi(-1));
  EXPECT_NEAR(sum_t / n, mean_t, 4 * 0.07 / std::sqrt(n));
  EXPECT_GE(lo_t, 0.9);
  EXPECT_LE(hi_t, 1.3);
  EXPECT_LT(lo_t, 0.901);
  // A list: each value about a third of the time.
  ASSERT_EQ(picks.size(), 3u);
  for (const auto& [v, c] : picks) EXPECT_NEAR(static_cast<double>(c) / n, 1.0 / 3, 0.015) << v;
}

TEST(SweepCases, AGridEnumeratesEveryCombinationOnce) {
  const SweepSpec s = parse(spec_text(
      "  ei_scale: {values: [0.8, 1.0, 1.2]}\n  rhoa_scale: 1.1\n  delay_steps: {values: [0, 1]}\n"
      "  pulse_scale: {values: [0.5, 1.5]}\n",
      "grid: true\n"));
  ASSERT_EQ(s.cases, 12);
  std::set<std::tuple<double, int, double>> seen;
  for (long i = 0; i < s.cases; ++i) {
    const RunPerturbation p = sweep_case(s, i);
    EXPECT_EQ(p.rhoa_scale, 1.1);
    seen.insert({p.ei_scale, p.delay_steps, p.pulse_scale});
  }
  EXPECT_EQ(seen.size(), 12u);
  // The last list varies fastest.
  EXPECT_EQ(sweep_case(s, 0).pulse_scale, 0.5);
  EXPECT_EQ(sweep_case(s, 1).pulse_scale, 1.5);
  EXPECT_EQ(sweep_case(s, 2).delay_steps, 1);
}

TEST(SweepTasks, CoverEachControllersCasesOnceExpensiveFirst) {
  const SweepSpec s = parse("system: ../configs/paper.yaml\nscenarios: [pulse, pulse-bounded]\n"
                            "controllers: [lqr, {name: rti, cases: 3}]\ncases: 5\n");
  const auto tasks = sweep_tasks(s);
  ASSERT_EQ(tasks.size(), 2u * 5 + 2u * 3);
  EXPECT_EQ(s.controllers[static_cast<std::size_t>(tasks.front().controller)].name, "rti");
  std::set<std::tuple<long, int, int>> keys;
  for (const auto& t : tasks) keys.insert({t.case_index, t.scenario, t.controller});
  EXPECT_EQ(keys.size(), tasks.size());
  const std::set<SweepKey> done{{0, "pulse", "lqr"}, {2, "pulse-bounded", "rti"}};
  EXPECT_EQ(remaining_tasks(s, done).size(), tasks.size() - 2);
}

TEST(SweepTask, IsARecordWithItsParametersAndNoTime) {
  const SweepSpec s = parse(spec_text("  ei_scale: {distribution: uniform, min: 0.8, max: 1.2}\n", "cases: 3\n"));
  const SweepOutput a = run_sweep_task(s, {1, 0, 0}), b = run_sweep_task(s, {1, 0, 0}, 3);
  EXPECT_EQ(a.record, b.record);  // rank and timing are not in the record
  const auto r = nlohmann::json::parse(a.record);
  EXPECT_EQ(r["status"], "success");
  EXPECT_EQ(r["spec"], s.hash);
  EXPECT_EQ(r["case"], 1);
  EXPECT_EQ(r["controller"], "lqr");
  EXPECT_DOUBLE_EQ(r["parameters"]["ei_scale"].get<double>(), sweep_case(s, 1).ei_scale);
  EXPECT_GT(r["rms_tip_deflection"].get<double>(), 0.0);
  EXPECT_GE(r["peak_tip_deflection"].get<double>(), r["rms_tip_deflection"].get<double>());
  EXPECT_EQ(nlohmann::json::parse(b.timing)["rank"], 3);
  // The plant differs from case to case: another EI, another response.
  EXPECT_NE(nlohmann::json::parse(run_sweep_task(s, {2, 0, 0}).record)["rms_tip_deflection"], r["rms_tip_deflection"]);
}

// A second method: a case without perturbation is the benchmark's own run of the scenario.
TEST(SweepTask, WithoutPerturbationIsTheBenchmarksRun) {
  const SweepSpec s = parse("system: ../configs/paper.yaml\ncontrollers: [lqr, mpc]\ncases: 1\noptions: {duration: 3}\n");
  LqrVsMpcOptions o = s.options;
  o.out_dir = "";
  o.figures = false;
  o.scenarios = {"pulse-bounded"};
  o.controllers = {"lqr", "mpc"};
  const LqrVsMpcResult bench = run_lqr_vs_mpc(s.system.system, o);
  for (int c = 0; c < 2; ++c) {
    const auto r = nlohmann::json::parse(run_sweep_task(s, {0, 0, c}).record);
    const LqrVsMpcRun& b = bench.get("pulse-bounded", c == 0 ? "lqr" : "mpc");
    EXPECT_DOUBLE_EQ(r["rms_tip_deflection"].get<double>(), b.rms_tip_deflection);
    EXPECT_DOUBLE_EQ(r["peak_tip_deflection"].get<double>(), b.peak_tip_deflection);
    EXPECT_DOUBLE_EQ(r["lqr_cost"].get<double>(), b.lqr_cost);
  }
}

TEST(SweepStore, ResumesDropsATornLineAndRefusesAnotherSpec) {
  const SweepSpec s = parse(spec_text("  ei_scale: 1.0\n", "cases: 3\n"));
  const std::string dir = temp_dir("store");
  {
    SweepStore store(dir, s);
    EXPECT_TRUE(store.done().empty());
    store.append(run_sweep_task(s, {0, 0, 0}));
    store.append(run_sweep_task(s, {1, 0, 1}));
    // A second sweep into the same folder while this one runs.
    EXPECT_THROW(SweepStore(dir, s), InputError);
  }
  // A torn last line, as a kill in the middle of a write leaves it.
  {
    std::ofstream out(dir + "/records.jsonl", std::ios::app);
    out << "{\"spec\":\"" << s.hash << "\",\"case\":2,";
  }
  {
    SweepStore store(dir, s);
    EXPECT_EQ(store.dropped_torn(), 1);
    EXPECT_EQ(store.done().size(), 2u);
    EXPECT_EQ(remaining_tasks(s, store.done()).size(), 4u);
  }
  EXPECT_EQ(read_sweep_records(dir).size(), 2u);
  // Another spec into the same folder.
  const SweepSpec other = parse(spec_text("  ei_scale: 1.1\n", "cases: 3\n"));
  try {
    SweepStore store(dir, other);
    ADD_FAILURE() << "another spec was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("another spec"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

/// A record line of `spec` with the given status and metrics.
std::string record(const SweepSpec& s, long c, const std::string& ctrl, const std::string& status, double rms,
                   double peak) {
  return nlohmann::json{{"spec", s.hash},         {"case", c},          {"scenario", "pulse-bounded"},
                        {"controller", ctrl},     {"status", status},   {"rms_tip_deflection", rms},
                        {"peak_tip_deflection", peak}, {"bound_violation_time", 0.0}, {"rms_effort", 1.0}}
      .dump();
}

TEST(SweepSummary, CountsFailuresApartAndPairsOnTheSameCases) {
  const SweepSpec s = parse(spec_text("  ei_scale: 1.0\n", "cases: 6\n"));
  std::vector<std::string> lines;
  const double lqr[6] = {1, 2, 3, 4, 5, 6}, mpc[6] = {0.5, 1.5, 3.5, 3.0, 4.0, 100};
  for (long i = 0; i < 6; ++i) {
    lines.push_back(record(s, i, "lqr", "success", lqr[i], 2 * lqr[i]));
    lines.push_back(record(s, i, "mpc", i == 5 ? "blow-up" : "success", mpc[i], 2 * mpc[i]));
  }
  lines.push_back(record(s, 0, "lqr", "success", 1, 2));  // a duplicate key counts once
  const SweepSummary sum = summarize_sweep(s, lines);
  EXPECT_EQ(sum.records, 12);
  EXPECT_EQ(sum.expected, 12);
  ASSERT_EQ(sum.groups.size(), 2u);
  const SweepGroup& g_lqr = sum.groups[0];
  const SweepGroup& g_mpc = sum.groups[1];
  EXPECT_EQ(g_lqr.controller, "lqr");
  EXPECT_EQ(g_lqr.failures, 0);
  EXPECT_EQ(g_mpc.failures, 1);
  EXPECT_EQ(g_mpc.failed_cases, std::vector<long>{5});
  EXPECT_EQ(g_mpc.statuses.at("blow-up"), 1);
  EXPECT_NEAR(g_mpc.failure_rate.value, 1.0 / 6, 1e-12);
  EXPECT_LT(g_mpc.failure_rate.ci.lo, 1.0 / 6);
  EXPECT_GT(g_mpc.failure_rate.ci.hi, 1.0 / 6);
  // Statistics over the successes: lqr median of 1..6 = 3.5, p90 = 5.5; mpc's worst is 4 (case 4):
  // the failed case's 100 is not a metric.
  const auto& rms_lqr = g_lqr.metrics.at("rms_tip_deflection");
  EXPECT_DOUBLE_EQ(rms_lqr.median.value, 3.5);
  EXPECT_DOUBLE_EQ(rms_lqr.p90.value, 5.5);
  EXPECT_DOUBLE_EQ(rms_lqr.mean.value, 3.5);
  EXPECT_LE(rms_lqr.median.ci.lo, 3.5);
  EXPECT_GE(rms_lqr.median.ci.hi, 3.5);
  EXPECT_DOUBLE_EQ(rms_lqr.worst, 6.0);
  EXPECT_EQ(rms_lqr.worst_case, 5);
  EXPECT_DOUBLE_EQ(g_mpc.metrics.at("rms_tip_deflection").worst, 4.0);
  EXPECT_EQ(g_mpc.metrics.at("rms_tip_deflection").worst_case, 4);
  // Paired on cases 0..4: lqr - mpc = 0.5, 0.5, -0.5, 1, 1: median 0.5, mean 0.5, lqr lower on 1 of 5.
  const auto pair = std::find_if(sum.pairs.begin(), sum.pairs.end(),
                                 [](const SweepPair& p) { return p.metric == "rms_tip_deflection"; });
  ASSERT_NE(pair, sum.pairs.end());
  EXPECT_EQ(pair->a, "lqr");
  EXPECT_EQ(pair->b, "mpc");
  EXPECT_EQ(pair->cases, 5);
  EXPECT_DOUBLE_EQ(pair->median_difference.value, 0.5);
  EXPECT_DOUBLE_EQ(pair->mean_difference.value, 0.5);
  EXPECT_DOUBLE_EQ(pair->a_better.value, 0.2);
  // The summary is a function of the records: the same twice, in any order.
  std::vector<std::string> reversed(lines.rbegin() + 1, lines.rend());
  const SweepSummary again = summarize_sweep(s, reversed);
  EXPECT_EQ(sweep_summary_json(s, sum), sweep_summary_json(s, again));
  // Records of another spec are refused.
  lines.push_back(nlohmann::json{{"spec", "0000000000000000"}, {"case", 0}}.dump());
  EXPECT_THROW(summarize_sweep(s, lines), InputError);
  EXPECT_NE(sweep_summary_markdown(s, sum).find("| lqr - mpc | rms_tip_deflection | 5 |"), std::string::npos);
}

}  // namespace
}  // namespace magmas::studies
