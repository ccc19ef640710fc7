// Tests of the YAML system configuration: the shipped paper config, and every
// bad-input case naming the key path, the value and what is expected.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "magmas/beam/modal_beam.hpp"

#include <string>

#include "magmas/core/error.hpp"
#include "io/io_test_support.hpp"
#include "magmas/io/system_file.hpp"

using magmas::InputError;
using magmas::io::parse_system;
using ::testing::HasSubstr;
using ::testing::AllOf;

namespace {

const char* kPaper = R"(
gravity: 9.81
arm:
  links:
    - {mass: 4.0, length: 0.4}
    - {mass: 4.0, length: 0.4}
    - {mass: 4.0, length: 0.4}
load:
  length: 2.5
  EI: 51.3
  rhoA: 0.205
  clamp_angle: 0.0
  modes: 2
  damping_ratio: 0.0
aerial_robots:
  - {mass: 1.0, position: 2.5}
)";

using magmas::test::replace_once;
std::string replace(const std::string& s, const std::string& from, const std::string& to) {
  return replace_once(s, from, to);
}

// Parses `text` and returns the InputError message (fails the test if none is thrown).
std::string error_of(const std::string& text) {
  return magmas::test::input_error_of([&] { parse_system(text, "test.yaml"); }, text);
}

}  // namespace

TEST(Config, PaperSystemParses) {
  const auto c = parse_system(kPaper, "paper.yaml");
  ASSERT_EQ(c.n(), 3);
  EXPECT_EQ(c.m(), 2);
  EXPECT_EQ(c.k(), 1);
  EXPECT_DOUBLE_EQ(c.links[1].com, 0.2);                        // mid-link by default
  EXPECT_DOUBLE_EQ(c.links[2].inertia, 4.0 * 0.4 * 0.4 / 12.0);  // uniform bar by default
  EXPECT_EQ(c.load.damping_ratio.size(), 2u);                   // scalar broadcast to every mode
  EXPECT_DOUBLE_EQ(c.aerial_robots[0].position, 2.5);
  EXPECT_DOUBLE_EQ(c.aerial_robots[0].thrust_min, 0.0);
  EXPECT_DOUBLE_EQ(c.aerial_robots[0].thrust_max, 3.0 * 9.81);
}

TEST(Config, ShippedPaperFileMatchesPaperSystem) {
  const auto c = magmas::io::load_system(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  const auto p = magmas::paper_system();
  EXPECT_EQ(c.n(), p.n());
  EXPECT_EQ(c.m(), p.m());
  EXPECT_EQ(c.k(), p.k());
  EXPECT_DOUBLE_EQ(c.load.EI, p.load.EI);
  EXPECT_DOUBLE_EQ(c.load.rhoA, p.load.rhoA);
  EXPECT_DOUBLE_EQ(c.aerial_robots[0].thrust_max, p.aerial_robots[0].thrust_max);
  EXPECT_DOUBLE_EQ(c.links[0].inertia, p.links[0].inertia);
}

TEST(Config, ShippedPaperFileHasThePaperGains) {
  // paper.yaml has no `control:` block: its gains are the defaults, the paper study's.
  const auto f = magmas::io::load_system_file(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  const magmas::control::ControlGains d;
  EXPECT_EQ(f.gains.Ke, d.Ke);
  EXPECT_EQ(f.gains.De, d.De);
  EXPECT_EQ(f.gains.attitude_gain, d.attitude_gain);
  EXPECT_EQ(f.gains.lqr_q_velocity, d.lqr_q_velocity);
  EXPECT_EQ(f.gains.lqr_q_deflection, d.lqr_q_deflection);
  EXPECT_EQ(f.gains.lqr_r_thrust, d.lqr_r_thrust);
  EXPECT_EQ(f.gains.nominal_pose, d.nominal_pose);
  EXPECT_EQ(f.gains.elbow, d.elbow);
}

TEST(Config, ControlBlockSetsTheGainsNotTheSystem) {
  const auto f = magmas::io::parse_system_file(
      std::string(kPaper) + "control:\n  Ke: [100, 200, 30]\n  lqr_r_thrust: 0.01\n  elbow: -1\n", "gains.yaml");
  EXPECT_EQ(f.gains.Ke, Eigen::Vector3d(100.0, 200.0, 30.0));
  EXPECT_EQ(f.gains.lqr_r_thrust, 0.01);
  EXPECT_EQ(f.gains.elbow, -1);
  EXPECT_EQ(f.gains.De, magmas::control::ControlGains{}.De);  // unset keys keep their defaults
  EXPECT_EQ(f.system.n(), 3);
  EXPECT_THAT(error_of(std::string(kPaper) + "control:\n  elbow: 2\n"), HasSubstr("elbow"));
}

TEST(Config, PhysicalRangesAreCheckedUpFrontWithTheReason) {
  // Before: accepted, then "ModalBeam: root not bracketed" (exit 1) deep inside, or absurd results.
  EXPECT_THAT(error_of(replace(kPaper, "rhoA: 0.205", "rhoA: 1e300")), HasSubstr("times the load's mass"));
  // rhoA L overflows: the key named is the load's, not the first link's mass ("0 times ... inf kg").
  EXPECT_THAT(error_of(replace(kPaper, "rhoA: 0.205", "rhoA: 1e308")),
              AllOf(HasSubstr("load.rhoA"), HasSubstr("infinite load mass")));
  EXPECT_THAT(error_of(replace(kPaper, "{mass: 1.0, position: 2.5}", "{mass: 1e-17, position: 2.5}")),
              HasSubstr("aerial_robots[0].mass"));
  EXPECT_THAT(error_of(replace(kPaper, "EI: 51.3", "EI: 1e308")), HasSubstr("rad/s"));
  EXPECT_THAT(error_of(replace(kPaper, "EI: 51.3", "EI: 1e-12")), HasSubstr("first modal frequency"));
  EXPECT_THAT(error_of(replace(kPaper, "gravity: 9.81", "gravity: 1e300")), HasSubstr("gravity"));
  // The edges of the ranges build: a robot 1e-5 and 1e5 times the load's mass, at the tip and mid-span.
  for (const char* robot : {"{mass: 5.125e-6, position: 2.5}", "{mass: 5.125e4, position: 1.3}"}) {
    const auto c = parse_system(replace(kPaper, "{mass: 1.0, position: 2.5}", robot), "edge.yaml");
    EXPECT_NO_THROW((void)magmas::ModalBeam::build({c.load.length, c.load.EI, c.load.rhoA},
                                                   {{c.aerial_robots[0].position, c.aerial_robots[0].mass}}, 30))
        << robot;
  }
}

TEST(Config, AListAsAKeyOrADirectoryIsNamed) {
  EXPECT_THAT(error_of(std::string(kPaper) + "[a, b]: 1\n"), HasSubstr("test.yaml:17:"));
  const std::string dir = std::filesystem::temp_directory_path().string();
  EXPECT_THAT(magmas::test::input_error_of([&] { (void)magmas::io::load_system(dir); }, dir), HasSubstr("is a directory"));
}

TEST(Config, NotYaml) {
  EXPECT_THAT(error_of("gravity: [1, 2\narm: {"), HasSubstr("not valid YAML"));
  EXPECT_THAT(error_of(""), HasSubstr("empty document"));
}

TEST(Config, MissingFile) {
  try {
    magmas::io::load_system("/nonexistent/x.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/x.yaml"));
  }
}

TEST(Config, MissingKeyNamesPath) {
  const auto msg = error_of(replace(kPaper, "  EI: 51.3\n", ""));
  EXPECT_THAT(msg, HasSubstr("key `load`"));
  EXPECT_THAT(msg, HasSubstr("missing required key `EI`"));
}

TEST(Config, MistypedValue) {
  const auto msg = error_of(replace(kPaper, "EI: 51.3", "EI: stiff"));
  EXPECT_THAT(msg, HasSubstr("load.EI"));
  EXPECT_THAT(msg, HasSubstr("'stiff'"));
  EXPECT_THAT(msg, HasSubstr("expected a number"));
  EXPECT_THAT(msg, HasSubstr("test.yaml:"));  // file and line
}

TEST(Config, NonPositivePhysicalValues) {
  EXPECT_THAT(error_of(replace(kPaper, "EI: 51.3", "EI: -1")), HasSubstr("load.EI"));
  EXPECT_THAT(error_of(replace(kPaper, "EI: 51.3", "EI: 0")), HasSubstr("positive"));
  EXPECT_THAT(error_of(replace(kPaper, "rhoA: 0.205", "rhoA: 0")), HasSubstr("load.rhoA"));
  EXPECT_THAT(error_of(replace(kPaper, "length: 2.5", "length: -2.5")), HasSubstr("load.length"));
  EXPECT_THAT(error_of(replace(kPaper, "{mass: 1.0, position: 2.5}", "{mass: 0, position: 2.5}")),
              HasSubstr("aerial_robots[0].mass"));
  EXPECT_THAT(error_of(replace(kPaper, "- {mass: 4.0, length: 0.4}\n    - {mass: 4.0",
                               "- {mass: -4.0, length: 0.4}\n    - {mass: 4.0")),
              HasSubstr("arm.links[0].mass"));
}

TEST(Config, ModesOutOfRange) {
  EXPECT_THAT(error_of(replace(kPaper, "modes: 2", "modes: 31")), HasSubstr("0..30"));
  EXPECT_THAT(error_of(replace(kPaper, "modes: 2", "modes: -1")), HasSubstr("load.modes"));
  EXPECT_THAT(error_of(replace(kPaper, "modes: 2", "modes: 1.5")), HasSubstr("whole number"));
}

TEST(Config, RobotPositionOutsideLoad) {
  const auto msg = error_of(replace(kPaper, "position: 2.5", "position: 3.0"));
  EXPECT_THAT(msg, HasSubstr("aerial_robots[0].position"));
  EXPECT_THAT(msg, HasSubstr("(0, load.length"));
  EXPECT_THAT(error_of(replace(kPaper, "position: 2.5", "position: 0")), HasSubstr("position"));
}

TEST(Config, TwoRobotsAtOnePosition) {
  const auto msg = error_of(replace(kPaper, "  - {mass: 1.0, position: 2.5}",
                                    "  - {mass: 1.0, position: 2.5}\n  - {mass: 0.5, position: 2.5}"));
  EXPECT_THAT(msg, HasSubstr("two aerial robots at one position"));
}

TEST(Config, UnknownKeyWithSuggestion) {
  const auto msg = error_of(replace(kPaper, "rhoA: 0.205", "rho_A: 0.205\n  rhoA: 0.205"));
  EXPECT_THAT(msg, HasSubstr("unknown key `rho_A`"));
  EXPECT_THAT(msg, HasSubstr("did you mean `rhoA`"));
  EXPECT_THAT(error_of(replace(kPaper, "gravity: 9.81", "gravty: 9.81\ngravity: 9.81")),
              HasSubstr("did you mean `gravity`"));
}

TEST(Config, DampingPerModeCount) {
  EXPECT_THAT(error_of(replace(kPaper, "damping_ratio: 0.0", "damping_ratio: [0.01, 0.02, 0.03]")),
              HasSubstr("one per mode (2)"));
  EXPECT_THAT(error_of(replace(kPaper, "damping_ratio: 0.0", "damping_ratio: -0.1")), HasSubstr(">= 0"));
}

TEST(Config, ThrustLimits) {
  EXPECT_THAT(error_of(replace(kPaper, "{mass: 1.0, position: 2.5}",
                               "{mass: 1.0, position: 2.5, thrust_min: 5, thrust_max: 2}")),
              HasSubstr("thrust_max > thrust_min"));
}

TEST(Config, ValidateCatchesProgrammaticErrors) {
  auto c = magmas::paper_system();
  c.load.EI = -3.0;
  EXPECT_THROW(magmas::require_valid(c.validate()), InputError);
  c = magmas::paper_system();
  c.aerial_robots.push_back(c.aerial_robots[0]);
  EXPECT_THROW(magmas::require_valid(c.validate()), InputError);
}
