// Tests of the planar MAGMaS model (magmas/model/dynamics.hpp), part 2: an independently
// coded rigid reference (arm + rigid bar + point masses), the Euler-Bernoulli static
// deflection of a clamped beam with a tip mass, argument errors and constants. Part 1 (the
// battery over every configuration) is test_magmas_model.cpp.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Dense>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <unsupported/Eigen/AutoDiff>
#include <vector>

#include "magmas/core/error.hpp"
#include "magmas/model/dynamics.hpp"
#include "model_test_support.hpp"

namespace magmas {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// ---------------------------------------------------------------------------
// Independent rigid reference: arm + rigid bar + point masses
// ---------------------------------------------------------------------------

// A planar chain of rigid bodies, each fixed to the frame of one joint: body b
// is attached after joint `joint`, has mass, inertia about its CoM, and its CoM
// at `offset` in its own frame (rotated by `angle` from the joint's link). Coded
// from T = sum 1/2 m |v|^2 + 1/2 I w^2 with CoM Jacobians by automatic
// differentiation of the positions and the Euler-Lagrange velocity terms
// c = Mdot thd - dT/dth by central differences of M (no formula shared with the model).
struct RigidChain {
  std::vector<double> link_length;
  struct Body {
    int joint;
    double mass, inertia, angle;
    Eigen::Vector2d offset;
    bool at_link_end;  // offset from the distal end of the joint's link (load, robots) or its start (links)
  };
  std::vector<Body> bodies;
  double gravity = 9.81;

  template <typename T>
  Eigen::Matrix<T, 2, 1> position(const Eigen::Matrix<T, Eigen::Dynamic, 1>& th, const Body& b) const {
    using std::cos;
    using std::sin;
    T px(0.0), py(0.0), a(0.0);
    for (int i = 0; i <= b.joint; ++i) {
      a = a + th(i);
      if (i < b.joint || b.at_link_end) {
        px = px + link_length[static_cast<std::size_t>(i)] * cos(a);
        py = py + link_length[static_cast<std::size_t>(i)] * sin(a);
      }
    }
    const T ab = a + b.angle;
    return Eigen::Matrix<T, 2, 1>(px + cos(ab) * b.offset(0) - sin(ab) * b.offset(1),
                                  py + sin(ab) * b.offset(0) + cos(ab) * b.offset(1));
  }
  MatrixXd jacobian(const VectorXd& th, const Body& b) const {
    using AD = Eigen::AutoDiffScalar<VectorXd>;
    const int n = static_cast<int>(th.size());
    Eigen::Matrix<AD, Eigen::Dynamic, 1> ta(n);
    for (int i = 0; i < n; ++i) ta(i) = AD(th(i), n, i);
    const Eigen::Matrix<AD, 2, 1> p = position(ta, b);
    MatrixXd J(2, n);
    J.row(0) = p(0).derivatives().transpose();
    J.row(1) = p(1).derivatives().transpose();
    return J;
  }
  MatrixXd mass(const VectorXd& th) const {
    const int n = static_cast<int>(th.size());
    MatrixXd M = MatrixXd::Zero(n, n);
    for (const auto& b : bodies) {
      const MatrixXd J = jacobian(th, b);
      VectorXd a = VectorXd::Zero(n);
      a.head(b.joint + 1).setOnes();
      M += b.mass * J.transpose() * J + b.inertia * a * a.transpose();
    }
    return M;
  }
  VectorXd gravity_vector(const VectorXd& th) const {
    VectorXd g = VectorXd::Zero(th.size());
    for (const auto& b : bodies) g += gravity * b.mass * jacobian(th, b).row(1).transpose();
    return g;
  }
  VectorXd bias(const VectorXd& th, const VectorXd& thd) const {
    const double h = 1e-5;
    const int n = static_cast<int>(th.size());
    const MatrixXd Mdot = (mass(th + h * thd) - mass(th - h * thd)) / (2 * h);
    VectorXd dT(n);
    for (int i = 0; i < n; ++i) {
      VectorXd p = th, mth = th;
      p(i) += h;
      mth(i) -= h;
      dT(i) = 0.5 * thd.dot((mass(p) - mass(mth)) / (2 * h) * thd);
    }
    return Mdot * thd - dT;
  }
};

RigidChain rigid_reference(const SystemConfig& c) {
  RigidChain r;
  r.gravity = c.gravity;
  const int n = c.n();
  for (const auto& l : c.links) r.link_length.push_back(l.length);
  for (int i = 0; i < n; ++i) {
    const auto& l = c.links[static_cast<std::size_t>(i)];
    r.bodies.push_back({i, l.mass, l.inertia, 0.0, Eigen::Vector2d(l.com, 0.0), false});
  }
  const double L = c.load.length, mb = c.load.rhoA * L;
  r.bodies.push_back({n - 1, mb, mb * L * L / 12.0, c.load.clamp_angle, Eigen::Vector2d(L / 2, 0.0), true});
  for (const auto& a : c.aerial_robots)
    r.bodies.push_back({n - 1, a.mass, 0.0, c.load.clamp_angle, Eigen::Vector2d(a.position, 0.0), true});
  return r;
}

TEST(RigidLimit, ArmBlocksAtZeroDeflectionMatchRigidReference) {
  // At delta = deltadot = 0 the theta blocks of M, C qdot, g and B are those of
  // the rigid arm + bar + point masses, for any EI.
  for (const auto& nc : test::battery_configs()) {
    const MagmasModel model = MagmasModel::build(nc.config);
    const RigidChain ref = rigid_reference(nc.config);
    const int n = model.n();
    std::mt19937 rng(21);
    for (int trial = 0; trial < 3; ++trial) {
      VectorXd q = VectorXd::Zero(model.nq()), qd = VectorXd::Zero(model.nq());
      q.head(n) = test::random_vector(rng, n, 1.5);
      qd.head(n) = test::random_vector(rng, n, 1.0);
      MagmasData<double> d(model);
      compute_mass_matrix(model, d, q);
      const MatrixXd Mref = ref.mass(q.head(n));
      EXPECT_LT((d.mass_matrix.topLeftCorner(n, n) - Mref).norm(), 1e-7 * Mref.norm()) << nc.name;
      compute_coriolis(model, d, q, qd);
      const VectorXd cref = ref.bias(q.head(n), qd.head(n));
      EXPECT_LT((d.coriolis.head(n) - cref).norm(), 1e-5 * (1 + cref.norm())) << nc.name;
      compute_gravity(model, d, q);
      const VectorXd gref = ref.gravity_vector(q.head(n));
      EXPECT_LT((d.gravity.head(n) - gref).norm(), 1e-7 * gref.norm()) << nc.name;
    }
  }
}

TEST(RigidLimit, StiffLoadSimulationMatchesRigidReference) {
  // EI = 1e6 N m^2 (first frequency ~ 70 Hz with the 1 kg robot) with critical
  // modal damping: the flexible model follows the rigid one up to the quasi-static
  // deflection O(g / omega^2). Free fall of the arm from rest for 0.3 s, RK4.
  SystemConfig c = test::with_modes(paper_system(), 2, 1.0);
  c.load.EI = 1e6;
  const MagmasModel model = MagmasModel::build(c);
  const RigidChain ref = rigid_reference(c);
  const int n = model.n(), nq = model.nq();
  MagmasData<double> d(model);
  const VectorXd u = VectorXd::Zero(model.nu()), th = VectorXd::Constant(model.k(), std::numbers::pi / 2);
  VectorXd q = VectorXd::Zero(nq), qd = VectorXd::Zero(nq);
  q.head(n) << 0.6, -0.4, -0.3;
  // Start on the static deflection of the initial pose (K delta = -g_delta) to avoid a transient.
  compute_gravity(model, d, q);
  for (int i = 0; i < model.m(); ++i) q(n + i) = -d.gravity(n + i) / model.stiffness_diag()(i);
  VectorXd qr = q.head(n), qdr = VectorXd::Zero(n);
  auto f = [&](const VectorXd& x, const VectorXd& v) {
    forward_dynamics(model, d, x, v, u, th);
    return VectorXd(d.qddot);
  };
  auto fr = [&](const VectorXd& x, const VectorXd& v) {
    return VectorXd(ref.mass(x).llt().solve(-ref.bias(x, v) - ref.gravity_vector(x)));
  };
  const double dt_flex = 2e-5, dt_rigid = 1e-3, T = 0.3;
  // Classical RK4 on (x, v), v' = acc(x, v), over T (the same scheme for both models).
  auto rk4 = [T](auto&& acc, VectorXd& x, VectorXd& v, double dt) {
    for (int step = 0; step < static_cast<int>(std::lround(T / dt)); ++step) {
      const VectorXd k1v = acc(x, v), k1x = v;
      const VectorXd k2v = acc(x + 0.5 * dt * k1x, v + 0.5 * dt * k1v), k2x = v + 0.5 * dt * k1v;
      const VectorXd k3v = acc(x + 0.5 * dt * k2x, v + 0.5 * dt * k2v), k3x = v + 0.5 * dt * k2v;
      const VectorXd k4v = acc(x + dt * k3x, v + dt * k3v), k4x = v + dt * k3v;
      x += dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
      v += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
  };
  rk4(f, q, qd, dt_flex);
  rk4(fr, qr, qdr, dt_rigid);
  EXPECT_GT((qr - Eigen::Vector3d(0.6, -0.4, -0.3)).norm(), 0.1);  // it fell noticeably
  EXPECT_LT((q.head(n) - qr).norm(), 1e-3) << "flexible " << q.head(n).transpose() << " rigid " << qr.transpose();
  EXPECT_LT(std::abs(tip_deflection(model, q)), 1e-3);
}

// ---------------------------------------------------------------------------
// Static deflection of the clamped horizontal load (Euler-Bernoulli)
// ---------------------------------------------------------------------------

double static_tip_deflection(int modes) {
  // Arm and load horizontal (theta = 0, clamp_angle = 0); arm held by torques
  // equal to its gravity; K delta = -g_delta.
  SystemConfig c = test::with_modes(paper_system(), modes);
  const MagmasModel model = MagmasModel::build(c);
  MagmasData<double> d(model);
  VectorXd q = VectorXd::Zero(model.nq());
  compute_gravity(model, d, q);
  for (int i = 0; i < model.m(); ++i) q(model.n() + i) = -d.gravity(model.n() + i) / model.stiffness_diag()(i);
  // Check the equilibrium through forward dynamics: with tau = g_theta and no thrust, qddot = 0.
  VectorXd u = VectorXd::Zero(model.nu());
  compute_gravity(model, d, q);
  u.head(model.n()) = d.gravity.head(model.n());
  forward_dynamics(model, d, q, VectorXd::Zero(model.nq()), u, VectorXd::Constant(model.k(), std::numbers::pi / 2));
  EXPECT_LT(d.qddot.norm(), 1e-9);
  return tip_deflection(model, q);
}

TEST(StaticDeflection, ClampedLoadUnderGravityMatchesBeamTheory) {
  const SystemConfig c = paper_system();
  const double L = c.load.length, EI = c.load.EI, rhoA = c.load.rhoA, g = c.gravity;
  const double mt = c.aerial_robots[0].mass;
  const double exact = -(rhoA * g * std::pow(L, 4) / 8.0 + mt * g * std::pow(L, 3) / 3.0) / EI;
  const double w8 = static_tip_deflection(8), w2 = static_tip_deflection(2);
  // Modal truncation: the static deflection converges like sum_{i>m} 1/omega_i^2.
  EXPECT_NEAR(w8, exact, 2e-4 * std::abs(exact)) << "8 modes";
  EXPECT_NEAR(w2, exact, 1e-2 * std::abs(exact)) << "2 modes";
  EXPECT_LT(std::abs(w8 - exact), std::abs(w2 - exact) + 1e-15);
}

// ---------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------

TEST(Errors, WrongSizesAndNonFiniteValuesThrowNamingTheArgument) {
  const MagmasModel model = MagmasModel::build(paper_system());
  MagmasData<double> d(model);
  const VectorXd q = VectorXd::Zero(model.nq()), u = VectorXd::Zero(model.nu()), th = VectorXd::Zero(model.k());
  auto message_of = [](const std::function<void()>& f) -> std::string {
    try {
      f();
    } catch (const NumericalError& e) {
      return e.what();
    }
    return "(no NumericalError)";
  };
  EXPECT_NE(message_of([&] { compute_mass_matrix(model, d, VectorXd::Zero(4)); }).find("'q' has size 4, expected 5"),
            std::string::npos);
  VectorXd qn = q;
  qn(3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message_of([&] { compute_gravity(model, d, qn); }).find("'q[3]'"), std::string::npos);
  EXPECT_NE(message_of([&] { forward_dynamics(model, d, q, qn, u, th); }).find("'qdot[3]'"), std::string::npos);
  EXPECT_NE(message_of([&] { forward_dynamics(model, d, q, q, VectorXd::Zero(3), th); }).find("'u' has size 3"),
            std::string::npos);
  EXPECT_NE(message_of([&] { forward_dynamics(model, d, q, q, u, VectorXd::Zero(2)); }).find("'theta_ar'"),
            std::string::npos);
  EXPECT_NE(message_of([&] { (void)load_point_position(model, d, q, 3.0); }).find("outside [0, L"),
            std::string::npos);
  SystemConfig bad = paper_system();
  bad.load.EI = -1.0;
  EXPECT_THROW(MagmasModel::build(bad), InputError);
}

TEST(Model, ConstantsFromConfig) {
  const MagmasModel model = MagmasModel::build(paper_system());
  EXPECT_EQ(model.n(), 3);
  EXPECT_EQ(model.m(), 2);
  EXPECT_EQ(model.k(), 1);
  // The modal mass block is P = int phi phi^T dmu = identity (docs/paper-corrections.md C5).
  EXPECT_LT((model.moments().phi_phi - MatrixXd::Identity(2, 2)).norm(), 1e-8);
  // docs/paper-corrections.md C8: about 0.472 Hz and 6.393 Hz with the 1 kg robot at the tip.
  EXPECT_NEAR(model.omega()(0) / (2 * std::numbers::pi), 0.472, 5e-3);
  EXPECT_NEAR(model.omega()(1) / (2 * std::numbers::pi), 6.393, 5e-3);
  EXPECT_NEAR(model.moments().mass, 0.205 * 2.5 + 1.0, 1e-12);
  const MatrixXd K = model.stiffness_matrix();
  EXPECT_DOUBLE_EQ(K(3, 3), model.omega()(0) * model.omega()(0));
  EXPECT_DOUBLE_EQ(K(0, 0), 0.0);
}

}  // namespace
}  // namespace magmas
