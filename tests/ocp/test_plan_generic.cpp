// The planner's size-generic pieces, without a solve: the static equilibrium for
// k = 0..3 robots and m = 0, 1, 3 modes (checked against lib's forward_dynamics
// with the thrust through the input matrix B of eq. (11), an independent path),
// the rigid-IK start pose and guess for n = 2, 4, 5 (checked against the rigid
// kinematics of the minimum-jerk tip path), and the task checks that the sizes
// imply (a tip angle for n < 3, the tip deflection target for m = 0 or k = 0).
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <string>
#include <tuple>

#include "../support/model_factory.hpp"
#include "magmas/control/inverse_kinematics.hpp"
#include "magmas/control/trajectory.hpp"
#include "magmas/core/error.hpp"
#include "magmas/io/task_file.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/ocp/magmas_plan.hpp"
#include "test_collocation_support.hpp"

namespace magmas::ocp {
namespace {

using test::expect_input_error;

// ---------------------------------------------------------------------------
// Static equilibrium, any k and m.
// ---------------------------------------------------------------------------

class PlanEquilibrium : public ::testing::TestWithParam<std::tuple<int, int, int>> {};

TEST_P(PlanEquilibrium, IsARestPointOfLibsDynamics) {
  const auto [n, m, k] = GetParam();
  const MagmasModel model = MagmasModel::build(testing::factory_system(n, m, k));
  // A bent pose with the load near horizontal (its angle is where (15) matters most).
  Eigen::VectorXd theta = Eigen::VectorXd::Constant(n, -0.3 / n);
  theta(0) = 0.6;
  const StaticEquilibrium eq = static_equilibrium(model, theta);
  ASSERT_EQ(eq.q.size(), n + m);
  ASSERT_EQ(eq.u.size(), n + 2 * k);
  EXPECT_EQ((eq.q.head(n) - theta).cwiseAbs().maxCoeff(), 0.0);
  // Independent check: each thrust force f_j as the robot's thrust lambda_j = |f_j|
  // along its body axis at attitude theta_ar_j = atan2(-fx, fy), through lib's B.
  Eigen::VectorXd u(n + k), th_ar(k);
  u.head(n) = eq.u.head(n);
  for (int j = 0; j < k; ++j) {
    const Eigen::Vector2d f = eq.u.segment(n + 2 * j, 2);
    u(n + j) = f.norm();
    th_ar(j) = std::atan2(-f(0), f(1));
  }
  MagmasData<double> d(model);
  forward_dynamics(model, d, eq.q, Eigen::VectorXd::Zero(n + m), u, th_ar);
  EXPECT_LT(d.qddot.cwiseAbs().maxCoeff(), 1e-9) << d.qddot.transpose();
  const double th_l = d.theta_bar_l;
  if (k >= 1 && m >= 1) {
    EXPECT_NEAR(tip_deflection(model, eq.q), 0.0, 1e-12);  // eq. (15)
    for (int j = 0; j < k; ++j)  // normal to the load
      EXPECT_NEAR(std::remainder(th_ar(j) - th_l, M_PI), 0.0, 1e-9) << "robot " << j + 1;
  }
  if (k == 0 && m >= 1) {
    // The static deflection under gravity: K delta = -g_delta, not zero for a near-horizontal load.
    compute_gravity(model, d, eq.q);
    for (int i = 0; i < m; ++i)
      EXPECT_NEAR(model.stiffness_diag()(i) * eq.q(n + i), -d.gravity(n + i), 1e-10 * (1 + std::abs(d.gravity(n + i))));
    EXPECT_GT(std::abs(tip_deflection(model, eq.q)), 1e-4);
  }
  if (k >= 1 && m == 0) {
    // Rigid load: zero thrust (static_equilibrium.hpp), the arm holds it all.
    EXPECT_EQ(eq.u.tail(2 * k).cwiseAbs().maxCoeff(), 0.0);
  }
}

std::string sizes_name(const ::testing::TestParamInfo<std::tuple<int, int, int>>& pi) {
  return "n" + std::to_string(std::get<0>(pi.param)) + "_m" + std::to_string(std::get<1>(pi.param)) + "_k" +
         std::to_string(std::get<2>(pi.param));
}

INSTANTIATE_TEST_SUITE_P(Sizes, PlanEquilibrium,
                         ::testing::Combine(::testing::Values(2, 3, 4), ::testing::Values(0, 1, 3),
                                            ::testing::Values(0, 1, 2, 3)),
                         sizes_name);

TEST(PlanEquilibrium, WrongThetaSizeIsAnInputError) {
  const MagmasModel model = MagmasModel::build(testing::factory_system(3, 2, 1));
  const std::string msg = expect_input_error([&] { static_equilibrium(model, Eigen::VectorXd::Zero(2)); });
  EXPECT_NE(msg.find("expected n = 3"), std::string::npos) << msg;
}

// ---------------------------------------------------------------------------
// Rigid-IK start pose and guess for any n.
// ---------------------------------------------------------------------------

/// The task of the paper's manoeuvre for an arm of n joints ([x, y] only for n < 3).
PlanTask lift_task(const SystemConfig& cfg) {
  const bool angle = cfg.n() >= 3;
  const std::string yaml = std::string("intervals: 10\nhorizon: {final_time: 3.0}\n") +
                           (angle ? "initial: {tip: [3.0, 0.2, 0.0]}\ntarget: {tip: [3.0, 0.7, 0.0]}\n"
                                  : "initial: {tip: [3.0, 0.2]}\ntarget: {tip: [3.0, 0.7]}\n") +
                           "bounds: {joint_velocity: 3.0, torque: 200.0}\n";
  return io::parse_task(yaml, cfg, "lift n=" + std::to_string(cfg.n()));
}

class PlanGuess : public ::testing::TestWithParam<int> {};

TEST_P(PlanGuess, RigidIkReachesTheMinimumJerkTipPath) {
  const int n = GetParam();
  const SystemConfig cfg = testing::factory_system(n, 2, 1);
  const MagmasModel model = MagmasModel::build(cfg);
  const PlanTask task = lift_task(cfg);
  const Eigen::VectorXd theta0 = plan_initial_joint_angles(model, task);
  const double L = model.load_length();
  const Eigen::Vector3d tip0 = control::rigid_task_point(model, theta0, L);
  EXPECT_NEAR(tip0(0), 3.0, 1e-9);
  EXPECT_NEAR(tip0(1), 0.2, 1e-9);
  if (n >= 3) { EXPECT_NEAR(std::remainder(tip0(2), 2 * M_PI), 0.0, 1e-9); }
  const int P = 21;
  const CollocationGuess g = plan_initial_guess(model, task, theta0, P);
  ASSERT_EQ(g.states.rows(), 2 * model.nq());
  ASSERT_EQ(g.states.cols(), P);
  ASSERT_EQ(g.controls.rows(), n + 2 * model.k());
  // The path, recomputed: the minimum-jerk rigid tip path from the start to the target.
  const Eigen::Vector3d tip1(3.0, 0.7, n >= 3 ? 0.0 : tip0(2));
  const control::MinimumJerkTrajectory path(tip0, tip1, 3.0);
  const int rows = n >= 3 ? 3 : 2;
  for (int p = 0; p < P; ++p) {
    const double t = 3.0 * p / (P - 1);
    const Eigen::VectorXd th = g.states.col(p).head(n);
    const control::PoseReference ref = path(t);
    const Eigen::Vector3d y = control::rigid_task_point(model, th, L);
    EXPECT_NEAR(y(0), ref.pose(0), 1e-8) << "point " << p;
    EXPECT_NEAR(y(1), ref.pose(1), 1e-8) << "point " << p;
    if (n >= 3) { EXPECT_NEAR(std::remainder(y(2) - ref.pose(2), 2 * M_PI), 0.0, 1e-8) << "point " << p; }
    for (int i = 0; i < n; ++i) {
      EXPECT_GE(th(i), task.joint_angle_lower(i) - 1e-12);
      EXPECT_LE(th(i), task.joint_angle_upper(i) + 1e-12);
    }
    // Continuity along the path (seeded by the previous point, posture: the start).
    if (p > 0) { EXPECT_LT((th - g.states.col(p - 1).head(n)).cwiseAbs().maxCoeff(), 0.2) << "point " << p; }
    // Joint rates: the tip velocity of the path (finite differences of the rigid kinematics).
    if (p > 0 && p < P - 1) {
      const Eigen::VectorXd thd = g.states.col(p).segment(model.nq(), n);
      const double h = 1e-6;
      const Eigen::Vector3d v =
          (control::rigid_task_point(model, th + h * thd, L) - control::rigid_task_point(model, th - h * thd, L)) /
          (2 * h);
      EXPECT_LT((v.head(rows) - ref.velocity.head(rows)).norm(), 1e-6 * (1.0 + ref.velocity.norm())) << "point " << p;
    }
    // The controls of each point hold its static equilibrium.
    const StaticEquilibrium eq = static_equilibrium(model, th);
    EXPECT_LT((g.controls.col(p) - eq.u).cwiseAbs().maxCoeff(), 1e-12);
  }
  EXPECT_EQ(g.states.col(0).tail(model.nq()).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(g.states.col(P - 1).tail(model.nq()).cwiseAbs().maxCoeff(), 0.0);
}

INSTANTIATE_TEST_SUITE_P(Arms, PlanGuess, ::testing::Values(2, 3, 4, 5),
                         [](const ::testing::TestParamInfo<int>& pi) { return "n" + std::to_string(pi.param); });

TEST(PlanGuess, ThreeLinkStartIsTheClosedFormOfTheElbowBranch) {
  const SystemConfig cfg = testing::factory_system(3, 2, 1);
  const MagmasModel model = MagmasModel::build(cfg);
  for (int elbow : {1, -1}) {
    PlanTask task = lift_task(cfg);
    task.elbow = elbow;
    task.joint_angle_lower.setConstant(-M_PI);
    task.joint_angle_upper.setConstant(M_PI);
    const Eigen::VectorXd theta0 = plan_initial_joint_angles(model, task);
    const Eigen::Vector3d closed = rigid_tip_inverse_kinematics(model, task.initial_tip, elbow);
    EXPECT_LT((theta0 - closed).cwiseAbs().maxCoeff(), 1e-12) << "elbow " << elbow;
    EXPECT_LE(elbow * theta0(1), 0.0);
  }
}

TEST(PlanGuess, RedundantArmPosesAreTheNearestToTheStartPose) {
  // n = 4, 5: every pose of the guess reaches its path point nearest the start pose
  // (the posture), locally: the first-order condition N (theta - theta_0) = 0 with N
  // the null-space projector of the rigid tip Jacobian (finite differences of lib's
  // rigid kinematics). Without the posture term the redundancy would drift.
  for (int n : {4, 5}) {
    const SystemConfig cfg = testing::factory_system(n, 2, 1);
    const MagmasModel model = MagmasModel::build(cfg);
    const PlanTask task = lift_task(cfg);
    const Eigen::VectorXd theta0 = plan_initial_joint_angles(model, task);
    const CollocationGuess g = plan_initial_guess(model, task, theta0, 11);
    const double L = model.load_length(), h = 1e-7;
    for (int p = 1; p < 11; ++p) {
      const Eigen::VectorXd th = g.states.col(p).head(n);
      Eigen::MatrixXd J(3, n);
      for (int i = 0; i < n; ++i) {
        Eigen::VectorXd a = th, b = th;
        a(i) += h;
        b(i) -= h;
        J.col(i) = (control::rigid_task_point(model, a, L) - control::rigid_task_point(model, b, L)) / (2 * h);
      }
      const Eigen::MatrixXd N =
          Eigen::MatrixXd::Identity(n, n) - J.completeOrthogonalDecomposition().pseudoInverse() * J;
      const Eigen::VectorXd dev = th - theta0;
      EXPECT_LT((N * dev).norm(), 1e-5 * (1.0 + dev.norm())) << "n = " << n << " point " << p;
      EXPECT_GT(dev.norm(), 1e-3) << "n = " << n << " point " << p;  // it did move
    }
  }
}

// ---------------------------------------------------------------------------
// Task checks that follow from the sizes (before the point function is built).
// ---------------------------------------------------------------------------

TEST(PlanGuess, TipAngleWithFewerThanThreeJointsIsRefusedNamingTheKey) {
  for (int n : {1, 2}) {
    const SystemConfig cfg = testing::factory_system(n, 2, 1);
    const MagmasModel model = MagmasModel::build(cfg);
    PlanTask task = lift_task(cfg);
    task.target_tip_angle = 0.1;
    std::string msg = expect_input_error([&] { transcribe(model, task); });
    EXPECT_NE(msg.find("target.tip"), std::string::npos) << msg;
    EXPECT_NE(msg.find("n >= 3"), std::string::npos) << msg;
    EXPECT_NE(msg.find("0.1"), std::string::npos) << msg;
    task = lift_task(cfg);
    task.initial_tip_has_angle = true;
    msg = expect_input_error([&] { transcribe(model, task); });
    EXPECT_NE(msg.find("initial.tip"), std::string::npos) << msg;
    EXPECT_NE(msg.find("n >= 3"), std::string::npos) << msg;
  }
}

TEST(PlanGuess, UnreachableStartNamesInitialTipAndTheIkMessage) {
  for (int n : {2, 4}) {
    const SystemConfig cfg = testing::factory_system(n, 2, 1);
    const MagmasModel model = MagmasModel::build(cfg);
    PlanTask task = lift_task(cfg);
    task.initial_tip = Eigen::Vector3d(0.0, 3.6, 0.0);  // within the arm + load reach, not with the angle / bounds
    task.joint_angle_lower.setConstant(-0.5);
    task.joint_angle_upper.setConstant(0.5);
    const std::string msg = expect_input_error([&] { plan_initial_joint_angles(model, task); });
    EXPECT_NE(msg.find("initial.tip"), std::string::npos) << msg;
    EXPECT_NE(msg.find("is not reached"), std::string::npos) << msg;  // the IK's message
    EXPECT_NE(msg.find("lift n=" + std::to_string(n)), std::string::npos) << msg;
  }
}

TEST(PlanGuess, TipDeflectionTargetTheSystemCannotTakeIsRefused) {
  // m = 0: only 0 (and it adds no row).
  {
    const SystemConfig cfg = testing::factory_system(3, 0, 1);
    const MagmasModel model = MagmasModel::build(cfg);
    PlanTask task = lift_task(cfg);
    task.target_tip_deflection = 0.01;
    const std::string msg = expect_input_error([&] { transcribe(model, task); });
    EXPECT_NE(msg.find("target.tip_deflection"), std::string::npos) << msg;
    EXPECT_NE(msg.find("rigid"), std::string::npos) << msg;
  }
  // k = 0 with the final pose fixed by a target angle: over-determined.
  {
    const SystemConfig cfg = testing::factory_system(3, 2, 0);
    const MagmasModel model = MagmasModel::build(cfg);
    PlanTask task = lift_task(cfg);
    task.target_tip_angle = 0.0;
    task.target_tip_deflection = 0.0;
    const std::string msg = expect_input_error([&] { transcribe(model, task); });
    EXPECT_NE(msg.find("target.tip_deflection"), std::string::npos) << msg;
    EXPECT_NE(msg.find("no aerial robot"), std::string::npos) << msg;
  }
}

TEST(PlanGuess, SizesOutsideThePointFunctionAreRefusedNamingThem) {
  struct Case {
    int n, m, k;
  };
  for (const Case& c : {Case{3, 11, 1}, Case{3, 2, 5}}) {
    const SystemConfig cfg = testing::factory_system(c.n, c.m, c.k);
    const MagmasModel model = MagmasModel::build(cfg);
    const PlanTask task = lift_task(cfg);
    const std::string msg = expect_input_error([&] { transcribe(model, task); });
    EXPECT_NE(msg.find("m = 0..10"), std::string::npos) << msg;
    EXPECT_NE(msg.find("k = 0..4"), std::string::npos) << msg;
    EXPECT_NE(msg.find("m = " + std::to_string(c.m) + ", k = " + std::to_string(c.k)), std::string::npos) << msg;
  }
}

}  // namespace
}  // namespace magmas::ocp
