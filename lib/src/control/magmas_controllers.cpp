#include "magmas/control/magmas_controllers.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "magmas/control/controllability.hpp"
#include "magmas/core/error.hpp"
#include "magmas/model/dynamics.hpp"

namespace magmas::control {

const char* to_string(PaperController c) {
  switch (c) {
    case PaperController::kProposed: return "1) proposed: workspace control (12) + LQR (19)";
    case PaperController::kFeedforwardOnly: return "2) workspace control (12) + feedforward (15) only";
    case PaperController::kPdBaseline: return "3) PD control of [18] + feedforward (15)";
  }
  return "?";
}

const char* short_name(PaperController c) {
  switch (c) {
    case PaperController::kProposed: return "proposed";
    case PaperController::kFeedforwardOnly: return "feedforward";
    case PaperController::kPdBaseline: return "pd";
  }
  return "?";
}

void gravity_deflection_feedforward(const MagmasModel& model, const Eigen::Ref<const Eigen::VectorXd>& g_delta,
                                    const Eigen::Ref<const Eigen::MatrixXd>& B_delta,
                                    Eigen::Ref<Eigen::VectorXd> lambda_ff, Eigen::Ref<Eigen::VectorXd> delta_e) {
  const int m = model.m(), k = model.k();
  // c = Phi(L) K^-1 (row, dim m); K = diag(omega^2).
  double cg = 0.0, cBBc = 0.0;
  for (int i = 0; i < m; ++i) cg += model.phi_tip()(i) / model.stiffness_diag()(i) * g_delta(i);
  // cB (dim k) = sum_i c_i B(i, j)
  for (int j = 0; j < k; ++j) {
    double cb = 0.0;
    for (int i = 0; i < m; ++i) cb += model.phi_tip()(i) / model.stiffness_diag()(i) * B_delta(i, j);
    lambda_ff(j) = cb;  // temporarily cB
    cBBc += cb * cb;
  }
  // Scale of c B for a unit input at the tip: sum phi_i(L)^2 / omega_i^2.
  double scale = 0.0;
  for (int i = 0; i < m; ++i) scale += model.phi_tip()(i) * model.phi_tip()(i) / model.stiffness_diag()(i);
  if (!(std::sqrt(cBBc) > 1e-9 * scale)) {
    throw NumericalError(
        "gravity-deflection feedforward (15): Phi(L) K^-1 b vanishes (an aerial robot at a node, or its "
        "thrust along the load: cos(theta_ar^L) = 0); the tip deflection cannot be compensated");
  }
  // Least-norm lambda with c B lambda = c g: lambda = (cB)^T (cg) / |cB|^2.
  for (int j = 0; j < k; ++j) lambda_ff(j) = lambda_ff(j) * cg / cBBc;
  for (int i = 0; i < m; ++i) {
    double bl = 0.0;
    for (int j = 0; j < k; ++j) bl += B_delta(i, j) * lambda_ff(j);
    delta_e(i) = (bl - g_delta(i)) / model.stiffness_diag()(i);
  }
}

VibrationLqrProblem vibration_lqr_problem(const MagmasModel& model, const ControlGains& gains) {
  std::vector<ThrustAttachment> robots;
  for (int j = 0; j < model.k(); ++j) robots.push_back({model.robot_position()(j), 0.0});
  const DeflectionDynamics lin = linearised_deflection_dynamics(model.beam(), robots, model.damping_ratio());
  const int m = model.m();
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(2 * m, 2 * m);
  Q.topLeftCorner(m, m) = gains.lqr_q_velocity * Eigen::MatrixXd::Identity(m, m);
  Q.bottomRightCorner(m, m) = gains.lqr_q_deflection * 0.5 * (lin.Kbar + lin.Kbar.transpose());
  const Eigen::MatrixXd R = gains.lqr_r_thrust * Eigen::MatrixXd::Identity(model.k(), model.k());
  return {lin.F, lin.G, Q, R};
}

LqrResult vibration_lqr(const MagmasModel& model, const ControlGains& gains) {
  const VibrationLqrProblem p = vibration_lqr_problem(model, gains);
  return lqr(p.F, p.G, p.Q, p.R);
}

PaperMagmasController::PaperMagmasController(const MagmasModel& model, const ControlGains& gains,
                                             PaperController which, Reference reference)
    : model_(model), gains_(gains), which_(which), reference_(std::move(reference)), data_(model) {
  const int n = model.n(), m = model.m(), k = model.k();
  if (n < 3)
    throw InputError("paper controllers: the arm has " + std::to_string(n) +
                     " links; workspace control (12) needs n >= 3 joints: a planar end-effector pose (x, y, "
                     "theta) has three degrees of freedom");
  if (m < 1) throw InputError("paper controllers: load.modes is 0; the vibration controllers need m >= 1");
  if (k < 1) throw InputError("paper controllers: no aerial robot in the config (aerial_robots is empty)");
  if (!(gains.Ke.minCoeff() > 0.0 && gains.De.minCoeff() > 0.0))
    throw InputError("paper controllers: control.Ke and control.De must be positive");
  if (!(gains.null_space_damping >= 0.0 && std::isfinite(gains.null_space_damping)))
    throw InputError("paper controllers: control.null_space_damping must be finite and >= 0 (1/s)");
  if (which == PaperController::kProposed) {
    const LqrResult r = vibration_lqr(model, gains);
    if (!r.ok()) throw NumericalError("paper controllers: LQR of (16) failed: " + r.message);
    K_lqr_ = r.K;
  } else {
    K_lqr_ = Eigen::MatrixXd::Zero(k, 2 * m);
  }
  lambda_min_ = model.thrust_min();
  lambda_max_ = model.thrust_max();
  Mbar_.resize(n, n);
  h_t_.resize(n);
  h_d_.resize(m);
  b_t_.resize(n);
  b_d_.resize(m);
  r_d_.resize(m);
  lambda_.resize(k);
  lambda_applied_.resize(k);
  x_tilde_.resize(2 * m);
  tau_.resize(n);
  J_.resize(3, n);
  acc_.resize(n);
  null_rate_.resize(n);
  J3_.setZero();
  J_inv_.setZero();
  JJt_llt_.compute(Eigen::Matrix3d::Identity());
  diag_.lambda_ff.resize(k);
  diag_.delta_e.resize(m);
}

void PaperMagmasController::set_vibration_law(VibrationLaw law) {
  if (which_ != PaperController::kProposed && law)
    throw InputError(std::string("paper controllers: a vibration law replaces (19) of controller 1; controller ") +
                     to_string(which_) + " has no vibration feedback");
  vibration_law_ = std::move(law);
}

void PaperMagmasController::compute(double t, const sim::SimState& s, sim::Command& u) {
  // The paper's arm (n = 3) on a path whose loops the compiler unrolls; any other n on the generic one.
  if (model_.n() == 3) compute_n<3>(t, s, u);
  else compute_n<-1>(t, s, u);
}

template <int kN>
void PaperMagmasController::compute_n(double t, const sim::SimState& s, sim::Command& u) {
  const int n = kN > 0 ? kN : model_.n(), m = model_.m(), k = model_.k();
  computed_ = false;
  const PoseReference ref = reference_(t);

  // Dynamics terms at the measured state (the paper assumes delta measured, Sec. V): the arm
  // block of M (upper triangle), C qdot, g, B. The rest of M is structured
  // (kin::structured_solve_from_kinematics): M_td = W E^T (rank 2), M_dd = P constant.
  forward_kinematics<double, kN>(model_, data_, s.q, s.qdot);
  kin::arm_mass_block_from_kinematics<double, kN>(model_, data_);
  kin::coriolis_vector_from_kinematics<double, kN>(model_, data_);  // C qdot only (the matrix is not used)
  kin::gravity_from_kinematics<double, kN>(model_, data_);
  kin::input_matrix_from_kinematics<double, kN>(model_, data_, s.theta_ar);
  const auto& M = data_.mass_matrix;
  const auto& B = data_.input_matrix;
  const Eigen::Vector3d xi(data_.joint_position(0, n), data_.joint_position(1, n), data_.theta_bar(n - 1));
  for (int j = 0; j < n; ++j) {
    J_(0, j) = -(data_.joint_position(1, n) - data_.joint_position(1, j));
    J_(1, j) = data_.joint_position(0, n) - data_.joint_position(0, j);
    J_(2, j) = 1.0;
  }
  double ax = 0.0, ay = 0.0;  // Jdot_xi theta_dot
  for (int j = 0; j < n; ++j) {
    ax -= s.qdot(j) * (data_.joint_velocity(1, n) - data_.joint_velocity(1, j));
    ay += s.qdot(j) * (data_.joint_velocity(0, n) - data_.joint_velocity(0, j));
  }
  const Eigen::Vector3d Jdot_qdot(ax, ay, 0.0);
  // Conditioning: sigma_min(J) from the eigenvalues of the 3 x 3 J J^T (no allocation).
  Eigen::Matrix3d JJt;
  if constexpr (kN == 3) {
    J3_ = J_;
    JJt = J3_.lazyProduct(J3_.transpose());
  } else {
    JJt = J_.lazyProduct(J_.transpose());
  }
  // Cheap certificate first: lambda_min >= 4 det / tr^2 (lambda_2 lambda_3 <= tr^2 / 4), so the
  // eigenvalues are only computed near a singularity (same decision, same message).
  const double tr = JJt.trace(), det = JJt.determinant();
  const double kBoundMargin = 4.0;  // the bound must clear sigma_min^2 with margin for det's rounding
  double sigma_min = std::numeric_limits<double>::infinity();
  if (!(4.0 * det > kBoundMargin * kSingularJacobian * kSingularJacobian * tr * tr)) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> JJt_eig(JJt, Eigen::EigenvaluesOnly);
    sigma_min = std::sqrt(std::max(0.0, JJt_eig.eigenvalues()(0)));
  }
  if (!(sigma_min > kSingularJacobian)) {
    std::ostringstream os;
    os << "workspace control (12): J_xi is singular at t = " << t << " s (smallest singular value " << sigma_min
       << " <= " << kSingularJacobian << ", theta = " << s.q.head(n).transpose()
       << " rad): the arm is at a kinematic singularity";
    throw NumericalError(os.str());
  }
  constexpr bool kFixed3 = kN == 3;
  const bool redundant = n > 3;
  Eigen::Vector3d xi_dot;
  if (kFixed3 || !redundant) {
    if constexpr (!kFixed3) J3_ = J_;
    J_inv_ = J3_.inverse();  // 3 x 3 cofactors (J is well conditioned: checked above)
    xi_dot = J3_ * s.qdot.template head<3>();
  } else {
    JJt_llt_.compute(JJt);
    xi_dot.noalias() = J_ * s.qdot.head(n);
  }
  const Eigen::Vector3d e = xi - ref.pose, e_dot = xi_dot - ref.velocity;

  // --- Aerial robots: feedforward (15), LQR (19), attitude rate.
  gravity_deflection_feedforward(model_, data_.gravity.tail(m), B.bottomRightCorner(m, k), diag_.lambda_ff,
                                 diag_.delta_e);
  for (int i = 0; i < m; ++i) {
    x_tilde_(i) = s.qdot(n + i);
    x_tilde_(m + i) = s.q(n + i) - diag_.delta_e(i);
  }
  if (vibration_law_) {
    vibration_law_(t, x_tilde_, diag_.lambda_ff, lambda_min_, lambda_max_, lambda_);
    if (lambda_.size() != k || !lambda_.allFinite()) {
      std::ostringstream os;
      os << "vibration law at t = " << t << " s returned " << lambda_.size() << " thrusts (expected " << k
         << ", all finite)";
      throw NumericalError(os.str());
    }
  } else {
    // lambda = lambda_ff - K_lqr x (plain loops: k x 2m is too small for Eigen's GEMV call).
    for (int j = 0; j < k; ++j) {
      double kx = 0.0;
      for (int c = 0; c < 2 * m; ++c) kx += K_lqr_(j, c) * x_tilde_(c);
      lambda_(j) = -kx + diag_.lambda_ff(j);
    }
  }
  for (int j = 0; j < k; ++j) {
    lambda_applied_(j) = std::clamp(lambda_(j), lambda_min_(j), lambda_max_(j));
    u.thrust(j) = lambda_(j);
    u.attitude_rate(j) =
        ref.velocity.z() + gains_.attitude_gain * (ref.pose.z() + model_.clamp_angle() - s.theta_ar(j));
  }

  // --- Manipulator: reduced dynamics of the arm with the load's modal rows eliminated.
  // b = B_thrust lambda_applied (the thrust columns of B; plain loops for the tiny k).
  for (int r = 0; r < n + m; ++r) {
    double v = 0.0;
    for (int j = 0; j < k; ++j) v += B(r, n + j) * lambda_applied_(j);
    if (r < n) b_t_(r) = v;
    else b_d_(r - n) = v;
  }
  // M_bar = M_tt - M_td P^-1 M_dt = A - W G W^T: the Schur complement of
  // kin::structured_solve_from_kinematics (G = E^T P^-1 E, 2 x 2, a model constant).
  const ModalBlock& block = model_.modal_block();
  for (int j = 0; j < n; ++j) {
    const double dxj = data_.d_load(0, j);
    const double cj = block.gaa * dxj + block.gab, ej = block.gab * dxj + block.gbb;  // row j of W G
    for (int kk = j; kk < n; ++kk) {
      Mbar_(j, kk) = M(j, kk) - (cj * data_.d_load(0, kk) + ej);
      Mbar_(kk, j) = Mbar_(j, kk);
    }
  }
  const Eigen::Vector3d pd_force = -(gains_.De.cwiseProduct(e_dot) + gains_.Ke.cwiseProduct(e));

  // Task acceleration xi_d'' - Jdot th' of (12); the PD of [18] drops Jdot th', the
  // Coriolis and the elastic coupling (h_t and r_d = M_dd^-1 (h_d - b_d) below).
  Eigen::Vector3d task_acc = ref.acceleration;
  if (which_ == PaperController::kPdBaseline) {
    for (int j = 0; j < n; ++j) h_t_(j) = data_.gravity(j) - b_t_(j);
    for (int i = 0; i < m; ++i) r_d_(i) = data_.gravity(n + i) - b_d_(i);
  } else {
    task_acc -= Jdot_qdot;
    for (int j = 0; j < n; ++j) h_t_(j) = data_.coriolis(j) + data_.gravity(j) - b_t_(j);
    for (int i = 0; i < m; ++i)
      r_d_(i) = data_.coriolis(n + i) + data_.gravity(n + i) + model_.stiffness_diag()(i) * s.q(n + i) +
                model_.damping_diag()(i) * s.qdot(n + i) - b_d_(i);
  }
  // z = M_dd^-1 r_d (M_dd = P: the model's modal block, diagonal in practice), then
  // M_td z = W E^T z: row j is dx_j a^T z + b^T z.
  auto& z = h_d_;
  if (block.diagonal) {
    for (int i = 0; i < m; ++i) z(i) = block.diag_inv(i) * r_d_(i);
  } else {
    for (int i = 0; i < m; ++i) {
      double v = 0.0;
      for (int l = 0; l < m; ++l) v += block.inverse(i, l) * r_d_(l);
      z(i) = v;
    }
  }
  double az = 0.0, bz = 0.0;
  for (int i = 0; i < m; ++i) {
    az += data_.a(i) * z(i);
    bz += data_.b(i) * z(i);
  }
  if (kFixed3 || !redundant) {
    // n = 3: M_bar J^-1 (task_acc) - J^T (D e' + K e) (the fixed-size path of the paper's arm).
    const Eigen::Vector3d acc = J_inv_ * task_acc;
    const Eigen::Vector3d Jt_pd = J3_.transpose() * pd_force;
    for (int j = 0; j < 3; ++j)
      tau_(j) = Mbar_(j, 0) * acc(0) + Mbar_(j, 1) * acc(1) + Mbar_(j, 2) * acc(2) + Jt_pd(j);
  } else {
    // M_bar J^+ (task_acc) - J^T (D e' + K e) - M_bar N d_N th', J^+ = J^T (J J^T)^-1.
    acc_.noalias() = J_.transpose() * JJt_llt_.solve(task_acc);
    // N th' = th' - J^+ (J th') = th' - J^T (J J^T)^-1 xi'.
    null_rate_.noalias() = J_.transpose() * JJt_llt_.solve(xi_dot);
    null_rate_ = s.qdot.head(n) - null_rate_;
    acc_ -= gains_.null_space_damping * null_rate_;
    tau_.noalias() = Mbar_ * acc_;
    tau_.noalias() += J_.transpose() * pd_force;
  }
  for (int j = 0; j < n; ++j) {
    tau_(j) += h_t_(j);
    tau_(j) -= data_.d_load(0, j) * az + bz;
  }
  u.tau = tau_;
  computed_ = true;
  diag_.xi = xi;
  diag_.xi_d = ref.pose;
  diag_.error = e;
}

template void PaperMagmasController::compute_n<3>(double, const sim::SimState&, sim::Command&);
template void PaperMagmasController::compute_n<-1>(double, const sim::SimState&, sim::Command&);

}  // namespace magmas::control
