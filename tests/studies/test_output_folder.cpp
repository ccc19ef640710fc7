// An --out folder is all or nothing, per run (studies/output_folder.hpp), and a figure is
// published only whole (studies/gnuplot.hpp):
//  - the OutputFolder on its own: publish onto an absent and onto an earlier folder, nothing
//    published by a run that threw, a second run refused while the first holds the lock
//    (naming the folder and the PID), stale temporaries removed, a folder of someone else's
//    files refused, the text files' paths moved onto D;
//  - `magmas paper` killed by SIGKILL mid-way: D is still the earlier complete run, a
//    concurrent run was refused (exit 2), the next run leaves no temporary;
//  - png_problem on whole, empty, truncated and foreign files, and render_png refusing a PNG
//    that gnuplot truncated (as on a full disk) while exiting 0.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "magmas/core/atomic_file.hpp"
#include "magmas/core/error.hpp"
#include "studies/gnuplot.hpp"
#include "studies/output_folder.hpp"
#include "support/cli_run.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using magmas::InputError;
using magmas::studies::OutputFolder;
using ::testing::HasSubstr;

/// A fresh empty directory for one test, below the system's temporary directory.
std::string fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("magmas_output_folder_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

std::string text_of(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Names in `parent` that start with `prefix`.
int entries_starting(const std::string& parent, const std::string& prefix) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(parent)) n += e.path().filename().string().rfind(prefix, 0) == 0;
  return n;
}

std::string thrown_by(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  ADD_FAILURE() << "nothing thrown";
  return "";
}

TEST(OutputFolder, PublishesWholeAndReplacesAnEarlierRun) {
  const std::string root = fresh_dir("publish"), d = root + "/out";
  {
    OutputFolder f(d, "test");
    EXPECT_EQ(f.staging(), d + ".tmp." + std::to_string(::getpid()));
    EXPECT_FALSE(fs::exists(d));  // nothing before publish()
    magmas::write_file_atomic(f.staging() + "/a.txt", "first\n");
    magmas::write_file_atomic(f.staging() + "/run.json", "{\"log\": \"" + f.staging() + "/a.txt\"}\n");
    std::vector<std::string> files{f.staging() + "/a.txt"};
    f.publish(&files);
    EXPECT_EQ(files[0], d + "/a.txt");
  }
  EXPECT_EQ(text_of(d + "/a.txt"), "first\n");
  EXPECT_EQ(text_of(d + "/run.json"), "{\"log\": \"" + d + "/a.txt\"}\n");  // the path moved onto D
  EXPECT_THAT(text_of(d + "/.magmas-output"), HasSubstr("magmas test\npid "));
  EXPECT_TRUE(magmas::studies::is_published_folder(d));
  {
    OutputFolder f(d, "test");  // an earlier run's folder: replaced whole
    magmas::write_file_atomic(f.staging() + "/b.txt", "second\n");
    EXPECT_EQ(text_of(d + ".lock"), std::to_string(::getpid()) + "\n");  // held, naming its holder
    f.publish();
  }
  EXPECT_FALSE(fs::exists(d + "/a.txt"));  // nothing of the earlier run is mixed in
  EXPECT_EQ(text_of(d + "/b.txt"), "second\n");
  EXPECT_EQ(entries_starting(root, "out."), 0);  // no .tmp, no .old, and the lock file went with the run
}

TEST(OutputFolder, ARunThatThrowsPublishesNothing) {
  const std::string root = fresh_dir("throws"), d = root + "/out";
  {
    OutputFolder f(d, "test");
    magmas::write_file_atomic(f.staging() + "/a.txt", "kept\n");
    f.publish();
  }
  try {
    OutputFolder f(d, "test");
    magmas::write_file_atomic(f.staging() + "/b.txt", "half\n");
    throw std::runtime_error("the study failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(text_of(d + "/a.txt"), "kept\n");
  EXPECT_FALSE(fs::exists(d + "/b.txt"));
  EXPECT_EQ(entries_starting(root, "out.tmp"), 0);
}

TEST(OutputFolder, ASecondRunIsRefusedWhileTheFirstHoldsTheLock) {
  const std::string d = fresh_dir("lock") + "/out";
  OutputFolder first(d, "test");
  // flock is per open file: a second open in this process conflicts like another process.
  const std::string m = thrown_by([&] { OutputFolder second(d, "test"); });
  EXPECT_EQ(m, d + " is in use by another magmas run (PID " + std::to_string(::getpid()) + ", lock " + d +
                   ".lock): wait for it to end or use another --out");
  EXPECT_TRUE(fs::exists(first.staging()));  // the refused run did not touch the first's files
}

TEST(OutputFolder, StaleTemporariesAreRemoved) {
  const std::string root = fresh_dir("stale"), d = root + "/out";
  fs::create_directories(d + ".tmp.999999999/sub");  // a killed run's
  fs::create_directories(d + ".old.12");
  std::ofstream(root + "/out.tmp.notes") << "the user's\n";  // not a temporary of ours
  OutputFolder f(d, "test");
  EXPECT_FALSE(fs::exists(d + ".tmp.999999999"));
  EXPECT_FALSE(fs::exists(d + ".old.12"));
  EXPECT_TRUE(fs::exists(root + "/out.tmp.notes"));
}

TEST(OutputFolder, RefusesAFolderItDidNotPublish) {
  const std::string root = fresh_dir("foreign");
  fs::create_directories(root + "/mine");
  std::ofstream(root + "/mine/thesis.tex") << "years of work\n";
  EXPECT_THAT(thrown_by([&] { OutputFolder f(root + "/mine", "test"); }),
              HasSubstr("--out " + root + "/mine: exists and holds files that no magmas run published"));
  EXPECT_TRUE(fs::exists(root + "/mine/thesis.tex"));
  std::ofstream(root + "/file") << "x\n";
  EXPECT_THAT(thrown_by([&] { OutputFolder f(root + "/file", "test"); }), HasSubstr("exists and is not a folder"));
  EXPECT_THAT(thrown_by([&] { OutputFolder f(".", "test"); }), HasSubstr("name a folder of its own"));
  const fs::path here = fs::current_path();
  fs::current_path(root + "/mine");
  EXPECT_THAT(thrown_by([&] { OutputFolder f(root, "test"); }), HasSubstr("the current directory or one above it"));
  fs::current_path(here);
  fs::create_directories(root + "/empty");  // an empty folder is fine
  OutputFolder f(root + "/empty/", "test");
  f.publish();
  EXPECT_TRUE(magmas::studies::is_published_folder(root + "/empty"));
}

/// Starts `cmd` (argv, no shell) in its own process group; returns its pid.
pid_t spawn(const std::vector<std::string>& cmd) {
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  std::vector<char*> argv;
  for (const auto& a : cmd) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  posix_spawn(&pid, argv[0], nullptr, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  return pid;
}

TEST(OutputFolderCli, PaperKilledMidwayLeavesTheEarlierRunWhole) {
  using magmas::test::run_cli;
  const std::string root = fresh_dir("paper_kill"), d = root + "/paper";
  const std::string quick = "paper --no-figures --no-report --out " + d + " --duration ";
  const auto first = run_cli(quick + "0.2");
  ASSERT_EQ(first.code, 0) << first.out;
  const std::string metrics = text_of(d + "/metrics.json");
  ASSERT_THAT(metrics, HasSubstr("\"duration_s\": 0.2"));
  // A long run, killed after its first file appears in its staging folder.
  const pid_t pid = spawn({MAGMAS_CLI, "paper", "--no-figures", "--no-report", "--duration", "600", "--out", d});
  ASSERT_GT(pid, 0);
  const std::string staging = d + ".tmp." + std::to_string(pid);
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  auto has_a_file = [&] {
    std::error_code ec;
    return fs::exists(staging, ec) && !fs::is_empty(staging, ec);
  };
  while (std::chrono::steady_clock::now() < end && !has_a_file())
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_TRUE(has_a_file()) << "no file appeared in " << staging;
  // While it runs, a second run on the folder is refused before any work.
  const auto second = run_cli(quick + "0.1");
  EXPECT_EQ(second.code, 2) << second.out;
  EXPECT_THAT(second.out, HasSubstr(d + " is in use by another magmas run (PID " + std::to_string(pid)));
  ::kill(-pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFSIGNALED(status));
  // D is the earlier complete run, untouched.
  EXPECT_EQ(text_of(d + "/metrics.json"), metrics);
  EXPECT_TRUE(fs::exists(staging));  // the dead run's temporary, until the next run
  const auto next = run_cli(quick + "0.1");
  ASSERT_EQ(next.code, 0) << next.out;
  EXPECT_THAT(next.out, HasSubstr(" files to " + d + " ("));
  EXPECT_THAT(text_of(d + "/metrics.json"), HasSubstr("\"duration_s\": 0.1"));
  EXPECT_THAT(text_of(d + "/metrics.json"), HasSubstr("\"log\": \"" + d + "/scenario1_proposed.csv\""));
  EXPECT_EQ(entries_starting(root, "paper."), 0);  // no .tmp, no .old, no lock file left
  // A sweep into a folder another verb published is refused, the folder kept.
  const auto sweep = run_cli("sweep --spec " + std::string(MAGMAS_SOURCE_DIR) + "/experiments/sweeps/tiny.yaml --out " +
                             d + " --no-figures");
  EXPECT_EQ(sweep.code, 2) << sweep.out;
  EXPECT_THAT(sweep.out, HasSubstr(d + " holds the output of another verb"));
  EXPECT_FALSE(fs::exists(d + "/records.jsonl"));
}

std::string write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

const std::string kSignature("\x89PNG\r\n\x1a\n", 8);
const std::string kIend("\0\0\0\0IEND\xae\x42\x60\x82", 12);

TEST(Figures, PngCheckWantsTheSignatureAndTheEndChunk) {
  using magmas::studies::png_problem;
  const std::string d = fresh_dir("png");
  const std::string ihdr("\0\0\0\x0dIHDR\0\0\0\x01\0\0\0\x01\x08\x02\0\0\0\x90wS\xde", 25);
  EXPECT_EQ(png_problem(write_bytes(d + "/whole.png", kSignature + ihdr + kIend)), "");
  EXPECT_EQ(png_problem(d + "/absent.png"), "missing");
  EXPECT_EQ(png_problem(write_bytes(d + "/empty.png", "")), "empty");
  EXPECT_EQ(png_problem(write_bytes(d + "/gif.png", "GIF89a" + ihdr + kIend)), "not a PNG (no PNG signature at the start)");
  EXPECT_EQ(png_problem(write_bytes(d + "/cut.png", kSignature + ihdr)), "truncated (no IEND chunk at the end; 33 bytes)");
  EXPECT_EQ(png_problem(write_bytes(d + "/cut_iend.png", kSignature + ihdr + kIend.substr(0, 11))),
            "truncated (no IEND chunk at the end; 44 bytes)");
  EXPECT_EQ(png_problem(write_bytes(d + "/sig_only.png", kSignature)), "truncated (no IEND chunk at the end; 8 bytes)");
}

TEST(Figures, ATruncatedFigureIsNotPublished) {
  if (!magmas::studies::gnuplot_available()) GTEST_SKIP() << "gnuplot is not installed";
  const std::string d = fresh_dir("render");
  const std::string plot = "set terminal pngcairo size 200,150\nset output '@OUT@'\nplot x\nunset output\n";
  magmas::studies::render_png(d + "/whole.png", plot);
  EXPECT_EQ(magmas::studies::png_problem(d + "/whole.png"), "");  // a real figure passes
  // gnuplot exits 0 but the file is cut short, as when the disk fills up.
  const std::string m = thrown_by(
      [&] { magmas::studies::render_png(d + "/cut.png", plot + "system('truncate -s 100 \"@OUT@\"')\n"); });
  EXPECT_THAT(m, HasSubstr("gnuplot exited 0 but the figure " + d + "/cut.png is truncated (no IEND chunk at the end; "
                           "100 bytes) (disk full?); not published"));
  EXPECT_FALSE(fs::exists(d + "/cut.png"));
  EXPECT_EQ(entries_starting(d, "cut.png.tmp"), 0);
}

}  // namespace
