// ceres::Jet through the same templated MAGMaS dynamics: the Jacobian of the
// forward dynamics by Jet equals the one by Eigen::AutoDiffScalar (and the
// values equal the double evaluation). This is the path Ceres-based
// identification differentiates.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <random>
#include <unsupported/Eigen/AutoDiff>

#include "magmas/model/dynamics.hpp"
#include "model_test_support.hpp"

namespace magmas {
namespace {

TEST(JetDynamics, JacobianMatchesAutoDiffScalar) {
  constexpr int kN = 3, kM = 2, kK = 1, kNx = 2 * (kN + kM) + kN + kK + kK;  // q, qdot, u, theta_ar
  using Jet = ceres::Jet<double, kNx>;
  using AD = Eigen::AutoDiffScalar<Eigen::VectorXd>;
  const MagmasModel model = MagmasModel::build(paper_system());
  std::mt19937 rng(31);
  const auto s = test::random_state(rng, kN, kM);
  Eigen::VectorXd x(kNx);
  x << s.q, s.qd, test::random_vector(rng, kN + kK, 2.0), Eigen::VectorXd::Constant(kK, 1.3);
  const int nq = kN + kM, nu = kN + kK;

  Eigen::Matrix<Jet, Eigen::Dynamic, 1> xj(kNx);
  Eigen::Matrix<AD, Eigen::Dynamic, 1> xa(kNx);
  for (int i = 0; i < kNx; ++i) {
    xj(i) = Jet(x(i), i);
    xa(i) = AD(x(i), kNx, i);
  }
  MagmasData<Jet> dj(model);
  MagmasData<AD> da(model);
  MagmasData<double> dd(model);
  const Eigen::Matrix<Jet, Eigen::Dynamic, 1> qj = xj.head(nq), qdj = xj.segment(nq, nq), uj = xj.segment(2 * nq, nu),
                                              tj = xj.tail(kK);
  const Eigen::Matrix<AD, Eigen::Dynamic, 1> qa = xa.head(nq), qda = xa.segment(nq, nq), ua = xa.segment(2 * nq, nu),
                                             ta = xa.tail(kK);
  forward_dynamics(model, dj, qj, qdj, uj, tj);
  forward_dynamics(model, da, qa, qda, ua, ta);
  forward_dynamics(model, dd, x.head(nq), x.segment(nq, nq), x.segment(2 * nq, nu), x.tail(kK));
  for (int r = 0; r < nq; ++r) {
    EXPECT_NEAR(dj.qddot(r).a, dd.qddot(r), 1e-12 * (1 + std::abs(dd.qddot(r))));
    for (int c = 0; c < kNx; ++c)
      EXPECT_NEAR(dj.qddot(r).v(c), da.qddot(r).derivatives()(c), 1e-9 * (1 + std::abs(da.qddot(r).derivatives()(c))))
          << "row " << r << " column " << c;
  }
  // The structured solve (forward_dynamics) against the old dense Cholesky, values and derivatives.
  MagmasData<Jet> dj_dense(model);
  forward_dynamics_dense(model, dj_dense, qj, qdj, uj, tj, Eigen::Matrix<Jet, Eigen::Dynamic, 1>::Zero(nq).eval());
  for (int r = 0; r < nq; ++r) {
    EXPECT_NEAR(dj.qddot(r).a, dj_dense.qddot(r).a, 1e-12 * (1 + std::abs(dj_dense.qddot(r).a)));
    for (int c = 0; c < kNx; ++c)
      EXPECT_NEAR(dj.qddot(r).v(c), dj_dense.qddot(r).v(c), 1e-11 * (1 + std::abs(dj_dense.qddot(r).v(c))));
  }
  // Energies through Jet too.
  const Jet T = kinetic_energy(model, dj, qj, qdj);
  EXPECT_NEAR(T.a, kinetic_energy(model, dd, x.head(nq), x.segment(nq, nq)), 1e-12);
}

}  // namespace
}  // namespace magmas
