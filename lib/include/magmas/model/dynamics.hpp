#pragma once
/// \file dynamics.hpp
/// Algorithms of the planar MAGMaS model (paper Sec. III, eq. (9)-(11), (14);
/// docs/paper-corrections.md C3-C6) as free function templates on the scalar type (double,
/// ceres::Jet, Eigen::AutoDiffScalar): the simulator, the controllers (eq. 12,
/// 15, 19), direct collocation (exact derivatives by AD) and MPC differentiate
/// THE SAME code. Conventions: magmas/model/magmas_model.hpp. SI units, radians.
///
/// Pinocchio style: `algo(model, data, q, ...)` writes into `data` (the field
/// is named in each doc). Every algorithm taking q (and qdot) first runs
/// forward_kinematics; the `*_from_kinematics` variants in namespace `kin`
/// reuse what a previous forward_kinematics call left in `data` (forward_dynamics
/// does that internally: kinematics once, then M, C, g, B). No allocation for
/// Scalar = double. Wrong sizes or non-finite values in arguments throw
/// NumericalError naming the function, the argument and the size/value.
///
/// Derivation (documented here because the closed forms are not in the paper):
/// the load plus robots is the measure mu(dx) = rhoA dx + sum_k m_k delta(x-x_k)
/// with moments M0 = int dmu, F1 = int x dmu, F2 = int x^2 dmu, a = int Phi^T dmu,
/// b = int x Phi^T dmu, P = int Phi^T Phi dmu (= I). A load point moves as
///     p_f(x) = p_e + R r(x),  r = [x; w],  w = Phi(x) delta,
///     pdot_f = J_f(x) qdot,  J_f = [ S (p_f - p_j) (column j <= n) , R e2 Phi(x) ]
/// (S = [[0,-1],[1,0]]; rotating joint j turns every distal point about p_j;
/// this equals J_e + R S r 1^T with J_e the end-effector Jacobian). With d_j = R^T (p_e - p_j) and
/// u_j = R^T (v_e - v_j) (load frame), rotations preserving inner products give
///   M_{th_j th_k} = arm + M0 d_j.d_k + (d_j + d_k).rbar + F2 + delta^T P delta,
///   M_{th_j de_i} = d_jx a_i + b_i,   M_{de de} = P,     rbar = [F1; a^T delta],
/// and the Coriolis matrix C = sum_bodies m J^T Jdot (for point masses and for
/// rigid links, whose rotational Jacobian is constant, this IS the Christoffel
/// matrix: (J^T Jdot)_{kj} = sum_i p_{,k}.p_{,ij} qdot_i = Gamma_{ijk} qdot_i),
/// so Mdot - 2C = sum m (Jdot^T J - J^T Jdot) is skew:
///   C_{th_j th_k} = arm + M0 d_j.u_k + omega d_j.[-a^T delta; F1] + d_jy a^T deltadot
///                   + rbar.u_k + delta^T P deltadot,
///   C_{th_j de_i} = omega (d_jy a_i + (P delta)_i),
///   C_{de_i th_k} = u_kx a_i - omega (P delta)_i,      C_{de de} = 0,
/// with omega = sum theta_dot the load-frame rate, and for the arm
///   M_{jk} += sum_{i>=max(j,k)} m_i (p_ci - p_j).(p_ci - p_k) + I_i,
///   C_{jk} += sum_{i>=max(j,k)} m_i (p_ci - p_j).(v_ci - v_k).
/// Gravity (U_g = g e2^T (sum m_i p_ci + int p_f dmu), docs/paper-corrections.md C6):
///   g_{th_j} = g [ sum_{i>=j} m_i (p_ci - p_j)_x + M0 (p_e - p_j)_x + F1 cos th_l - a^T delta sin th_l ],
///   g_{de} = g cos(th_l) a.
/// Thrust of robot j, f_j = lambda_j [-sin; cos](theta_ar_j) at x_j: column n+j
/// of B is J_f(x_j)^T [-sin; cos](theta_ar_j); its modal block is
/// Phi(x_j)^T cos(theta_ar_j - theta_bar_l), paper eq. (11)/(14).
#include <Eigen/Core>
#include <cmath>
#include <string>
#include <type_traits>

#include "magmas/core/cholesky.hpp"
#include "magmas/core/error.hpp"
#include "magmas/model/magmas_model.hpp"
#include "magmas/core/scalar.hpp"
#include "magmas/core/sincos.hpp"

namespace magmas {

/// Read-only vector argument. Wrapped in std::type_identity_t so that Scalar is
/// deduced from the MagmasData<Scalar> argument only: a VectorXd, a block or a
/// Map binds without the caller spelling Ref.
template <typename Scalar>
using ConstVectorRef = std::type_identity_t<Eigen::Ref<const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>>>;

namespace detail {

/// Throws NumericalError if `v` does not have `size` entries or has a non-finite value.
template <typename Vec>
void check_argument(const Vec& v, Eigen::Index size, const char* function, const char* argument) {
  if (v.size() != size)
    throw NumericalError(std::string(function) + ": argument '" + argument + "' has size " +
                         std::to_string(v.size()) + ", expected " + std::to_string(size));
  // Fast accept: sum (v_i * 0) is 0 exactly when every v_i is finite (inf * 0 and NaN * 0 are NaN).
  double zero = 0.0;
  for (Eigen::Index i = 0; i < v.size(); ++i) zero += value_of(v(i)) * 0.0;
  if (zero == 0.0) return;
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!is_finite_value(v(i)))
      throw NumericalError(std::string(function) + ": argument '" + argument + "[" + std::to_string(i) +
                           "]' = " + std::to_string(value_of(v(i))) + " is not finite");
}

/// out = P v(offset : offset + m), P the modal block: m products when P is diagonal
/// (ModalBlock::diagonal), else by columns (P is symmetric; contiguous for the compiler).
template <typename Scalar, typename Vec, typename Out>
void modal_block_times(const ModalBlock& block, const MagmasData<Scalar>& data, const Vec& v, int offset, Out& out) {
  const int m = block.m;
  if (block.diagonal) {
    for (int i = 0; i < m; ++i) out(i) = Scalar(block.diag(i)) * v(offset + i);
    return;
  }
  for (int i = 0; i < m; ++i) out(i) = Scalar(0.0);
  for (int j = 0; j < m; ++j) {
    const Scalar vj = v(offset + j);
    for (int i = 0; i < m; ++i) out(i) = out(i) + data.P(i, j) * vj;
  }
}

inline void check_load_point(const MagmasModel& model, double x, const char* function) {
  if (!(x >= 0.0 && x <= model.load_length()))
    throw NumericalError(std::string(function) + ": load point x = " + std::to_string(x) +
                         " m outside [0, L = " + std::to_string(model.load_length()) + "]");
}

}  // namespace detail

/// Kinematics from q (dim n+m, rad / modal units): fills data.theta_bar,
/// joint_position, com_position, theta_bar_l, cos_l, sin_l, a_delta, d_load, Pdelta.
template <typename Scalar, int kN = -1>
void forward_kinematics(const MagmasModel& model, MagmasData<Scalar>& data, const ConstVectorRef<Scalar>& q) {
  detail::check_argument(q, model.nq(), "forward_kinematics", "q");
  const int n = kN > 0 ? kN : model.n(), m = model.m();
  Scalar acc(0.0);
  data.joint_position(0, 0) = Scalar(0.0);
  data.joint_position(1, 0) = Scalar(0.0);
  for (int i = 0; i < n; ++i) {
    acc = acc + q(i);
    data.theta_bar(i) = acc;
    Scalar s, c;
    sin_cos(acc, s, c);  // magmas/core/sincos.hpp: an inline evaluation for double
    data.cos_bar(i) = c;
    data.sin_bar(i) = s;
    const Scalar lc(model.link_com()(i)), ll(model.link_length()(i));
    data.com_position(0, i) = data.joint_position(0, i) + lc * c;
    data.com_position(1, i) = data.joint_position(1, i) + lc * s;
    data.joint_position(0, i + 1) = data.joint_position(0, i) + ll * c;
    data.joint_position(1, i + 1) = data.joint_position(1, i) + ll * s;
  }
  data.theta_bar_l = acc + Scalar(model.clamp_angle());
  // [cos; sin](theta_bar_e + theta_l) by the addition theorem (one sincos less).
  const Scalar cc(data.cos_clamp), sc(data.sin_clamp);
  data.cos_l = data.cos_bar(n - 1) * cc - data.sin_bar(n - 1) * sc;
  data.sin_l = data.sin_bar(n - 1) * cc + data.cos_bar(n - 1) * sc;
  Scalar ad(0.0);
  for (int i = 0; i < m; ++i) ad = ad + data.a(i) * q(n + i);
  data.a_delta = ad;
  detail::modal_block_times(model.modal_block(), data, q, n, data.Pdelta);
  Scalar dpd(0.0);
  for (int i = 0; i < m; ++i) {
    data.delta(i) = q(n + i);
    dpd = dpd + q(n + i) * data.Pdelta(i);
  }
  data.dPd = dpd;
  for (int j = 0; j < n; ++j) {
    const Scalar dx = data.joint_position(0, n) - data.joint_position(0, j);
    const Scalar dy = data.joint_position(1, n) - data.joint_position(1, j);
    data.d_load(0, j) = data.cos_l * dx + data.sin_l * dy;
    data.d_load(1, j) = data.cos_l * dy - data.sin_l * dx;
  }
}

/// Kinematics from q and qdot (dim n+m each): forward_kinematics(q) and
/// data.omega, joint_velocity, com_velocity, u_load, a_deltadot, Pdeltadot.
template <typename Scalar, int kN = -1>
void forward_kinematics(const MagmasModel& model, MagmasData<Scalar>& data, const ConstVectorRef<Scalar>& q,
                        const ConstVectorRef<Scalar>& qdot) {
  forward_kinematics<Scalar, kN>(model, data, q);
  detail::check_argument(qdot, model.nq(), "forward_kinematics", "qdot");
  using std::cos;
  using std::sin;
  const int n = kN > 0 ? kN : model.n(), m = model.m();
  Scalar w(0.0);
  data.joint_velocity(0, 0) = Scalar(0.0);
  data.joint_velocity(1, 0) = Scalar(0.0);
  for (int i = 0; i < n; ++i) {
    w = w + qdot(i);
    data.omega(i) = w;
    data.thetadot(i) = qdot(i);
    // d/dt [cos; sin](theta_bar_i) = omega_i [-sin; cos]
    const Scalar wc = w * data.cos_bar(i), ws = w * data.sin_bar(i);
    const Scalar lc(model.link_com()(i)), ll(model.link_length()(i));
    data.com_velocity(0, i) = data.joint_velocity(0, i) - lc * ws;
    data.com_velocity(1, i) = data.joint_velocity(1, i) + lc * wc;
    data.joint_velocity(0, i + 1) = data.joint_velocity(0, i) - ll * ws;
    data.joint_velocity(1, i + 1) = data.joint_velocity(1, i) + ll * wc;
  }
  Scalar ad(0.0);
  for (int i = 0; i < m; ++i) ad = ad + data.a(i) * qdot(n + i);
  data.a_deltadot = ad;
  detail::modal_block_times(model.modal_block(), data, qdot, n, data.Pdeltadot);
  Scalar dpdd(0.0), ddpdd(0.0);
  for (int i = 0; i < m; ++i) {
    data.deltadot(i) = qdot(n + i);
    dpdd = dpdd + data.delta(i) * data.Pdeltadot(i);
    ddpdd = ddpdd + qdot(n + i) * data.Pdeltadot(i);
  }
  data.dPdd = dpdd;
  data.ddPdd = ddpdd;
  for (int j = 0; j < n; ++j) {
    const Scalar dx = data.joint_velocity(0, n) - data.joint_velocity(0, j);
    const Scalar dy = data.joint_velocity(1, n) - data.joint_velocity(1, j);
    data.u_load(0, j) = data.cos_l * dx + data.sin_l * dy;
    data.u_load(1, j) = data.cos_l * dy - data.sin_l * dx;
  }
}

namespace kin {

/// The arm block M_{th th} (n x n) into the upper triangle of the top-left
/// corner of data.mass_matrix (the lower triangle and the other blocks are not
/// written); requires forward_kinematics(q).
template <typename Scalar, int kN = -1>
void arm_mass_block_from_kinematics(const MagmasModel& model, MagmasData<Scalar>& data) {
  const int n = kN > 0 ? kN : model.n();
  const MassMoments& mo = model.moments();
  const Scalar M0(mo.mass), F1(mo.first), F2(mo.second);
  auto& M = data.mass_matrix;
  const auto& pj = data.joint_position;
  const auto& pc = data.com_position;
  for (int j = 0; j < n; ++j) {
    for (int kk = j; kk < n; ++kk) {
      Scalar s(0.0);
      for (int i = kk; i < n; ++i) {
        const Scalar ex = pc(0, i) - pj(0, j), ey = pc(1, i) - pj(1, j);
        const Scalar fx = pc(0, i) - pj(0, kk), fy = pc(1, i) - pj(1, kk);
        s = s + Scalar(model.link_mass()(i)) * (ex * fx + ey * fy) + Scalar(model.link_inertia()(i));
      }
      const Scalar djx = data.d_load(0, j), djy = data.d_load(1, j);
      const Scalar dkx = data.d_load(0, kk), dky = data.d_load(1, kk);
      s = s + M0 * (djx * dkx + djy * dky) + (djx + dkx) * F1 + (djy + dky) * data.a_delta + F2 + data.dPd;
      M(j, kk) = s;
    }
  }
}

/// M(q) into data.mass_matrix ((n+m) x (n+m), kg / kg m / kg m^2 per unit);
/// requires forward_kinematics(q).
template <typename Scalar>
void mass_matrix_from_kinematics(const MagmasModel& model, MagmasData<Scalar>& data) {
  const int n = model.n(), m = model.m();
  auto& M = data.mass_matrix;
  arm_mass_block_from_kinematics(model, data);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < m; ++i) M(j, n + i) = data.d_load(0, j) * data.a(i) + data.b(i);
  for (int i = 0; i < m; ++i)
    for (int l = 0; l < m; ++l) M(n + i, n + l) = data.P(i, l);
  for (int j = 0; j < n + m; ++j)
    for (int kk = 0; kk < j; ++kk) M(j, kk) = M(kk, j);
}

/// Christoffel Coriolis matrix C(q, qdot) into data.coriolis_matrix and the
/// vector C qdot into data.coriolis (N m or N per modal unit); requires
/// forward_kinematics(q, qdot). Mdot - 2C is skew-symmetric.
template <typename Scalar>
void coriolis_from_kinematics(const MagmasModel& model, MagmasData<Scalar>& data) {
  const int n = model.n(), m = model.m(), nq = model.nq();
  const MassMoments& mo = model.moments();
  const Scalar M0(mo.mass), F1(mo.first);
  auto& C = data.coriolis_matrix;
  const auto& pj = data.joint_position;
  const auto& pc = data.com_position;
  const auto& vj = data.joint_velocity;
  const auto& vc = data.com_velocity;
  const Scalar w = data.omega(n - 1);
  for (int j = 0; j < n; ++j) {
    const Scalar djx = data.d_load(0, j), djy = data.d_load(1, j);
    for (int kk = 0; kk < n; ++kk) {
      Scalar s(0.0);
      for (int i = (j > kk ? j : kk); i < n; ++i) {
        const Scalar ex = pc(0, i) - pj(0, j), ey = pc(1, i) - pj(1, j);
        const Scalar fx = vc(0, i) - vj(0, kk), fy = vc(1, i) - vj(1, kk);
        s = s + Scalar(model.link_mass()(i)) * (ex * fx + ey * fy);
      }
      const Scalar ukx = data.u_load(0, kk), uky = data.u_load(1, kk);
      s = s + M0 * (djx * ukx + djy * uky) + w * (F1 * djy - data.a_delta * djx) + djy * data.a_deltadot +
          F1 * ukx + data.a_delta * uky + data.dPdd;
      C(j, kk) = s;
    }
    for (int i = 0; i < m; ++i) C(j, n + i) = w * (djy * data.a(i) + data.Pdelta(i));
  }
  for (int i = 0; i < m; ++i) {
    for (int kk = 0; kk < n; ++kk) C(n + i, kk) = data.u_load(0, kk) * data.a(i) - w * data.Pdelta(i);
    for (int l = 0; l < m; ++l) C(n + i, n + l) = Scalar(0.0);
  }
  for (int r = 0; r < nq; ++r) {
    Scalar s(0.0);
    for (int c = 0; c < n; ++c) s = s + C(r, c) * data.thetadot(c);
    for (int c = 0; c < m; ++c) s = s + C(r, n + c) * data.deltadot(c);
    data.coriolis(r) = s;
  }
}

/// The vector C(q, qdot) qdot alone into data.coriolis, in O(n^2 + n m + m^2)
/// instead of the O(n^3) of building C first (same value as
/// coriolis_from_kinematics, tested); requires forward_kinematics(q, qdot).
/// Sums of C(j, kk) thetadot_kk over kk are regrouped by link i:
/// sum_kk thetadot_kk (vc_i - vj_kk) = omega_i vc_i - V_i, V_i = sum_{kk<=i} thetadot_kk vj_kk.
template <typename Scalar, int kN = -1>
void coriolis_vector_from_kinematics(const MagmasModel& model, MagmasData<Scalar>& data) {
  const int n = kN > 0 ? kN : model.n(), m = model.m();
  const MassMoments& mo = model.moments();
  const Scalar M0(mo.mass), F1(mo.first);
  const auto& pj = data.joint_position;
  const auto& pc = data.com_position;
  const auto& vj = data.joint_velocity;
  const auto& vc = data.com_velocity;
  const Scalar w = data.omega(n - 1);
  // U = sum_kk thetadot_kk u_load(:, kk) (load frame); ad_dd = a^T deltadot; pdd = (P delta)^T deltadot.
  Scalar Ux(0.0), Uy(0.0);
  for (int kk = 0; kk < n; ++kk) {
    Ux = Ux + data.thetadot(kk) * data.u_load(0, kk);
    Uy = Uy + data.thetadot(kk) * data.u_load(1, kk);
  }
  // rel_i = omega_i vc_i - V_i (world), accumulated over the links.
  Scalar Vx(0.0), Vy(0.0);
  for (int i = 0; i < n; ++i) {
    Vx = Vx + data.thetadot(i) * vj(0, i);
    Vy = Vy + data.thetadot(i) * vj(1, i);
    data.com_velocity_rel(0, i) = data.omega(i) * vc(0, i) - Vx;
    data.com_velocity_rel(1, i) = data.omega(i) * vc(1, i) - Vy;
  }
  for (int j = 0; j < n; ++j) {
    const Scalar djx = data.d_load(0, j), djy = data.d_load(1, j);
    Scalar s(0.0);
    for (int i = j; i < n; ++i) {
      const Scalar ex = pc(0, i) - pj(0, j), ey = pc(1, i) - pj(1, j);
      s = s + Scalar(model.link_mass()(i)) * (ex * data.com_velocity_rel(0, i) + ey * data.com_velocity_rel(1, i));
    }
    // Load terms of C(j, kk) summed with thetadot_kk (sum_kk thetadot_kk = w).
    s = s + M0 * (djx * Ux + djy * Uy) + w * (w * (F1 * djy - data.a_delta * djx) + djy * data.a_deltadot + data.dPdd) +
        F1 * Ux + data.a_delta * Uy;
    // Modal columns: sum_i C(j, n+i) deltadot_i = w (djy a^T deltadot + (P delta)^T deltadot).
    s = s + w * (djy * data.a_deltadot + data.dPdd);
    data.coriolis(j) = s;
  }
  for (int i = 0; i < m; ++i) data.coriolis(n + i) = data.a(i) * Ux - w * w * data.Pdelta(i);
}

/// g(q) = dU_g/dq into data.gravity (dim n+m, N m / N per modal unit);
/// requires forward_kinematics(q).
template <typename Scalar, int kN = -1>
void gravity_from_kinematics(const MagmasModel& model, MagmasData<Scalar>& data) {
  const int n = kN > 0 ? kN : model.n(), m = model.m();
  const MassMoments& mo = model.moments();
  const Scalar g(model.gravity()), M0(mo.mass), F1(mo.first);
  const auto& pj = data.joint_position;
  const auto& pc = data.com_position;
  const Scalar load_x = F1 * data.cos_l - data.a_delta * data.sin_l;
  for (int j = 0; j < n; ++j) {
    Scalar s = M0 * (pj(0, n) - pj(0, j)) + load_x;
    for (int i = j; i < n; ++i) s = s + Scalar(model.link_mass()(i)) * (pc(0, i) - pj(0, j));
    data.gravity(j) = g * s;
  }
  for (int i = 0; i < m; ++i) data.gravity(n + i) = g * data.cos_l * data.a(i);
}

/// Adds J_f(x)^T f to `tau` (dim n+m): the generalised force of a world-frame
/// force f = (fx, fy) (N) applied at load point x (m from the clamp, in
/// [0, L]); requires forward_kinematics(q). Uses data.phi_x.
template <typename Scalar, typename Derived>
void add_load_point_force_from_kinematics(const MagmasModel& model, MagmasData<Scalar>& data, double x,
                                          const std::type_identity_t<Scalar>& fx, const std::type_identity_t<Scalar>& fy, Eigen::MatrixBase<Derived>& tau) {
  const int n = model.n(), m = model.m();
  if (m > 0) model.beam().shape_row(x, data.phi_x);
  Scalar wx(0.0);
  for (int i = 0; i < m; ++i) wx = wx + Scalar(data.phi_x(i)) * data.delta(i);
  // f in the load frame.
  const Scalar flx = data.cos_l * fx + data.sin_l * fy, fly = data.cos_l * fy - data.sin_l * fx;
  const Scalar xs(x);
  for (int j = 0; j < n; ++j)
    tau(j) = tau(j) - (data.d_load(1, j) + wx) * flx + (data.d_load(0, j) + xs) * fly;
  for (int i = 0; i < m; ++i) tau(n + i) = tau(n + i) + Scalar(data.phi_x(i)) * fly;
}

/// B(q, theta_ar) into data.input_matrix ((n+m) x (n+k)); requires
/// forward_kinematics(q). theta_ar: absolute robot attitudes, rad, dim k.
template <typename Scalar, int kN = -1>
void input_matrix_from_kinematics(const MagmasModel& model, MagmasData<Scalar>& data,
                                  const ConstVectorRef<Scalar>& theta_ar) {
  const int n = kN > 0 ? kN : model.n(), m = model.m(), k = model.k();
  auto& B = data.input_matrix;  // joint-torque columns: [I; 0], set once by MagmasData
  for (int j = 0; j < k; ++j) {
    // Thrust direction in the load frame: [-sin; cos](theta_ar - theta_bar_l).
    Scalar sa, ca;
    sin_cos(Scalar(theta_ar(j)), sa, ca);
    const Scalar crel = ca * data.cos_l + sa * data.sin_l;  // cos(theta_ar - theta_bar_l)
    const Scalar srel = sa * data.cos_l - ca * data.sin_l;  // sin(theta_ar - theta_bar_l)
    Scalar wj(0.0);
    for (int i = 0; i < m; ++i) wj = wj + Scalar(model.phi_robot()(i, j)) * data.delta(i);
    const Scalar xj(model.robot_position()(j));
    for (int r = 0; r < n; ++r) B(r, n + j) = (data.d_load(1, r) + wj) * srel + (data.d_load(0, r) + xj) * crel;
    for (int i = 0; i < m; ++i) B(n + i, n + j) = Scalar(model.phi_robot()(i, j)) * crel;  // eq. (14)
  }
}

}  // namespace kin

/// M(q) into data.mass_matrix. q: dim n+m.
template <typename Scalar>
void compute_mass_matrix(const MagmasModel& model, MagmasData<Scalar>& data, const ConstVectorRef<Scalar>& q) {
  forward_kinematics(model, data, q);
  kin::mass_matrix_from_kinematics(model, data);
}

/// C(q, qdot) into data.coriolis_matrix and C qdot into data.coriolis.
template <typename Scalar>
void compute_coriolis(const MagmasModel& model, MagmasData<Scalar>& data, const ConstVectorRef<Scalar>& q,
                      const ConstVectorRef<Scalar>& qdot) {
  forward_kinematics(model, data, q, qdot);
  kin::coriolis_from_kinematics(model, data);
}

/// g(q) into data.gravity.
template <typename Scalar>
void compute_gravity(const MagmasModel& model, MagmasData<Scalar>& data, const ConstVectorRef<Scalar>& q) {
  forward_kinematics(model, data, q);
  kin::gravity_from_kinematics(model, data);
}

/// B(q, theta_ar) into data.input_matrix. theta_ar: dim k, rad (absolute).
template <typename Scalar>
void compute_input_matrix(const MagmasModel& model, MagmasData<Scalar>& data, const ConstVectorRef<Scalar>& q,
                          const ConstVectorRef<Scalar>& theta_ar) {
  forward_kinematics(model, data, q);
  detail::check_argument(theta_ar, model.k(), "compute_input_matrix", "theta_ar");
  kin::input_matrix_from_kinematics(model, data, theta_ar);
}

/// Generalised force J_f(x)^T f of a world-frame force f (N) at load point x
/// (m, in [0, L]) added to tau (dim n+m).
template <typename Scalar, typename Derived>
void add_load_point_force(const MagmasModel& model, MagmasData<Scalar>& data, const ConstVectorRef<Scalar>& q,
                          double x, const std::type_identity_t<Scalar>& fx, const std::type_identity_t<Scalar>& fy, Eigen::MatrixBase<Derived>& tau) {
  detail::check_load_point(model, x, "add_load_point_force");
  forward_kinematics(model, data, q);
  if (tau.size() != model.nq())
    throw NumericalError("add_load_point_force: argument 'tau' has size " + std::to_string(tau.size()) +
                         ", expected " + std::to_string(model.nq()));
  kin::add_load_point_force_from_kinematics(model, data, x, fx, fy, tau);
}

namespace kin {

/// data.rhs = B u + tau_ext - C qdot - g from the C qdot, g and B already in data (the last
/// step of soft_force_from_kinematics).
template <typename Scalar, int kN = -1>
void assemble_soft_force(const MagmasModel& model, MagmasData<Scalar>& data, const ConstVectorRef<Scalar>& u,
                         const ConstVectorRef<Scalar>& tau_ext) {
  const int n = kN > 0 ? kN : model.n(), nq = n + model.m(), nu = n + model.k();
  for (int r = 0; r < nq; ++r) {
    Scalar s = tau_ext(r) - data.coriolis(r) - data.gravity(r);
    if (r < n) s = s + u(r);  // B = [[I; 0], thrust columns]
    for (int c = n; c < nu; ++c) s = s + data.input_matrix(r, c) * u(c);
    data.rhs(r) = s;
  }
}

/// The right-hand side without the modal stiffness and damping,
/// data.rhs = B u + tau_ext - C qdot - g (dim n+m), leaving C qdot, g and B in
/// data; requires forward_kinematics(q, qdot). Sizes are the caller's to check.
template <typename Scalar, int kN = -1>
void soft_force_from_kinematics(const MagmasModel& model, MagmasData<Scalar>& data, const ConstVectorRef<Scalar>& u,
                                const ConstVectorRef<Scalar>& theta_ar, const ConstVectorRef<Scalar>& tau_ext) {
  kin::coriolis_vector_from_kinematics<Scalar, kN>(model, data);
  kin::gravity_from_kinematics<Scalar, kN>(model, data);
  kin::input_matrix_from_kinematics<Scalar, kN>(model, data, theta_ar);
  kin::assemble_soft_force<Scalar, kN>(model, data, u, tau_ext);
}

/// Structured solve: qddot = Mt^-1 data.rhs into `qddot` (dim n+m), where Mt is
/// M(q) with its modal block replaced by block's Pt (Pt = P: the mass matrix
/// itself, model.modal_block()); requires forward_kinematics(q) and
/// arm_mass_block_from_kinematics. Returns false if the Schur complement is not
/// positive definite (M is not). Cost O(n^3/6 + n m) (+ m^2 for a dense Pt),
/// against O((n+m)^3/6) for the dense Cholesky of M.
///
/// Derivation (dimensions in brackets). M = [A [n x n], Bm [n x m]; Bm^T, Pt [m x m]],
/// A = M_{th th}, and from mass_matrix_from_kinematics M_{th_j de_i} = d_jx a_i + b_i, so
///     Bm = W E^T,  W = [dx, 1_n] [n x 2],  E = [a, b] [m x 2],  dx_j = d_load(0, j):
/// the arm-modal coupling has rank <= 2 whatever m. Pt is constant (P = int Phi^T Phi dmu,
/// robots included; ~I but not assumed: ModalBlock measures it). With rhs = [r1 [n]; r2 [m]]
/// and qddot = [x [n]; y [m]], the modal rows give y = Pt^-1 (r2 - Bm^T x); putting it into
/// the arm rows:
///     S x = r1 - Bm Pt^-1 r2,   S = A - Bm Pt^-1 Bm^T = A - W G W^T,  G = E^T Pt^-1 E [2 x 2]
///     i.e. S_jk = A_jk - (g_aa dx_j dx_k + g_ab (dx_j + dx_k) + g_bb),
///          s_j  = r1_j - dx_j a^T z - b^T z,   z = Pt^-1 r2 [m],
///     y = z - Pt^-1 a (dx^T x) - Pt^-1 b (1^T x).
/// S is the Schur complement of the SPD block Pt in the SPD M, hence SPD (Cholesky, n x n).
/// G, Pt^-1 a, Pt^-1 b (and Pt^-1 when Pt is not diagonal) are constants of the model.
template <typename Scalar, int kN = -1, typename Out>
bool structured_solve_from_kinematics(const MagmasModel& model, MagmasData<Scalar>& data, const ModalBlock& block,
                                      Out&& qddot) {
  const int n = kN > 0 ? kN : model.n(), m = model.m();
  auto& z = data.modal_work;
  if (block.diagonal) {
    for (int i = 0; i < m; ++i) z(i) = Scalar(block.diag_inv(i)) * data.rhs(n + i);
  } else {
    for (int i = 0; i < m; ++i) z(i) = Scalar(0.0);
    for (int j = 0; j < m; ++j) {
      const Scalar rj = data.rhs(n + j);
      for (int i = 0; i < m; ++i) z(i) = z(i) + Scalar(block.inverse(i, j)) * rj;
    }
  }
  Scalar az(0.0), bz(0.0);
  for (int i = 0; i < m; ++i) {
    az = az + data.a(i) * z(i);
    bz = bz + data.b(i) * z(i);
  }
  const Scalar gaa(block.gaa), gab(block.gab), gbb(block.gbb);
  for (int j = 0; j < n; ++j) {
    const Scalar dxj = data.d_load(0, j);
    const Scalar cj = gaa * dxj + gab, ej = gab * dxj + gbb;  // row j of W G
    for (int kk = j; kk < n; ++kk) data.schur(j, kk) = data.mass_matrix(j, kk) - (cj * data.d_load(0, kk) + ej);
    data.schur_rhs(j) = data.rhs(j) - dxj * az - bz;
  }
  if (!ldlt_solve_in_place<kN>(data.schur, data.schur_factor, data.schur_rhs, qddot.head(n))) return false;
  Scalar dxx(0.0), sx(0.0);
  for (int j = 0; j < n; ++j) {
    dxx = dxx + data.d_load(0, j) * qddot(j);
    sx = sx + qddot(j);
  }
  for (int i = 0; i < m; ++i) qddot(n + i) = z(i) - Scalar(block.inv_a(i)) * dxx - Scalar(block.inv_b(i)) * sx;
  return true;
}

}  // namespace kin

namespace detail {

/// forward_dynamics with the arm dimension n fixed at compile time (kN > 0) or not (-1).
template <typename Scalar, int kN>
void forward_dynamics_n(const MagmasModel& model, MagmasData<Scalar>& data, const ConstVectorRef<Scalar>& q,
                        const ConstVectorRef<Scalar>& qdot, const ConstVectorRef<Scalar>& u,
                        const ConstVectorRef<Scalar>& theta_ar, const ConstVectorRef<Scalar>& tau_ext) {
  forward_kinematics<Scalar, kN>(model, data, q, qdot);
  detail::check_argument(u, model.nu(), "forward_dynamics", "u");
  detail::check_argument(theta_ar, model.k(), "forward_dynamics", "theta_ar");
  detail::check_argument(tau_ext, model.nq(), "forward_dynamics", "tau_ext");
  kin::arm_mass_block_from_kinematics<Scalar, kN>(model, data);
  kin::soft_force_from_kinematics<Scalar, kN>(model, data, u, theta_ar, tau_ext);
  const int n = kN > 0 ? kN : model.n(), m = model.m();
  for (int i = 0; i < m; ++i)
    data.rhs(n + i) = data.rhs(n + i) - Scalar(model.stiffness_diag()(i)) * q(n + i) -
                      Scalar(model.damping_diag()(i)) * qdot(n + i);
  if (!kin::structured_solve_from_kinematics<Scalar, kN>(model, data, model.modal_block(), data.qddot))
    throw NumericalError("forward_dynamics: the mass matrix M(q) is not positive definite");
}

}  // namespace detail

/// Forward dynamics: qddot = M^-1 (B u + tau_ext - C qdot - g - K q - D qdot)
/// into data.qddot (dim n+m), by the structured (Schur-complement) solve of
/// kin::structured_solve_from_kinematics. Also leaves C qdot, g, B in data, and
/// the arm block of M in the upper triangle of data.mass_matrix's top-left n x n
/// corner (not M itself: compute_mass_matrix builds it; not the matrix C:
/// compute_coriolis builds it).
/// q, qdot: dim n+m; u = [tau (N m, n); lambda (N, k)]; theta_ar: dim k, rad;
/// tau_ext: generalised external force, dim n+m (see add_load_point_force).
/// Throws NumericalError if M is not positive definite (impossible for a
/// validated model with finite q).
template <typename Scalar>
void forward_dynamics(const MagmasModel& model, MagmasData<Scalar>& data, const ConstVectorRef<Scalar>& q,
                      const ConstVectorRef<Scalar>& qdot, const ConstVectorRef<Scalar>& u,
                      const ConstVectorRef<Scalar>& theta_ar, const ConstVectorRef<Scalar>& tau_ext) {
  // Fixed-size paths (loops the compiler unrolls) for double and the usual arms; AD
  // scalars take the generic one (one instantiation each: their cost is in their arithmetic).
  if constexpr (std::is_same_v<Scalar, double>) {
    switch (model.n()) {
      case 2: return detail::forward_dynamics_n<Scalar, 2>(model, data, q, qdot, u, theta_ar, tau_ext);
      case 3: return detail::forward_dynamics_n<Scalar, 3>(model, data, q, qdot, u, theta_ar, tau_ext);
      case 4: return detail::forward_dynamics_n<Scalar, 4>(model, data, q, qdot, u, theta_ar, tau_ext);
      default: break;
    }
  }
  detail::forward_dynamics_n<Scalar, -1>(model, data, q, qdot, u, theta_ar, tau_ext);
}

/// The previous path of forward_dynamics, kept as the reference the structured
/// solve is tested against: the same right-hand side, M built in full and solved by a
/// dense unblocked Cholesky of dimension n+m. Leaves M in data.mass_matrix.
template <typename Scalar>
void forward_dynamics_dense(const MagmasModel& model, MagmasData<Scalar>& data, const ConstVectorRef<Scalar>& q,
                            const ConstVectorRef<Scalar>& qdot, const ConstVectorRef<Scalar>& u,
                            const ConstVectorRef<Scalar>& theta_ar, const ConstVectorRef<Scalar>& tau_ext) {
  forward_kinematics(model, data, q, qdot);
  detail::check_argument(u, model.nu(), "forward_dynamics_dense", "u");
  detail::check_argument(theta_ar, model.k(), "forward_dynamics_dense", "theta_ar");
  detail::check_argument(tau_ext, model.nq(), "forward_dynamics_dense", "tau_ext");
  kin::mass_matrix_from_kinematics(model, data);
  kin::soft_force_from_kinematics(model, data, u, theta_ar, tau_ext);
  const int n = model.n(), m = model.m();
  for (int i = 0; i < m; ++i)
    data.rhs(n + i) = data.rhs(n + i) - Scalar(model.stiffness_diag()(i)) * q(n + i) -
                      Scalar(model.damping_diag()(i)) * qdot(n + i);
  if (!cholesky_solve_in_place(data.mass_matrix, data.mass_factor, data.rhs, data.qddot))
    throw NumericalError("forward_dynamics_dense: the mass matrix M(q) is not positive definite");
}

/// forward_dynamics without external force.
template <typename Scalar>
void forward_dynamics(const MagmasModel& model, MagmasData<Scalar>& data, const ConstVectorRef<Scalar>& q,
                      const ConstVectorRef<Scalar>& qdot, const ConstVectorRef<Scalar>& u,
                      const ConstVectorRef<Scalar>& theta_ar) {
  forward_dynamics(model, data, q, qdot, u, theta_ar, ConstVectorRef<Scalar>(data.zero_force));
}

// ---------------------------------------------------------------------------
// Energies (J)
// ---------------------------------------------------------------------------

/// Kinetic energy T(q, qdot) of arm, load and robots, computed from the
/// velocities (an independent path from M: T = 1/2 qdot^T M qdot is a test).
template <typename Scalar>
Scalar kinetic_energy(const MagmasModel& model, MagmasData<Scalar>& data, const ConstVectorRef<Scalar>& q,
                      const ConstVectorRef<Scalar>& qdot) {
  forward_kinematics(model, data, q, qdot);
  const int n = model.n();
  const MassMoments& mo = model.moments();
  Scalar t(0.0);
  for (int i = 0; i < n; ++i) {
    const Scalar vx = data.com_velocity(0, i), vy = data.com_velocity(1, i);
    t = t + Scalar(model.link_mass()(i)) * (vx * vx + vy * vy) +
        Scalar(model.link_inertia()(i)) * data.omega(i) * data.omega(i);
  }
  // Load-frame velocity of a load point: ue + omega S r + e2 wdot, ue = R^T v_e.
  const Scalar ux = data.u_load(0, 0), uy = data.u_load(1, 0);  // base joint is fixed: u_0 = R^T v_e
  const Scalar w = data.omega(n - 1);
  const Scalar M0(mo.mass), F1(mo.first), F2(mo.second);
  Scalar bdd(0.0);
  for (int i = 0; i < model.m(); ++i) bdd = bdd + data.b(i) * data.deltadot(i);
  t = t + M0 * (ux * ux + uy * uy) + w * w * (F2 + data.dPd) + data.ddPdd +
      Scalar(2.0) * w * (uy * F1 - ux * data.a_delta) + Scalar(2.0) * uy * data.a_deltadot + Scalar(2.0) * w * bdd;
  return Scalar(0.5) * t;
}

/// Gravitational potential energy U_g(q) = g e2^T (sum m_i p_ci + int p_f dmu) (docs/paper-corrections.md C6).
template <typename Scalar>
Scalar potential_gravity(const MagmasModel& model, MagmasData<Scalar>& data, const ConstVectorRef<Scalar>& q) {
  forward_kinematics(model, data, q);
  const int n = model.n();
  const MassMoments& mo = model.moments();
  Scalar u(0.0);
  for (int i = 0; i < n; ++i) u = u + Scalar(model.link_mass()(i)) * data.com_position(1, i);
  u = u + Scalar(mo.mass) * data.joint_position(1, n) + Scalar(mo.first) * data.sin_l + data.cos_l * data.a_delta;
  return Scalar(model.gravity()) * u;
}

/// Elastic energy U_el = 1/2 delta^T K delta, K = diag(omega^2).
template <typename Derived>
typename Derived::Scalar potential_elastic(const MagmasModel& model, const Eigen::MatrixBase<Derived>& q) {
  using Scalar = typename Derived::Scalar;
  detail::check_argument(q, model.nq(), "potential_elastic", "q");
  Scalar u(0.0);
  for (int i = 0; i < model.m(); ++i)
    u = u + Scalar(model.stiffness_diag()(i)) * q(model.n() + i) * q(model.n() + i);
  return Scalar(0.5) * u;
}

// ---------------------------------------------------------------------------
// Kinematics queries
// ---------------------------------------------------------------------------

/// End-effector pose xi = (p_e (m, world), theta_bar_e (rad)).
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 1> end_effector_pose(const MagmasModel& model, MagmasData<Scalar>& data,
                                              const ConstVectorRef<Scalar>& q) {
  forward_kinematics(model, data, q);
  const int n = model.n();
  return Eigen::Matrix<Scalar, 3, 1>(data.joint_position(0, n), data.joint_position(1, n), data.theta_bar(n - 1));
}

/// J_xi (3 x n): xi_dot = J_xi theta_dot (Sec. IV-A), into `J`.
template <typename Scalar, typename Derived>
void end_effector_jacobian(const MagmasModel& model, MagmasData<Scalar>& data, const ConstVectorRef<Scalar>& q,
                           Eigen::MatrixBase<Derived>& J) {
  forward_kinematics(model, data, q);
  const int n = model.n();
  J.derived().resize(3, n);
  for (int j = 0; j < n; ++j) {
    J(0, j) = -(data.joint_position(1, n) - data.joint_position(1, j));
    J(1, j) = data.joint_position(0, n) - data.joint_position(0, j);
    J(2, j) = Scalar(1.0);
  }
}

/// Jdot_xi theta_dot (dim 3, m/s^2, m/s^2, rad/s^2): the velocity-product term of
/// xi_ddot = J_xi theta_ddot + Jdot_xi theta_dot (needed by eq. (12)).
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 1> end_effector_jacobian_dot_times_qdot(const MagmasModel& model, MagmasData<Scalar>& data,
                                                                  const ConstVectorRef<Scalar>& q,
                                                                  const ConstVectorRef<Scalar>& qdot) {
  forward_kinematics(model, data, q, qdot);
  const int n = model.n();
  Scalar ax(0.0), ay(0.0);
  for (int j = 0; j < n; ++j) {
    const Scalar thd = qdot(j);
    ax = ax - thd * (data.joint_velocity(1, n) - data.joint_velocity(1, j));
    ay = ay + thd * (data.joint_velocity(0, n) - data.joint_velocity(0, j));
  }
  return Eigen::Matrix<Scalar, 3, 1>(ax, ay, Scalar(0.0));
}

/// Position p_f(x) (m, world) of load point x (m from the clamp, in [0, L]).
template <typename Scalar>
Eigen::Matrix<Scalar, 2, 1> load_point_position(const MagmasModel& model, MagmasData<Scalar>& data,
                                                const ConstVectorRef<Scalar>& q, double x) {
  detail::check_load_point(model, x, "load_point_position");
  forward_kinematics(model, data, q);
  if (model.m() > 0) model.beam().shape_row(x, data.phi_x);
  Scalar wx(0.0);
  for (int i = 0; i < model.m(); ++i) wx = wx + Scalar(data.phi_x(i)) * data.delta(i);
  const Scalar xs(x);
  const int n = model.n();
  return Eigen::Matrix<Scalar, 2, 1>(data.joint_position(0, n) + data.cos_l * xs - data.sin_l * wx,
                                     data.joint_position(1, n) + data.sin_l * xs + data.cos_l * wx);
}

/// J_f(x) (2 x (n+m)): pdot_f(x) = J_f(x) qdot, eq. (9) (with R e2 Phi), into `J`.
template <typename Scalar, typename Derived>
void load_point_jacobian(const MagmasModel& model, MagmasData<Scalar>& data, const ConstVectorRef<Scalar>& q,
                         double x, Eigen::MatrixBase<Derived>& J) {
  detail::check_load_point(model, x, "load_point_jacobian");
  forward_kinematics(model, data, q);
  const int n = model.n(), m = model.m();
  J.derived().resize(2, n + m);
  if (m > 0) model.beam().shape_row(x, data.phi_x);
  Scalar wx(0.0);
  for (int i = 0; i < m; ++i) wx = wx + Scalar(data.phi_x(i)) * data.delta(i);
  const Scalar xs(x);
  for (int j = 0; j < n; ++j) {
    // R S (d_j + r): S (a, b) = (-b, a) in the load frame, then rotate.
    const Scalar lx = -(data.d_load(1, j) + wx), ly = data.d_load(0, j) + xs;
    J(0, j) = data.cos_l * lx - data.sin_l * ly;
    J(1, j) = data.sin_l * lx + data.cos_l * ly;
  }
  for (int i = 0; i < m; ++i) {
    J(0, n + i) = -data.sin_l * Scalar(data.phi_x(i));
    J(1, n + i) = data.cos_l * Scalar(data.phi_x(i));
  }
}

/// Tip deflection w(L) = Phi(L) delta (m, load frame y).
template <typename Derived>
typename Derived::Scalar tip_deflection(const MagmasModel& model, const Eigen::MatrixBase<Derived>& q) {
  using Scalar = typename Derived::Scalar;
  detail::check_argument(q, model.nq(), "tip_deflection", "q");
  Scalar w(0.0);
  for (int i = 0; i < model.m(); ++i) w = w + Scalar(model.phi_tip()(i)) * q(model.n() + i);
  return w;
}

/// Load-tip pose (x, y (m, world), angle (rad)) = (p_f(L), theta_bar_l + atan(w'(L))).
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 1> load_tip_pose(const MagmasModel& model, MagmasData<Scalar>& data,
                                          const ConstVectorRef<Scalar>& q) {
  using std::atan;
  const Eigen::Matrix<Scalar, 2, 1> p = load_point_position(model, data, q, model.load_length());
  Scalar slope(0.0);
  for (int i = 0; i < model.m(); ++i) slope = slope + Scalar(model.dphi_tip()(i)) * data.delta(i);
  return Eigen::Matrix<Scalar, 3, 1>(p(0), p(1), data.theta_bar_l + atan(slope));
}

/// Jacobian (1 x (n+m), as a vector) of the load-tip angle theta_bar_l + atan(w'(L)).
template <typename DerivedQ, typename Derived>
void tip_angle_jacobian(const MagmasModel& model, const Eigen::MatrixBase<DerivedQ>& q, Eigen::MatrixBase<Derived>& J) {
  using Scalar = typename DerivedQ::Scalar;
  detail::check_argument(q, model.nq(), "tip_angle_jacobian", "q");
  const int n = model.n(), m = model.m();
  J.derived().resize(n + m);
  Scalar slope(0.0);
  for (int i = 0; i < m; ++i) slope = slope + Scalar(model.dphi_tip()(i)) * q(n + i);
  const Scalar den = Scalar(1.0) / (Scalar(1.0) + slope * slope);
  for (int j = 0; j < n; ++j) J(j) = Scalar(1.0);
  for (int i = 0; i < m; ++i) J(n + i) = Scalar(model.dphi_tip()(i)) * den;
}

}  // namespace magmas
