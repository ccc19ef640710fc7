// Tests of the planar MAGMaS model (magmas/model/dynamics.hpp), part 1: the battery of
// invariants and finite-difference consistency over every configuration of the factory
// (model_test_support.hpp). Every quantity is checked against an independent value:
// finite differences of another quantity (energies -> g, M; M -> Christoffel C), invariants
// (M SPD, Mdot - 2C skew, energy conservation), a quadrature of J_f^T J_f over the load.
// Part 2 (the independently coded rigid reference, the Euler-Bernoulli static deflection,
// errors) is test_magmas_model_reference.cpp: two units of one test program, compiled in
// parallel (build time).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Dense>
#include <boost/math/quadrature/gauss.hpp>
#include <cmath>
#include <random>
#include <unsupported/Eigen/AutoDiff>
#include <vector>

#include "magmas/model/dynamics.hpp"
#include "model_test_support.hpp"

namespace magmas {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using test::NamedConfig;

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------

MatrixXd mass_matrix(const MagmasModel& model, const VectorXd& q) {
  MagmasData<double> d(model);
  compute_mass_matrix(model, d, q);
  return d.mass_matrix;
}

double kinetic(const MagmasModel& model, const VectorXd& q, const VectorXd& qd) {
  MagmasData<double> d(model);
  return kinetic_energy(model, d, q, qd);
}

double total_energy(const MagmasModel& model, const VectorXd& q, const VectorXd& qd) {
  MagmasData<double> d(model);
  return kinetic_energy(model, d, q, qd) + potential_gravity(model, d, q) + potential_elastic(model, q);
}

VectorXd theta_ar_for(const MagmasModel& model, double base) {
  VectorXd t(model.k());
  for (int j = 0; j < model.k(); ++j) t(j) = base + 0.2 * j;
  return t;
}

class ModelBattery : public ::testing::TestWithParam<NamedConfig> {
 protected:
  void SetUp() override { model = MagmasModel::build(GetParam().config); }
  MagmasModel model;
};

// ---------------------------------------------------------------------------
// Invariants and finite-difference consistency, over every configuration
// ---------------------------------------------------------------------------

TEST_P(ModelBattery, MassMatrixSymmetricPositiveDefinite) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 25; ++trial) {
    const auto s = test::random_state(rng, model.n(), model.m());
    const MatrixXd M = mass_matrix(model, s.q);
    ASSERT_TRUE(M.allFinite());
    EXPECT_LT((M - M.transpose()).norm(), 1e-12 * M.norm());
    Eigen::SelfAdjointEigenSolver<MatrixXd> es(M);
    EXPECT_GT(es.eigenvalues().minCoeff(), 1e-6) << "trial " << trial;
  }
}

TEST_P(ModelBattery, MassMatrixIsHessianOfKineticEnergy) {
  // T is computed from the velocities (not from M); T is quadratic in qdot, so
  // the polarisation identity with unit steps is an exact second difference.
  std::mt19937 rng(12);
  const int nq = model.nq();
  for (int trial = 0; trial < 5; ++trial) {
    const auto s = test::random_state(rng, model.n(), model.m());
    const MatrixXd M = mass_matrix(model, s.q);
    MatrixXd H(nq, nq);
    for (int i = 0; i < nq; ++i)
      for (int j = 0; j < nq; ++j) {
        const VectorXd ei = VectorXd::Unit(nq, i), ej = VectorXd::Unit(nq, j);
        H(i, j) = kinetic(model, s.q, ei + ej) - kinetic(model, s.q, ei) - kinetic(model, s.q, ej);
        if (i == j) H(i, j) = 2.0 * kinetic(model, s.q, ei);
      }
    EXPECT_LT((H - M).norm(), 1e-10 * M.norm()) << "\nH=\n" << H << "\nM=\n" << M;
    EXPECT_NEAR(kinetic(model, s.q, s.qd), 0.5 * s.qd.dot(M * s.qd), 1e-10 * (1 + s.qd.dot(M * s.qd)));
  }
}

TEST_P(ModelBattery, GravityIsGradientOfPotential) {
  std::mt19937 rng(13);
  const double h = 1e-6;
  for (int trial = 0; trial < 5; ++trial) {
    const auto s = test::random_state(rng, model.n(), model.m());
    MagmasData<double> d(model);
    compute_gravity(model, d, s.q);
    const VectorXd g = d.gravity;
    for (int i = 0; i < model.nq(); ++i) {
      VectorXd qp = s.q, qm = s.q;
      qp(i) += h;
      qm(i) -= h;
      const double fd = (potential_gravity(model, d, qp) - potential_gravity(model, d, qm)) / (2 * h);
      EXPECT_NEAR(g(i), fd, 1e-6 * (1.0 + std::abs(fd))) << "component " << i;
    }
  }
}

TEST_P(ModelBattery, CoriolisIsChristoffelOfMassMatrix) {
  // C_kj = sum_i Gamma_ijk qdot_i, Gamma_ijk = 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k),
  // with dM/dq by central differences.
  std::mt19937 rng(14);
  const int nq = model.nq();
  const double h = 1e-5;
  for (int trial = 0; trial < 4; ++trial) {
    const auto s = test::random_state(rng, model.n(), model.m());
    std::vector<MatrixXd> dM(static_cast<std::size_t>(nq));
    for (int i = 0; i < nq; ++i) {
      VectorXd qp = s.q, qm = s.q;
      qp(i) += h;
      qm(i) -= h;
      dM[static_cast<std::size_t>(i)] = (mass_matrix(model, qp) - mass_matrix(model, qm)) / (2 * h);
    }
    auto D = [&](int i, int r, int c) { return dM[static_cast<std::size_t>(i)](r, c); };
    MatrixXd Cfd = MatrixXd::Zero(nq, nq);
    for (int kk = 0; kk < nq; ++kk)
      for (int j = 0; j < nq; ++j)
        for (int i = 0; i < nq; ++i) Cfd(kk, j) += 0.5 * (D(i, kk, j) + D(j, kk, i) - D(kk, i, j)) * s.qd(i);
    MagmasData<double> d(model);
    compute_coriolis(model, d, s.q, s.qd);
    EXPECT_LT((d.coriolis_matrix - Cfd).norm(), 1e-6 * (1.0 + Cfd.norm())) << "\nC=\n"
                                                                           << d.coriolis_matrix << "\nCfd=\n"
                                                                           << Cfd;
    EXPECT_LT((d.coriolis - Cfd * s.qd).norm(), 1e-6 * (1.0 + (Cfd * s.qd).norm()));
  }
}

TEST_P(ModelBattery, ForwardDynamicsCoriolisVectorEqualsMatrixTimesQdot) {
  // forward_dynamics uses the O(n^2) C qdot; compute_coriolis builds C first.
  std::mt19937 rng(15);
  MagmasData<double> d1(model), d2(model);
  const VectorXd u = VectorXd::Zero(model.nu());
  const VectorXd th = theta_ar_for(model, 0.7);
  for (int trial = 0; trial < 5; ++trial) {
    const auto s = test::random_state(rng, model.n(), model.m());
    compute_coriolis(model, d1, s.q, s.qd);
    const VectorXd Cqd = d1.coriolis_matrix * s.qd;
    forward_dynamics(model, d2, s.q, s.qd, u, th);
    EXPECT_LT((d2.coriolis - Cqd).norm(), 1e-12 * (1.0 + Cqd.norm())) << d2.coriolis.transpose() << "\n"
                                                                       << Cqd.transpose();
  }
}

TEST_P(ModelBattery, MdotMinusTwoCSkewAlongTrajectory) {
  // A short RK4 trajectory under gravity and a constant input; at each sample
  // Mdot (central difference along the motion) - 2C must be skew.
  std::mt19937 rng(15);
  auto s = test::random_state(rng, model.n(), model.m());
  MagmasData<double> d(model);
  VectorXd u = VectorXd::Constant(model.nu(), 1.0);
  const VectorXd th = theta_ar_for(model, 1.5);
  const double dt = 1e-3, h = 1e-6;
  auto f = [&](const VectorXd& q, const VectorXd& qd) {
    forward_dynamics(model, d, q, qd, u, th);
    return VectorXd(d.qddot);
  };
  for (int step = 0; step < 50; ++step) {
    if (step % 10 == 0) {
      const MatrixXd Mdot = (mass_matrix(model, s.q + h * s.qd) - mass_matrix(model, s.q - h * s.qd)) / (2 * h);
      compute_coriolis(model, d, s.q, s.qd);
      const MatrixXd N = Mdot - 2.0 * d.coriolis_matrix;
      EXPECT_LT((N + N.transpose()).norm(), 1e-6 * (1.0 + Mdot.norm())) << "step " << step;
    }
    const VectorXd k1v = f(s.q, s.qd), k1x = s.qd;
    const VectorXd k2v = f(s.q + 0.5 * dt * k1x, s.qd + 0.5 * dt * k1v), k2x = s.qd + 0.5 * dt * k1v;
    const VectorXd k3v = f(s.q + 0.5 * dt * k2x, s.qd + 0.5 * dt * k2v), k3x = s.qd + 0.5 * dt * k2v;
    const VectorXd k4v = f(s.q + dt * k3x, s.qd + dt * k3v), k4x = s.qd + dt * k3v;
    s.q += dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    s.qd += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
  }
}

TEST_P(ModelBattery, EnergyConservedWithoutInputAndDamping) {
  // Unforced, undamped: T + U_g + U_el is a first integral. RK4, dt = 2e-4 s, 0.4 s.
  SystemConfig c = GetParam().config;
  for (double& z : c.load.damping_ratio) z = 0.0;
  const MagmasModel mdl = MagmasModel::build(c);
  MagmasData<double> d(mdl);
  std::mt19937 rng(16);
  auto s = test::random_state(rng, mdl.n(), mdl.m());
  const VectorXd u = VectorXd::Zero(mdl.nu());
  const VectorXd th = theta_ar_for(mdl, 0.0);
  auto f = [&](const VectorXd& q, const VectorXd& qd) {
    forward_dynamics(mdl, d, q, qd, u, th);
    return VectorXd(d.qddot);
  };
  const double E0 = total_energy(mdl, s.q, s.qd);
  const double dt = 2e-4;
  for (int step = 0; step < 2000; ++step) {
    const VectorXd k1v = f(s.q, s.qd), k1x = s.qd;
    const VectorXd k2v = f(s.q + 0.5 * dt * k1x, s.qd + 0.5 * dt * k1v), k2x = s.qd + 0.5 * dt * k1v;
    const VectorXd k3v = f(s.q + 0.5 * dt * k2x, s.qd + 0.5 * dt * k2v), k3x = s.qd + 0.5 * dt * k2v;
    const VectorXd k4v = f(s.q + dt * k3x, s.qd + dt * k3v), k4x = s.qd + dt * k3v;
    s.q += dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    s.qd += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
  }
  const double E1 = total_energy(mdl, s.q, s.qd);
  const double T1 = kinetic(mdl, s.q, s.qd);
  EXPECT_GT(T1, 1e-3);  // it moved
  EXPECT_NEAR(E1, E0, 1e-6 * (1.0 + std::abs(E0) + T1));
}

TEST_P(ModelBattery, MassMatrixMatchesQuadratureOfLoadJacobians) {
  // Second method for the closed-form load integrals: M_load = int J_f^T J_f dmu
  // by Gauss-Legendre quadrature of J_f(x) (built from ModalBeam::shape) on each
  // segment between robots, plus m_k J_f(x_k)^T J_f(x_k). The arm part is
  // sum m_i Jc_i^T Jc_i + I_i a_i a_i^T with Jc_i from central differences of the CoM positions.
  std::mt19937 rng(17);
  const auto s = test::random_state(rng, model.n(), model.m());
  MagmasData<double> d(model);
  const int n = model.n(), nq = model.nq();
  const double L = model.load_length(), rhoA = model.load_rhoA();
  std::vector<double> cuts{0.0};
  for (int j = 0; j < model.k(); ++j) cuts.push_back(model.robot_position()(j));
  if (cuts.back() < L) cuts.push_back(L);
  MatrixXd Mq = MatrixXd::Zero(nq, nq);
  Eigen::Matrix<double, 2, Eigen::Dynamic> J(2, nq);
  for (int r = 0; r < nq; ++r)
    for (int c = 0; c < nq; ++c) {
      auto integrand = [&](double x) {
        load_point_jacobian(model, d, s.q, x, J);
        return rhoA * J.col(r).dot(J.col(c));
      };
      for (std::size_t sgm = 0; sgm + 1 < cuts.size(); ++sgm)
        Mq(r, c) += boost::math::quadrature::gauss<double, 30>::integrate(integrand, cuts[sgm], cuts[sgm + 1]);
    }
  for (int j = 0; j < model.k(); ++j) {
    load_point_jacobian(model, d, s.q, model.robot_position()(j), J);
    Mq += model.robot_mass()(j) * J.transpose() * J;
  }
  // Arm: CoM Jacobians by central differences of the CoM positions.
  const double h = 1e-6;
  for (int i = 0; i < n; ++i) {
    Eigen::Matrix<double, 2, Eigen::Dynamic> Jc(2, nq);
    for (int c = 0; c < nq; ++c) {
      VectorXd qp = s.q, qm = s.q;
      qp(c) += h;
      qm(c) -= h;
      forward_kinematics(model, d, qp);
      const Eigen::Vector2d pp = d.com_position.col(i);
      forward_kinematics(model, d, qm);
      Jc.col(c) = (pp - d.com_position.col(i)) / (2 * h);
    }
    VectorXd a = VectorXd::Zero(nq);
    a.head(i + 1).setOnes();
    Mq += model.link_mass()(i) * Jc.transpose() * Jc + model.link_inertia()(i) * a * a.transpose();
  }
  const MatrixXd M = mass_matrix(model, s.q);
  EXPECT_LT((M - Mq).norm(), 1e-7 * M.norm()) << "\nM=\n" << M << "\nquadrature=\n" << Mq;
}

TEST_P(ModelBattery, KinematicJacobiansMatchFiniteDifferences) {
  std::mt19937 rng(18);
  const auto s = test::random_state(rng, model.n(), model.m());
  MagmasData<double> d(model);
  const int n = model.n(), nq = model.nq();
  const double h = 1e-6;
  // J_f(x) against p_f(x).
  for (double x : {0.0, 0.37 * model.load_length(), model.load_length()}) {
    Eigen::Matrix<double, 2, Eigen::Dynamic> J;
    load_point_jacobian(model, d, s.q, x, J);
    for (int c = 0; c < nq; ++c) {
      VectorXd qp = s.q, qm = s.q;
      qp(c) += h;
      qm(c) -= h;
      const Eigen::Vector2d fd =
          (load_point_position(model, d, qp, x) - load_point_position(model, d, qm, x)) / (2 * h);
      EXPECT_LT((J.col(c) - fd).norm(), 1e-6) << "x " << x << " column " << c;
    }
  }
  // J_xi against xi, Jdot_xi qdot against d/dt (J_xi) qdot, tip angle Jacobian.
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jx, Jxp, Jxm;
  end_effector_jacobian(model, d, s.q, Jx);
  VectorXd Jt;
  tip_angle_jacobian(model, s.q, Jt);
  for (int c = 0; c < nq; ++c) {
    VectorXd qp = s.q, qm = s.q;
    qp(c) += h;
    qm(c) -= h;
    const Eigen::Vector3d fd = (end_effector_pose(model, d, qp) - end_effector_pose(model, d, qm)) / (2 * h);
    if (c < n) {
      EXPECT_LT((Jx.col(c) - fd).norm(), 1e-6) << "J_xi column " << c;
    } else {
      EXPECT_LT(fd.norm(), 1e-12);  // xi does not depend on delta
    }
    const double fa = (load_tip_pose(model, d, qp)(2) - load_tip_pose(model, d, qm)(2)) / (2 * h);
    EXPECT_NEAR(Jt(c), fa, 1e-6) << "tip angle column " << c;
  }
  end_effector_jacobian(model, d, s.q + h * s.qd, Jxp);
  end_effector_jacobian(model, d, s.q - h * s.qd, Jxm);
  const Eigen::Vector3d jdqd_fd = (Jxp - Jxm) / (2 * h) * s.qd.head(n);
  const Eigen::Vector3d jdqd = end_effector_jacobian_dot_times_qdot(model, d, s.q, s.qd);
  EXPECT_LT((jdqd - jdqd_fd).norm(), 1e-6 * (1 + jdqd.norm()));
  // Tip deflection and the tip point.
  const Eigen::Vector3d tip = load_tip_pose(model, d, s.q);
  const Eigen::Vector3d xi = end_effector_pose(model, d, s.q);
  const double thl = xi(2) + model.clamp_angle(), w = tip_deflection(model, s.q);
  const double L = model.load_length();
  EXPECT_NEAR(tip(0), xi(0) + std::cos(thl) * L - std::sin(thl) * w, 1e-12);
  EXPECT_NEAR(tip(1), xi(1) + std::sin(thl) * L + std::cos(thl) * w, 1e-12);
}

TEST_P(ModelBattery, InputMatrixIsJacobianTransposeOfThrustAndEq14) {
  std::mt19937 rng(19);
  const auto s = test::random_state(rng, model.n(), model.m());
  MagmasData<double> d(model);
  const int n = model.n(), m = model.m(), nq = model.nq();
  const VectorXd th = theta_ar_for(model, 1.9);
  compute_input_matrix(model, d, s.q, th);
  const MatrixXd B = d.input_matrix;
  EXPECT_EQ(B.rows(), nq);
  EXPECT_EQ(B.cols(), model.nu());
  EXPECT_LT((B.topLeftCorner(n, n) - MatrixXd::Identity(n, n)).norm(), 0.0 + 1e-15);
  EXPECT_LT(B.bottomLeftCorner(m, n).norm(), 1e-15);
  const double thl = end_effector_pose(model, d, s.q)(2) + model.clamp_angle();
  for (int j = 0; j < model.k(); ++j) {
    Eigen::Matrix<double, 2, Eigen::Dynamic> J;
    load_point_jacobian(model, d, s.q, model.robot_position()(j), J);
    const Eigen::Vector2d f(-std::sin(th(j)), std::cos(th(j)));
    EXPECT_LT((B.col(n + j) - J.transpose() * f).norm(), 1e-12);
    // Paper eq. (14): modal block Phi(x_j)^T cos(theta_ar - theta_bar_l).
    for (int i = 0; i < m; ++i)
      EXPECT_NEAR(B(n + i, n + j), model.beam().shape(i, model.robot_position()(j)) * std::cos(th(j) - thl), 1e-12);
    // and add_load_point_force gives the same column.
    VectorXd tau = VectorXd::Zero(nq);
    add_load_point_force(model, d, s.q, model.robot_position()(j), f(0), f(1), tau);
    EXPECT_LT((tau - B.col(n + j)).norm(), 1e-12);
  }
}

TEST_P(ModelBattery, AutoDiffJacobianOfForwardDynamicsMatchesFiniteDifferences) {
  using AD = Eigen::AutoDiffScalar<VectorXd>;
  using VectorXad = Eigen::Matrix<AD, Eigen::Dynamic, 1>;
  std::mt19937 rng(20);
  const auto s = test::random_state(rng, model.n(), model.m());
  const int nq = model.nq(), nu = model.nu(), k = model.k();
  const VectorXd u = test::random_vector(rng, nu, 3.0), th = theta_ar_for(model, 1.4);
  const int nx = 2 * nq + nu + k;
  VectorXd x(nx);
  x << s.q, s.qd, u, th;
  VectorXad xa(nx);
  for (int i = 0; i < nx; ++i) xa(i) = AD(x(i), nx, i);
  MagmasData<AD> da(model);
  const VectorXad qa = xa.segment(0, nq), qda = xa.segment(nq, nq), ua = xa.segment(2 * nq, nu),
                  tha = xa.segment(2 * nq + nu, k);
  forward_dynamics(model, da, qa, qda, ua, tha);
  MatrixXd Jad(nq, nx);
  for (int r = 0; r < nq; ++r) Jad.row(r) = da.qddot(r).derivatives().transpose();
  MagmasData<double> d(model);
  auto f = [&](const VectorXd& z) {
    forward_dynamics(model, d, z.segment(0, nq), z.segment(nq, nq), z.segment(2 * nq, nu), z.segment(2 * nq + nu, k));
    return VectorXd(d.qddot);
  };
  const VectorXd f0 = f(x);
  for (int r = 0; r < nq; ++r) EXPECT_NEAR(da.qddot(r).value(), f0(r), 1e-10 * (1 + std::abs(f0(r))));
  const double h = 1e-6;
  MatrixXd Jfd(nq, nx);
  for (int c = 0; c < nx; ++c) {
    VectorXd xp = x, xm = x;
    xp(c) += h;
    xm(c) -= h;
    Jfd.col(c) = (f(xp) - f(xm)) / (2 * h);
  }
  EXPECT_LT((Jad - Jfd).norm(), 1e-5 * (1.0 + Jfd.norm())) << "\nAD=\n" << Jad << "\nFD=\n" << Jfd;
}

// ---------------------------------------------------------------------------
// The structured (Schur-complement) forward dynamics against the old dense path
// ---------------------------------------------------------------------------

// A battery wider than battery_configs(): links 1..5, modes 1..30, robots 0..3, soft and
// stiff loads (EI x 1 .. x 1000), fixed seeds.
std::vector<NamedConfig> structured_battery() {
  std::vector<NamedConfig> out;
  const SystemConfig paper = paper_system();
  const int links[] = {1, 2, 3, 4, 5}, modes[] = {1, 2, 5, 10, 20, 30}, robots[] = {0, 1, 2, 3};
  const double stiffness[] = {1.0, 30.0, 1000.0};
  int i = 0;
  for (int n : links)
    for (int m : modes) {
      const int k = robots[i % 4];
      const double ei = stiffness[(i / 2) % 3];
      ++i;
      SystemConfig c = test::with_modes(paper, m, 0.01 * (i % 3));
      c.links.resize(static_cast<std::size_t>(n), paper.links.back());
      for (int j = 0; j < n; ++j) {
        c.links[static_cast<std::size_t>(j)].length = 0.6 / n + 0.1 * j;
        c.links[static_cast<std::size_t>(j)].com = 0.4 * c.links[static_cast<std::size_t>(j)].length;
        c.links[static_cast<std::size_t>(j)].mass = 1.0 + 0.5 * j;
      }
      c.load.EI *= ei;
      c.load.clamp_angle = 0.1 * (i % 5) - 0.2;
      c.aerial_robots.clear();
      for (int r = 0; r < k; ++r) c.aerial_robots.push_back(test::robot(0.5 + 0.3 * r, c.load.length * (0.3 + 0.3 * r)));
      out.push_back({"n" + std::to_string(n) + "_m" + std::to_string(m) + "_k" + std::to_string(k) + "_EIx" +
                         std::to_string(static_cast<int>(ei)),
                     c});
    }
  return out;
}

TEST(StructuredForwardDynamics, MatchesDenseCholeskyOnBattery) {
  std::mt19937 rng(41);
  int diagonal_blocks = 0, systems = 0;
  for (const auto& nc : structured_battery()) {
    const MagmasModel model = MagmasModel::build(nc.config);
    ++systems;
    // The identity assumption measured on the model's actual P: diagonal path only when
    // every off-diagonal entry is below the tolerance, and the measured value is P's.
    const MatrixXd& P = model.moments().phi_phi;
    const double off = (P - MatrixXd(P.diagonal().asDiagonal())).cwiseAbs().maxCoeff();
    EXPECT_DOUBLE_EQ(model.modal_block().max_offdiagonal, model.m() > 1 ? off : 0.0) << nc.name;
    EXPECT_EQ(model.modal_block().diagonal, off <= ModalBlock::kDiagonalTolerance * P.diagonal().minCoeff()) << nc.name;
    EXPECT_LT((P - MatrixXd::Identity(model.m(), model.m())).cwiseAbs().maxCoeff(), 1e-8) << nc.name;
    if (model.modal_block().diagonal) ++diagonal_blocks;
    MagmasData<double> ds(model), dd(model);
    for (int trial = 0; trial < 4; ++trial) {
      const auto s = test::random_state(rng, model.n(), model.m());
      const VectorXd u = test::random_vector(rng, model.nu(), 5.0), th = test::random_vector(rng, model.k(), 2.0),
                     f = test::random_vector(rng, model.nq(), 1.0);
      forward_dynamics(model, ds, s.q, s.qd, u, th, f);
      forward_dynamics_dense(model, dd, s.q, s.qd, u, th, f);
      const double scale = 1.0 + dd.qddot.cwiseAbs().maxCoeff();
      EXPECT_LT((ds.qddot - dd.qddot).cwiseAbs().maxCoeff(), 1e-12 * scale) << nc.name << " trial " << trial;
      // And against an independent dense solve of M qddot = rhs (Eigen's LLT of compute_mass_matrix).
      MagmasData<double> dm(model);
      compute_mass_matrix(model, dm, s.q);
      const VectorXd ref = dm.mass_matrix.llt().solve(dd.rhs);
      EXPECT_LT((ds.qddot - ref).cwiseAbs().maxCoeff(), 1e-12 * scale) << nc.name << " trial " << trial;
    }
  }
  EXPECT_EQ(systems, 30);
  RecordProperty("diagonal_modal_blocks", diagonal_blocks);
}

// The dense branch of the structured solve (a modal block that is not diagonal) and the
// modified blocks Pt = P + diag(extra) of the semi-implicit integrator: against Eigen's
// LLT of M with its modal block replaced.
TEST(StructuredForwardDynamics, DenseAndModifiedModalBlocksMatchLlt) {
  std::mt19937 rng(42);
  for (const auto& nc : structured_battery()) {
    const MagmasModel model = MagmasModel::build(nc.config);
    const int n = model.n(), m = model.m(), nq = model.nq();
    for (int variant = 0; variant < 2; ++variant) {
      MassMoments mo = model.moments();
      const VectorXd extra = (test::random_vector(rng, m, 1.0).array() + 1.0).matrix() * (variant == 0 ? 0.0 : 50.0);
      if (variant == 0 && m > 1) {  // a symmetric off-diagonal perturbation, still SPD
        const MatrixXd E = 0.002 * test::random_vector(rng, m * m, 1.0).reshaped(m, m);
        mo.phi_phi += E + E.transpose();
      }
      const ModalBlock block = ModalBlock::build(mo, extra);
      if (variant == 0 && m > 1) {
        EXPECT_FALSE(block.diagonal) << nc.name;
      }
      MagmasData<double> d(model);
      const auto s = test::random_state(rng, n, m);
      forward_kinematics(model, d, s.q, s.qd);
      compute_mass_matrix(model, d, s.q);
      MatrixXd Mt = d.mass_matrix;
      Mt.bottomRightCorner(m, m) = mo.phi_phi;
      Mt.bottomRightCorner(m, m).diagonal() += extra;
      d.rhs = test::random_vector(rng, nq, 10.0);
      VectorXd qdd(nq);
      ASSERT_TRUE(kin::structured_solve_from_kinematics(model, d, block, qdd)) << nc.name;
      const VectorXd ref = Mt.llt().solve(d.rhs);
      EXPECT_LT((qdd - ref).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + ref.cwiseAbs().maxCoeff())) << nc.name << " " << variant;
    }
  }
}

TEST(StructuredForwardDynamics, AutoDiffScalarMatchesDensePathWithDerivatives) {
  using AD = Eigen::AutoDiffScalar<VectorXd>;
  using VectorXad = Eigen::Matrix<AD, Eigen::Dynamic, 1>;
  std::mt19937 rng(43);
  const auto battery = structured_battery();
  for (std::size_t c = 0; c < battery.size(); c += 7) {
    const MagmasModel model = MagmasModel::build(battery[c].config);
    const int nq = model.nq(), nu = model.nu(), k = model.k(), nx = 2 * nq + nu + k;
    const auto s = test::random_state(rng, model.n(), model.m());
    const VectorXd u = test::random_vector(rng, nu, 5.0), th = test::random_vector(rng, k, 2.0);
    VectorXad q(nq), qd(nq), ua(nu), tha(k), f(nq);
    for (int i = 0; i < nq; ++i) {
      q(i) = AD(s.q(i), nx, i);
      qd(i) = AD(s.qd(i), nx, nq + i);
      f(i) = AD(0.0);
    }
    for (int i = 0; i < nu; ++i) ua(i) = AD(u(i), nx, 2 * nq + i);
    for (int i = 0; i < k; ++i) tha(i) = AD(th(i), nx, 2 * nq + nu + i);
    MagmasData<AD> ds(model), dd(model);
    forward_dynamics(model, ds, q, qd, ua, tha, f);
    forward_dynamics_dense(model, dd, q, qd, ua, tha, f);
    double scale = 1.0;  // the max-norm of qddot, as for double
    double gscale = 1.0;
    for (int r = 0; r < nq; ++r) {
      scale = std::max(scale, 1.0 + std::abs(dd.qddot(r).value()));
      gscale = std::max(gscale, 1.0 + dd.qddot(r).derivatives().cwiseAbs().maxCoeff());
    }
    for (int r = 0; r < nq; ++r) {
      EXPECT_NEAR(ds.qddot(r).value(), dd.qddot(r).value(), 1e-12 * scale) << battery[c].name;
      const VectorXd gs = ds.qddot(r).derivatives(), gd = dd.qddot(r).derivatives();
      ASSERT_EQ(gs.size(), gd.size());
      EXPECT_LT((gs - gd).cwiseAbs().maxCoeff(), 1e-11 * gscale) << battery[c].name << " row " << r;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Configs, ModelBattery, ::testing::ValuesIn(test::battery_configs()),
                         [](const ::testing::TestParamInfo<NamedConfig>& i) { return i.param.name; });

}  // namespace
}  // namespace magmas
