// The MAGMaS point function (magmas_point_function.hpp): f(x, u) of the flexible
// dynamics (10) and the plan's outputs, differentiated by AD for the paper's sizes.
#include "magmas/ocp/magmas_point_function.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include "magmas/control/magmas_controllers.hpp"
#include "magmas/control/trajectory.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/ocp/plan_kinematics.hpp"
#include "plan_detail.hpp"

namespace magmas::ocp {

using detail::check_plan_sizes;

namespace {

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

/// f(x, u) and the outputs of magmas_plan.hpp for one point, on any scalar.
/// The dynamics are lib's forward_dynamics with the thrusts entering as the
/// external generalised force sum_j J_f(x_j)^T f_j (their lambda inputs stay 0).
template <int NZ, int NF>
struct MagmasFunctor {
  // The AD types of AdPointFunction<MagmasFunctor, NZ, NF> (spelled out: naming
  // them through AdPointFunction here would need this type to be complete).
  using AD1 = Eigen::AutoDiffScalar<Eigen::Matrix<double, NZ, 1>>;
  using AD2 = Eigen::AutoDiffScalar<Eigen::Matrix<AD1, NZ, 1>>;

  std::shared_ptr<const MagmasModel> model;
  PlanWeights w;
  Eigen::VectorXd inv_tau_sq, inv_thrust_sq, f_static;
  // Load points of the height outputs (height_points after the n joints): x (m)
  // and the mode-shape rows Phi(x) (m x count), constants of the point function.
  Eigen::VectorXd height_x;
  Eigen::MatrixXd height_phi;
  std::tuple<MagmasWork<double>, MagmasWork<AD1>, MagmasWork<AD2>, MagmasWork<AdjointScalar>> work;

  MagmasFunctor(std::shared_ptr<const MagmasModel> m, const PlanWeights& weights, const Eigen::VectorXd& tau_max,
                const Eigen::VectorXd& thrust_max, const Eigen::VectorXd& fs)
      : model(m), w(weights), f_static(fs),
        work(MagmasWork<double>(*m), MagmasWork<AD1>(*m), MagmasWork<AD2>(*m), MagmasWork<AdjointScalar>(*m)) {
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

  template <class S>
  void operator()(const Eigen::Matrix<S, NZ, 1>& z, Eigen::Matrix<S, NF, 1>& F) {
    using std::atan2;
    const MagmasModel& mo = *model;
    const int n = mo.n(), m = mo.m(), k = mo.k(), nq = mo.nq(), nx = 2 * nq;
    MagmasWork<S>& wk = std::get<MagmasWork<S>>(work);
    MagmasData<S>& d = wk.d;
    for (int r = 0; r < nq; ++r) {
      wk.q(r) = z(r);
      wk.qd(r) = z(nq + r);
      wk.tau_ext(r) = S(0.0);
    }
    for (int i = 0; i < n; ++i) wk.u(i) = z(nx + i);
    forward_kinematics(mo, d, ConstVectorRef<S>(wk.q));
    for (int j = 0; j < k; ++j)
      kin::add_load_point_force_from_kinematics(mo, d, mo.robot_position()(j), z(nx + n + 2 * j),
                                                z(nx + n + 2 * j + 1), wk.tau_ext);
    forward_dynamics(mo, d, ConstVectorRef<S>(wk.q), ConstVectorRef<S>(wk.qd), ConstVectorRef<S>(wk.u),
                     ConstVectorRef<S>(wk.theta_ar), ConstVectorRef<S>(wk.tau_ext));
    for (int r = 0; r < nq; ++r) {
      F(r) = z(nq + r);
      F(nq + r) = d.qddot(r);
    }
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

template <int NZ, int NF>
std::unique_ptr<PointFunction> make_fixed(std::shared_ptr<const MagmasModel> m, const PlanWeights& w,
                                          const Eigen::VectorXd& tau_max, const Eigen::VectorXd& thrust_max,
                                          const Eigen::VectorXd& fs, HessianMethod method) {
  const int nx = 2 * m->nq();
  if (MagmasOutputs(*m).size() != NF)
    throw InputError("make_magmas_point_function: the kernel has " + std::to_string(NF) + " outputs, the layout " +
                     std::to_string(MagmasOutputs(*m).size()));
  return std::make_unique<AdPointFunction<MagmasFunctor<NZ, NF>, NZ, NF>>(
      MagmasFunctor<NZ, NF>(std::move(m), w, tau_max, thrust_max, fs), nx, method);
}

}  // namespace

std::unique_ptr<PointFunction> make_magmas_point_function(const MagmasModel& model, const PlanWeights& w,
                                                          const Eigen::VectorXd& torque_max,
                                                          const Eigen::VectorXd& thrust_max,
                                                          const Eigen::VectorXd& f_static,
                                                          HessianMethod method) {
  const int n = model.n(), m = model.m(), k = model.k();
  if (torque_max.size() != n || thrust_max.size() != k || f_static.size() != 2 * k)
    throw InputError("make_magmas_point_function: torque_max has size " + std::to_string(torque_max.size()) +
                     ", thrust_max " + std::to_string(thrust_max.size()) + ", f_static " +
                     std::to_string(f_static.size()) + "; expected n = " + std::to_string(n) + ", k = " +
                     std::to_string(k) + ", 2k");
  check_plan_sizes(model, "make_magmas_point_function");
  auto shared = std::make_shared<const MagmasModel>(model);
  if (n == 3 && k == 1 && m == 2) return make_fixed<15, 25>(shared, w, torque_max, thrust_max, f_static, method);
  if (n == 3 && k == 1 && m == 1) return make_fixed<13, 23>(shared, w, torque_max, thrust_max, f_static, method);
  throw InputError("planning: the AD kernels are compiled for n = 3 joints, k = 1 aerial robot, m = 1 or 2 modes; "
                   "this system has n = " + std::to_string(n) + ", m = " + std::to_string(m) + ", k = " +
                   std::to_string(k) + " (add a make_fixed<NZ, NF> line in ocp/src/magmas_point_function.cpp)");
}

}  // namespace magmas::ocp
