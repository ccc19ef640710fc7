// studies/report.hpp: report.html is self-contained, carries the runs' data decimated for
// the animation, and draws the joints where the model's kinematics puts them. (The page in
// a real browser: tests/studies/report_browser_test.py.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <unistd.h>

#include "magmas/core/error.hpp"
#include "magmas/io/system_file.hpp"
#include "magmas/io/table_file.hpp"
#include "magmas/model/dynamics.hpp"
#include "studies/paper_study.hpp"
#include "studies/report.hpp"

namespace {

namespace fs = std::filesystem;
using magmas::studies::PaperStudyOptions;

const magmas::SystemConfig& paper_config() {
  static const magmas::SystemConfig cfg =
      magmas::io::load_system(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  return cfg;
}

std::string temp_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("magmas_test_report_" + std::to_string(getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The JSON of <script id="magmas-data">.
nlohmann::json report_data(const std::string& html) {
  const std::string open = "<script type=\"application/json\" id=\"magmas-data\">";
  const auto a = html.find(open);
  EXPECT_NE(a, std::string::npos) << "no data element";
  if (a == std::string::npos) return {};
  const auto b = html.find("</script>", a);
  return nlohmann::json::parse(html.substr(a + open.size(), b - a - open.size()));
}

constexpr double kDuration = 2.0;

/// A short paper study written to a temporary directory, with its report.
struct Study {
  std::string dir, html;
  magmas::studies::PaperStudyResult result;
};
const Study& study() {
  static const Study s = [] {
    Study st;
    st.dir = temp_dir("paper");
    PaperStudyOptions o;
    o.out_dir = st.dir;
    o.duration = kDuration;
    o.figures = false;
    o.report.command_line = "magmas paper --duration 2";
    o.report.files.emplace_back("note", "a </script> inside a text");
    st.result = magmas::studies::run_paper_study(paper_config(), o);
    st.html = read_text(st.dir + "/report.html");
    return st;
  }();
  return s;
}

/// True if `html` has src= or href= (any case, spaces and a quote allowed) followed by http://,
/// https:// or a protocol-relative //. (Scanned by hand: std::regex trips GCC 12's
/// -Wmaybe-uninitialized in the sanitizer build.)
bool refers_to_network(const std::string& html) {
  std::string low(html.size(), ' ');
  std::transform(html.begin(), html.end(), low.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  auto skip = [&](std::size_t p) {
    while (p < low.size() && std::isspace(static_cast<unsigned char>(low[p]))) ++p;
    return p;
  };
  for (const std::string attr : {"src", "href"})
    for (std::size_t at = low.find(attr); at != std::string::npos; at = low.find(attr, at + 1)) {
      std::size_t p = skip(at + attr.size());
      if (p >= low.size() || low[p] != '=') continue;
      p = skip(p + 1);
      if (p < low.size() && (low[p] == '"' || low[p] == '\'')) p = skip(p + 1);
      for (const char* prefix : {"//", "http://", "https://"})
        if (low.compare(p, std::char_traits<char>::length(prefix), prefix) == 0) return true;
    }
  return false;
}

TEST(Report, NetworkReferencesAreFound) {
  EXPECT_TRUE(refers_to_network("<script SRC = 'https://cdn.x/y.js'>"));
  EXPECT_TRUE(refers_to_network("<a href=//x.org>"));
  EXPECT_TRUE(refers_to_network("<img src=\"http://a\">"));
  EXPECT_FALSE(refers_to_network("<a href=\"#t=1\"> src = data:image/png"));
}

TEST(Report, PaperStudyWritesASelfContainedFile) {
  const std::string& html = study().html;
  ASSERT_FALSE(html.empty());
  EXPECT_NE(std::find(study().result.files.begin(), study().result.files.end(), study().dir + "/report.html"),
            study().result.files.end());
  // Nothing from the network: no src/href to http(s) or protocol-relative URLs.
  EXPECT_FALSE(refers_to_network(html));
  // The script and style are inline, and a "</script>" in a text cannot close the data element.
  EXPECT_NE(html.find("function frameAt"), std::string::npos);
  EXPECT_NE(html.find("<style>"), std::string::npos);
  std::size_t closes = 0;
  for (auto p = html.find("</script>"); p != std::string::npos; p = html.find("</script>", p + 1)) ++closes;
  EXPECT_EQ(closes, 2u);  // the data element and the script
  // Size: everything but the fixed assets grows with the run; 30 s must stay under 5 MB.
  EXPECT_LT(html.size() * static_cast<std::size_t>(30.0 / kDuration), 5u * 1024u * 1024u) << html.size() << " bytes";
}

TEST(Report, CarriesTheInputsTheRunsAndThePlots) {
  const nlohmann::json d = report_data(study().html);
  ASSERT_TRUE(d.is_object());
  EXPECT_EQ(d["study"], "paper");
  EXPECT_EQ(d["inputs"]["command_line"], "magmas paper --duration 2");
  EXPECT_EQ(d["inputs"]["files"][0]["text"], "a </script> inside a text");
  EXPECT_EQ(d["version"], magmas::studies::report_version());
  ASSERT_EQ(d["runs"].size(), 6u);
  EXPECT_EQ(d["model"]["xs"].size(), static_cast<std::size_t>(magmas::studies::report_load_points));
  EXPECT_GE(d["plots"].size(), 3u);  // w(L) per scenario, the thrust per robot
  EXPECT_EQ(d["markdown"].size(), 1u);
  EXPECT_EQ(d["json"].size(), 1u);
  for (const auto& run : d["runs"]) {
    const auto& t = run["frames"]["t"];
    // ~30 frames per simulated second, not the log's 100 (decimated), first and last kept.
    EXPECT_GE(t.size(), static_cast<std::size_t>(0.8 * 30 * kDuration));
    EXPECT_LE(t.size(), static_cast<std::size_t>(30 * kDuration + 2));
    EXPECT_DOUBLE_EQ(t.front().get<double>(), 0.0);
    EXPECT_NEAR(t.back().get<double>(), kDuration, 1e-9);
    for (std::size_t i = 1; i + 1 < t.size(); ++i) EXPECT_GE(t[i].get<double>() - t[i - 1].get<double>(), 1.0 / 30 - 1e-6);
    EXPECT_EQ(run["reference"]["t"].size(), run["reference"]["xy"].size());
    EXPECT_GT(run["reference"]["t"].size(), 1u);
  }
}

TEST(Report, JointsAndTipAreTheModelsKinematicsOfTheLoggedState) {
  const nlohmann::json d = report_data(study().html);
  ASSERT_TRUE(d.is_object());
  const magmas::MagmasModel model = magmas::MagmasModel::build(paper_config());
  for (const auto& run : d["runs"]) {
    const magmas::io::NumericTable log = magmas::io::read_numeric_csv(run["log"].get<std::string>());
    const auto& f = run["frames"];
    const int tc = log.column("t");
    for (const std::size_t i : {std::size_t{0}, f["t"].size() / 2, f["t"].size() - 1}) {
      const double t = f["t"][i];
      const auto row = std::find_if(log.rows.begin(), log.rows.end(), [&](const std::vector<double>& r) {
        return std::abs(r[static_cast<std::size_t>(tc)] - t) < 1e-9;
      });
      ASSERT_NE(row, log.rows.end()) << "frame time " << t << " is no log time";
      Eigen::VectorXd q(model.nq());
      for (int j = 0; j < model.nq(); ++j) q(j) = (*row)[static_cast<std::size_t>(log.column("q" + std::to_string(j + 1)))];
      // Independent of the report: the log's end-effector and tip columns.
      const auto& joints = f["joints"][i];
      const std::size_t n = static_cast<std::size_t>(model.n());
      EXPECT_NEAR(joints[2 * n].get<double>(), (*row)[static_cast<std::size_t>(log.column("pe_x"))], 1e-5);
      EXPECT_NEAR(joints[2 * n + 1].get<double>(), (*row)[static_cast<std::size_t>(log.column("pe_y"))], 1e-5);
      EXPECT_NEAR(f["tip"][i][0].get<double>(), (*row)[static_cast<std::size_t>(log.column("tip_x"))], 1e-5);
      EXPECT_NEAR(f["tip"][i][1].get<double>(), (*row)[static_cast<std::size_t>(log.column("tip_y"))], 1e-5);
      // The drawn tip p_n + L t + w(L) n from the frame's angle and modal coordinates.
      double w = 0.0;
      for (int j = 0; j < model.m(); ++j)
        w += d["model"]["phi_tip"][static_cast<std::size_t>(j)].get<double>() * f["delta"][i][static_cast<std::size_t>(j)].get<double>();
      const double a = f["angle"][i], L = model.load_length();
      EXPECT_NEAR(joints[2 * n].get<double>() + L * std::cos(a) - w * std::sin(a), f["tip"][i][0].get<double>(), 1e-5);
      EXPECT_NEAR(joints[2 * n + 1].get<double>() + L * std::sin(a) + w * std::cos(a), f["tip"][i][1].get<double>(), 1e-5);
    }
  }
}

TEST(Report, DisabledWritesNoReport) {
  PaperStudyOptions o;
  o.out_dir = temp_dir("disabled");
  o.duration = 0.2;
  o.figures = false;
  o.report.enabled = false;
  (void)magmas::studies::run_paper_study(paper_config(), o);
  EXPECT_FALSE(fs::exists(o.out_dir + "/report.html"));
}

TEST(Report, RefusesALogWithoutTheModelsColumnsAndEscapesTheTitle) {
  const std::string dir = temp_dir("bad");
  const std::string log = dir + "/log.csv";
  std::ofstream(log) << "t,x\n0,1\n";
  const magmas::MagmasModel model = magmas::MagmasModel::build(paper_config());
  magmas::studies::ReportSpec spec;
  spec.runs.push_back({"run", "group", log, true, {}, {}, "reference"});
  try {
    (void)magmas::studies::report_html(model, spec);
    ADD_FAILURE() << "no InputError";
  } catch (const magmas::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(log), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("q1..q5"), std::string::npos) << e.what();
  }
  magmas::studies::ReportSpec empty;
  empty.title = "<b>&";
  EXPECT_NE(magmas::studies::report_html(model, empty).find("<title>&lt;b&gt;&amp;</title>"), std::string::npos);
}

TEST(Report, SkipsTheNonFiniteRowsOfAFailedRun) {
  const std::string dir = temp_dir("nan");
  const std::string log = dir + "/log.csv";
  std::ofstream(log) << "t,q1,q2,q3,q4,q5,theta_ar1,thrust1\n0,1.5,-1.4,0,0,0,0,10\n0.1,nan,0,0,0,0,0,10\n";
  std::ofstream(dir + "/bad.csv") << "t,q1,q2,q3,q4,q5,theta_ar1,thrust1\n0,nan,0,0,0,0,0,10\n";
  const magmas::MagmasModel model = magmas::MagmasModel::build(paper_config());
  magmas::studies::ReportSpec spec;
  spec.runs.push_back({"failed late", "g", log, true, {}, {}, "reference"});
  spec.runs.push_back({"failed at once", "g", dir + "/bad.csv", true, {}, {}, "reference"});
  const nlohmann::json d = report_data(magmas::studies::report_html(model, spec));
  ASSERT_EQ(d["runs"].size(), 2u);
  EXPECT_EQ(d["runs"][0]["frames"]["t"].size(), 1u);
  EXPECT_TRUE(d["runs"][0]["animate"].get<bool>());
  EXPECT_FALSE(d["runs"][1]["animate"].get<bool>());  // nothing to draw: plotted only
}

}  // namespace
