// Damped-least-squares IK of the rigid load (inverse_kinematics.hpp) on arms of
// 1..6 links. Independent values: the closed-form 3-link solution, the model's
// own forward kinematics (dynamics.hpp end_effector_pose), the null-space
// optimality of the posture term.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "magmas/control/inverse_kinematics.hpp"
#include "magmas/control/trajectory.hpp"
#include "magmas/model/dynamics.hpp"
#include "support/model_factory.hpp"

namespace mc = magmas::control;
using Eigen::Vector3d;
using Eigen::VectorXd;

namespace {

Vector3d fk_end_effector(const magmas::MagmasModel& model, const VectorXd& theta) {
  magmas::MagmasData<double> d(model);
  VectorXd q = VectorXd::Zero(model.nq());
  q.head(model.n()) = theta;
  return magmas::end_effector_pose(model, d, magmas::ConstVectorRef<double>(q));
}

}  // namespace

TEST(InverseKinematics, TaskPointIsTheModelsForwardKinematics) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int n = 1; n <= 5; ++n) {
    const magmas::MagmasModel model = magmas::MagmasModel::build(magmas::testing::factory_system(n, 2, 1));
    VectorXd th(n);
    for (int i = 0; i < n; ++i) th(i) = u(rng);
    const Vector3d xi = fk_end_effector(model, th);
    const Vector3d y = mc::rigid_task_point(model, th, 0.0);
    EXPECT_NEAR(y(0), xi(0), 1e-13);
    EXPECT_NEAR(y(1), xi(1), 1e-13);
    EXPECT_NEAR(y(2), xi(2) + model.clamp_angle(), 1e-13);
    // The load tip of the rigid map of trajectory.hpp.
    const Vector3d tip = mc::rigid_task_point(model, th, model.load_length());
    EXPECT_LT((tip - mc::rigid_tip_from_end_effector(model, xi)).norm(), 1e-12) << "n = " << n;
  }
}

TEST(InverseKinematics, ThreeLinksFindsTheClosedFormSolution) {
  const magmas::MagmasModel model = magmas::MagmasModel::build(magmas::paper_system());
  const Vector3d xi(0.8, 0.3, 0.2);
  for (int elbow : {1, -1}) {
    const Eigen::Vector3d exact = mc::inverse_kinematics_3link(model, xi, elbow);
    // Start 0.3 rad away from the branch: DLS converges to that branch.
    const VectorXd start = exact + Vector3d(0.3, -0.2, 0.25);
    const mc::IkResult r = mc::rigid_inverse_kinematics(model, Vector3d(xi(0), xi(1), xi(2) + model.clamp_angle()),
                                                        start);
    ASSERT_TRUE(r.converged) << r.message;
    EXPECT_LT((r.theta - exact).norm(), 1e-8) << "elbow " << elbow;
  }
}

TEST(InverseKinematics, RedundantArmsReachTheTipAndStayNearThePosture) {
  for (int n : {4, 5, 6}) {
    const magmas::MagmasModel model = magmas::MagmasModel::build(magmas::testing::factory_system(n, 2, 1));
    const Vector3d target(2.9, 0.4, 0.1);  // rigid load tip, load angle
    mc::IkOptions o;
    o.lever = model.load_length();
    o.posture = VectorXd::Constant(n, 0.2);
    o.posture(0) = 0.4;
    const mc::IkResult r = mc::rigid_inverse_kinematics(model, target, o.posture, o);
    ASSERT_TRUE(r.converged) << "n = " << n << ": " << r.message;
    EXPECT_LT((mc::rigid_task_point(model, r.theta, o.lever) - target).norm(), 1e-9);
    // Optimality of the posture term: the posture error has no component in the
    // task's null space (a first-order condition of min |theta - posture|^2 on the
    // solution manifold), checked with an SVD null-space basis.
    Eigen::MatrixXd J(3, n);
    const double h = 1e-6;
    for (int j = 0; j < n; ++j) {
      VectorXd a = r.theta, b = r.theta;
      a(j) += h;
      b(j) -= h;
      J.col(j) = (mc::rigid_task_point(model, a, o.lever) - mc::rigid_task_point(model, b, o.lever)) / (2 * h);
    }
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeFullV);
    const Eigen::MatrixXd N = svd.matrixV().rightCols(n - 3);
    EXPECT_LT((N.transpose() * (r.theta - o.posture)).norm(), 1e-5) << "n = " << n;
  }
}

TEST(InverseKinematics, BoundsHoldAndAnglesWrapIntoThem) {
  const magmas::MagmasModel model = magmas::MagmasModel::build(magmas::testing::factory_system(4, 1, 1));
  mc::IkOptions o;
  o.lever = model.load_length();
  o.lower = VectorXd::Constant(4, 0.0);
  o.upper = VectorXd::Constant(4, 1.0);
  o.lower(0) = 5.0;  // joint 1 lives one turn up: [5, 7] rad
  o.upper(0) = 7.0;
  VectorXd th(4);
  th << 0.3 + 2 * M_PI, 0.2, 0.1, 0.3;
  const Vector3d target = mc::rigid_task_point(model, th, o.lever);
  VectorXd start(4);
  start << 0.0, 0.5, 0.5, 0.5;  // joint 1 wraps to 2 pi
  const mc::IkResult r = mc::rigid_inverse_kinematics(model, target, start, o);
  ASSERT_TRUE(r.converged) << r.message;
  for (int i = 0; i < 4; ++i) {
    EXPECT_GE(r.theta(i), o.lower(i));
    EXPECT_LE(r.theta(i), o.upper(i));
  }
  EXPECT_NEAR(mc::wrap_angle_into(0.1, 0.0, 5.0, 7.0), 0.1 + 2 * M_PI, 1e-15);
  EXPECT_NEAR(mc::wrap_angle_into(3.0, -3.0, -4.0, 4.0), 3.0 - 2 * M_PI, 1e-15);
}

TEST(InverseKinematics, OutOfReachIsReportedNotThrown) {
  const magmas::MagmasModel model = magmas::MagmasModel::build(magmas::testing::factory_system(4, 1, 1));
  mc::IkOptions o;
  o.lever = model.load_length();
  const mc::IkResult r = mc::rigid_inverse_kinematics(model, Vector3d(9.0, 0.0, 0.0), VectorXd::Zero(4), o);
  EXPECT_FALSE(r.converged);
  EXPECT_NE(r.message.find("not reached"), std::string::npos) << r.message;
  EXPECT_THROW(mc::rigid_inverse_kinematics(model, Vector3d(1, 0, 0), VectorXd::Zero(3), o), magmas::InputError);
}

TEST(InverseKinematics, ShortArmsSolveThePositionOnly) {
  for (int n : {1, 2}) {
    const magmas::MagmasModel model = magmas::MagmasModel::build(magmas::testing::factory_system(n, 1, 1));
    mc::IkOptions o;
    o.lever = model.load_length();
    o.angle_weight = 0.0;
    VectorXd th = VectorXd::Constant(n, 0.3);
    const Vector3d target = mc::rigid_task_point(model, th, o.lever);
    const mc::IkResult r = mc::rigid_inverse_kinematics(model, target, VectorXd::Constant(n, 0.1), o);
    ASSERT_TRUE(r.converged) << "n = " << n << ": " << r.message;
    EXPECT_LT((mc::rigid_task_point(model, r.theta, o.lever).head<2>() - target.head<2>()).norm(), 1e-9);
  }
}
