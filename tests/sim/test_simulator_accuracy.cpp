// The simulator's honesty on stiff loads: RK4 substeps (or refuses) when dt is too long for the
// highest frequency, and every run reports its energy-balance residual; a run whose residual
// is large is kInaccurate, not kSuccess. Independent values: the adaptive Dormand-Prince
// solution at a tight tolerance, the clamped modal frequency (heavy-arm limit).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "magmas/control/controllability.hpp"
#include "magmas/core/error.hpp"
#include "magmas/model/magmas_model.hpp"
#include "magmas/sim/simulator.hpp"

namespace {

using namespace magmas;
using namespace magmas::sim;

SystemConfig paper_with(int modes, double ei_scale = 1.0) {
  SystemConfig c = paper_system();
  c.load.modes = modes;
  c.load.damping_ratio.assign(static_cast<std::size_t>(modes), 0.0);
  c.load.EI *= ei_scale;
  return c;
}

SimulationResult free_response(const MagmasModel& model, double duration, SimulationOptions o) {
  o.duration = duration;
  Simulator sim(model, o);
  ConstantInput zero(Command::zero(model));
  return sim.run(SimState::zero(model), zero);
}

SimulationResult reference(const MagmasModel& model, double duration) {
  SimulationOptions o;
  o.integrator = IntegratorKind::kAdaptive;
  o.adaptive.rtol = 1e-11;
  o.adaptive.atol = 1e-13;
  return free_response(model, duration, o);
}

}  // namespace

TEST(SimulatorAccuracy, HighestFrequencyTendsToTheClampedModeForAHeavyArm) {
  // With a (nearly) immovable arm the coupled system is the clamped beam: omega_max -> omega_m.
  SystemConfig c = paper_with(3);
  for (auto& l : c.links) l.mass *= 1e7, l.inertia *= 1e7;
  const MagmasModel heavy = MagmasModel::build(c);
  const double w3 = control::beam_of(c).omega()(2);
  EXPECT_NEAR(highest_frequency(heavy, Eigen::VectorXd::Zero(heavy.nq())), w3, 1e-4 * w3);
  // A light arm moves with the load: the highest coupled frequency lies above the clamped one.
  const MagmasModel paper = MagmasModel::build(paper_with(3));
  EXPECT_GT(highest_frequency(paper, Eigen::VectorXd::Zero(paper.nq())), w3);
}

TEST(SimulatorAccuracy, TenModeLoadIsSubsteppedAndMatchesTheAdaptiveSolution) {
  const MagmasModel model = MagmasModel::build(paper_with(10));
  const SimulationResult ref = reference(model, 1.0);
  ASSERT_TRUE(ref.ok()) << ref.message;
  SimulationOptions o;  // RK4, dt = 1 ms, the default policy
  const SimulationResult r = free_response(model, 1.0, o);
  EXPECT_TRUE(r.ok()) << r.message;
  EXPECT_GT(r.substeps, 1);
  EXPECT_LE(r.step * r.omega_max, 0.5 + 1e-12);
  EXPECT_NE(r.note.find("substepped"), std::string::npos) << r.note;
  EXPECT_LT((r.final_state.q - ref.final_state.q).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LT(r.relative_energy_residual(), 1e-4);
}

TEST(SimulatorAccuracy, ExcitedHighModeWithoutSubstepsIsInaccurateNotSuccess) {
  // Energy in mode 10 (2 % damping): at dt = 1 ms (dt omega_max = 2.1, inside RK4's stability
  // region) RK4 dissipates the mode numerically; the energy balance must say so.
  SystemConfig c = paper_with(10);
  c.load.damping_ratio.assign(10, 0.02);
  const MagmasModel model = MagmasModel::build(c);
  SimState s0 = SimState::zero(model);
  s0.qdot(model.n() + 9) = 0.3;
  auto run = [&](SimulationOptions o) {
    o.duration = 0.1;
    Simulator sim(model, o);
    ConstantInput zero(Command::zero(model));
    return sim.run(s0, zero);
  };
  SimulationOptions a;
  a.integrator = IntegratorKind::kAdaptive;
  a.adaptive.rtol = 1e-11;
  a.adaptive.atol = 1e-13;
  const SimulationResult ref = run(a);
  ASSERT_TRUE(ref.ok()) << ref.message;
  const SimulationResult good = run(SimulationOptions{});
  EXPECT_TRUE(good.ok()) << good.message;
  EXPECT_LT((good.final_state.q - ref.final_state.q).cwiseAbs().maxCoeff(), 1e-6);
  SimulationOptions o;
  o.max_step_omega = 1e9;  // no substeps: the old behaviour
  const SimulationResult bad = run(o);
  EXPECT_EQ(bad.status, SimulationStatus::kInaccurate) << bad.message;
  EXPECT_GT(bad.relative_energy_residual(), 1e-3);
  EXPECT_NE(bad.message.find("energy-balance residual"), std::string::npos);
  EXPECT_STREQ(to_string(bad.status), "inaccurate");
}

TEST(SimulatorAccuracy, StiffLoadIsSubsteppedAndMatchesTheAdaptiveSolution) {
  const MagmasModel model = MagmasModel::build(paper_with(2, 100.0));
  const SimulationResult ref = reference(model, 1.0);
  ASSERT_TRUE(ref.ok()) << ref.message;
  const SimulationResult r = free_response(model, 1.0, SimulationOptions{});
  EXPECT_TRUE(r.ok()) << r.message;
  EXPECT_LT((r.final_state.q - ref.final_state.q).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_LT(r.relative_energy_residual(), 1e-5);
  EXPECT_LT(ref.relative_energy_residual(), 1e-6);
}

TEST(SimulatorAccuracy, RefusePolicyNamesDtOmegaAndTheStepNeeded) {
  const MagmasModel model = MagmasModel::build(paper_with(10));
  SimulationOptions o;
  o.stiff_step = StiffStepPolicy::kRefuse;
  try {
    free_response(model, 0.1, o);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("dt = 0.001"), std::string::npos) << m;
    EXPECT_NE(m.find("omega_max"), std::string::npos) << m;
    EXPECT_NE(m.find("needs dt <="), std::string::npos) << m;
  }
  // The paper's 2-mode load is well within RK4's reach at 1 ms: no substeps, no note.
  const MagmasModel paper = MagmasModel::build(paper_with(2));
  const SimulationResult r = free_response(paper, 0.5, o);
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.substeps, 1);
  EXPECT_TRUE(r.note.empty());
  EXPECT_EQ(r.step, 1e-3);
}

TEST(SimulatorAccuracy, LogStartsWithTheRunSummary) {
  const MagmasModel model = MagmasModel::build(paper_with(2));
  const auto dir = std::filesystem::temp_directory_path() / ("magmas_sim_acc_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  SimulationOptions o;
  o.log_path = (dir / "free.csv").string();
  const SimulationResult r = free_response(model, 0.5, o);
  ASSERT_TRUE(r.ok());
  std::ifstream in(o.log_path);
  std::string l1, l2, l3, header;
  std::getline(in, l1);
  std::getline(in, l2);
  std::getline(in, l3);
  std::getline(in, header);
  EXPECT_EQ(l1.rfind("# magmas simulation log", 0), 0u) << l1;
  EXPECT_NE(l2.find("rk4, step 0.001 s"), std::string::npos) << l2;
  EXPECT_EQ(l3.rfind("# status: success; energy_residual_J: ", 0), 0u) << l3;
  // The residual written is the result's (12 significant digits are enough to read it back).
  const auto p = l3.find("energy_residual_J: ") + 19;
  EXPECT_NEAR(std::stod(l3.substr(p)), r.energy_residual, 1e-9 + 1e-6 * std::abs(r.energy_residual));
  EXPECT_EQ(header.rfind("t,q1,", 0), 0u) << header;
  std::filesystem::remove_all(dir);
}
