// The OCP QP by condensing onto the dense dual active-set QP (magmas/qp/ocp_qp_condensing.hpp).
#include "magmas/qp/ocp_qp_condensing.hpp"

#include <cmath>
#include <limits>

#include "magmas/core/format.hpp"
#include "qp_checks.hpp"

namespace magmas::ocp {

using detail::require;

void CondensedOcpQp::prepare(const OcpQp& qp, const std::vector<QpConstraint>* guess) {
  if (auto e = qp.validate()) throw NumericalError("CondensedOcpQp: " + *e);
  qp_ = &qp;
  const int N = qp.horizon();
  const auto& st = qp.stages;
  const int nx0 = st[0].nx();
  off_.resize(static_cast<std::size_t>(N) + 2);
  off_[0] = 0;
  for (int i = 0; i <= N; ++i) off_[i + 1] = off_[i] + st[i].nu();
  const int nU = off_[N + 1];

  // Forward: Phi_i, Gamma_i, c_i.
  Gam_.resize(static_cast<std::size_t>(N) + 1);
  Phi_.resize(Gam_.size());
  c_.resize(Gam_.size());
  Gam_[0].setZero(nx0, nU);
  Phi_[0].setIdentity(nx0, nx0);
  c_[0].setZero(nx0);
  for (int i = 0; i < N; ++i) {
    const OcpQpStage& s = st[i];
    const int nx1 = st[i + 1].nx(), used = off_[i];
    Eigen::MatrixXd& G = Gam_[i + 1];
    G.setZero(nx1, nU);
    if (used > 0) G.leftCols(used) = s.A.lazyProduct(Gam_[i].leftCols(used));
    G.middleCols(off_[i], s.nu()) = s.B;
    Phi_[i + 1] = s.A.lazyProduct(Phi_[i]);
    c_[i + 1] = s.b;
    c_[i + 1].noalias() += s.A * c_[i];
  }

  // Backward: P_i and the blocks of H; the adjoints of the free response for g.
  P_.resize(Gam_.size());
  lamPhi_.resize(Gam_.size());
  lamc_.resize(Gam_.size());
  H_.setZero(nU, nU);
  g0_.resize(nU);
  Gx_.resize(nU, nx0);
  P_[N] = st[N].Q;
  lamPhi_[N] = st[N].Q.lazyProduct(Phi_[N]);
  lamc_[N] = st[N].q;
  lamc_[N].noalias() += st[N].Q * c_[N];
  auto stage_terms = [&](int i, const Eigen::MatrixXd* BtP, const Eigen::MatrixXd* K) {
    const OcpQpStage& s = st[i];
    const int o = off_[i], nu = s.nu();
    if (nu == 0) return;
    auto Hii = H_.block(o, o, nu, nu);
    Hii = s.R;
    auto gi = g0_.segment(o, nu);
    gi = s.r;
    gi.noalias() += s.S * c_[i];
    auto Gxi = Gx_.middleRows(o, nu);
    Gxi = s.S.lazyProduct(Phi_[i]);
    if (BtP) {
      Hii += BtP->lazyProduct(s.B);
      gi.noalias() += s.B.transpose() * lamc_[i + 1];
      Gxi += s.B.transpose().lazyProduct(lamPhi_[i + 1]);
    }
    // H_ij = K_i Gamma_{i,j} for j < i (K_i = B_i^T P_{i+1} A_i + S_i), mirrored.
    if (o > 0) {
      auto Hij = H_.block(o, 0, nu, o);
      if (K) Hij = K->lazyProduct(Gam_[i].leftCols(o));
      else Hij = s.S.lazyProduct(Gam_[i].leftCols(o));
      H_.block(0, o, o, nu) = Hij.transpose();
    }
  };
  stage_terms(N, nullptr, nullptr);
  Eigen::MatrixXd BtP, K, AtP;
  for (int i = N - 1; i >= 0; --i) {
    const OcpQpStage& s = st[i];
    BtP = s.B.transpose().lazyProduct(P_[i + 1]);
    K = s.S;
    K += BtP.lazyProduct(s.A);
    stage_terms(i, &BtP, &K);
    AtP = s.A.transpose().lazyProduct(P_[i + 1]);
    P_[i] = s.Q;
    P_[i] += AtP.lazyProduct(s.A);
    lamPhi_[i] = s.Q.lazyProduct(Phi_[i]);
    lamPhi_[i] += s.A.transpose().lazyProduct(lamPhi_[i + 1]);
    lamc_[i] = s.q;
    lamc_[i].noalias() += s.Q * c_[i];
    lamc_[i].noalias() += s.A.transpose() * lamc_[i + 1];
  }
  H_ = 0.5 * (H_ + H_.transpose()).eval();

  // Bounds of U and the rows.
  lo_.resize(nU);
  hi_.resize(nU);
  rows_.clear();
  for (int i = 0; i <= N; ++i) {
    lo_.segment(off_[i], st[i].nu()) = st[i].lbu;
    hi_.segment(off_[i], st[i].nu()) = st[i].ubu;
    for (int r = 0; r < st[i].ng(); ++r) rows_.push_back({i, 0, r});
    if (i >= 1)
      for (int r = 0; r < st[i].nx(); ++r)
        if (std::isfinite(st[i].lbx(r)) || std::isfinite(st[i].ubx(r))) rows_.push_back({i, 1, r});
  }
  const int nr = static_cast<int>(rows_.size());
  Ac_.setZero(nr, nU);
  Cx_.resize(nr, nx0);
  cr_.resize(nr);
  bl0_.resize(nr);
  bu0_.resize(nr);
  for (int k = 0; k < nr; ++k) {
    const RowRef& rr = rows_[static_cast<std::size_t>(k)];
    const OcpQpStage& s = st[rr.stage];
    if (rr.kind == 0) {
      Ac_.row(k).noalias() = s.C.row(rr.index) * Gam_[rr.stage];
      Ac_.row(k).segment(off_[rr.stage], s.nu()) += s.D.row(rr.index);
      Cx_.row(k).noalias() = s.C.row(rr.index) * Phi_[rr.stage];
      cr_(k) = s.C.row(rr.index).dot(c_[rr.stage]);
      bl0_(k) = s.lg(rr.index);
      bu0_(k) = s.ug(rr.index);
    } else {
      Ac_.row(k) = Gam_[rr.stage].row(rr.index);
      Cx_.row(k) = Phi_[rr.stage].row(rr.index);
      cr_(k) = c_[rr.stage](rr.index);
      bl0_(k) = s.lbx(rr.index);
      bu0_(k) = s.ubx(rr.index);
    }
    // The x0-free part of the bounds (an infinite side stays infinite).
    bl0_(k) -= cr_(k);
    bu0_(k) -= cr_(k);
  }

  Hf_ = DenseQpHessian(H_);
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

  // Expand: states by the dynamics, multipliers by the adjoint recursion.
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
    s.y_u[i] = result_.y_bounds.segment(off_[i], st[i].nu());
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
    (rr.kind == 0 ? s.y_g : s.y_x)[rr.stage](rr.index) = result_.y_rows(static_cast<Eigen::Index>(k));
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
