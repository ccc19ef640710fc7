// Planner diagnosis: the largest constraint violations of a failed solve, named
// and checked against an independent recomputation from the returned trajectory;
// the meaning of the tip angle (rigid load angle at both ends); the guess wrapped
// into the joint bounds; the warnings (grid resolution, free final time on its
// bound, large final deflection); bounds.min_height; the sizes the planner
// refuses. On a battery of systems: the paper's, a 10x softer and a 100x stiffer
// load, a 5 kg robot, one mode.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "magmas/core/error.hpp"
#include "magmas/io/task_file.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/ocp/collocation_nlp_structure.hpp"
#include "magmas/ocp/magmas_plan.hpp"
#include "test_collocation_support.hpp"

namespace magmas::ocp {
namespace {

using io::parse_task;

/// The shipped manoeuvre (experiments/tasks/rest_to_rest.yaml) at a small N.
const char* kTask = R"(
intervals: 12
horizon: {final_time: 3.0}
initial: {tip: [3.0, 0.2, 0.0]}
target: {tip: [3.0, 0.7, 0.0], tip_deflection: 0.0}
bounds:
  joint_angle: {lower: [-3.1416, -3.1416, -3.1416], upper: [3.1416, -0.5, 3.1416]}
  joint_velocity: 3.0
  torque: 200.0
)";

enum class System { kPaper, kSoft, kStiff, kHeavyRobot, kOneMode };
const char* name(System s) {
  switch (s) {
    case System::kPaper: return "Paper";
    case System::kSoft: return "SoftLoad";
    case System::kStiff: return "StiffLoad";
    case System::kHeavyRobot: return "HeavyRobot";
    case System::kOneMode: return "OneMode";
  }
  return "?";
}
SystemConfig system_of(System s) {
  SystemConfig c = paper_system();
  if (s == System::kSoft) c.load.EI /= 10.0;
  if (s == System::kStiff) c.load.EI *= 100.0;
  if (s == System::kHeavyRobot) {
    c.aerial_robots[0].mass = 5.0;
    c.aerial_robots[0].thrust_max = 3.0 * 5.0 * 9.81;
  }
  if (s == System::kOneMode) {
    c.load.modes = 1;
    c.load.damping_ratio.resize(1);
  }
  require_valid(c.validate());
  return c;
}

using test::expect_input_error;

double rigid_angle(const MagmasModel& model, const Eigen::VectorXd& x) {
  return x.head(model.n()).sum() + model.clamp_angle();
}

// ---------------------------------------------------------------------------
// Battery: every system solves the manoeuvre, start and target angle both rigid.
// ---------------------------------------------------------------------------

class PlanBattery : public ::testing::TestWithParam<System> {};

TEST_P(PlanBattery, StartAndTargetAnglesAreBothTheRigidLoadAngle) {
  const SystemConfig cfg = system_of(GetParam());
  const MagmasModel model = MagmasModel::build(cfg);
  PlanTask task = parse_task(kTask, cfg, "battery.yaml");
  task.target_tip_angle = 0.05;  // a target angle different from the start's
  const PlanReport r = plan(model, task);
  ASSERT_TRUE(r.solution.success) << r.solution.status << "\n" << r.diagnosis;
  const CollocationResult& s = r.solution;
  const int last = static_cast<int>(s.time.size()) - 1;
  // Independent of the point function: the rigid load angle is the sum of the
  // joint angles plus the clamp angle, at the start and at the end.
  EXPECT_NEAR(rigid_angle(model, s.states.col(0)), 0.0, 1e-9);
  EXPECT_NEAR(rigid_angle(model, s.states.col(last)), 0.05, 1e-7);
  // The tip position from lib's kinematics at the final state.
  MagmasData<double> d(model);
  const Eigen::VectorXd qT = s.states.col(last).head(model.nq());
  const Eigen::Vector3d tip = load_tip_pose(model, d, qT);
  EXPECT_NEAR(tip(0), 3.0, 1e-7);
  EXPECT_NEAR(tip(1), 0.7, 1e-7);
  EXPECT_NEAR(tip_deflection(model, qT), 0.0, 1e-8);
  EXPECT_LT(r.replay.final_state_error, 0.5);  // N = 12 is coarse: accuracy vs N is ReplayErrorShrinksWithN
  // The grid warning exactly when h omega_max > 2 (at N = 12 only the one-mode system passes).
  const bool grid_warning = std::any_of(r.warnings.begin(), r.warnings.end(),
                                        [](const PlanWarning& w) { return w.code == "grid_resolution"; });
  EXPECT_EQ(grid_warning, 3.0 / 24.0 * model.omega().maxCoeff() > 2.0);
  EXPECT_EQ(r.outcome, r.warnings.empty() ? "success" : "success_with_warnings");
}

INSTANTIATE_TEST_SUITE_P(Systems, PlanBattery,
                         ::testing::Values(System::kPaper, System::kSoft, System::kStiff, System::kHeavyRobot,
                                           System::kOneMode),
                         [](const ::testing::TestParamInfo<System>& pi) { return name(pi.param); });

TEST(PlanDiagnosis, SoftLoadTangentAngleDiffersFromTheRigidOne) {
  // Why the meaning matters: on the 10x softer load the tangent of the deflected
  // tip at the static equilibrium differs from the rigid load angle by atan w'(L)
  // (tenths of a radian), so a start given as a rigid angle and a target given as
  // a tangent angle are different poses. Both ends of the shipped task are rigid.
  const SystemConfig cfg = system_of(System::kSoft);
  const MagmasModel model = MagmasModel::build(cfg);
  const PlanTask task = parse_task(kTask, cfg, "soft.yaml");
  const TranscribedTask tt = transcribe(model, task);
  MagmasData<double> d(model);
  const Eigen::Vector3d tip = load_tip_pose(model, d, tt.initial.q);
  EXPECT_GT(std::abs(tip(2) - rigid_angle(model, tt.initial.q)), 0.05) << "tangent " << tip(2);
  EXPECT_NEAR(rigid_angle(model, tt.initial.q), 0.0, 1e-12);
  const MagmasOutputs out(model);
  bool target_on_load_angle = false;
  for (const PointConstraint& pc : tt.problem.point_constraints) {
    EXPECT_NE(pc.output, out.tip_angle) << "no constraint on the tangent angle";
    target_on_load_angle = target_on_load_angle || pc.output == out.load_angle;
  }
  EXPECT_TRUE(target_on_load_angle);
}

// ---------------------------------------------------------------------------
// Infeasible solves name their largest violations.
// ---------------------------------------------------------------------------

/// Every violation of a returned Hermite-Simpson MAGMaS plan, recomputed from its
/// states and outputs (not through the NLP's constraint rows): defects, terminal
/// rest and target, thrust discs (in N), joint-velocity boxes. The largest scaled one.
double independent_largest_violation(const MagmasModel& model, const PlanTask& task, const CollocationResult& s) {
  const int nx = 2 * model.nq(), P = static_cast<int>(s.time.size()), N = (P - 1) / 2, n = model.n();
  const MagmasOutputs out(model);
  const double h = s.final_time / N;
  double worst = 0.0;
  auto f = [&](int p) { return s.outputs.col(p).head(nx); };
  for (int k = 0; k < N; ++k) {
    const int a = 2 * k, c = 2 * k + 1, b = 2 * k + 2;
    const Eigen::VectorXd mid = s.states.col(c) - 0.5 * (s.states.col(a) + s.states.col(b)) - h / 8.0 * (f(a) - f(b));
    const Eigen::VectorXd simpson = s.states.col(b) - s.states.col(a) - h / 6.0 * (f(a) + 4.0 * f(c) + f(b));
    worst = std::max({worst, mid.cwiseAbs().maxCoeff(), simpson.cwiseAbs().maxCoeff()});
  }
  const int last = P - 1;
  worst = std::max(worst, s.outputs.col(last).segment(model.nq(), model.nq()).cwiseAbs().maxCoeff());
  worst = std::max({worst, std::abs(s.outputs(out.tip_x, last) - task.target_tip(0)),
                    std::abs(s.outputs(out.tip_y, last) - task.target_tip(1))});
  if (task.target_tip_angle) worst = std::max(worst, std::abs(s.outputs(out.load_angle, last) - *task.target_tip_angle));
  if (task.target_tip_deflection)
    worst = std::max(worst, std::abs(s.outputs(out.tip_deflection, last) - *task.target_tip_deflection));
  const double tmax = task.thrust_max(0);
  for (int p = 0; p < P; ++p) {
    worst = std::max(worst, (s.outputs(out.thrust_sq0, p) - tmax * tmax) / (2.0 * tmax));
    for (int i = 0; i < n; ++i) {  // beyond Ipopt's bound relaxation (1e-8 relative) only
      const double a = std::abs(s.states(model.nq() + i, p)) - task.joint_velocity_max(i);
      if (a > 2e-8 * std::max(1.0, task.joint_velocity_max(i))) worst = std::max(worst, a);
    }
  }
  return worst;
}

TEST(PlanDiagnosis, InfeasibleSolveNamesTheLargestViolations) {
  // 0.5 m of tip motion in 0.4 s with the joints limited to 0.3 rad/s: at most
  // about 0.3 * 0.4 * 3.2 = 0.38 m of tip motion, so no plan exists.
  const SystemConfig cfg = paper_system();
  const MagmasModel model = MagmasModel::build(cfg);
  PlanTask task = parse_task(kTask, cfg, "infeasible.yaml");
  task.grid.final_time = 0.4;
  task.grid.intervals = 8;
  task.joint_velocity_max.setConstant(0.3);
  task.solver.max_iterations = 200;
  const PlanReport r = plan(model, task);
  const CollocationResult& s = r.solution;
  ASSERT_FALSE(s.success) << s.status;
  EXPECT_EQ(r.outcome, "failure");
  EXPECT_FALSE(r.replayed);
  ASSERT_FALSE(s.largest_violations.empty()) << r.diagnosis;
  EXPECT_LE(s.largest_violations.size(), 5u);
  for (size_t i = 1; i < s.largest_violations.size(); ++i)
    EXPECT_GE(s.largest_violations[i - 1].scaled, s.largest_violations[i].scaled);
  const ConstraintViolation& top = s.largest_violations.front();
  EXPECT_NEAR(top.scaled, independent_largest_violation(model, task, s), 1e-9 * (1.0 + top.scaled)) << top.describe();
  EXPECT_GT(top.scaled, 1e-3);
  EXPECT_FALSE(top.name.empty());
  EXPECT_GE(top.time_begin, 0.0);
  EXPECT_LE(top.time_end, task.grid.final_time + 1e-12);
  // The diagnosis carries the names.
  EXPECT_NE(r.diagnosis.find("largest violations"), std::string::npos) << r.diagnosis;
  EXPECT_NE(r.diagnosis.find(top.describe()), std::string::npos) << r.diagnosis;
}

TEST(PlanDiagnosis, ViolationNamesAndTimesOfKnownRows) {
  // rank_violations on a hand-made point: one Simpson defect, the terminal target
  // and one thrust disc, at known times and with known amounts.
  const SystemConfig cfg = paper_system();
  const MagmasModel model = MagmasModel::build(cfg);
  PlanTask task = parse_task(kTask, cfg, "known.yaml");
  task.grid.intervals = 4;
  const TranscribedTask tt = transcribe(model, task);
  CollocationNlpStructure st(tt.problem, *tt.point_function);
  // A consistent point: rest at the initial equilibrium everywhere (all defects 0).
  CollocationGuess g = tt.guess;
  for (int p = 0; p < tt.problem.points(); ++p) {
    g.states.col(p) << tt.initial.q, Eigen::VectorXd::Zero(model.nq());
    g.controls.col(p) = tt.initial.u;
  }
  Eigen::VectorXd w = st.pack(g);
  // Push the thrust of point 3 (t = 3 * 3 / 8 s) to thrust_max + 2 N along its direction:
  // the disc violation reads ~2 N; this also breaks defects around it.
  const int nz = tt.point_function->nz(), nx = tt.point_function->nx(), n = model.n();
  const Eigen::Vector2d f3 = tt.initial.u.tail(2);
  w.segment(3 * nz + nx + n, 2) = f3.normalized() * (task.thrust_max(0) + 2.0);
  const std::vector<ConstraintViolation> v = rank_violations(tt.problem, *tt.point_function, w, 1000);
  auto find = [&](const std::string& key) {
    return std::find_if(v.begin(), v.end(), [&](const ConstraintViolation& c) { return c.name.find(key) == 0; });
  };
  const auto thrust = find("thrust bound of robot 1");
  ASSERT_NE(thrust, v.end());
  EXPECT_EQ(thrust->kind, "path");
  EXPECT_NEAR(thrust->time_begin, 3.0 * 3.0 / 8.0, 1e-12);
  const double tm = task.thrust_max(0);
  EXPECT_NEAR(thrust->amount, (tm + 2.0) * (tm + 2.0) - tm * tm, 1e-9);
  EXPECT_NEAR(thrust->scaled, ((tm + 2.0) * (tm + 2.0) - tm * tm) / (2.0 * tm), 1e-9);  // ~2 N
  // The target is 0.5 m above the rest pose: tip y misses by 0.5 at t = T.
  const auto target = find("target tip y");
  ASSERT_NE(target, v.end());
  EXPECT_NEAR(target->amount, 0.5, 1e-9);
  EXPECT_NEAR(target->time_begin, 3.0, 1e-12);
  // Point 3 is the midpoint of interval 1 ([0.75, 1.5] s): f there enters the
  // interval's Simpson defect (not its midpoint defect): a joint rate's is violated.
  EXPECT_EQ(find("midpoint defect"), v.end());
  const auto defect = find("Simpson defect of thetadot_");
  ASSERT_NE(defect, v.end());
  EXPECT_EQ(defect->kind, "defect");
  EXPECT_NEAR(defect->time_begin, 0.75, 1e-12);
  EXPECT_NEAR(defect->time_end, 1.5, 1e-12);
  EXPECT_NE(defect->describe().find("on [0.750, 1.500] s"), std::string::npos) << defect->describe();
  for (size_t i = 1; i < v.size(); ++i) EXPECT_GE(v[i - 1].scaled, v[i].scaled);
  // Nothing at a consistent rest point except the target (and its waypoint-free rows).
  const std::vector<ConstraintViolation> rest = rank_violations(tt.problem, *tt.point_function, st.pack(g), 1000, 1e-9);
  for (const ConstraintViolation& c : rest) EXPECT_EQ(c.name.rfind("target tip", 0), 0u) << c.describe();
}

// ---------------------------------------------------------------------------
// Guess and initial pose wrapped into the joint bounds.
// ---------------------------------------------------------------------------

TEST(PlanDiagnosis, GuessAndInitialPoseAreWrappedIntoTheJointBounds) {
  // Load pointing up-left (2.84 rad), wrist below and left of the base: the rigid
  // IK gives theta_3 ~ 6.8 rad, outside the default [-pi, pi] bound; the same pose
  // is theta_3 - 2 pi inside it.
  const SystemConfig cfg = paper_system();
  const MagmasModel model = MagmasModel::build(cfg);
  const char* yaml = R"(
intervals: 10
horizon: {final_time: 3.0}
initial: {tip: [-3.27, 0.81, 2.84]}
target: {tip: [-3.27, 1.01, 2.84], tip_deflection: 0.0}
bounds: {joint_velocity: 3.0, torque: 200.0}
)";
  const PlanTask task = parse_task(yaml, cfg, "wrap.yaml");
  const Eigen::Vector3d raw0 = rigid_tip_inverse_kinematics(model, task.initial_tip);
  ASSERT_GT(raw0.cwiseAbs().maxCoeff(), M_PI) << raw0.transpose();  // the precondition of the test
  const TranscribedTask tt = transcribe(model, task);
  for (int p = 0; p < tt.problem.points(); ++p)
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(tt.guess.states(i, p), -M_PI) << "point " << p << " joint " << i;
      EXPECT_LE(tt.guess.states(i, p), M_PI) << "point " << p << " joint " << i;
    }
  // The wrapped start is the requested pose (lib's kinematics).
  MagmasData<double> d(model);
  const Eigen::Vector3d tip = load_tip_pose(model, d, tt.initial.q);
  EXPECT_NEAR(tip(0), -3.27, 1e-9);
  EXPECT_NEAR(tip(1), 0.81, 1e-9);
  EXPECT_NEAR(std::remainder(rigid_angle(model, tt.initial.q) - 2.84, 2 * M_PI), 0.0, 1e-9);
  const PlanReport r = plan(model, task);
  ASSERT_TRUE(r.solution.success) << r.diagnosis;
  const int last = static_cast<int>(r.solution.time.size()) - 1;
  const Eigen::VectorXd qT = r.solution.states.col(last).head(model.nq());
  const Eigen::Vector3d tipT = load_tip_pose(model, d, qT);
  EXPECT_NEAR(tipT(0), -3.27, 1e-7);
  EXPECT_NEAR(tipT(1), 1.01, 1e-7);
}

// ---------------------------------------------------------------------------
// Warnings.
// ---------------------------------------------------------------------------

TEST(PlanDiagnosis, GridResolutionIsTheSpacingOfThePointsTimesTheHighestMode) {
  for (System sys : {System::kPaper, System::kStiff}) {
    const SystemConfig cfg = system_of(sys);
    const MagmasModel model = MagmasModel::build(cfg);
    PlanTask task = parse_task(kTask, cfg, "grid.yaml");
    task.grid.intervals = 50;
    const double w2 = model.omega().maxCoeff();
    EXPECT_NEAR(grid_omega_h(model, task), 3.0 / 100.0 * w2, 1e-12);
    task.grid.transcription = Transcription::kTrapezoidal;
    EXPECT_NEAR(grid_omega_h(model, task), 3.0 / 50.0 * w2, 1e-12);
    task.grid.transcription = Transcription::kHermiteSimpson;
    CollocationResult s;
    s.final_time = 3.0;
    const std::vector<PlanWarning> w = plan_warnings(model, task, s);
    // Paper: 3/100 * omega_2 < 2 at N = 50; the 100x stiffer load has 10x omega_2.
    EXPECT_EQ(w.size(), sys == System::kStiff ? 1u : 0u) << (w.empty() ? "" : w[0].message);
    if (!w.empty()) {
      EXPECT_EQ(w[0].code, "grid_resolution");
      task.grid.intervals = static_cast<int>(std::ceil(3.0 * w2 / 4.0));  // the N the warning asks for
      EXPECT_NE(w[0].message.find("intervals >= " + std::to_string(task.grid.intervals)), std::string::npos) << w[0].message;
      EXPECT_LE(grid_omega_h(model, task), 2.0);
      EXPECT_TRUE(plan_warnings(model, task, s).empty());
    }
  }
}

TEST(PlanDiagnosis, FreeFinalTimeOnItsBoundWarns) {
  // Minimum time (time_weight 20) with a lower bound well above the minimum
  // feasible time: the optimum sits on horizon.min.
  const SystemConfig cfg = paper_system();
  const MagmasModel model = MagmasModel::build(cfg);
  const char* yaml = R"(
intervals: 10
horizon: {free: true, min: 2.5, max: 4.0, guess: 3.0, time_weight: 20.0}
initial: {tip: [3.0, 0.2, 0.0]}
target: {tip: [3.0, 0.7, 0.0], tip_deflection: 0.0}
bounds: {joint_velocity: 3.0, torque: 200.0}
)";
  const PlanTask task = parse_task(yaml, cfg, "free.yaml");
  const PlanReport r = plan(model, task);
  ASSERT_TRUE(r.solution.success) << r.diagnosis;
  EXPECT_NEAR(r.solution.final_time, 2.5, 1e-5);
  auto on_bound = [](const std::vector<PlanWarning>& w) {
    return std::find_if(w.begin(), w.end(), [](const PlanWarning& x) { return x.code == "final_time_on_bound"; });
  };
  const auto it = on_bound(r.warnings);
  ASSERT_NE(it, r.warnings.end());
  EXPECT_NE(it->message.find("horizon.min = 2.5 s"), std::string::npos) << it->message;
  EXPECT_EQ(r.outcome, "success_with_warnings");
  // An interior final time does not warn (about its bound).
  CollocationResult interior = r.solution;
  interior.final_time = 3.2;
  const std::vector<PlanWarning> wi = plan_warnings(model, task, interior);
  EXPECT_EQ(on_bound(wi), wi.end());
  interior.final_time = 4.0;
  const std::vector<PlanWarning> wmax = plan_warnings(model, task, interior);
  ASSERT_NE(on_bound(wmax), wmax.end());
  EXPECT_NE(on_bound(wmax)->message.find("horizon.max"), std::string::npos);
}

TEST(PlanDiagnosis, LargeFinalDeflectionWithoutATargetWarns) {
  // The soft load without target.tip_deflection: the optimum rests at a deflected
  // equilibrium. Warn above 0.05 L, and never with a deflection target.
  const SystemConfig cfg = system_of(System::kSoft);
  const MagmasModel model = MagmasModel::build(cfg);
  PlanTask task = parse_task(kTask, cfg, "free_deflection.yaml");
  task.target_tip_deflection.reset();
  const PlanReport r = plan(model, task);
  ASSERT_TRUE(r.solution.success) << r.diagnosis;
  const MagmasOutputs out(model);
  const int last = static_cast<int>(r.solution.time.size()) - 1;
  const double wT = tip_deflection(model, Eigen::VectorXd(r.solution.states.col(last).head(model.nq())));
  const bool large = std::abs(wT) > 0.05 * model.load_length();
  const bool warned = std::any_of(r.warnings.begin(), r.warnings.end(),
                                  [](const PlanWarning& w) { return w.code == "large_final_deflection"; });
  EXPECT_EQ(warned, large) << "w(L) = " << wT;
  // The same solution with the final deflection moved above / below the threshold.
  CollocationResult s = r.solution;
  s.outputs(out.tip_deflection, last) = -0.895;
  std::vector<PlanWarning> w = plan_warnings(model, task, s);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].code, "large_final_deflection");
  EXPECT_NE(w[0].message.find("-895 mm"), std::string::npos) << w[0].message;
  s.outputs(out.tip_deflection, last) = 0.049 * model.load_length();
  EXPECT_TRUE(plan_warnings(model, task, s).empty());
  s.outputs(out.tip_deflection, last) = -0.895;
  task.target_tip_deflection = -0.895;
  EXPECT_TRUE(plan_warnings(model, task, s).empty());
}

TEST(PlanDiagnosis, AReplayThatFailsIsAWarning) {
  // Replayed at 20 Hz, the joint PD on the open-loop unstable arm cannot hold the
  // plan: the simulator run does not succeed, and the plan must not say success.
  const SystemConfig cfg = paper_system();
  const MagmasModel model = MagmasModel::build(cfg);
  const PlanTask task = parse_task(kTask, cfg, "replay.yaml");
  const PlanReport r = plan(model, task, nullptr, 20.0);
  ASSERT_TRUE(r.solution.success) << r.diagnosis;
  ASSERT_FALSE(r.replay.simulation.ok()) << "the test needs a failing replay";
  const auto it = std::find_if(r.warnings.begin(), r.warnings.end(),
                               [](const PlanWarning& w) { return w.code == "replay_failed"; });
  ASSERT_NE(it, r.warnings.end());
  EXPECT_NE(it->message.find(sim::to_string(r.replay.simulation.status)), std::string::npos) << it->message;
  EXPECT_EQ(r.outcome, "success_with_warnings");
  // At the default 2 kHz the same plan replays cleanly: no such warning.
  const PlanReport ok = plan(model, task);
  EXPECT_TRUE(ok.replay.simulation.ok());
  EXPECT_TRUE(std::none_of(ok.warnings.begin(), ok.warnings.end(),
                           [](const PlanWarning& w) { return w.code == "replay_failed"; }));
}

// ---------------------------------------------------------------------------
// bounds.min_height
// ---------------------------------------------------------------------------

/// Lowest y (m) over the arm joints and the deflected load at 101 points, at every
/// collocation point of a plan (lib's kinematics, independent of the height outputs).
double lowest_point(const MagmasModel& model, const CollocationResult& s) {
  MagmasData<double> d(model);
  double low = std::numeric_limits<double>::infinity();
  for (Eigen::Index p = 0; p < s.states.cols(); ++p) {
    const Eigen::VectorXd q = s.states.col(p).head(model.nq());
    forward_kinematics(model, d, ConstVectorRef<double>(q));
    for (int i = 1; i <= model.n(); ++i) low = std::min(low, d.joint_position(1, i));
    for (int c = 0; c <= 100; ++c)
      low = std::min(low, load_point_position(model, d, ConstVectorRef<double>(q), model.load_length() * c / 100.0)(1));
  }
  return low;
}

TEST(PlanDiagnosis, HeightOutputsMatchLibKinematics) {
  const MagmasModel model = MagmasModel::build(paper_system());
  auto pf = make_magmas_point_function(model, PlanWeights{}, Eigen::VectorXd::Constant(3, 100.0),
                                       Eigen::VectorXd::Constant(1, 30.0), Eigen::Vector2d(0.0, 10.0));
  const MagmasOutputs out(model);
  const std::vector<HeightPoint> hp = height_points(model);
  ASSERT_EQ(static_cast<int>(hp.size()), out.heights);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(pf->nz()), F(pf->nf());
  z.head(5) << 0.7, -1.1, 0.3, 0.04, -0.01;
  pf->eval(z.data(), F.data());
  MagmasData<double> d(model);
  const Eigen::VectorXd q = z.head(5);
  forward_kinematics(model, d, ConstVectorRef<double>(q));
  EXPECT_NEAR(F(out.load_angle), 0.7 - 1.1 + 0.3, 1e-15);
  for (int c = 0; c < out.heights; ++c) {
    const double y = hp[c].joint > 0 ? d.joint_position(1, hp[c].joint)
                                     : load_point_position(model, d, ConstVectorRef<double>(q), hp[c].x)(1);
    EXPECT_NEAR(F(out.height0 + c), y, 1e-14) << hp[c].name;
  }
}

TEST(PlanDiagnosis, MinHeightKeepsTheArmAndTheLoadAboveIt) {
  // Tip from (3.0, 0.2) to (3.3, 0.0): without a height bound the plan takes the
  // wrist 3 cm below the arm base (y = -0.031), lower than either end pose; with
  // bounds.min_height no checked point goes below it, and the independent dense
  // check (lib's kinematics, 101 load points) agrees to the sampling.
  const SystemConfig cfg = paper_system();
  const MagmasModel model = MagmasModel::build(cfg);
  PlanTask task = parse_task(kTask, cfg, "low.yaml");
  task.target_tip = Eigen::Vector2d(3.3, 0.0);
  task.grid.intervals = 10;
  const PlanReport free_plan = plan(model, task);
  ASSERT_TRUE(free_plan.solution.success) << free_plan.diagnosis;
  const double low_free = lowest_point(model, free_plan.solution);
  const double hmin = -0.015;
  ASSERT_LT(low_free, hmin - 0.01) << "the unbounded plan must go below the bound for the test to mean something";
  task.min_height = hmin;
  const PlanReport bounded = plan(model, task);
  ASSERT_TRUE(bounded.solution.success) << bounded.diagnosis;
  const MagmasOutputs out(model);
  EXPECT_GE(bounded.solution.outputs.middleRows(out.height0, out.heights).minCoeff(), hmin - 1e-7);
  EXPECT_GE(lowest_point(model, bounded.solution), hmin - 2e-3);
  // A start or a target below the bound is refused before solving, naming the key.
  PlanTask below = task;
  below.min_height = 0.1;  // the target (y = 0) is below it
  std::string m = expect_input_error([&] { transcribe(model, below); });
  EXPECT_NE(m.find("target.tip"), std::string::npos) << m;
  EXPECT_NE(m.find("bounds.min_height"), std::string::npos) << m;
  below.target_tip(1) = 0.7;
  below.min_height = 0.25;  // the start pose (tip and clamp at y = 0.2) is below it
  m = expect_input_error([&] { transcribe(model, below); });
  EXPECT_NE(m.find("start pose"), std::string::npos) << m;
  EXPECT_NE(m.find("bounds.min_height"), std::string::npos) << m;
  // The task file key.
  const PlanTask parsed = parse_task(std::string(kTask) + "\n", cfg, "t.yaml");
  EXPECT_FALSE(parsed.min_height.has_value());
  const std::string with_bound = R"(
horizon: {final_time: 3.0}
initial: {tip: [3.0, 0.2, 0.0]}
target: {tip: [3.0, 0.7]}
bounds: {min_height: -0.25}
)";
  EXPECT_DOUBLE_EQ(*parse_task(with_bound, cfg, "t.yaml").min_height, -0.25);
}

// ---------------------------------------------------------------------------
// Sizes the planner refuses.
// ---------------------------------------------------------------------------

TEST(PlanDiagnosis, OtherSizesAreRefusedNamingTheSizes) {
  // Per-joint bounds as scalars: the task parses for any n. The planner supports
  // n >= 1, m <= 10, k <= 4 (the point function's sizes); beyond: refused first.
  const char* kSizesTask = test::kSmallTask;
  struct Case {
    std::function<void(SystemConfig&)> edit;
    std::string sizes;
  };
  const std::vector<Case> cases = {
      {[](SystemConfig& c) { c.load.modes = 11; }, "n = 3, m = 11, k = 1"},
      {[](SystemConfig& c) {
         const AerialRobotConfig r = c.aerial_robots[0];
         c.aerial_robots.clear();
         for (int j = 0; j < 5; ++j) {
           c.aerial_robots.push_back(r);
           c.aerial_robots.back().position = 0.5 * (j + 1);
         }
       },
       "n = 3, m = 2, k = 5"},
  };
  for (const Case& cs : cases) {
    SystemConfig cfg = paper_system();
    cs.edit(cfg);
    cfg.load.damping_ratio.assign(cfg.load.modes, 0.0);
    const MagmasModel model = MagmasModel::build(cfg);
    const std::string m = expect_input_error([&] { plan(model, parse_task(kSizesTask, cfg, "sizes.yaml")); });
    EXPECT_NE(m.find(cs.sizes), std::string::npos) << m;
    EXPECT_NE(m.find("n >= 1 joints, m = 0..10 load modes and k = 0..4 aerial robots"), std::string::npos) << m;
    EXPECT_NE(m.find("sizes.yaml"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace magmas::ocp
