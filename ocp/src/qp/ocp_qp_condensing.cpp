// The OCP QP by condensing with Riccati feedback onto the dense dual active-set QP
// (magmas/qp/ocp_qp_condensing.hpp).
#include "magmas/qp/ocp_qp_condensing.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

#include "magmas/core/format.hpp"
#include "qp_checks.hpp"

namespace magmas::ocp {

using detail::require;

namespace {
/// Row r of a, as a vector. A matrix of no columns (a stage without a state or without inputs)
/// has no storage, and a block of it at a row offset is pointer arithmetic on null: undefined
/// behaviour (clang's UBSan), although Eigen would read nothing.
Eigen::RowVectorXd row_of(const Eigen::MatrixXd& a, int r) {
  return a.cols() > 0 ? Eigen::RowVectorXd(a.row(r)) : Eigen::RowVectorXd(0);
}
}  // namespace

void CondensedOcpQp::prepare(const OcpQp& qp, const std::vector<QpConstraint>* guess) {
  if (auto e = qp.validate()) throw NumericalError("CondensedOcpQp: " + *e);
  qp_ = &qp;
  const int N = qp.horizon();
  const auto& st = qp.stages;
  const int nx0 = st[0].nx();
  const auto n1 = static_cast<std::size_t>(N) + 1;
  off_.resize(n1 + 1);
  off_[0] = 0;
  for (int i = 0; i <= N; ++i) off_[i + 1] = off_[i] + st[i].nu();
  const int nV = off_[N + 1];

  // Backward Riccati recursion of the unconstrained QP: K_i, Rt_i, P_i.
  P_.resize(n1);
  K_.resize(n1);
  Rt_.resize(n1);
  Acl_.resize(n1);
  P_[N] = st[N].Q;
  Eigen::MatrixXd G, BtP, AtP;  // G = S + B^T P A
  for (int i = N; i >= 0; --i) {
    const OcpQpStage& s = st[i];
    Rt_[i] = s.R;
    G = s.S;
    if (i < N) {
      BtP = s.B.transpose().lazyProduct(P_[i + 1]);
      Rt_[i] += BtP.lazyProduct(s.B);
      G += BtP.lazyProduct(s.A);
    }
    if (s.nu() > 0) {
      const Eigen::LLT<Eigen::MatrixXd> llt(Rt_[i]);
      require(llt.info() == Eigen::Success,
              "CondensedOcpQp: R + B^T P B of stage " + std::to_string(i) +
                  " is not positive definite (the QP is not strictly convex in u)");
      // (a solve with an empty right-hand side, nx_i = 0, binds a null reference in Eigen)
      if (s.nx() > 0) K_[i] = -llt.solve(G);
      else K_[i].setZero(s.nu(), 0);
    } else {
      K_[i].setZero(0, s.nx());
    }
    if (i > 0) {  // P_0 is not needed (x_0 is fixed)
      P_[i] = s.Q;
      if (i < N) {
        AtP = s.A.transpose().lazyProduct(P_[i + 1]);
        P_[i] += AtP.lazyProduct(s.A);
      }
      P_[i] += G.transpose().lazyProduct(K_[i]);
      P_[i] = 0.5 * (P_[i] + P_[i].transpose()).eval();
    }
    if (i < N) Acl_[i] = s.A + s.B.lazyProduct(K_[i]);
  }

  // Forward along the closed loop: Phi_i, Gamma_i, c_i.
  Gam_.resize(n1);
  Phi_.resize(n1);
  c_.resize(n1);
  Gam_[0].setZero(nx0, nV);
  Phi_[0].setIdentity(nx0, nx0);
  c_[0].setZero(nx0);
  for (int i = 0; i < N; ++i) {
    const OcpQpStage& s = st[i];
    const int nx1 = st[i + 1].nx(), used = off_[i];
    Eigen::MatrixXd& Gm = Gam_[i + 1];
    Gm.setZero(nx1, nV);
    if (used > 0) Gm.leftCols(used) = Acl_[i].lazyProduct(Gam_[i].leftCols(used));
    Gm.middleCols(off_[i], s.nu()) = s.B;
    Phi_[i + 1] = Acl_[i].lazyProduct(Phi_[i]);
    c_[i + 1] = s.b;
    c_[i + 1].noalias() += Acl_[i] * c_[i];
  }

  // The gradient in V: the adjoint of the free response along the closed loop,
  //   lambda_k = Qt_k xhat_k + qt_k + Acl_k^T lambda_{k+1},  g_i = rt_i + St_i xhat_i + B_i^T lambda_{i+1}
  // with Qt = Q + S^T K + K^T S + K^T R K, St = S + R K, qt = q + K^T r, rt = r; xhat = Phi x0 + c.
  g0_.resize(nV);
  Gx_.resize(nV, nx0);
  lamPhi_.resize(n1);
  lamc_.resize(n1);
  Eigen::MatrixXd St, Qt;
  Eigen::VectorXd qt;
  for (int i = N; i >= 0; --i) {
    const OcpQpStage& s = st[i];
    St = s.S + s.R.lazyProduct(K_[i]);
    Qt = s.Q + s.S.transpose().lazyProduct(K_[i]) + K_[i].transpose().lazyProduct(St);
    qt = s.q;
    qt.noalias() += K_[i].transpose() * s.r;
    const int o = off_[i], nu = s.nu();
    auto gi = g0_.segment(o, nu);
    // Without an initial state (nx0 = 0) Gx_ and Phi_ have no columns and no storage: a block
    // of them at a row offset would be pointer arithmetic on null (undefined; clang's UBSan).
    const bool has_x0 = nx0 > 0;
    gi = s.r;
    gi.noalias() += St * c_[i];
    if (has_x0) Gx_.middleRows(o, nu) = St.lazyProduct(Phi_[i]);
    lamPhi_[i] = Qt.lazyProduct(Phi_[i]);
    lamc_[i] = qt;
    lamc_[i].noalias() += Qt * c_[i];
    if (i < N) {
      gi.noalias() += s.B.transpose() * lamc_[i + 1];
      if (has_x0) Gx_.middleRows(o, nu) += s.B.transpose().lazyProduct(lamPhi_[i + 1]);
      lamPhi_[i] += Acl_[i].transpose().lazyProduct(lamPhi_[i + 1]);
      lamc_[i].noalias() += Acl_[i].transpose() * lamc_[i + 1];
    }
  }

  // The rows: C/D rows, finite u-bounds, finite x-bounds (i >= 1), stage-major.
  rows_.clear();
  for (int i = 0; i <= N; ++i) {
    const OcpQpStage& s = st[i];
    for (int r = 0; r < s.ng(); ++r) rows_.push_back({i, 0, r});
    for (int r = 0; r < s.nu(); ++r)
      if (std::isfinite(s.lbu(r)) || std::isfinite(s.ubu(r))) rows_.push_back({i, 2, r});
    if (i >= 1)
      for (int r = 0; r < s.nx(); ++r)
        if (std::isfinite(s.lbx(r)) || std::isfinite(s.ubx(r))) rows_.push_back({i, 1, r});
  }
  const int nr = static_cast<int>(rows_.size());
  Ac_.setZero(nr, nV);
  Cx_.resize(nr, nx0);
  cr_.resize(nr);
  bl0_.resize(nr);
  bu0_.resize(nr);
  Eigen::RowVectorXd cx;  // the row's coefficients on x_i (u_i = K_i x_i + v_i substituted)
  for (int k = 0; k < nr; ++k) {
    const RowRef& rr = rows_[static_cast<std::size_t>(k)];
    const OcpQpStage& s = st[rr.stage];
    const int o = off_[rr.stage];
    double lo = 0.0, hi = 0.0;
    Ac_.row(k).setZero();
    if (rr.kind == 0) {  // C x + D u = (C + D K) x + D v
      cx = row_of(s.C, rr.index);
      if (s.nu() > 0) {  // (a stage without inputs has a D of no columns and no storage)
        cx += s.D.row(rr.index) * K_[rr.stage];
        Ac_.row(k).segment(o, s.nu()) = s.D.row(rr.index);
      }
      lo = s.lg(rr.index);
      hi = s.ug(rr.index);
    } else if (rr.kind == 2) {  // u_r = K_r x + v_r
      cx = row_of(K_[rr.stage], rr.index);
      Ac_(k, o + rr.index) = 1.0;
      lo = s.lbu(rr.index);
      hi = s.ubu(rr.index);
    } else {
      cx = Eigen::RowVectorXd::Unit(s.nx(), rr.index);
      lo = s.lbx(rr.index);
      hi = s.ubx(rr.index);
    }
    Ac_.row(k) += cx * Gam_[rr.stage];
    if (Cx_.cols() > 0) Cx_.row(k) = cx * Phi_[rr.stage];  // no storage without x0 (above)
    cr_(k) = cx.dot(c_[rr.stage]);
    // The x0-free part of the bounds (an infinite side stays infinite).
    bl0_(k) = lo - cr_(k);
    bu0_(k) = hi - cr_(k);
  }
  lo_ = Eigen::VectorXd::Constant(nV, -std::numeric_limits<double>::infinity());
  hi_ = Eigen::VectorXd::Constant(nV, std::numeric_limits<double>::infinity());

  Hf_ = DenseQpHessian(Rt_);
  static const std::vector<QpConstraint> none;
  prepare_dense_qp_working_set(Hf_, Ac_, lo_, hi_, bl0_, bu0_, guess ? *guess : none, ws_);
  prepared_ = true;
}

void CondensedOcpQp::feedback(const Eigen::VectorXd& x0, OcpQpSolution& s, int max_iterations) {
  require(prepared_ && qp_ != nullptr, "CondensedOcpQp::feedback: no prepare() since the last feedback");
  const OcpQp& qp = *qp_;
  const auto& st = qp.stages;
  const int N = qp.horizon(), nx0 = st[0].nx();
  require(x0.size() == nx0, "CondensedOcpQp::feedback: x0 has dim " + std::to_string(x0.size()) + ", expected " +
                                std::to_string(nx0));
  require(x0.allFinite(), "CondensedOcpQp::feedback: x0 is not finite");
  g_ = g0_;
  g_.noalias() += Gx_ * x0;
  bl_ = bl0_;
  bu_ = bu0_;
  if (Cx_.rows() > 0 && nx0 > 0) {
    U_.noalias() = Cx_ * x0;  // scratch: the x0 part of each row
    bl_ -= U_;
    bu_ -= U_;
  }
  DenseQpOptions o;
  o.prepared = true;
  o.max_iterations = max_iterations;
  solve_dense_qp(Hf_, g_, lo_, hi_, Ac_, bl_, bu_, o, ws_, result_);
  prepared_ = false;

  // Expand: u_i = K_i x_i + v_i and the states by the dynamics; multipliers by the adjoint recursion.
  s.status = result_.status;
  s.message = result_.message;
  s.iterations = result_.iterations;
  const auto n1 = static_cast<std::size_t>(N) + 1;
  s.x.resize(n1);
  s.u.resize(n1);
  s.y_x.resize(n1);
  s.y_u.resize(n1);
  s.y_g.resize(n1);
  s.pi.resize(static_cast<std::size_t>(N));
  s.x[0] = x0;
  for (int i = 0; i <= N; ++i) {
    s.u[i] = result_.z.segment(off_[i], st[i].nu());
    s.u[i].noalias() += K_[i] * s.x[i];
    s.y_u[i].setZero(st[i].nu());
    s.y_x[i].setZero(st[i].nx());
    s.y_g[i].setZero(st[i].ng());
    if (i < N) {
      s.x[i + 1] = st[i].b;
      s.x[i + 1].noalias() += st[i].A * s.x[i];
      s.x[i + 1].noalias() += st[i].B * s.u[i];
    }
  }
  for (std::size_t k = 0; k < rows_.size(); ++k) {
    const RowRef& rr = rows_[k];
    auto& y = rr.kind == 0 ? s.y_g : rr.kind == 1 ? s.y_x : s.y_u;
    y[rr.stage](rr.index) = result_.y_rows(static_cast<Eigen::Index>(k));
  }
  // pi_{i-1} = Q_i x_i + S_i^T u_i + q_i + A_i^T pi_i - y_x_i - C_i^T y_g_i (i = N..1).
  double obj = 0.0;
  for (int i = N; i >= 0; --i) {
    const OcpQpStage& t = st[i];
    const Eigen::VectorXd Qx = t.Q * s.x[i];
    obj += 0.5 * s.x[i].dot(Qx) + s.u[i].dot(t.S * s.x[i]) + 0.5 * s.u[i].dot(t.R * s.u[i]) + t.q.dot(s.x[i]) +
           t.r.dot(s.u[i]);
    if (i == 0) break;
    Eigen::VectorXd v = Qx + t.q - s.y_x[i];
    v.noalias() += t.S.transpose() * s.u[i];
    if (t.ng() > 0) v.noalias() -= t.C.transpose() * s.y_g[i];
    if (i < N) v.noalias() += t.A.transpose() * s.pi[i];
    s.pi[i - 1] = std::move(v);
  }
  s.objective = obj;
}

OcpQpSolution CondensedOcpQp::solve(const OcpQp& qp, const std::vector<QpConstraint>* guess) {
  prepare(qp, guess);
  OcpQpSolution s;
  feedback(qp.x0, s);
  return s;
}

}  // namespace magmas::ocp
