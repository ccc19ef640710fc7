// The study option structs: every default passes validate(), each check names the field
// (or the CLI flag) and the bad value, and the defaults taken from the library structs
// are the library's.
#include <gtest/gtest.h>

#include <string>

#include "studies/attach_study.hpp"
#include "studies/identify_study.hpp"
#include "studies/lqr_vs_mpc.hpp"
#include "studies/paper_study.hpp"
#include "studies/plan_compare.hpp"

namespace {

using namespace magmas::studies;

void expect_error(const magmas::ValidationError& e, const std::string& needle) {
  ASSERT_TRUE(e.has_value()) << needle;
  EXPECT_NE(e->find(needle), std::string::npos) << *e;
}

TEST(StudyOptions, DefaultsAreValid) {
  EXPECT_FALSE(PaperStudyOptions{}.validate());
  EXPECT_FALSE(LqrVsMpcOptions{}.validate());
  EXPECT_FALSE(PlanCompareOptions{}.validate());
  AttachOptions a;
  a.robots = 1;  // required
  EXPECT_FALSE(a.validate());
  IdentifyOptions i;
  i.length = 2.5;  // required, with one configuration
  i.frequencies = {"1.44,8.98"};
  EXPECT_FALSE(i.validate());
}

TEST(StudyOptions, LibraryDefaultsLiveInTheLibrary) {
  const LqrVsMpcOptions o;
  EXPECT_EQ(o.nmpc.intervals, magmas::ocp::NmpcSettings{}.intervals);
  EXPECT_EQ(o.nmpc.rate, magmas::ocp::NmpcSettings{}.rate);
  EXPECT_EQ(o.mpc.rate, magmas::ocp::SampledLawSettings{}.rate);
  EXPECT_EQ(o.mpc.horizon, magmas::ocp::SampledLawSettings{}.horizon);
  EXPECT_EQ(o.pulse_times, PaperStudyOptions{}.pulse_times);
  EXPECT_EQ(PaperStudyOptions{}.dt, magmas::sim::SimulationOptions{}.dt);
  EXPECT_EQ(AttachOptions{}.search.global_algorithm, magmas::design::SearchOptions{}.global_algorithm);
}

TEST(StudyOptions, ChecksNameTheFieldAndValue) {
  PaperStudyOptions p;
  p.duration = -1.0;
  expect_error(p.validate(), "--duration: -1 s");
  LqrVsMpcOptions l;
  l.nmpc.intervals = 1;
  expect_error(l.validate(), "nmpc intervals = 1, expected 2..500");
  l = {};
  l.mpc.rate = 2000.0;
  expect_error(l.validate(), "mpc rate = 2000 Hz");
  PlanCompareOptions c;
  c.settle_time = 0.0;
  expect_error(c.validate(), "settle_time, dt and control_rate must be > 0");
  AttachOptions a;
  a.robots = 13;
  expect_error(a.validate(), "--robots: 13");
  a.robots = 1;
  a.measure = "best";
  expect_error(a.validate(), "--measure: 'best', expected gain or gramian");
  IdentifyOptions i;
  i.frequencies = {"1.44"};
  expect_error(i.validate(), "--length");
  i.length = 2.5;
  i.tip_mass = {1.0, 2.0};
  expect_error(i.validate(), "--tip-mass: 2 value(s) for 1 configuration(s)");
  i.tip_mass = {};
  i.static_load = 1.0;
  expect_error(i.validate(), "--static-load and --static-deflection go together");
  i.static_load = 0.0;
  i.modes = 31;
  expect_error(i.validate(), "--modes: 31, expected 1..30");
}

}  // namespace
