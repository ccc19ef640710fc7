// The MAGMaS simulator against invariants and exact values: energy
// conservation (free, undamped), the energy balance E(t) - E(0) = W_in - W_d
// (gravity compensation, damping), the zero-order hold at the controller rate
// (exact staircase integral), force pulses applied for exactly their duration
// (generalized impulse J^T F d of a system at rest), saturation statistics,
// the observer (every tick, commanded and applied), failure statuses with a
// readable partial log, and misuse errors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/csv_log.hpp"
#include "magmas/core/error.hpp"
#include "magmas/model/system_config.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/model/magmas_model.hpp"
#include "magmas/sim/simulator.hpp"

namespace {

using namespace magmas;
using namespace magmas::sim;
namespace fs = std::filesystem;

using magmas::test::Csv;
using magmas::test::read_csv;

std::string temp_path(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("magmas_sim_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

SimState arm_pose(const MagmasModel& model) {
  SimState s = SimState::zero(model);
  s.q << 0.4, -0.3, 0.2, 0.0, 0.0;  // paper system: n = 3, m = 2
  return s;
}

// Gravity compensation of the arm joints only: tau = g_theta(q) (the modal
// gravity force stays, so the load still vibrates and the arm still moves).
class ArmGravityCompensation final : public Controller {
 public:
  explicit ArmGravityCompensation(const MagmasModel& model) : model_(model), data_(model) {}
  void compute(double, const SimState& s, Command& u) override {
    compute_gravity<double>(model_, data_, s.q);
    u.tau = data_.gravity.head(model_.n());
    u.thrust.setZero();
    u.attitude_rate.setZero();
  }

 private:
  const MagmasModel& model_;
  MagmasData<double> data_;
};

// Energy of the log rows: max |E - E0| relative to the energy scale
// max(|E0|, max kinetic) (E0 alone may be near zero).
double max_relative_energy_error(const Csv& c, bool subtract_work) {
  const int ct = c.col("total"), ck = c.col("kinetic"), cw = c.col("work_in"), cd = c.col("work_damping");
  const double e0 = c.rows.front()[ct];
  double scale = std::abs(e0), err = 0.0;
  for (const auto& r : c.rows) scale = std::max(scale, r[ck]);
  for (const auto& r : c.rows) {
    const double balance = subtract_work ? r[cw] - r[cd] : 0.0;
    err = std::max(err, std::abs(r[ct] - e0 - balance));
  }
  return err / scale;
}

TEST(Simulator, EnergyConservedInFreeFallAdaptive) {
  // Paper system, no damping, zero inputs: the arm falls under gravity and the
  // load vibrates; T + U_g + U_el is constant.
  const MagmasModel model = MagmasModel::build(paper_system());
  SimulationOptions o;
  o.duration = 10.0;
  o.integrator = IntegratorKind::kAdaptive;
  o.adaptive.rtol = 1e-11;
  o.adaptive.atol = 1e-12;
  o.log_rate = 50.0;
  o.log_path = temp_path("free.csv");
  Simulator sim(model, o);
  ConstantInput zero(Command::zero(model));
  const SimulationResult r = sim.run(arm_pose(model), zero);
  ASSERT_TRUE(r.ok()) << r.message;
  const Csv c = read_csv(o.log_path);
  ASSERT_EQ(c.rows.size(), 501u);
  EXPECT_DOUBLE_EQ(c.rows.back()[0], 10.0);
  // The arm really moved (kinetic energy comparable to the potential drop).
  double max_kinetic = 0.0;
  for (const auto& row : c.rows) max_kinetic = std::max(max_kinetic, row[c.col("kinetic")]);
  EXPECT_GT(max_kinetic, 10.0);
  EXPECT_LT(max_relative_energy_error(c, false), 1e-6);
  EXPECT_LT(std::abs(r.final_energy.total() - r.initial_energy.total()) / max_kinetic, 1e-6);
  EXPECT_EQ(r.work_in, 0.0);
  EXPECT_EQ(r.work_damping, 0.0);
}

TEST(Simulator, EnergyBalanceWithGravityCompensationAndDamping) {
  // tau = g_theta(q) at 1 kHz (ZOH) and modal damping 2 %: the energy is not
  // conserved, but E(t) - E(0) = W_in - W_d must hold to the same accuracy.
  SystemConfig cfg = paper_system();
  cfg.load.damping_ratio = {0.02, 0.02};
  const MagmasModel model = MagmasModel::build(cfg);
  SimulationOptions o;
  o.duration = 10.0;
  o.integrator = IntegratorKind::kAdaptive;
  o.adaptive.rtol = 1e-11;
  o.adaptive.atol = 1e-12;
  o.log_rate = 50.0;
  o.log_path = temp_path("gcomp.csv");
  Simulator sim(model, o);
  ArmGravityCompensation ctrl(model);
  SimState s0 = arm_pose(model);
  s0.q[3] = 0.05;  // initial modal deflection
  const SimulationResult r = sim.run(s0, ctrl);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_GT(std::abs(r.work_in), 1.0);
  EXPECT_GT(r.work_damping, 1e-3);
  const Csv c = read_csv(o.log_path);
  EXPECT_LT(max_relative_energy_error(c, true), 1e-6);
  // Without the work terms the balance is far off: the check is not vacuous.
  EXPECT_GT(max_relative_energy_error(c, false), 1e-3);
}

TEST(Simulator, Rk4ConvergesToAdaptiveAtFourthOrder) {
  // Two methods, one answer: RK4 at h and h/2 against a tight adaptive
  // reference; the error ratio is ~2^4 (break points every 1 ms are step
  // ends for both h, so the order is not spoiled by the splitting; a step
  // above 1 ms is cut to the 1 kHz controller grid, and at 1 ms -> 0.5 ms the
  // ratio is still pre-asymptotic, ~25).
  const MagmasModel model = MagmasModel::build(paper_system());
  ConstantInput zero(Command::zero(model));
  SimulationOptions o;
  o.duration = 2.0;
  o.integrator = IntegratorKind::kAdaptive;
  o.adaptive.rtol = 1e-12;
  o.adaptive.atol = 1e-13;
  Simulator dp(model, o);
  const auto ref = dp.run(arm_pose(model), zero);
  ASSERT_TRUE(ref.ok()) << ref.message;
  double err[2];
  const double h[2] = {5e-4, 2.5e-4};
  for (int i = 0; i < 2; ++i) {
    o.integrator = IntegratorKind::kRk4;
    o.dt = h[i];
    Simulator rk(model, o);
    const auto a = rk.run(arm_pose(model), zero);
    ASSERT_TRUE(a.ok()) << a.message;
    EXPECT_EQ(a.steps, static_cast<long>(std::lround(2.0 / h[i])));
    EXPECT_EQ(a.evaluations, 4 * a.steps);
    err[i] = (a.final_state.q - ref.final_state.q).lpNorm<Eigen::Infinity>();
  }
  EXPECT_LT(err[0], 1e-6);
  EXPECT_GT(err[0] / err[1], 12.0);
  EXPECT_LT(err[0] / err[1], 20.0);
}

// Commands an attitude rate equal to the tick time and records the ticks.
class TickRecorder final : public Controller {
 public:
  std::vector<double> ticks;
  void compute(double t, const SimState&, Command& u) override {
    ticks.push_back(t);
    u.tau.setZero();
    u.thrust.setZero();
    u.attitude_rate.setConstant(t);
  }
};

TEST(Simulator, ZeroOrderHoldAtControllerRate) {
  // theta_ar' = held command = t_j on [t_j, t_j + T): theta_ar(end) is the
  // staircase sum T^2 sum_j j = T^2 N (N - 1) / 2, not the ramp integral t^2/2.
  SystemConfig cfg = paper_system();
  cfg.gravity = 0.0;
  const MagmasModel model = MagmasModel::build(cfg);
  SimulationOptions o;
  o.duration = 0.1;
  o.control_rate = 250.0;  // T = 4 ms, RK4 step 1 ms
  o.dt = 1e-3;
  o.log_rate = 1000.0;
  o.log_path = temp_path("zoh.csv");
  Simulator sim(model, o);
  TickRecorder rec;
  const auto r = sim.run(SimState::zero(model), rec);
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(rec.ticks.size(), 25u);
  EXPECT_EQ(r.controller_ticks, 25);
  for (std::size_t j = 0; j < rec.ticks.size(); ++j) EXPECT_NEAR(rec.ticks[j], j * 0.004, 1e-15);
  const double T = 0.004, N = 25.0;
  EXPECT_NEAR(r.final_state.theta_ar[0], T * T * N * (N - 1.0) / 2.0, 1e-14);
  // The log shows the held command: constant within each 4 ms interval.
  const Csv c = read_csv(o.log_path);
  const int cr = c.col("rate_cmd1");
  for (const auto& row : c.rows)
    if (row[0] < 0.1) {
      EXPECT_NEAR(row[cr], T * std::floor(row[0] / T + 1e-9), 1e-12) << "t = " << row[0];
    }
}

TEST(Simulator, PulseAppliedForExactlyItsDuration) {
  // Zero gravity, at rest: nothing moves until the pulse. A pulse of F for d
  // (not aligned with ticks or steps) gives a generalized momentum
  // p = M(q) qdot = J_f(x)^T F d + O(d^3 omega^2, d^2 |qdot|^2), i.e. relative
  // error ~1e-3 here; a pulse one 1 ms tick too long or short would be ~40 % off.
  SystemConfig cfg = paper_system();
  cfg.gravity = 0.0;
  const MagmasModel model = MagmasModel::build(cfg);
  const double start = 0.10037, d = 0.0023, x = 2.5;
  const Eigen::Vector2d F(5.0, 15.0);
  SimulationOptions o;
  o.duration = start + d;
  o.dt = 1e-4;
  o.pulses.push_back({x, F, start, d});
  o.pulses.push_back({1.0, F, 5.0, 0.1});  // after the end: never applied
  Simulator sim(model, o);
  ConstantInput zero(Command::zero(model));
  SimState s0 = SimState::zero(model);
  s0.q.head(3) << 0.3, 0.4, -0.2;
  const auto r = sim.run(s0, zero);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(r.pulse_time[0], d, 1e-15);
  EXPECT_EQ(r.pulse_time[1], 0.0);

  MagmasData<double> data(model);
  Eigen::MatrixXd J;
  load_point_jacobian<double>(model, data, s0.q, x, J);
  const Eigen::VectorXd impulse = J.transpose() * F * d;
  compute_mass_matrix<double>(model, data, r.final_state.q);
  const Eigen::VectorXd p = data.mass_matrix * r.final_state.qdot;
  EXPECT_LT((p - impulse).norm(), 5e-3 * impulse.norm()) << "p = " << p.transpose() << "\nJ^T F d = "
                                                         << impulse.transpose();
  // The work of the pulse is all the energy there is.
  EXPECT_NEAR(r.final_energy.total(), r.work_in, 1e-9 * r.work_in);
}

TEST(Simulator, EnergyConstantAfterPulse) {
  // A paper-like tip pulse (5, 15) N for 0.05 s, zero gravity: the energy jumps by
  // the pulse's work and stays constant afterwards.
  SystemConfig cfg = paper_system();
  cfg.gravity = 0.0;
  const MagmasModel model = MagmasModel::build(cfg);
  SimulationOptions o;
  o.duration = 1.0;
  o.integrator = IntegratorKind::kAdaptive;
  o.adaptive.rtol = 1e-11;
  o.adaptive.atol = 1e-12;
  o.pulses.push_back({2.5, Eigen::Vector2d(5.0, 15.0), 0.2, 0.05});
  o.log_rate = 100.0;
  o.log_path = temp_path("pulse.csv");
  Simulator sim(model, o);
  ConstantInput zero(Command::zero(model));
  SimState s0 = SimState::zero(model);
  s0.q.head(3) << 0.3, 0.4, -0.2;
  const auto r = sim.run(s0, zero);
  ASSERT_TRUE(r.ok()) << r.message;
  const Csv c = read_csv(o.log_path);
  const int ct = c.col("total"), cw = c.col("work_in");
  for (const auto& row : c.rows) {
    if (row[0] <= 0.2) {
      EXPECT_EQ(row[ct], 0.0) << row[0];
    }
    if (row[0] >= 0.25) {
      EXPECT_NEAR(row[ct], r.work_in, 1e-7 * r.work_in) << row[0];
    }
    EXPECT_NEAR(row[ct], row[cw], 1e-7 * r.work_in) << row[0];
  }
  EXPECT_GT(r.work_in, 0.1);
}

TEST(Simulator, SaturationRecorded) {
  SystemConfig cfg = paper_system();
  cfg.torque_limit = {10.0, 10.0, 10.0};
  const MagmasModel model = MagmasModel::build(cfg);
  SimulationOptions o;
  o.duration = 0.05;
  o.log_rate = 1000.0;
  o.log_path = temp_path("sat.csv");
  Simulator sim(model, o);
  Command u = Command::zero(model);
  u.tau << 50.0, -3.0, -25.0;
  u.thrust << 100.0;  // above thrust_max = 3 m g
  ConstantInput ctrl(u);
  const auto r = sim.run(arm_pose(model), ctrl);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.controller_ticks, 50);
  EXPECT_EQ(r.saturation.torque_ticks, (std::vector<long>{50, 0, 50}));
  EXPECT_EQ(r.saturation.thrust_ticks, (std::vector<long>{50}));
  EXPECT_NEAR(r.saturation.torque_time[0], 0.05, 1e-12);
  EXPECT_EQ(r.saturation.torque_time[1], 0.0);
  EXPECT_NEAR(r.saturation.thrust_time[0], 0.05, 1e-12);
  EXPECT_EQ(r.saturation.total_ticks(), 150);
  const Csv c = read_csv(o.log_path);
  const auto& row = c.rows[10];
  EXPECT_EQ(row[c.col("tau_cmd1")], 50.0);
  EXPECT_EQ(row[c.col("tau1")], 10.0);
  EXPECT_EQ(row[c.col("tau2")], -3.0);
  EXPECT_EQ(row[c.col("tau3")], -10.0);
  EXPECT_EQ(row[c.col("thrust_cmd1")], 100.0);
  EXPECT_NEAR(row[c.col("thrust1")], cfg.aerial_robots[0].thrust_max, 1e-12);

  // Below thrust_min saturates too.
  u.tau.setZero();
  u.thrust << -1.0;
  ConstantInput low(u);
  const auto r2 = sim.run(arm_pose(model), low);
  EXPECT_EQ(r2.saturation.thrust_ticks, (std::vector<long>{50}));
  EXPECT_EQ(r2.saturation.torque_ticks, (std::vector<long>{0, 0, 0}));
}

// Records every observer call.
class TickLog final : public Observer {
 public:
  void on_tick(double t, const SimState& s, const Command& commanded, const Command& applied) override {
    t_.push_back(t);
    state_t_.push_back(s.t);
    q0_.push_back(s.q(0));
    commanded_.push_back(commanded);
    applied_.push_back(applied);
  }
  std::vector<double> t_, state_t_, q0_;
  std::vector<Command> commanded_, applied_;
};

// Counts its own ticks and remembers the state it saw, independently of the observer.
class CountingInput final : public Controller {
 public:
  explicit CountingInput(Command u) : u_(std::move(u)) {}
  void compute(double t, const SimState& s, Command& u) override {
    u = u_;
    t_.push_back(t);
    q0_.push_back(s.q(0));
  }
  std::vector<double> t_, q0_;

 private:
  Command u_;
};

TEST(Simulator, ObserverSeesCommandedAndAppliedAtEveryTick) {
  SystemConfig cfg = paper_system();
  cfg.torque_limit = {10.0, 10.0, 10.0};
  const MagmasModel model = MagmasModel::build(cfg);
  SimulationOptions o;
  o.duration = 0.5;
  o.control_rate = 200.0;
  o.dt = 1e-3;
  Simulator sim(model, o);
  Command u = Command::zero(model);
  u.tau << 50.0, -3.0, -25.0;     // joints 1 and 3 saturate at +-10 N m
  u.thrust << 100.0;              // above thrust_max = 3 m g
  u.attitude_rate << 0.25;
  CountingInput ctrl(u);
  TickLog log;
  const auto r = sim.run(arm_pose(model), ctrl, &log);
  ASSERT_TRUE(r.ok()) << r.message;
  // Ticks at j / 200 s for j = 0..99 (none at the final time 0.5 s).
  const std::size_t ticks = 100;
  ASSERT_EQ(log.t_.size(), ticks);
  EXPECT_EQ(r.controller_ticks, static_cast<long>(ticks));
  ASSERT_EQ(ctrl.t_.size(), ticks);
  const double thrust_max = 3.0 * 1.0 * 9.81;  // paper_system(): 3 m g for the 1 kg robot
  for (std::size_t j = 0; j < ticks; ++j) {
    EXPECT_NEAR(log.t_[j], static_cast<double>(j) / 200.0, 1e-12) << j;
    EXPECT_EQ(log.t_[j], ctrl.t_[j]) << j;
    EXPECT_EQ(log.state_t_[j], log.t_[j]) << j;
    EXPECT_EQ(log.q0_[j], ctrl.q0_[j]) << j;  // the state the controller saw
    const Command& c = log.commanded_[j];
    const Command& a = log.applied_[j];
    EXPECT_EQ(c.tau, u.tau) << j;
    EXPECT_EQ(c.thrust, u.thrust) << j;
    EXPECT_EQ(a.tau, Eigen::Vector3d(10.0, -3.0, -10.0)) << j;
    EXPECT_EQ(a.thrust(0), thrust_max) << j;
    EXPECT_EQ(a.attitude_rate(0), 0.25) << j;
  }
  EXPECT_EQ(r.saturation.torque_ticks, (std::vector<long>{100, 0, 100}));
  EXPECT_EQ(r.saturation.thrust_ticks, (std::vector<long>{100}));
  // The state moves between ticks (the observer is not shown a stale state).
  EXPECT_NE(log.q0_.front(), log.q0_.back());
  // No observer: the same run.
  CountingInput again(u);
  const auto r2 = sim.run(arm_pose(model), again);
  EXPECT_EQ(r2.final_state.q, r.final_state.q);
}

TEST(Simulator, BlowUpStopsWithTimeCoordinateAndReadableLog) {
  const MagmasModel model = MagmasModel::build(paper_system());
  SimulationOptions o;
  o.duration = 5.0;
  o.max_abs_state = 50.0;  // a constant 500 N m spins joint 1 past 50 rad/s quickly
  o.log_rate = 100.0;
  o.log_path = temp_path("blowup.csv");
  Simulator sim(model, o);
  Command u = Command::zero(model);
  u.tau << 500.0, 0.0, 0.0;
  ConstantInput ctrl(u);
  const auto r = sim.run(arm_pose(model), ctrl);
  EXPECT_EQ(r.status, SimulationStatus::kBlowUp);
  EXPECT_NE(r.message.find("t = "), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("max_abs_state"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("theta_"), std::string::npos) << r.message;
  EXPECT_LT(r.final_state.t, 5.0);
  EXPECT_LE(r.final_state.qdot.lpNorm<Eigen::Infinity>(), 50.0);
  const Csv c = read_csv(o.log_path);
  ASSERT_GT(c.rows.size(), 1u);
  EXPECT_LE(c.rows.back()[0], r.final_state.t);
  for (const auto& row : c.rows)
    for (double v : row) EXPECT_TRUE(std::isfinite(v));
}

TEST(Simulator, NonFiniteStopsWithStatus) {
  // An absurd pulse (1e300 N) overflows the state within one step.
  const MagmasModel model = MagmasModel::build(paper_system());
  for (auto kind : {IntegratorKind::kRk4, IntegratorKind::kAdaptive}) {
    SimulationOptions o;
    o.duration = 1.0;
    o.integrator = kind;
    o.pulses.push_back({2.5, Eigen::Vector2d(0.0, 1e300), 0.5, 0.1});
    o.log_path = temp_path("nan.csv");
    Simulator sim(model, o);
    ConstantInput zero(Command::zero(model));
    const auto r = sim.run(arm_pose(model), zero);
    EXPECT_FALSE(r.ok());
    EXPECT_TRUE(r.status == SimulationStatus::kNonFinite || r.status == SimulationStatus::kBlowUp ||
                r.status == SimulationStatus::kIntegratorFailure);
    EXPECT_NE(r.message.find("t = 0.5"), std::string::npos) << r.message;
    EXPECT_NEAR(r.final_state.t, 0.5, 1e-12);
    EXPECT_TRUE(r.final_state.q.allFinite());
    const Csv c = read_csv(o.log_path);
    ASSERT_EQ(c.rows.size(), 51u);  // 0, 0.01, ..., 0.5
    for (const auto& row : c.rows)
      for (double v : row) EXPECT_TRUE(std::isfinite(v));
  }
}

class WrongSize final : public Controller {
 public:
  void compute(double, const SimState&, Command& u) override { u.tau = Eigen::VectorXd::Zero(2); }
};

TEST(Simulator, WrongSizesAndBadOptionsThrow) {
  const MagmasModel model = MagmasModel::build(paper_system());
  Simulator sim(model, SimulationOptions{});
  ConstantInput zero(Command::zero(model));
  SimState bad = SimState::zero(model);
  bad.q = Eigen::VectorXd::Zero(3);
  try {
    sim.run(bad, zero);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("initial state q has size 3, expected 5"), std::string::npos) << e.what();
  }
  bad = SimState::zero(model);
  bad.theta_ar = Eigen::VectorXd::Zero(2);
  EXPECT_THROW(sim.run(bad, zero), InputError);
  bad = SimState::zero(model);
  bad.qdot[1] = std::nan("");
  EXPECT_THROW(sim.run(bad, zero), InputError);
  WrongSize ws;
  try {
    sim.run(SimState::zero(model), ws);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tau has size 2, expected 3"), std::string::npos) << e.what();
  }
  SimulationOptions o;
  o.dt = 0.0;
  EXPECT_THROW(Simulator(model, o), InputError);
  o = SimulationOptions{};
  o.pulses.push_back({3.0, Eigen::Vector2d(1.0, 0.0), 0.0, 0.1});  // beyond L = 2.5
  try {
    Simulator s(model, o);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pulses[0].position"), std::string::npos) << e.what();
  }
  o = SimulationOptions{};
  o.log_path = "/nonexistent-dir/x/sim.csv";
  Simulator s2(model, o);
  EXPECT_THROW(s2.run(SimState::zero(model), zero), InputError);
}

}  // namespace
