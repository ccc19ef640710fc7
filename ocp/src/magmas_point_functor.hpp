#pragma once
// The MAGMaS point function's functor (not installed): f(x, u) of the flexible
// dynamics (10) and the plan's outputs (magmas_point_function.hpp) for one
// point, on any scalar, from lib's templated dynamics. Shared by the library's
// size-generic path (magmas_point_function.cpp) and the fixed-size reference
// of tests/ocp/bench_collocation.cpp.
#include <Eigen/Core>
#include <memory>
#include <tuple>
#include <vector>

#include "magmas/model/dynamics.hpp"
#include "magmas/ocp/magmas_point_function.hpp"
#include "magmas/ocp/plan_kinematics.hpp"

namespace magmas::ocp::detail {

/// Per-scalar workspace of the MAGMaS point function.
template <class S>
struct MagmasWork {
  explicit MagmasWork(const MagmasModel& m)
      : d(m), q(m.nq()), qd(m.nq()), u(m.nu()), theta_ar(m.k()), tau_ext(m.nq()) {
    u.setConstant(S(0.0));
    theta_ar.setConstant(S(0.0));
  }
  MagmasData<S> d;
  Eigen::Matrix<S, Eigen::Dynamic, 1> q, qd, u, theta_ar, tau_ext;
};

/// xdot = f(x, u) of the flexible dynamics (10) for z = (x, u), u = (tau, f_1, ..., f_k):
/// lib's forward_dynamics with the 2-D thrust forces f_j entering as the external
/// generalised force sum_j J_f(x_j)^T f_j (their lambda inputs stay 0). Writes F(0..nx-1)
/// and leaves the kinematics of q in wk.d. On any scalar; z and F fixed-size or dynamic.
template <class S, class VZ, class VF>
void thrust_force_dynamics(const MagmasModel& mo, MagmasWork<S>& wk, const VZ& z, VF& F) {
  const int n = mo.n(), k = mo.k(), nq = mo.nq(), nx = 2 * nq;
  MagmasData<S>& d = wk.d;
  for (int r = 0; r < nq; ++r) {
    wk.q(r) = z(r);
    wk.qd(r) = z(nq + r);
    wk.tau_ext(r) = S(0.0);
  }
  for (int i = 0; i < n; ++i) wk.u(i) = z(nx + i);
  forward_kinematics(mo, d, ConstVectorRef<S>(wk.q));
  for (int j = 0; j < k; ++j)
    kin::add_load_point_force_from_kinematics(mo, d, mo.robot_position()(j), z(nx + n + 2 * j), z(nx + n + 2 * j + 1),
                                              wk.tau_ext);
  forward_dynamics(mo, d, ConstVectorRef<S>(wk.q), ConstVectorRef<S>(wk.qd), ConstVectorRef<S>(wk.u),
                   ConstVectorRef<S>(wk.theta_ar), ConstVectorRef<S>(wk.tau_ext));
  for (int r = 0; r < nq; ++r) {
    F(r) = z(nq + r);
    F(nq + r) = d.qddot(r);
  }
}

/// f(x, u) and the outputs of magmas_plan.hpp for one point, on any scalar.
/// The dynamics are lib's forward_dynamics with the thrusts entering as the
/// external generalised force sum_j J_f(x_j)^T f_j (their lambda inputs stay 0).
/// Scalars...: the scalar types it is evaluated on (one workspace each), e.g.
/// double, AdjointScalar and the forward-over-forward AD2 of AdPointFunction.
/// The vectors z (dim nz = 2(n+m) + n + 2k) and F (dim MagmasOutputs::size())
/// may be fixed-size or dynamic: the same code serves both.
template <class... Scalars>
struct MagmasFunctor {
  std::shared_ptr<const MagmasModel> model;
  PlanWeights w;
  Eigen::VectorXd inv_tau_sq, inv_thrust_sq, f_static;
  // Load points of the height outputs (height_points after the n joints): x (m)
  // and the mode-shape rows Phi(x) (m x count), constants of the point function.
  Eigen::VectorXd height_x;
  Eigen::MatrixXd height_phi;
  std::tuple<MagmasWork<Scalars>...> work;

  MagmasFunctor(std::shared_ptr<const MagmasModel> m, const PlanWeights& weights, const Eigen::VectorXd& tau_max,
                const Eigen::VectorXd& thrust_max, const Eigen::VectorXd& fs)
      : model(m), w(weights), f_static(fs),
        work(MagmasWork<Scalars>(*m)...) {
    inv_tau_sq = tau_max.array().square().inverse();
    inv_thrust_sq = thrust_max.array().square().inverse();
    const std::vector<HeightPoint> hp = height_points(*m);
    const int nload = static_cast<int>(hp.size()) - m->n();
    height_x.resize(nload);
    height_phi.resize(m->m(), nload);
    for (int i = 0; i < nload; ++i) {
      height_x(i) = hp[m->n() + i].x;
      height_phi.col(i) = m->beam().shape_row(height_x(i));
    }
  }

  template <class VZ, class VF>
  void operator()(const VZ& z, VF& F) {
    using S = typename VF::Scalar;
    using std::atan2;
    const MagmasModel& mo = *model;
    const int n = mo.n(), m = mo.m(), k = mo.k(), nq = mo.nq(), nx = 2 * nq;
    MagmasWork<S>& wk = std::get<MagmasWork<S>>(work);
    MagmasData<S>& d = wk.d;
    thrust_force_dynamics(mo, wk, z, F);
    // Running cost.
    S l(0.0);
    for (int i = 0; i < n; ++i) l = l + S(w.effort * inv_tau_sq(i)) * z(nx + i) * z(nx + i);
    for (int j = 0; j < k; ++j) {
      const S ex = z(nx + n + 2 * j) - S(f_static(2 * j)), ey = z(nx + n + 2 * j + 1) - S(f_static(2 * j + 1));
      l = l + S(w.thrust_deviation * inv_thrust_sq(j)) * (ex * ex + ey * ey);
    }
    for (int i = 0; i < m; ++i) l = l + S(0.5 * w.vibration) * z(nq + n + i) * z(nq + n + i);
    F(nx) = l;
    // Load-tip pose from the kinematics already in d (load_tip_pose, without re-running them).
    S wl(0.0), slope(0.0);
    for (int i = 0; i < m; ++i) {
      wl = wl + S(mo.phi_tip()(i)) * z(n + i);
      slope = slope + S(mo.dphi_tip()(i)) * z(n + i);
    }
    const S L(mo.load_length());
    F(nx + 1) = d.joint_position(0, n) + d.cos_l * L - d.sin_l * wl;
    F(nx + 2) = d.joint_position(1, n) + d.sin_l * L + d.cos_l * wl;
    F(nx + 3) = d.theta_bar_l + atan2(slope, S(1.0));
    for (int j = 0; j < k; ++j) {
      const S fx = z(nx + n + 2 * j), fy = z(nx + n + 2 * j + 1);
      F(nx + 4 + j) = fx * fx + fy * fy;
    }
    F(nx + 4 + k) = wl;
    F(nx + 5 + k) = d.theta_bar_l;
    // Heights (height_points): the arm joints, then the deflected load points.
    const int h0 = nx + 6 + k;
    for (int i = 1; i <= n; ++i) F(h0 + i - 1) = d.joint_position(1, i);
    for (Eigen::Index c = 0; c < height_x.size(); ++c) {
      S wx(0.0);
      for (int i = 0; i < m; ++i) wx = wx + S(height_phi(i, c)) * z(n + i);
      F(h0 + n + c) = d.joint_position(1, n) + d.sin_l * S(height_x(c)) + d.cos_l * wx;
    }
  }
};

}  // namespace magmas::ocp::detail
