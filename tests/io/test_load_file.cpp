// Load files (magmas/io/load_file.hpp) and the system-file writer (system_file.hpp):
// --load replaces exactly length, EI, rhoA and the damping ratios of a config; every bad load
// file names the file, the line, the key and the value; a written load file and a written
// system file read back exactly (load -> write -> load gives the same SystemConfig and gains).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "magmas/core/error.hpp"
#include "io/io_test_support.hpp"
#include "magmas/io/load_file.hpp"
#include "magmas/io/system_file.hpp"
#include "magmas/io/task_file.hpp"
#include "magmas/io/yaml_reader.hpp"

using magmas::InputError;
using ::testing::HasSubstr;

namespace {

// Not the paper's: 4 links, explicit com/inertia, torque limits, 3 modes with their own damping,
// a clamp angle, 2 robots with thrust limits, every gain away from its default.
const char* kRich = R"(
gravity: 9.7
arm:
  links:
    - {mass: 4.5, length: 0.35, com: 0.1, inertia: 0.07}
    - {mass: 3.25, length: 0.3}
    - {mass: 2.0, length: 0.25, com: 0.2}
    - {mass: 1.1, length: 0.2, inertia: 0.003}
  torque_limit: [120, 80.5, 40, 12.25]
load:
  length: 2.2
  EI: 33.3
  rhoA: 0.1875
  clamp_angle: 0.3
  modes: 3
  damping_ratio: [0.01, 0.02, 0.035]
aerial_robots:
  - {mass: 0.8, position: 2.2, thrust_min: 1.5, thrust_max: 20}
  - {mass: 1.2, position: 1.1}
control:
  Ke: [300, 350.5, 90]
  De: [50, 55, 10.1]
  attitude_gain: 15
  lqr_q_velocity: 2
  lqr_q_deflection: 0.5
  lqr_r_thrust: 0.002
  nominal_pose: [0.65, 0.35, -0.1]
  elbow: -1
)";

const char* kLoad = R"(# identified
load:
  length: 2.5
  EI: 51.2993736259082
  rhoA: 0.20498469966983496
  modes: 4
  damping_ratio: [0.0075, 0.0238, 0.031, 0.049]
  clamp_angle: 0
identification:
  tool: "magmas identify"
  status: "ok"
  sources:
    - {file: "a.csv", tip_mass: 0.5, tip_position: 2.5}
  EI_sigma: 0.0033
  rhoA_sigma: 7.3e-05
  correlation: 0.926
)";

std::string replace(const std::string& s, const std::string& from, const std::string& to) {
  return magmas::test::replace_once(s, from, to);
}

std::string temp_file(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / ("magmas_test_load_file_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

std::string load_error(const std::string& text) {
  return magmas::test::input_error_of([&] { magmas::io::parse_load_file(text, "bad_load.yaml"); }, text);
}

std::string apply_error(const std::string& config, const std::string& load) {
  auto c = magmas::io::parse_system(config, "config.yaml");
  return magmas::test::input_error_of(
      [&] { magmas::io::apply_load_file(c, magmas::io::parse_load_file(load, "load.yaml")); }, load);
}

// Every field of two systems, exactly (the writer's numbers read back bit for bit).
void expect_same(const magmas::io::SystemFile& a, const magmas::io::SystemFile& b) {
  const auto &x = a.system, &y = b.system;
  EXPECT_EQ(x.gravity, y.gravity);
  ASSERT_EQ(x.n(), y.n());
  for (int i = 0; i < x.n(); ++i) {
    EXPECT_EQ(x.links[i].mass, y.links[i].mass) << i;
    EXPECT_EQ(x.links[i].length, y.links[i].length) << i;
    EXPECT_EQ(x.links[i].com, y.links[i].com) << i;
    EXPECT_EQ(x.links[i].inertia, y.links[i].inertia) << i;
  }
  EXPECT_EQ(x.torque_limit, y.torque_limit);
  EXPECT_EQ(x.load.length, y.load.length);
  EXPECT_EQ(x.load.EI, y.load.EI);
  EXPECT_EQ(x.load.rhoA, y.load.rhoA);
  EXPECT_EQ(x.load.clamp_angle, y.load.clamp_angle);
  EXPECT_EQ(x.load.modes, y.load.modes);
  EXPECT_EQ(x.load.damping_ratio, y.load.damping_ratio);
  ASSERT_EQ(x.k(), y.k());
  for (int j = 0; j < x.k(); ++j) {
    EXPECT_EQ(x.aerial_robots[j].mass, y.aerial_robots[j].mass) << j;
    EXPECT_EQ(x.aerial_robots[j].position, y.aerial_robots[j].position) << j;
    EXPECT_EQ(x.aerial_robots[j].thrust_min, y.aerial_robots[j].thrust_min) << j;
    EXPECT_EQ(x.aerial_robots[j].thrust_max, y.aerial_robots[j].thrust_max) << j;
  }
  EXPECT_EQ(a.gains.Ke, b.gains.Ke);
  EXPECT_EQ(a.gains.De, b.gains.De);
  EXPECT_EQ(a.gains.attitude_gain, b.gains.attitude_gain);
  EXPECT_EQ(a.gains.lqr_q_velocity, b.gains.lqr_q_velocity);
  EXPECT_EQ(a.gains.lqr_q_deflection, b.gains.lqr_q_deflection);
  EXPECT_EQ(a.gains.lqr_r_thrust, b.gains.lqr_r_thrust);
  EXPECT_EQ(a.gains.nominal_pose, b.gains.nominal_pose);
  EXPECT_EQ(a.gains.elbow, b.gains.elbow);
}

}  // namespace

TEST(IoLoadFile, ReplacesExactlyLengthEIRhoAAndDamping) {
  const std::string config = temp_file("rich.yaml", replace(kRich, "position: 2.2,", "position: 2.0,"));
  const std::string load = temp_file("load.yaml", kLoad);
  const auto before = magmas::io::load_system_file(config);
  const auto after = magmas::io::load_system_file(config, load);
  const auto& c = after.system;
  EXPECT_EQ(c.load.length, 2.5);
  EXPECT_EQ(c.load.EI, 51.2993736259082);
  EXPECT_EQ(c.load.rhoA, 0.20498469966983496);
  EXPECT_EQ(c.load.damping_ratio, (std::vector<double>{0.0075, 0.0238, 0.031}));  // the config's 3 modes of 4
  EXPECT_EQ(c.load.modes, 3);         // the config's, not the file's 4
  EXPECT_EQ(c.load.clamp_angle, 0.3);  // the config's, not the file's 0
  // Everything else is the config's.
  auto expected = before;
  expected.system.load.length = 2.5;
  expected.system.load.EI = 51.2993736259082;
  expected.system.load.rhoA = 0.20498469966983496;
  expected.system.load.damping_ratio = {0.0075, 0.0238, 0.031};
  expect_same(after, expected);
  EXPECT_EQ(c.source, config);
}

TEST(IoLoadFile, OneDampingValueAppliesToEveryMode) {
  auto c = magmas::io::parse_system(kRich, "config.yaml");
  magmas::io::apply_load_file(
      c, magmas::io::parse_load_file("load: {length: 2.4, EI: 40, rhoA: 0.2, damping_ratio: 0.02}\n", "l.yaml"));
  EXPECT_EQ(c.load.damping_ratio, (std::vector<double>{0.02, 0.02, 0.02}));
  EXPECT_EQ(c.load.length, 2.4);
}

TEST(IoLoadFile, WrittenFileReadsBackExactly) {
  magmas::io::LoadFile f;
  f.length = 2.5;
  f.EI = 51.2993736259082;
  f.rhoA = 0.1 + 0.2;  // 0.30000000000000004: needs all 17 digits
  f.damping_ratio = {1.0 / 3.0, 2.5e-300};
  f.modes = 2;
  magmas::io::LoadIdentification id;
  id.tool = "magmas identify";
  id.status = "ok";
  id.sources = {{"dir with: colon/\"quoted\".csv", 0.5, 2.5}, {"frequencies 1.44,8.98", 0.0, 2.5}};
  id.EI_sigma = 0.0033371900915611114;
  id.rhoA_sigma = 7.265427755767567e-05;
  id.correlation = 0.9259711950566459;
  id.damping_ratio_sigma = {7.1e-05, 0.000143};
  id.chi2 = 2.391758119975414;
  id.dof = 2;
  f.identification = id;
  const std::string path = temp_file("written.yaml", "");
  magmas::io::write_load_file(path, f);
  const auto g = magmas::io::load_load_file(path);
  EXPECT_EQ(g.length, f.length);
  EXPECT_EQ(g.EI, f.EI);
  EXPECT_EQ(g.rhoA, f.rhoA);
  EXPECT_EQ(g.damping_ratio, f.damping_ratio);
  EXPECT_EQ(g.modes, f.modes);
  ASSERT_TRUE(g.clamp_angle.has_value());  // the placeholder that completes the `load:` block
  EXPECT_EQ(*g.clamp_angle, 0.0);
  ASSERT_TRUE(g.identification.has_value());
  const auto& gi = *g.identification;
  EXPECT_EQ(gi.tool, id.tool);
  EXPECT_EQ(gi.status, id.status);
  ASSERT_EQ(gi.sources.size(), 2u);
  EXPECT_EQ(gi.sources[0].file, id.sources[0].file);
  EXPECT_EQ(gi.sources[0].tip_mass, 0.5);
  EXPECT_EQ(gi.sources[1].file, id.sources[1].file);
  EXPECT_EQ(gi.EI_sigma, id.EI_sigma);
  EXPECT_EQ(gi.rhoA_sigma, id.rhoA_sigma);
  EXPECT_EQ(gi.correlation, id.correlation);
  EXPECT_EQ(gi.damping_ratio_sigma, id.damping_ratio_sigma);
  EXPECT_EQ(gi.chi2, id.chi2);
  EXPECT_EQ(gi.dof, id.dof);
  // The block is a complete `load:` block: pasted into a system file, it parses.
  std::string text = magmas::io::load_file_text(f);
  text = text.substr(0, text.find("identification:"));
  const std::string system = replace(replace(kRich, "  modes: 3\n  damping_ratio: [0.01, 0.02, 0.035]\n", ""),
                                     "load:\n  length: 2.2\n  EI: 33.3\n  rhoA: 0.1875\n  clamp_angle: 0.3\n", "");
  const auto c = magmas::io::parse_system(system + text, "pasted.yaml");
  EXPECT_EQ(c.load.rhoA, f.rhoA);
  EXPECT_EQ(c.load.modes, 2);
}

TEST(IoLoadFile, MissingKeyNamesFileAndKey) {
  const auto msg = load_error(replace(kLoad, "  rhoA: 0.20498469966983496\n", ""));
  EXPECT_THAT(msg, HasSubstr("bad_load.yaml:"));
  EXPECT_THAT(msg, HasSubstr("key `load`"));
  EXPECT_THAT(msg, HasSubstr("missing required key `rhoA`"));
  EXPECT_THAT(load_error("identification: {tool: x}\n"), HasSubstr("missing required key `load`"));
  EXPECT_THAT(load_error(replace(kLoad, "  damping_ratio: [0.0075, 0.0238, 0.031, 0.049]\n", "")),
              HasSubstr("missing required key `damping_ratio`"));
}

TEST(IoLoadFile, NegativeEINamesKeyValueAndExpectation) {
  const auto msg = load_error(replace(kLoad, "EI: 51.2993736259082", "EI: -51.3"));
  EXPECT_THAT(msg, HasSubstr("bad_load.yaml:4: key `load.EI`"));
  EXPECT_THAT(msg, HasSubstr("'-51.3'"));
  EXPECT_THAT(msg, HasSubstr("expected a positive number"));
  EXPECT_THAT(load_error(replace(kLoad, "[0.0075, 0.0238, 0.031, 0.049]", "[0.0075, -0.02, 0.031, 0.049]")),
              HasSubstr("load.damping_ratio`: expected damping ratios >= 0"));
  EXPECT_THAT(load_error(replace(kLoad, "modes: 4", "modes: 3")), HasSubstr("one per mode (3)"));
}

TEST(IoLoadFile, UnknownKeyHasASuggestion) {
  auto msg = load_error(replace(kLoad, "  EI: ", "  stifness: 3\n  EI: "));
  EXPECT_THAT(msg, HasSubstr("key `load.stifness`"));
  EXPECT_THAT(msg, HasSubstr("unknown key `stifness`"));
  msg = load_error(replace(kLoad, "  EI_sigma:", "  EI_sgma: 1\n  EI_sigma:"));
  EXPECT_THAT(msg, HasSubstr("did you mean `EI_sigma`"));
  msg = load_error(std::string(kLoad) + "gravity: 9.81\n");  // a system file's key: not a load file's
  EXPECT_THAT(msg, HasSubstr("unknown key `gravity`"));
}

TEST(IoLoadFile, TooFewDampingRatiosOrTooShortNameTheLoadFile) {
  const std::string two = replace(replace(kLoad, "modes: 4", "modes: 2"), "[0.0075, 0.0238, 0.031, 0.049]", "[0.0075, 0.0238]");
  auto msg = apply_error(kRich, two);  // kRich has 3 modes
  EXPECT_THAT(msg, HasSubstr("load.yaml:7: key `load.damping_ratio`"));
  EXPECT_THAT(msg, HasSubstr("2 damping ratio(s) [0.0075, 0.0238] for the 3 modes of config.yaml"));
  EXPECT_THAT(msg, HasSubstr("--modes 3"));
  msg = apply_error(kRich, replace(kLoad, "length: 2.5", "length: 2.0"));  // robot 2 at 2.2 m
  EXPECT_THAT(msg, HasSubstr("load.yaml:3: key `load.length`"));
  EXPECT_THAT(msg, HasSubstr("2 m is shorter than the position 2.2 m of aerial robot 2 in config.yaml"));
}

TEST(IoLoadFile, MissingFileNamesIt) {
  try {
    magmas::io::load_system_file(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml",
                                 "/nonexistent/load.yaml");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/load.yaml: cannot open the load file"));
  }
}

TEST(IoSystemWriter, RoundTripGivesTheSameSystemAndGains) {
  for (const auto& [name, text] : {std::pair<std::string, std::string>{"rich", kRich},
                                   {"paper", "gravity: 9.81\narm:\n  links:\n    - {mass: 4.0, length: 0.4}\n"
                                             "load: {length: 2.5, EI: 51.3, rhoA: 0.205, clamp_angle: 0.0, modes: 2, "
                                             "damping_ratio: 0.0}\naerial_robots:\n  - {mass: 1.0, position: 2.5}\n"},
                                   {"rigid_no_robots", "gravity: 0\narm: {links: [{mass: 1, length: 1}]}\n"
                                                       "load: {length: 1, EI: 1, rhoA: 1, clamp_angle: -0.5, modes: 0, "
                                                       "damping_ratio: 0}\n"}}) {
    SCOPED_TRACE(name);
    const auto a = magmas::io::parse_system_file(text, name + ".yaml");
    const std::string written = magmas::io::system_file_text(a, "a comment\nof two lines", "round trip");
    EXPECT_THAT(written, HasSubstr("# a comment\n# of two lines\n"));
    const auto b = magmas::io::parse_system_file(written, name + "_written.yaml");
    expect_same(a, b);
    EXPECT_EQ(magmas::io::system_file_text(b, "a comment\nof two lines", "round trip"), written);  // a fixed point
  }
}

TEST(IoSystemWriter, ShippedConfigWrittenToAFileLoadsBack) {
  const auto a = magmas::io::load_system_file(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  const std::string path = temp_file("paper_written.yaml", "");
  magmas::io::write_system_file(path, a, "written by the test");
  const auto b = magmas::io::load_system_file(path);
  expect_same(a, b);
  EXPECT_EQ(b.system.source, path);
}

// A key given twice in one mapping is refused with both lines (yaml-cpp keeps both and
// node[key] returned the first: the second value was silently ignored). Same reader for
// system files, task files and sweep specs (parse_sweep_spec is Node::load_string + read_spec).
TEST(IoYamlReader, DuplicateKeyIsRefusedWithBothLines) {
  using magmas::test::input_error_of;
  const std::string system = std::string("# a system\n\ngravity: 9.81\n") +
                             "arm: {links: [{mass: 4.0, length: 0.4}]}\n"
                             "load: {length: 2.5, EI: 51.3, rhoA: 0.205, clamp_angle: 0.0, modes: 2}\n"
                             "aerial_robots:\n  - {mass: 1.0, position: 2.5}\n\ngravity: 3.7\n";
  EXPECT_EQ(input_error_of([&] { magmas::io::parse_system_file(system, "sys.yaml"); }, system),
            "sys.yaml:9: key `gravity`: given twice, at lines 3 and 9 (a mapping takes each key once: remove one)");
  // Nested, and in flow style: the key path names the mapping.
  const std::string nested = magmas::test::replace_once(system, "modes: 2}", "modes: 2, EI: 60}");
  EXPECT_THAT(input_error_of([&] { magmas::io::parse_system_file(nested, "sys.yaml"); }, nested),
              HasSubstr("sys.yaml:5: key `load.EI`: given twice, at lines 5 and 5"));
  // The same key in two mappings of a list is not a duplicate.
  EXPECT_NO_THROW(magmas::io::Node::load_string("robots:\n  - {mass: 1}\n  - {mass: 2}\n"));
  // A task file.
  const auto paper = magmas::io::load_system(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  const std::string task =
      "intervals: 20\nhorizon: {final_time: 3}\ninitial: {tip: [3, 0.2, 0]}\ntarget: {tip: [3, 0.7]}\nintervals: 40\n";
  EXPECT_THAT(input_error_of([&] { magmas::io::parse_task(task, paper, "task.yaml"); }, task),
              HasSubstr("task.yaml:5: key `intervals`: given twice, at lines 1 and 5"));
  // A sweep spec's text, through the reader parse_sweep_spec uses.
  const std::string spec = "system: paper.yaml\ncases: 4\nparameters:\n  ei_scale: {values: [1]}\n"
                           "  ei_scale: {values: [2]}\n";
  EXPECT_THAT(input_error_of([&] { magmas::io::Node::load_string(spec, "spec.yaml"); }, spec),
              HasSubstr("spec.yaml:5: key `parameters.ei_scale`: given twice, at lines 4 and 5"));
  // Aliases are single events: a billion-laughs document is checked in linear time.
  std::string laughs = "a: &a [x, x, x, x, x, x, x, x, x, x]\n";
  for (char c = 'b'; c <= 'k'; ++c) {
    laughs += std::string(1, c) + ": &" + c + " [";
    for (int i = 0; i < 10; ++i) laughs += std::string(i ? ", " : "") + "*" + static_cast<char>(c - 1);
    laughs += "]\n";
  }
  EXPECT_NO_THROW(magmas::io::Node::load_string(laughs));
}
