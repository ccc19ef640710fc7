// The simulator's honesty on stiff loads: RK4 substeps (or refuses) when dt is too long for the
// highest frequency, and every run reports its energy-balance residual; a run whose residual
// is large is kInaccurate, not kSuccess. Independent values: the adaptive Dormand-Prince
// solution at a tight tolerance, the clamped modal frequency (heavy-arm limit). The
// semi-implicit integrator against the adaptive reference (stiff 20-mode load) and against RK4
// at a short step (the paper's closed loop with a force pulse).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <vector>
#include <string>
#include <tuple>
#include <unistd.h>

#include "magmas/control/controllability.hpp"
#include "magmas/control/magmas_controllers.hpp"
#include "magmas/control/trajectory.hpp"
#include "magmas/model/dynamics.hpp"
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

namespace {

// Records q and the tip deflection at every `every`-th controller tick.
class Recorder final : public Observer {
 public:
  Recorder(const MagmasModel& model, int every) : model_(model), every_(every) {}
  void on_tick(double, const SimState& s, const Command&, const Command&) override {
    if (ticks_++ % every_ != 0) return;
    q.push_back(s.q);
    w_tip.push_back(tip_deflection(model_, s.q));
  }
  std::vector<Eigen::VectorXd> q;
  std::vector<double> w_tip;

 private:
  const MagmasModel& model_;
  int every_;
  long ticks_ = 0;
};

// Max over the samples of |joint angle difference| (rad), |tip deflection difference| (m),
// and the largest |tip deflection| of the reference (m); recorded as test properties.
std::tuple<double, double, double> differences(const Recorder& r, const Recorder& ref) {
  double dq = 0.0, dw = 0.0, wmax = 0.0;
  for (std::size_t i = 0; i < ref.q.size(); ++i) {
    dq = std::max(dq, (r.q[i].head(3) - ref.q[i].head(3)).cwiseAbs().maxCoeff());
    dw = std::max(dw, std::abs(r.w_tip[i] - ref.w_tip[i]));
    wmax = std::max(wmax, std::abs(ref.w_tip[i]));
  }
  ::testing::Test::RecordProperty("max_joint_angle_error_rad", std::to_string(dq));
  ::testing::Test::RecordProperty("max_tip_deflection_error_m", std::to_string(dw));
  return {dq, dw, wmax};
}

SimState swinging_start(const MagmasModel& model) {
  SimState s = SimState::zero(model);
  s.q.head(3) << -1.2, 0.2, -0.1;
  s.q(3) = 0.01;
  return s;
}

}  // namespace

TEST(SimulatorAccuracy, SemiImplicitStepsAStiffTwentyModeLoadAtOneMillisecond) {
  // m = 20 (omega_max ~ 9.3e3 rad/s: RK4 at 1 ms would need 19 substeps): the semi-implicit
  // scheme at dt = 1 ms against the adaptive solution (rtol 1e-10) over 1 s, sampled every
  // 10 ms, and its energy balance over 20 s.
  SystemConfig c = paper_with(20);
  c.load.damping_ratio.assign(20, 0.01);
  const MagmasModel model = MagmasModel::build(c);
  const SimState s0 = swinging_start(model);
  auto run = [&](SimulationOptions o, double duration, Recorder* rec) {
    o.duration = duration;
    o.control_rate = 1000.0;
    Simulator sim(model, o);
    ConstantInput zero(Command::zero(model));
    return sim.run(s0, zero, rec);
  };
  SimulationOptions a;
  a.integrator = IntegratorKind::kAdaptive;
  a.adaptive.rtol = 1e-10;
  a.adaptive.atol = 1e-12;
  Recorder ref_rec(model, 10), semi_rec(model, 10);
  const SimulationResult ref = run(a, 1.0, &ref_rec);
  ASSERT_TRUE(ref.ok()) << ref.message;
  SimulationOptions o;
  o.integrator = IntegratorKind::kSemiImplicit;
  const SimulationResult r = run(o, 1.0, &semi_rec);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.substeps, 1);
  EXPECT_EQ(r.step, 1e-3);
  EXPECT_EQ(r.evaluations, 2 * r.steps);
  EXPECT_GT(r.omega_max * r.step, 9.0);  // far outside RK4's stability region
  ASSERT_EQ(ref_rec.q.size(), semi_rec.q.size());
  const auto [dq, dw, wmax] = differences(semi_rec, ref_rec);
  std::cout << "20 modes: max joint error " << dq << " rad, max tip error " << dw << " m of " << wmax << " m\n";
  EXPECT_LT(dq, 1e-4);         // rad (measured 1.4e-5)
  EXPECT_LT(dw, 1e-3 * wmax);  // of the largest tip deflection (measured 7e-5)
  const SimulationResult longrun = run(o, 20.0, nullptr);
  EXPECT_TRUE(longrun.ok()) << longrun.message;
  EXPECT_LT(longrun.relative_energy_residual(), 1e-4);
}

TEST(SimulatorAccuracy, SemiImplicitMatchesShortStepRk4OnThePaperClosedLoop) {
  // The paper's system under the proposed controller (workspace control + LQR), with a tip
  // force pulse: semi-implicit at dt = 1 ms against RK4 at 0.1 ms (its error there is far below
  // the tolerance), joint angles and tip deflection every 10 ms over 4 s.
  const MagmasModel model = MagmasModel::build(paper_system());
  const control::ControlGains gains;
  const control::EightShapedTrajectory eight(gains.nominal_pose);
  SimState s0 = SimState::zero(model);
  s0.q.head(3) = control::inverse_kinematics_3link(model, eight(0.0).pose, 1);
  {
    MagmasData<double> d(model);
    forward_kinematics<double>(model, d, s0.q);
    s0.theta_ar.setConstant(d.theta_bar_l);
  }
  auto run = [&](IntegratorKind kind, double dt, Recorder& rec) {
    control::PaperMagmasController ctrl(model, gains, control::PaperController::kProposed,
                                        [&](double t) { return eight(t); });
    SimulationOptions o;
    o.duration = 4.0;
    o.integrator = kind;
    o.dt = dt;
    o.control_rate = 1000.0;
    o.pulses.push_back({model.load_length(), Eigen::Vector2d(0.0, -20.0), 1.5, 0.05});
    Simulator sim(model, o);
    return sim.run(s0, ctrl, &rec);
  };
  Recorder ref_rec(model, 10), semi_rec(model, 10);
  const SimulationResult ref = run(IntegratorKind::kRk4, 1e-4, ref_rec);
  ASSERT_TRUE(ref.ok()) << ref.message;
  const SimulationResult r = run(IntegratorKind::kSemiImplicit, 1e-3, semi_rec);
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(ref_rec.q.size(), semi_rec.q.size());
  const auto [dq, dw, wmax] = differences(semi_rec, ref_rec);
  std::cout << "paper closed loop: max joint error " << dq << " rad, max tip error " << dw << " m of " << wmax
            << " m; energy residual " << r.relative_energy_residual() << "\n";
  EXPECT_LT(dq, 2e-5);         // rad (measured 3.3e-6)
  EXPECT_LT(dw, 1e-3 * wmax);  // of the largest tip deflection (measured 3.1e-4)
  EXPECT_LT(r.relative_energy_residual(), 1e-4);
}
