// Workspace control (12) on redundant arms (n = 4, 5; magmas_controllers.hpp):
// the joint acceleration the plant's forward dynamics produce under the commanded
// torque, against the law th'' = J^+ (xi_d'' - Jdot th') - M_bar^-1 J^T (D e' + K e)
// - d_N N th' recomputed here from the model's M, J (SVD pseudo-inverse, not the
// controller's Cholesky of J J^T) and the task-space identity
// Lambda e'' + D e' + K e = 0, Lambda = (J M_bar^-1 J^T)^-1; the error decay on a
// stiff load against the linear ODE, as the n = 3 test does; the decay of the
// self-motion N th' at the null-space damping rate (and its absence at d_N = 0);
// n = 2 refused for the three degrees of freedom of a planar pose.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>
#include <random>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

#include "magmas/control/magmas_controllers.hpp"
#include "magmas/control/trajectory.hpp"
#include "magmas/core/error.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/sim/simulator.hpp"
#include "support/model_factory.hpp"
#include "workspace_error_dynamics.hpp"

namespace {

using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;
using magmas::MagmasData;
using magmas::MagmasModel;
using magmas::control::ControlGains;
using magmas::control::PaperController;
using magmas::control::PaperMagmasController;
using magmas::control::PoseReference;

/// J (3 x n, arm columns), M_bar (n x n) at q.
struct ArmTerms {
  MatrixXd J, Mbar, Jpinv, N;
};
ArmTerms arm_terms(const MagmasModel& model, const VectorXd& q) {
  const int n = model.n(), m = model.m();
  MagmasData<double> d(model);
  MatrixXd Jfull(3, model.nq());
  magmas::end_effector_jacobian<double>(model, d, q, Jfull);
  magmas::compute_mass_matrix<double>(model, d, q);
  const MatrixXd M = d.mass_matrix;
  ArmTerms a;
  a.J = Jfull.leftCols(n);
  a.Mbar = M.topLeftCorner(n, n) - M.topRightCorner(n, m) * M.bottomRightCorner(m, m).llt().solve(M.bottomLeftCorner(m, n));
  a.Jpinv = a.J.jacobiSvd(Eigen::ComputeThinU | Eigen::ComputeThinV).solve(MatrixXd::Identity(3, 3));
  a.N = MatrixXd::Identity(n, n) - a.Jpinv * a.J;
  return a;
}

/// The load at the feedforward equilibrium (15) of state s (in place).
void load_at_equilibrium(const MagmasModel& model, magmas::sim::SimState& s) {
  MagmasData<double> d(model);
  magmas::compute_gravity<double>(model, d, s.q);
  magmas::compute_input_matrix<double>(model, d, s.q, s.theta_ar);
  VectorXd lambda(model.k()), delta_e(model.m());
  magmas::control::gravity_deflection_feedforward(model, d.gravity.tail(model.m()),
                                                  d.input_matrix.bottomRightCorner(model.m(), model.k()), lambda,
                                                  delta_e);
  s.q.tail(model.m()) = delta_e;
}

magmas::sim::SimState state_at(const MagmasModel& model, const Vector3d& pose) {
  magmas::sim::SimState s = magmas::sim::SimState::zero(model);
  s.q.head(model.n()) = magmas::control::arm_inverse_kinematics(model, pose, 1);
  s.theta_ar.setConstant(pose.z() + model.clamp_angle());
  load_at_equilibrium(model, s);
  return s;
}

TEST(RedundantWorkspaceControl, JointAccelerationIsTheLawAndTheTaskErrorObeysTheClosedLoop) {
  const ControlGains gains;
  const magmas::control::EightShapedTrajectory eight(gains.nominal_pose);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int n : {4, 5}) {
    const MagmasModel model = MagmasModel::build(magmas::testing::factory_system(n, 2, 2));
    for (PaperController which : {PaperController::kProposed, PaperController::kFeedforwardOnly}) {
      PaperMagmasController ctrl(model, gains, which, [&](double t) { return eight(t); });
      for (int trial = 0; trial < 10; ++trial) {
        const double t = 10.0 * (U(rng) + 1.0);
        const PoseReference ref = eight(t);
        magmas::sim::SimState s = state_at(model, ref.pose + Vector3d(0.02 * U(rng), 0.02 * U(rng), 0.05 * U(rng)));
        for (int i = 0; i < model.m(); ++i) s.q(n + i) += 0.01 * U(rng) / (i + 1);
        for (int i = 0; i < model.nq(); ++i) s.qdot(i) = 0.3 * U(rng);
        s.t = t;
        magmas::sim::Command u = magmas::sim::Command::zero(model);
        ctrl.compute(t, s, u);
        VectorXd uu(model.nu());
        uu << u.tau, u.thrust.cwiseMax(model.thrust_min()).cwiseMin(model.thrust_max());
        MagmasData<double> d(model);
        magmas::forward_dynamics<double>(model, d, s.q, s.qdot, uu, s.theta_ar);
        const VectorXd thdd = d.qddot.head(n), thd = s.qdot.head(n);
        const ArmTerms a = arm_terms(model, s.q);
        const Vector3d Jdqd = magmas::end_effector_jacobian_dot_times_qdot<double>(model, d, s.q, s.qdot);
        const Vector3d e = magmas::end_effector_pose<double>(model, d, s.q) - ref.pose;
        const Vector3d ed = a.J * thd - ref.velocity;
        const Vector3d edd = a.J * thdd + Jdqd - ref.acceleration;
        const Vector3d pd = gains.De.asDiagonal() * ed + gains.Ke.asDiagonal() * e;
        // The law, from an SVD pseudo-inverse.
        const VectorXd law = a.Jpinv * (ref.acceleration - Jdqd) - a.Mbar.llt().solve(a.J.transpose() * pd) -
                             gains.null_space_damping * a.N * thd;
        EXPECT_LT((thdd - law).norm(), 1e-8 * (1.0 + law.norm())) << "n " << n << " t " << t;
        // Task space: Lambda e'' + D e' + K e = 0 (the null-space term does not leak).
        const MatrixXd Lambda = (a.J * a.Mbar.llt().solve(a.J.transpose())).inverse();
        const Vector3d residual = Lambda * edd + pd;
        EXPECT_LT(residual.norm(), 1e-8 * (1.0 + pd.norm())) << "n " << n << " t " << t;
        // Not trivially zero: there is an error and a self-motion being damped.
        EXPECT_GT(e.norm() + ed.norm(), 1e-3);
        EXPECT_GT((a.N * thd).norm(), 1e-2);
      }
    }
  }
}

TEST(RedundantWorkspaceControl, ErrorOnAStiffLoadDecaysAsDeKePrescribe) {
  const ControlGains gains;
  PoseReference hold;
  hold.pose = gains.nominal_pose;
  const Vector3d e0(0.004, -0.003, 0.01);
  for (int n : {4, 5}) {
    const MagmasModel model = MagmasModel::build(magmas::testing::factory_system(n, 2, 1, 100.0));
    PaperMagmasController ctrl(model, gains, PaperController::kProposed, [&](double) { return hold; });
    const magmas::sim::SimState s0 = state_at(model, gains.nominal_pose + e0);
    // Linear prediction with Lambda frozen at the reference pose: x = [e; e'], x' = A x.
    const ArmTerms a = arm_terms(model, state_at(model, gains.nominal_pose).q);
    const MatrixXd Lambda = (a.J * a.Mbar.llt().solve(a.J.transpose())).inverse();
    const MatrixXd A = magmas::testing::workspace_error_dynamics(Lambda, gains);
    VectorXd x0(6);
    x0 << e0, Vector3d::Zero();
    for (double T : {0.3, 1.0}) {
      const auto run = magmas::testing::simulated_pose_error(model, s0, ctrl, T, hold.pose);
      ASSERT_TRUE(run.ok) << run.message;
      const Vector3d e = run.error;
      const VectorXd x_lin = (A * T).exp() * x0;
      EXPECT_LT((e - x_lin.head(3)).norm(), 0.03 * e0.norm())
          << "n " << n << " T " << T << " e " << e.transpose() << " linear " << x_lin.head(3).transpose();
    }
  }
}

/// |N th'| at every tick of a run (N at the tick's state).
class SelfMotion final : public magmas::sim::Observer {
 public:
  explicit SelfMotion(const MagmasModel& model) : model_(model) {}
  void on_tick(double t, const magmas::sim::SimState& s, const magmas::sim::Command&,
               const magmas::sim::Command&) override {
    const ArmTerms a = arm_terms(model_, s.q);
    t_.push_back(t);
    v_.push_back((a.N * s.qdot.head(model_.n())).norm());
    MagmasData<double> d(model_);
    e_.push_back((magmas::end_effector_pose<double>(model_, d, s.q) - pose).norm());
  }
  Vector3d pose = Vector3d::Zero();
  std::vector<double> t_, v_, e_;

 private:
  const MagmasModel& model_;
};

TEST(RedundantWorkspaceControl, SelfMotionDecaysAtTheNullSpaceDampingRate) {
  for (int n : {4, 5}) {
    const MagmasModel model = MagmasModel::build(magmas::testing::factory_system(n, 1, 1, 100.0));
    PoseReference hold;
    hold.pose = ControlGains{}.nominal_pose;
    // On the pose, moving only in the null space: th' = N z, J th' = 0.
    magmas::sim::SimState s0 = state_at(model, hold.pose);
    const ArmTerms a = arm_terms(model, s0.q);
    const VectorXd v0 = a.N * VectorXd::LinSpaced(n, 0.3, -0.3);
    s0.qdot.head(n) = v0;
    for (double dN : {5.0, 0.0}) {
      ControlGains gains;
      gains.null_space_damping = dN;
      PaperMagmasController ctrl(model, gains, PaperController::kProposed, [&](double) { return hold; });
      magmas::sim::SimulationOptions so;
      so.duration = 0.4;
      so.dt = 5e-4;
      so.control_rate = 2000.0;
      magmas::sim::Simulator sim(model, so);
      SelfMotion obs(model);
      obs.pose = hold.pose;
      const auto r = sim.run(s0, ctrl, &obs);
      ASSERT_TRUE(r.ok()) << r.message;
      ASSERT_GT(obs.v_.size(), 100u);
      EXPECT_NEAR(obs.v_.front(), v0.norm(), 1e-9);
      for (std::size_t i = 0; i < obs.t_.size(); i += 100) {
        const double ratio = obs.v_[i] / v0.norm();
        if (dN > 0.0) {
          // (N th')' = -d_N N th' + N' th': exp(-d_N t) up to the quadratic drift term.
          EXPECT_NEAR(ratio, std::exp(-dN * obs.t_[i]), 0.05) << "n " << n << " t " << obs.t_[i];
        } else {
          EXPECT_GT(ratio, 0.8) << "undamped self-motion, n " << n << " t " << obs.t_[i];
        }
        // The self-motion stays out of the task: the end effector keeps its pose.
        EXPECT_LT(obs.e_[i], 2e-3) << "n " << n << " d_N " << dN << " t " << obs.t_[i];
      }
    }
  }
}

TEST(RedundantWorkspaceControl, TwoLinksAreRefusedForTheThreeDegreesOfFreedom) {
  const MagmasModel model = MagmasModel::build(magmas::testing::factory_system(2, 2, 1));
  try {
    PaperMagmasController ctrl(model, ControlGains{}, PaperController::kProposed, [](double) { return PoseReference{}; });
    FAIL() << "n = 2 accepted";
  } catch (const magmas::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("three degrees of freedom"), std::string::npos) << e.what();
  }
  EXPECT_THROW(magmas::control::arm_inverse_kinematics(model, Vector3d(0.7, 0.4, 0.0)), magmas::InputError);
}

TEST(RedundantWorkspaceControl, SingularJacobianThrowsNamingTimeAndConfiguration) {
  const MagmasModel model = MagmasModel::build(magmas::testing::factory_system(4, 1, 1));
  PaperMagmasController ctrl(model, ControlGains{}, PaperController::kProposed, [](double) { return PoseReference{}; });
  magmas::sim::SimState s = magmas::sim::SimState::zero(model);  // stretched along x: rank 2
  magmas::sim::Command u = magmas::sim::Command::zero(model);
  try {
    ctrl.compute(1.25, s, u);
    FAIL() << "a stretched arm accepted";
  } catch (const magmas::NumericalError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("t = 1.25"), std::string::npos) << w;
    EXPECT_NE(w.find("theta ="), std::string::npos) << w;
  }
}

TEST(RedundantWorkspaceControl, PostureIkReachesThePoseOnAnyArm) {
  for (int n : {3, 4, 5, 7}) {
    const MagmasModel model = MagmasModel::build(magmas::testing::factory_system(n, 1, 1));
    for (const Vector3d& xi : {Vector3d(0.7, 0.4, 0.0), Vector3d(0.5, 0.6, 0.3), Vector3d(0.9, -0.1, -0.2)}) {
      const VectorXd th = magmas::control::arm_inverse_kinematics(model, xi, 1);
      ASSERT_EQ(th.size(), n);
      MagmasData<double> d(model);
      VectorXd q = VectorXd::Zero(model.nq());
      q.head(n) = th;
      EXPECT_LT((magmas::end_effector_pose<double>(model, d, q) - xi).norm(), 1e-8) << "n " << n;
      // The equal-link posture is itself exact (the arc), so the IK returns it.
      if (n > 3) {
        EXPECT_LT((th - magmas::control::arm_posture(model, xi, 1)).norm(), 1e-6) << "n " << n;
      }
    }
  }
}

}  // namespace
