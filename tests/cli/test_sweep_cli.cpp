// `magmas sweep` end to end: serial and under `mpirun -np 2` (byte-identical records after
// sorting), resume after `kill -9` of the serial run, of one MPI rank and of the whole MPI job
// (nothing lost, nothing duplicated), another spec into the same folder refused, bad specs
// exit 2 naming file, line and key.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "cli/cli_temp.hpp"
#include "support/cli_run.hpp"

extern char** environ;

namespace {

using magmas::test::CliRun;
using magmas::test::fresh_cli_dir;
using magmas::test::run_cli;
using magmas::test::run_shell;

const auto* const kCleanUp = ::testing::AddGlobalTestEnvironment(new magmas::test::CliTempCleanUp);

/// mpirun as root needs both variables; the ranks of a sanitizer build run without
/// LeakSanitizer (OpenMPI's own allocations are reported as leaks).
std::string mpirun(int ranks) {
  return "env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 "
         "mpirun -np " +
         std::to_string(ranks) + " --oversubscribe ";
}

bool have_mpirun() { return run_shell("command -v mpirun >/dev/null 2>&1").code == 0; }

/// A spec of `cases` cases of lqr and dlqr, 3 s each, in `dir`/spec.yaml.
std::string write_spec(const std::string& dir, int cases, const std::string& extra = "") {
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/spec.yaml";
  std::ofstream(path) << "system: " << MAGMAS_SOURCE_DIR << "/experiments/configs/paper.yaml\n"
                      << "controllers: [lqr, dlqr]\ncases: " << cases << "\nseed: 3\noptions: {duration: 3}\n"
                      << "parameters:\n  ei_scale: {distribution: uniform, min: 0.8, max: 1.2}\n"
                      << "  noise_deflection: {values: [0, 5.0e-4]}\n"
                      << "  pulse_time_shift: {distribution: uniform, min: -7.9, max: -6.5}\n"
                      << extra;
  return path;
}

std::vector<std::string> lines_of(const std::string& path) {
  std::vector<std::string> out;
  std::ifstream in(path);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

std::vector<std::string> sorted_records(const std::string& dir) {
  auto v = lines_of(dir + "/records.jsonl");
  std::sort(v.begin(), v.end());
  return v;
}

long count_lines(const std::string& path) {
  std::ifstream in(path);
  return std::count(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>(), '\n');
}

/// Starts `sh -c cmd` in its own process group; returns its pid.
pid_t spawn_shell(const std::string& cmd) {
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  const std::string full = "exec " + cmd;
  char* argv[] = {const_cast<char*>("sh"), const_cast<char*>("-c"), const_cast<char*>(full.c_str()), nullptr};
  pid_t pid = -1;
  posix_spawn(&pid, "/bin/sh", nullptr, &attr, argv, environ);
  posix_spawnattr_destroy(&attr);
  return pid;
}

/// Waits (up to 120 s) until `path` has at least `lines` lines; false if the process ended first.
bool wait_for_lines(const std::string& path, long lines, pid_t pid) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (std::chrono::steady_clock::now() < end) {
    if (count_lines(path) >= lines) return true;
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return false;
}

/// Waits (up to 60 s) until no process holds `dir`.lock (every rank of a killed job is gone).
bool wait_unlocked(const std::string& dir) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < end) {
    const int fd = ::open((dir + ".lock").c_str(), O_RDWR);
    if (fd < 0) return true;
    const bool free = ::flock(fd, LOCK_EX | LOCK_NB) == 0;
    ::close(fd);
    if (free) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

/// Every key once.
void expect_no_duplicates(const std::string& dir) {
  std::set<std::string> keys;
  for (const auto& l : lines_of(dir + "/records.jsonl")) {
    const auto r = nlohmann::json::parse(l);
    const std::string key = std::to_string(r["case"].get<long>()) + "/" + r["scenario"].get<std::string>() + "/" +
                            r["controller"].get<std::string>();
    EXPECT_TRUE(keys.insert(key).second) << "duplicate record " << key;
  }
}

class SweepCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // The reference: an uninterrupted serial run of a 30-case spec.
    ref_dir_ = fresh_cli_dir("sweep_ref");
    spec_ = write_spec(fresh_cli_dir("sweep_spec"), 30);
    const CliRun r = run_cli("sweep --spec " + spec_ + " --out " + ref_dir_ + " --no-figures --json", false);
    ASSERT_EQ(r.code, 0) << r.out;
    reference_ = sorted_records(ref_dir_);
  }
  static std::string spec_, ref_dir_;
  static std::vector<std::string> reference_;
};
std::string SweepCli::spec_, SweepCli::ref_dir_;
std::vector<std::string> SweepCli::reference_;

TEST_F(SweepCli, SerialRunWritesEveryRecordAndASummary) {
  ASSERT_EQ(reference_.size(), 60u);
  expect_no_duplicates(ref_dir_);
  const auto summary = nlohmann::json::parse(std::ifstream(ref_dir_ + "/summary.json"));
  EXPECT_EQ(summary["records"], 60);
  EXPECT_EQ(summary["complete"], true);
  ASSERT_EQ(summary["groups"].size(), 2u);
  for (const auto& g : summary["groups"]) {
    EXPECT_EQ(g["runs"], 30);
    const auto& median = g["metrics"]["rms_tip_deflection"]["median"];
    EXPECT_LE(median["ci95"][0].get<double>(), median["value"].get<double>());
    EXPECT_GE(median["ci95"][1].get<double>(), median["value"].get<double>());
  }
  EXPECT_TRUE(std::filesystem::exists(ref_dir_ + "/summary.md"));
  EXPECT_EQ(count_lines(ref_dir_ + "/timings.jsonl"), 60);
}

TEST_F(SweepCli, ARerunSkipsWhatIsDoneAndAnotherSpecIsRefused) {
  const CliRun again = run_cli("sweep --spec " + spec_ + " --out " + ref_dir_ + " --no-figures --json", false);
  ASSERT_EQ(again.code, 0) << again.out;
  const auto j = nlohmann::json::parse(again.out);
  EXPECT_EQ(j["run"]["ran"], 0);
  EXPECT_EQ(j["run"]["skipped"], 60);
  EXPECT_EQ(sorted_records(ref_dir_), reference_);
  // Another spec (one more case) into the same folder.
  const std::string other = write_spec(fresh_cli_dir("sweep_other_spec"), 31);
  const CliRun refused = run_cli("sweep --spec " + other + " --out " + ref_dir_ + " --no-figures");
  EXPECT_EQ(refused.code, 2) << refused.out;
  EXPECT_NE(refused.out.find("holds the sweep of another spec"), std::string::npos) << refused.out;
  EXPECT_EQ(sorted_records(ref_dir_), reference_);
}

TEST_F(SweepCli, ResumesAfterKill9WithNothingLostOrDuplicated) {
  const std::string dir = fresh_cli_dir("sweep_killed");
  const pid_t pid = spawn_shell(std::string(MAGMAS_CLI) + " sweep --spec " + spec_ + " --out " + dir +
                                " --no-figures >/dev/null 2>&1");
  ASSERT_TRUE(wait_for_lines(dir + "/records.jsonl", 12, pid)) << "the sweep ended before it could be killed";
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  const long before = count_lines(dir + "/records.jsonl");
  ASSERT_LT(before, 60);
  // As if the kill had come in the middle of a write: a torn last line.
  std::ofstream(dir + "/records.jsonl", std::ios::app) << "{\"spec\":\"torn";
  const CliRun resumed = run_cli("sweep --spec " + spec_ + " --out " + dir + " --no-figures --json", false);
  ASSERT_EQ(resumed.code, 0) << resumed.out;
  const auto j = nlohmann::json::parse(resumed.out);
  EXPECT_EQ(j["run"]["skipped"].get<long>(), before);
  EXPECT_EQ(j["run"]["dropped_torn_records"], 1);
  EXPECT_EQ(sorted_records(dir), reference_);
  expect_no_duplicates(dir);
}

TEST_F(SweepCli, MpiRecordsAreByteIdenticalToTheSerialOnes) {
  if (!have_mpirun()) {
    if (std::getenv("CI")) FAIL() << "mpirun is missing (scripts/setup.sh installs openmpi-bin)";
    GTEST_SKIP() << "mpirun is not installed";
  }
  const std::string dir = fresh_cli_dir("sweep_mpi");
  const CliRun r = run_shell(mpirun(2) + MAGMAS_CLI + " sweep --spec " + spec_ + " --out " + dir +
                             " --no-figures --json 2>/dev/null");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);  // rank 0 alone prints
  EXPECT_EQ(j["run"]["ranks"], 2);
  EXPECT_EQ(sorted_records(dir), reference_);
  // Both ranks worked: rank 1 is a real MPI rank, not a second rank 0 (sweep_mpi.hpp).
  long rank1 = 0;
  for (const auto& l : lines_of(dir + "/timings.jsonl")) rank1 += nlohmann::json::parse(l)["rank"] == 1;
  EXPECT_GT(rank1, 0);
  EXPECT_LT(rank1, 60);
  // The summary is a function of the records.
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(dir + "/summary.json"))["groups"],
            nlohmann::json::parse(std::ifstream(ref_dir_ + "/summary.json"))["groups"]);
}

TEST_F(SweepCli, MpiResumesAfterKill9OfARankAndOfTheWholeJob) {
  if (!have_mpirun()) {
    if (std::getenv("CI")) FAIL() << "mpirun is missing (scripts/setup.sh installs openmpi-bin)";
    GTEST_SKIP() << "mpirun is not installed";
  }
  // Each kill on its own folder, 8 records into the 60: 1. kill -9 of one rank (the newest
  // magmas process of the job: mpirun then ends the job); 2. kill -9 of the whole job, mpirun
  // and its ranks, as a scheduler does. Then the same command finishes the sweep.
  for (const bool whole_job : {false, true}) {
    const std::string dir = fresh_cli_dir(whole_job ? "sweep_mpi_killed_job" : "sweep_mpi_killed_rank");
    const std::string cmd = mpirun(2) + MAGMAS_CLI + " sweep --spec " + spec_ + " --out " + dir + " --no-figures";
    const pid_t pid = spawn_shell(cmd + " >/dev/null 2>&1");
    ASSERT_TRUE(wait_for_lines(dir + "/records.jsonl", 8, pid)) << "the job ended before it could be killed";
    if (whole_job) ::kill(-pid, SIGKILL);
    run_shell("pkill -9 " + std::string(whole_job ? "" : "-n ") + "-f '^" + std::string(MAGMAS_CLI) +
              " sweep --spec .*" + dir + "'");
    ::waitpid(pid, nullptr, 0);
    ASSERT_TRUE(wait_unlocked(dir)) << "a rank of the killed job still holds the folder";
    const long kept = count_lines(dir + "/records.jsonl");
    const CliRun r = run_shell(cmd + " --json 2>/dev/null");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_EQ(nlohmann::json::parse(r.out)["run"]["skipped"].get<long>(), kept);
    EXPECT_EQ(sorted_records(dir), reference_) << (whole_job ? "whole job killed" : "one rank killed");
    expect_no_duplicates(dir);
  }
}

TEST(SweepCliErrors, BadSpecsExit2NamingFileLineAndKey) {
  const std::string dir = fresh_cli_dir("sweep_bad");
  const std::string spec = write_spec(dir, 3, "  rhoa_scale: {distribution: uniform, min: 1.2, max: 0.8}\n");
  CliRun r = run_cli("sweep --spec " + spec + " --out " + dir + "/out");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(spec + ":10: key `parameters.rhoa_scale.max`"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/out"));
  r = run_cli("sweep --spec " + dir + "/missing.yaml --out " + dir + "/out");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("missing.yaml"), std::string::npos) << r.out;
  r = run_cli("sweep --help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("--spec"), std::string::npos);
  if (have_mpirun()) {
    // Under mpirun, the error is rank 0's, once, and the job fails.
    r = run_shell(mpirun(2) + MAGMAS_CLI + " sweep --spec " + spec + " --out " + dir + "/out 2>&1");
    EXPECT_NE(r.code, 0);
    EXPECT_NE(r.out.find("parameters.rhoa_scale.max"), std::string::npos) << r.out;
  }
}

}  // namespace
