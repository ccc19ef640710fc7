#include "magmas/qp/linear_mpc.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "magmas/control/riccati.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "qp_checks.hpp"

namespace magmas::ocp {

using detail::require;
using detail::dims;

ValidationError LinearMpcSettings::validate() const {
  if (horizon < 1) return "LinearMpc: horizon must be >= 1, found " + std::to_string(horizon);
  if (max_iterations < 1) return std::string("LinearMpc: max_iterations must be >= 1");
  if (std::isnan(rate_limit) || rate_limit < 0.0)
    return "LinearMpc: rate_limit = " + format_number(rate_limit) + ", expected >= 0 (units of u per s; +inf = off)";
  const bool rate = std::isfinite(rate_limit);
  if (rate && !(std::isfinite(dt) && dt > 0.0))
    return "LinearMpc: dt = " + format_number(dt) + " s, expected the MPC period > 0 with a rate_limit";
  if (std::isnan(output_max) || output_max < 0.0)
    return "LinearMpc: output_max = " + format_number(output_max) + ", expected >= 0 (+inf = off)";
  const bool soft = std::isfinite(output_max);
  if (soft) {
    if (!(std::isfinite(soft_linear_weight) && soft_linear_weight >= 0.0))
      return "LinearMpc: soft_linear_weight = " + format_number(soft_linear_weight) + ", expected >= 0";
    if (!(std::isfinite(soft_quadratic_weight) && soft_quadratic_weight > 0.0))
      return "LinearMpc: soft_quadratic_weight = " + format_number(soft_quadratic_weight) +
             ", expected > 0 (keeps the QP strictly convex)";
  }
  return std::nullopt;
}

LinearMpc::LinearMpc(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R, const LinearMpcSettings& settings, const Eigen::MatrixXd& output)
    : A_(A), B_(B), Q_(Q), R_(R), settings_(settings) {
  const Eigen::Index nx = A.rows(), nu = B.cols();
  require(A.cols() == nx && B.rows() == nx && Q.rows() == nx && Q.cols() == nx && R.rows() == nu && R.cols() == nu,
          "LinearMpc: sizes A " + dims(A) + ", B " + dims(B) + ", Q " + dims(Q) + ", R " + dims(R) + " do not agree");
  require(settings.horizon >= 1, "LinearMpc: horizon must be >= 1, found " + std::to_string(settings.horizon));
  require(settings.max_iterations >= 1, "LinearMpc: max_iterations must be >= 1");
  const control::LqrResult dare = control::dlqr(A, B, Q, R);
  require(dare.ok(), "LinearMpc: the discrete Riccati equation has no stabilising solution: " + dare.message);
  P_ = dare.P;
  K_ = dare.K;

  const int N = settings.horizon;
  Phi_.resize(N * nx, nx);
  Gamma_ = Eigen::MatrixXd::Zero(N * nx, N * nu);
  Eigen::MatrixXd Ai = A;  // A^(i+1)
  for (int i = 0; i < N; ++i) {
    Phi_.middleRows(i * nx, nx) = Ai;
    Ai = A * Ai;
  }
  // x_{i+1} = A x_i + B u_i: block (i, j) of Gamma = A^(i-j) B for j <= i.
  Eigen::MatrixXd AjB = B;
  for (int d = 0; d < N; ++d) {
    for (int j = 0; j + d < N; ++j) Gamma_.block((j + d) * nx, j * nu, nx, nu) = AjB;
    AjB = A * AjB;
  }
  Qbar_ = Eigen::MatrixXd::Zero(N * nx, N * nx);
  for (int i = 0; i < N - 1; ++i) Qbar_.block(i * nx, i * nx, nx, nx) = Q;
  Qbar_.block((N - 1) * nx, (N - 1) * nx, nx, nx) = P_;
  const Eigen::MatrixXd GQ = Gamma_.transpose() * Qbar_;
  H_ = 2.0 * GQ * Gamma_;
  for (int i = 0; i < N; ++i) H_.block(i * nu, i * nu, nu, nu) += 2.0 * R;
  H_ = 0.5 * (H_ + H_.transpose());
  F_ = 2.0 * GQ * Phi_;
  U_ = Eigen::VectorXd::Zero(N * nu);
  lo_.resize(N * nu);
  hi_.resize(N * nu);
  g_.resize(N * nu);
  z0_.resize(N * nu);
  Phix_.resize(N * nx);
  HU_.resize(N * nu);
  ws_.resize(N * nu);
  qp_.z.resize(N * nu);
  u_prev_ = Eigen::VectorXd::Zero(nu);
  build_general(output);
}

void LinearMpc::build_general(const Eigen::MatrixXd& output) {
  const LinearMpcSettings& st = settings_;
  const int N = st.horizon, nxv = nx(), nuv = nu();
  require_valid(st.validate());
  const bool rate = std::isfinite(st.rate_limit);
  const bool soft = std::isfinite(st.output_max);
  if (soft) {
    if (output.rows() != 1 || output.cols() != nxv || !output.allFinite())
      throw InputError("LinearMpc: the output row c of the soft bound is " + dims(output) + ", expected 1x" +
                       std::to_string(nxv) + " and finite (output_max = " + format_number(st.output_max) + ")");
  }
  general_ = rate || soft;
  if (!general_) return;
  ns_ = soft ? N : 0;
  nrate_ = rate ? (N - 1) * nuv : 0;
  const int nU = N * nuv, nz = ns_ + nU, mrow = nrate_ + 2 * ns_;
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(nz, nz);
  H.topLeftCorner(ns_, ns_).diagonal().setConstant(2.0 * st.soft_quadratic_weight);
  H.bottomRightCorner(nU, nU) = H_;
  Hg_ = DenseQpHessian(H);
  Ag_ = Eigen::MatrixXd::Zero(mrow, nz);
  bl_.resize(mrow);
  bu_.resize(mrow);
  // Rate rows: -rate dt <= u_i - u_{i-1} <= rate dt, i = 1..N-1 (i = 0 is in the box of u_0);
  // only with a rate limit: without one there are no such rows (nrate_ = 0) and
  // the first rows are the soft rows.
  for (int i = 1; rate && i < N; ++i)
    for (int a = 0; a < nuv; ++a) {
      const int r = (i - 1) * nuv + a;
      Ag_(r, ns_ + i * nuv + a) = 1.0;
      Ag_(r, ns_ + (i - 1) * nuv + a) = -1.0;
      bl_(r) = -st.rate_limit * st.dt;
      bu_(r) = st.rate_limit * st.dt;
    }
  // Soft rows for x_i, i = 1..N: c Gamma_i U - s_i <= w_max - c A^i x0 and
  // c Gamma_i U + s_i >= -w_max - c A^i x0 (the x0 parts set per step).
  cPhi_.resize(ns_, nxv);
  for (int i = 1; i <= ns_; ++i) {
    const int t = nrate_ + 2 * (i - 1);
    const Eigen::RowVectorXd W = output * Gamma_.middleRows((i - 1) * nxv, nxv);
    cPhi_.row(i - 1) = output * Phi_.middleRows((i - 1) * nxv, nxv);
    Ag_(t, i - 1) = -1.0;
    Ag_.row(t).tail(nU) = W;
    Ag_(t + 1, i - 1) = 1.0;
    Ag_.row(t + 1).tail(nU) = W;
    bl_(t) = -std::numeric_limits<double>::infinity();
    bu_(t + 1) = std::numeric_limits<double>::infinity();
  }
  gg_.resize(nz);
  lo_g_.resize(nz);
  hi_g_.resize(nz);
  S_ = Eigen::VectorXd::Zero(ns_);
  slack_was_active_ = Eigen::VectorXi::Zero(ns_);
  gws_.resize(nz, mrow);
  gqp_.z.resize(nz);
  gqp_.active.reserve(static_cast<std::size_t>(nz));
  warm_set_.reserve(static_cast<std::size_t>(nz + ns_));
}

void LinearMpc::reset_warm_start() {
  U_.setZero();
  S_.setZero();
  warm_ = false;
}

void LinearMpc::set_previous_move(const Eigen::VectorXd& u) {
  require(u.size() == nu() && u.allFinite(), "LinearMpc::set_previous_move: u has size " + std::to_string(u.size()) +
                                                 " (expected " + std::to_string(nu()) + ") or is not finite");
  u_prev_ = u;
}

void LinearMpc::solve_general(const Eigen::VectorXd& x0, const Eigen::VectorXd& u_lo, const Eigen::VectorXd& u_hi,
                              LinearMpcStep& s) {
  const int N = settings_.horizon, nuv = nu(), ns = ns_, nU = N * nuv, nz = ns + nU;
  constexpr double inf = std::numeric_limits<double>::infinity();
  gg_.head(ns).setConstant(settings_.soft_linear_weight);
  gg_.tail(nU) = g_;
  lo_g_.head(ns).setZero();
  hi_g_.head(ns).setConstant(inf);
  for (int i = 0; i < N; ++i) {
    lo_g_.segment(ns + i * nuv, nuv) = u_lo;
    hi_g_.segment(ns + i * nuv, nuv) = u_hi;
  }
  if (std::isfinite(settings_.rate_limit)) {  // the window of u_0 around the previous move, inside the box
    const double w = settings_.rate_limit * settings_.dt;
    for (int a = 0; a < nuv; ++a) {
      double lo = std::max(u_lo(a), u_prev_(a) - w), hi = std::min(u_hi(a), u_prev_(a) + w);
      if (lo > hi) {  // the window misses the box: the nearest box edge
        lo = hi = u_prev_(a) + w < u_lo(a) ? u_lo(a) : u_hi(a);
        s.rate_relaxed = true;
      }
      lo_g_(ns + a) = lo;
      hi_g_(ns + a) = hi;
    }
  }
  for (int i = 0; i < ns; ++i) {
    const double y = cPhi_.row(i).dot(x0);
    bu_(nrate_ + 2 * i) = settings_.output_max - y;
    bl_(nrate_ + 2 * i + 1) = -settings_.output_max - y;
  }
  // Warm start: the slack bounds s_i >= 0 first (free to add: the slacks come
  // first in z), then the previous active set shifted by one step, the last
  // step's constraints kept for the new last step too (as the box path repeats
  // the last move): the shifted plan with its last move repeated is then a
  // vertex of the guess, and in closed loop on the model it is the new optimum
  // or near it. Cold: every s_i >= 0 (dual feasible: multiplier rho1).
  warm_set_.clear();
  if (warm_) {
    slack_was_active_.setZero();
    for (const QpConstraint& c : gqp_.active)
      if (c.index < ns) slack_was_active_(c.index) = 1;
    for (int i = 0; i < ns; ++i)
      if (slack_was_active_(std::min(i + 1, ns - 1))) warm_set_.push_back({i, false});
    for (const QpConstraint& c : gqp_.active) {
      const int idx = c.index;
      if (idx < ns) continue;
      // Constraint of plan step `step` (0..N-1; soft rows: predicted state step + 1), its
      // index shifted one step earlier (`stride` = index distance between steps).
      int step = 0, stride = nuv;
      if (idx < nz) step = (idx - ns) / nuv;
      else if (idx < nz + nrate_) step = (idx - nz) / nuv + 1;
      else step = (idx - nz - nrate_) / 2, stride = 2;
      if (idx >= nz && idx < nz + nrate_ && step == 1) warm_set_.push_back({ns + (idx - nz), c.upper});  // -> u_0 window
      else if (step >= 1) warm_set_.push_back({idx - stride, c.upper});
      if (step == N - 1) warm_set_.push_back(c);
    }
  } else {
    for (int i = 0; i < ns; ++i) warm_set_.push_back({i, false});
  }
  // A cold start with binding soft rows exchanges slack bounds and rows many times
  // (measured: up to ~1900 changes at N = 50, n + m = 249; a warm one 0-40): the
  // general QP gets at least 10 (n + m).
  gopt_.max_iterations = std::max(settings_.max_iterations, 10 * (nz + static_cast<int>(Ag_.rows())));
  gopt_.warm_start = &warm_set_;
  solve_dense_qp(Hg_, gg_, lo_g_, hi_g_, Ag_, bl_, bu_, gopt_, gws_, gqp_);
  s.status = gqp_.status;
  s.message = gqp_.message;
  s.iterations = gqp_.iterations;
  s.active = static_cast<int>(gqp_.active.size());
  if (!gqp_.ok()) {
    warm_ = false;
    // A safe move: saturated LQR, inside the rate window.
    s.u0 = (-K_ * x0).cwiseMax(lo_g_.segment(ns, nuv)).cwiseMin(hi_g_.segment(ns, nuv));
    return;
  }
  U_ = gqp_.z.tail(nU);
  S_ = gqp_.z.head(ns);
  s.max_slack = ns > 0 ? S_.maxCoeff() : 0.0;
  warm_ = true;
  // Within the box and rate window exactly (the QP holds them to ~1e-10 relative).
  s.u0 = U_.head(nuv).cwiseMax(lo_g_.segment(ns, nuv)).cwiseMin(hi_g_.segment(ns, nuv));
  s.objective = gqp_.objective;
}

LinearMpcStep LinearMpc::step(const Eigen::VectorXd& x0, const Eigen::VectorXd& u_lo, const Eigen::VectorXd& u_hi) {
  const int N = settings_.horizon, nxv = nx(), nuv = nu();
  require(x0.size() == nxv && u_lo.size() == nuv && u_hi.size() == nuv,
          "LinearMpc::step: x0 has size " + std::to_string(x0.size()) + " (expected " + std::to_string(nxv) +
              "), bounds " + std::to_string(u_lo.size()) + "/" + std::to_string(u_hi.size()) + " (expected " +
              std::to_string(nuv) + ")");
  require(x0.allFinite(), "LinearMpc::step: x0 is not finite");
  for (int i = 0; i < N; ++i) {
    lo_.segment(i * nuv, nuv) = u_lo;
    hi_.segment(i * nuv, nuv) = u_hi;
  }
  g_.noalias() = F_ * x0;
  if (general_) {
    LinearMpcStep s;
    solve_general(x0, u_lo, u_hi, s);
    if (s.ok()) {
      Phix_.noalias() = Phi_ * x0;
      s.objective += x0.dot(Q_ * x0) + Phix_.dot(Qbar_ * Phix_);
    }
    u_prev_ = s.u0;
    return s;
  }
  // Warm start: the previous plan shifted by one step, last move repeated.
  if (warm_) {
    z0_.head((N - 1) * nuv) = U_.tail((N - 1) * nuv);
    z0_.tail(nuv) = U_.tail(nuv);
  } else {
    z0_.setZero();
  }
  solve_box_qp(H_, g_, lo_, hi_, z0_, settings_.max_iterations, ws_, qp_);
  LinearMpcStep s;
  s.status = qp_.status;
  s.message = qp_.message;
  s.iterations = qp_.iterations;
  s.active = qp_.active;
  if (!qp_.ok()) {
    warm_ = false;
    s.u0 = (-K_ * x0).cwiseMax(u_lo).cwiseMin(u_hi);  // a safe move: saturated LQR
    u_prev_ = s.u0;
    return s;
  }
  U_ = qp_.z;
  warm_ = true;
  s.u0 = U_.head(nuv);
  Phix_.noalias() = Phi_ * x0;
  HU_.noalias() = H_ * U_;
  s.objective = 0.5 * U_.dot(HU_) + g_.dot(U_) + x0.dot(Q_ * x0) + Phix_.dot(Qbar_ * Phix_);
  u_prev_ = s.u0;
  return s;
}

}  // namespace magmas::ocp
