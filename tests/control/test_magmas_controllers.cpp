// The paper's controllers (magmas/control/magmas_controllers.hpp) against
// independent values: the closed-loop identity that (12) imposes, recomputed
// here from the model's M, J and forward dynamics; the LQR closed loop of (16)
// recomputed from (F, G); the static equilibrium that the feedforward (15)
// implies, checked by simulating to rest; and the error decay of (12) on a
// stiff (nearly rigid) load against the linear ODE M_xi e'' + D_e e' + K_e e = 0.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <random>
#include <unsupported/Eigen/MatrixFunctions>

#include "magmas/control/controllability.hpp"
#include "magmas/control/magmas_controllers.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/sim/simulator.hpp"
#include "workspace_error_dynamics.hpp"

namespace {

using magmas::MagmasData;
using magmas::MagmasModel;
using magmas::control::ControlGains;
using magmas::control::PaperController;
using magmas::control::PaperMagmasController;
using magmas::control::PoseReference;

/// The arm on `pose` (3-link IK), load at delta, robot aligned with the load.
magmas::sim::SimState state_at(const MagmasModel& model, const Eigen::Vector3d& pose, const Eigen::VectorXd& delta) {
  magmas::sim::SimState s = magmas::sim::SimState::zero(model);
  s.q.head(3) = magmas::control::inverse_kinematics_3link(model, pose, 1);
  s.q.tail(model.m()) = delta;
  s.theta_ar.setConstant(pose.z() + model.clamp_angle());
  return s;
}

/// M_bar = M_tt - M_td M_dd^-1 M_dt at q (n x n).
Eigen::MatrixXd reduced_arm_inertia(const MagmasModel& model, const Eigen::VectorXd& q) {
  MagmasData<double> d(model);
  magmas::compute_mass_matrix<double>(model, d, q);
  const int n = model.n(), m = model.m();
  const Eigen::MatrixXd M = d.mass_matrix;
  return M.topLeftCorner(n, n) - M.topRightCorner(n, m) * M.bottomRightCorner(m, m).llt().solve(M.bottomLeftCorner(m, n));
}

TEST(WorkspaceControl, ImposesTheClosedLoopOf12AtRandomStates) {
  const MagmasModel model = MagmasModel::build(magmas::paper_system());
  const ControlGains gains;
  const magmas::control::EightShapedTrajectory eight(gains.nominal_pose);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (PaperController which : {PaperController::kProposed, PaperController::kFeedforwardOnly}) {
    PaperMagmasController ctrl(model, gains, which, [&](double t) { return eight(t); });
    for (int trial = 0; trial < 20; ++trial) {
      const double t = 10.0 * (U(rng) + 1.0);
      const PoseReference ref = eight(t);
      const Eigen::Vector3d pose = ref.pose + Eigen::Vector3d(0.02 * U(rng), 0.02 * U(rng), 0.05 * U(rng));
      Eigen::VectorXd delta(model.m());
      for (int i = 0; i < model.m(); ++i) delta(i) = 0.02 * U(rng) / (i + 1);
      magmas::sim::SimState s = state_at(model, pose, delta);
      s.t = t;
      for (int i = 0; i < model.nq(); ++i) s.qdot(i) = 0.3 * U(rng);
      magmas::sim::Command u = magmas::sim::Command::zero(model);
      ctrl.compute(t, s, u);
      // Apply exactly what the plant gets: the thrust clamped to the config's
      // limits (the torque (12) compensates the applied, not the requested, thrust).
      Eigen::VectorXd uu(model.nu());
      uu << u.tau, std::clamp(u.thrust(0), model.thrust_min()(0), model.thrust_max()(0));
      MagmasData<double> d(model);
      magmas::forward_dynamics<double>(model, d, s.q, s.qdot, uu, s.theta_ar);
      const Eigen::VectorXd qdd = d.qddot;
      Eigen::MatrixXd J(3, model.nq());
      magmas::end_effector_jacobian<double>(model, d, s.q, J);
      const Eigen::Matrix3d Jt = J.leftCols(3);
      const Eigen::Vector3d Jdqd = magmas::end_effector_jacobian_dot_times_qdot<double>(model, d, s.q, s.qdot);
      const Eigen::Vector3d xi = magmas::end_effector_pose<double>(model, d, s.q);
      const Eigen::Vector3d e = xi - ref.pose;
      const Eigen::Vector3d ed = Jt * s.qdot.head(3) - ref.velocity;
      const Eigen::Vector3d edd = Jt * qdd.head(3) + Jdqd - ref.acceleration;
      const Eigen::Matrix3d Jinv = Jt.inverse();
      const Eigen::Matrix3d Mxi = Jinv.transpose() * reduced_arm_inertia(model, s.q) * Jinv;
      const Eigen::Vector3d residual = Mxi * edd + gains.De.asDiagonal() * ed + gains.Ke.asDiagonal() * e;
      const double scale = (gains.Ke.asDiagonal() * e).norm() + (gains.De.asDiagonal() * ed).norm() + 1.0;
      EXPECT_LT(residual.norm(), 1e-9 * scale) << "controller " << magmas::control::short_name(which) << " t " << t;
      // The error is not trivially zero: the identity is tested, not e = 0.
      EXPECT_GT(e.norm() + ed.norm(), 1e-3);
    }
  }
}

TEST(VibrationLqr, ClosedLoopOf16IsStableAndSatisfiesTheRiccatiEquation) {
  const MagmasModel model = MagmasModel::build(magmas::paper_system());
  const ControlGains gains;
  const magmas::control::LqrResult lqr = magmas::control::vibration_lqr(model, gains);
  ASSERT_TRUE(lqr.ok()) << lqr.message;
  const int m = model.m();
  ASSERT_EQ(lqr.K.rows(), model.k());
  ASSERT_EQ(lqr.K.cols(), 2 * m);
  // Recompute (F, G) of (16) at theta_ar^L = 0 here and the closed loop's eigenvalues.
  std::vector<magmas::control::ThrustAttachment> at{{model.robot_position()(0), 0.0}};
  const auto dyn = magmas::control::linearised_deflection_dynamics(model.beam(), at);
  // Same state order in (16) and (19): x = [delta'; delta - delta_e].
  const Eigen::MatrixXd Acl = dyn.F - dyn.G * lqr.K;
  const Eigen::VectorXcd ev = Acl.eigenvalues();
  for (Eigen::Index i = 0; i < ev.size(); ++i) EXPECT_LT(ev(i).real(), -1e-3) << ev.transpose();
  // CARE residual with Q, R rebuilt from the documented weights.
  EXPECT_LT(lqr.residual, 1e-8);
  // Open loop is undamped (marginal): the LQR adds the damping.
  const Eigen::VectorXcd ev_open = dyn.F.eigenvalues();
  for (Eigen::Index i = 0; i < ev_open.size(); ++i) EXPECT_NEAR(ev_open(i).real(), 0.0, 1e-9);
}

TEST(Feedforward15, StaticEquilibriumHasZeroTipDeflection) {
  const MagmasModel model = MagmasModel::build(magmas::paper_system());
  const ControlGains gains;
  const int m = model.m(), k = model.k();
  for (double angle : {-0.3, 0.0, 0.25}) {
    Eigen::Vector3d pose = gains.nominal_pose;
    pose.z() = angle;
    const magmas::sim::SimState s = state_at(model, pose, Eigen::VectorXd::Zero(m));
    MagmasData<double> d(model);
    magmas::compute_gravity<double>(model, d, s.q);
    magmas::compute_input_matrix<double>(model, d, s.q, s.theta_ar);
    Eigen::VectorXd lambda(k), delta_e(m);
    magmas::control::gravity_deflection_feedforward(model, d.gravity.tail(m), d.input_matrix.bottomRightCorner(m, k),
                                                    lambda, delta_e);
    // Phi(L) delta_e = 0 and K delta_e = B_d lambda - g_d (the modal rows of (10) at rest).
    EXPECT_NEAR(model.phi_tip().dot(delta_e), 0.0, 1e-12);
    const Eigen::VectorXd static_residual = model.stiffness_diag().asDiagonal() * delta_e -
                                            (d.input_matrix.bottomRightCorner(m, k) * lambda - d.gravity.tail(m));
    EXPECT_LT(static_residual.norm(), 1e-9 * d.gravity.tail(m).norm());
    // Without thrust the same load sags by centimetres: the check is not vacuous.
    const Eigen::VectorXd sag = -(d.gravity.tail(m).array() / model.stiffness_diag().array()).matrix();
    EXPECT_GT(std::abs(model.phi_tip().dot(sag)), 0.05);
    // Plausible thrust: at most the weight of robot + load (it carries part of it).
    EXPECT_GT(lambda(0), 0.0);
    EXPECT_LT(lambda(0), (model.robot_mass().sum() + model.load_rhoA() * model.load_length()) * 9.81);
  }
}

TEST(Feedforward15, ProposedControllerSettlesAtZeroTipDeflection) {
  // Independent of the algebra above: the closed loop of the full nonlinear
  // model, held at a constant pose, comes to rest with w(L) = 0.
  const MagmasModel model = MagmasModel::build(magmas::paper_system());
  const ControlGains gains;
  PoseReference hold;
  hold.pose = gains.nominal_pose;
  PaperMagmasController ctrl(model, gains, PaperController::kProposed, [&](double) { return hold; });
  const magmas::sim::SimState s0 = state_at(model, gains.nominal_pose, Eigen::VectorXd::Zero(model.m()));
  magmas::sim::SimulationOptions so;
  so.duration = 15.0;
  so.dt = 1e-3;
  so.control_rate = 1000.0;
  magmas::sim::Simulator sim(model, so);
  const auto r = sim.run(s0, ctrl);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_LT(std::abs(magmas::tip_deflection(model, r.final_state.q)), 1e-5);
  EXPECT_LT(r.final_state.qdot.norm(), 1e-4);
  EXPECT_LT((r.final_state.q.tail(model.m()) - ctrl.diagnostics().delta_e).norm(), 1e-5);
}

TEST(WorkspaceControl, ErrorOnAStiffLoadDecaysAsDeKePrescribe) {
  magmas::SystemConfig cfg = magmas::paper_system();
  cfg.load.EI *= 100.0;  // nearly rigid: mode 2 at ~90 Hz
  const MagmasModel model = MagmasModel::build(cfg);
  const ControlGains gains;
  PoseReference hold;
  hold.pose = gains.nominal_pose;
  PaperMagmasController ctrl(model, gains, PaperController::kProposed, [&](double) { return hold; });
  const Eigen::Vector3d e0(0.004, -0.003, 0.01);
  magmas::sim::SimState s0 = state_at(model, gains.nominal_pose + e0, Eigen::VectorXd::Zero(model.m()));
  // Start the load at its feedforward equilibrium so that only the arm error moves.
  {
    MagmasData<double> d(model);
    magmas::compute_gravity<double>(model, d, s0.q);
    magmas::compute_input_matrix<double>(model, d, s0.q, s0.theta_ar);
    Eigen::VectorXd lambda(model.k()), delta_e(model.m());
    magmas::control::gravity_deflection_feedforward(model, d.gravity.tail(model.m()),
                                                    d.input_matrix.bottomRightCorner(model.m(), model.k()), lambda,
                                                    delta_e);
    s0.q.tail(model.m()) = delta_e;
  }
  // Linear prediction with M_xi frozen at the reference pose: x = [e; e'], x' = A x.
  const magmas::sim::SimState sref = state_at(model, gains.nominal_pose, Eigen::VectorXd::Zero(model.m()));
  MagmasData<double> d(model);
  Eigen::MatrixXd J(3, model.nq());
  magmas::end_effector_jacobian<double>(model, d, sref.q, J);
  const Eigen::Matrix3d Jinv = J.leftCols(3).inverse();
  const Eigen::Matrix3d Mxi = Jinv.transpose() * reduced_arm_inertia(model, sref.q) * Jinv;
  const Eigen::MatrixXd A = magmas::testing::workspace_error_dynamics(Mxi, gains);
  Eigen::VectorXd x0(6);
  x0 << e0, Eigen::Vector3d::Zero();

  for (double T : {0.2, 0.5, 1.0, 2.0}) {
    const auto run = magmas::testing::simulated_pose_error(model, s0, ctrl, T, hold.pose);
    ASSERT_TRUE(run.ok) << run.message;
    const Eigen::Vector3d e = run.error;
    const Eigen::VectorXd x_lin = (A * T).exp() * x0;
    EXPECT_LT((e - x_lin.head(3)).norm(), 0.03 * e0.norm()) << "T = " << T << " e = " << e.transpose()
                                                            << " linear " << x_lin.head(3).transpose();
  }
}

TEST(PaperController, RejectsSystemsItCannotControl) {
  const ControlGains gains;
  auto ref = [](double) { return PoseReference{}; };
  magmas::SystemConfig two_links = magmas::paper_system();
  two_links.links.pop_back();
  const MagmasModel m2 = MagmasModel::build(two_links);
  EXPECT_THROW(PaperMagmasController(m2, gains, PaperController::kProposed, ref), magmas::InputError);
  magmas::SystemConfig no_robot = magmas::paper_system();
  no_robot.aerial_robots.clear();
  const MagmasModel m0 = MagmasModel::build(no_robot);
  EXPECT_THROW(PaperMagmasController(m0, gains, PaperController::kProposed, ref), magmas::InputError);
}

}  // namespace

namespace {

/// The controller without its state_terms (sim::Controller's default): the simulator then
/// computes RK4's first stage itself, the path before the terms were shared.
class WithoutStateTerms final : public magmas::sim::Controller {
 public:
  explicit WithoutStateTerms(magmas::sim::Controller& c) : c_(c) {}
  void compute(double t, const magmas::sim::SimState& s, magmas::sim::Command& u) override { c_.compute(t, s, u); }

 private:
  magmas::sim::Controller& c_;
};

TEST(PaperController, SharedStateTermsGiveTheSameTrajectoryBitForBit) {
  // The simulator's first RK4 stage reuses the controller's kinematics, M, C qdot, g, B at the
  // tick's state (Controller::state_terms): the same functions at the same state, so the same
  // trajectory to the last bit, with and without a tip pulse; a different model object gets none.
  const MagmasModel model = MagmasModel::build(magmas::paper_system());
  const ControlGains gains;
  const magmas::control::EightShapedTrajectory eight(gains.nominal_pose);
  for (const PaperController which : {PaperController::kProposed, PaperController::kPdBaseline}) {
    PaperMagmasController shared(model, gains, which, [&](double t) { return eight(t); });
    PaperMagmasController own(model, gains, which, [&](double t) { return eight(t); });
    EXPECT_EQ(shared.state_terms(model), nullptr);  // before the first compute()
    const MagmasModel other = MagmasModel::build(magmas::paper_system());
    WithoutStateTerms plain(own);
    magmas::sim::SimState s0 = state_at(model, eight(0.0).pose, Eigen::VectorXd::Zero(model.m()));
    s0.qdot.setConstant(0.02);
    magmas::sim::SimulationOptions so;
    so.duration = 2.0;
    so.pulses.push_back({model.load_length(), Eigen::Vector2d(5.0, 15.0), 0.5, 0.05});
    const auto a = magmas::sim::Simulator(model, so).run(s0, shared);
    const auto b = magmas::sim::Simulator(model, so).run(s0, plain);
    ASSERT_TRUE(a.ok() && b.ok()) << a.message << b.message;
    EXPECT_EQ(a.evaluations, b.evaluations);
    EXPECT_TRUE(a.final_state.q == b.final_state.q) << (a.final_state.q - b.final_state.q).transpose();
    EXPECT_TRUE(a.final_state.qdot == b.final_state.qdot);
    EXPECT_TRUE(a.final_state.theta_ar == b.final_state.theta_ar);
    EXPECT_EQ(a.work_in, b.work_in);
    EXPECT_NE(shared.state_terms(model), nullptr);
    EXPECT_EQ(shared.state_terms(other), nullptr);
  }
}

}  // namespace
