// The size-generic MAGMaS point function (magmas_point_function.hpp) on a
// battery of systems, like Crocoddyl's action battery: n = 1..4 links, m = 0..5
// modes, k = 0..3 robots, each at random points. Independent values: central
// finite differences of the value (Jacobian, and second differences of w^T F
// for the Hessian), the Hessian's symmetry, and on a subset the nested forward
// AD (forward-over-forward), a second exact method.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>
#include <string>

#include "magmas/model/dynamics.hpp"
#include "magmas/ocp/magmas_point_function.hpp"
#include "magmas/ocp/numdiff_point_function.hpp"
#include "support/model_factory.hpp"

namespace magmas::ocp {
namespace {

struct Point {
  Eigen::VectorXd z, w;
};

/// A random point of a system of n links, m modes, k robots: angles and rates
/// O(1), modal amplitudes O(0.01), torques O(50 N m), thrusts about 10 N up.
Point random_point(std::mt19937& rng, int n, int m, int k, int nf) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  const int nq = n + m, nx = 2 * nq, nz = nx + n + 2 * k;
  Point p;
  p.z.resize(nz);
  for (int i = 0; i < nz; ++i) p.z(i) = uni(rng);
  p.z.segment(n, m) *= 0.01;
  p.z.segment(nq + n, m) *= 0.1;
  p.z.segment(nx, n) *= 50.0;
  for (int j = 0; j < k; ++j) {
    p.z(nx + n + 2 * j) = 3.0 * uni(rng);
    p.z(nx + n + 2 * j + 1) = 10.0 + 3.0 * uni(rng);
  }
  p.w.resize(nf);
  for (int o = 0; o < nf; ++o) p.w(o) = uni(rng);
  return p;
}

double max_abs(const Eigen::MatrixXd& A) { return A.size() ? A.cwiseAbs().maxCoeff() : 0.0; }

TEST(PointFunctionBattery, JacobianAndHessianMatchFiniteDifferencesOnEverySize) {
  std::mt19937 rng(20261216);
  int systems = 0;
  for (int n = 1; n <= 4; ++n)
    for (int m = 0; m <= 5; ++m)
      for (int k = 0; k <= 3; ++k) {
        const MagmasModel model = MagmasModel::build(testing::factory_system(n, m, k));
        auto pf = make_magmas_point_function(model, PlanWeights{}, Eigen::VectorXd::Constant(n, 150.0),
                                             Eigen::VectorXd::Constant(k, 30.0), Eigen::VectorXd::Zero(2 * k));
        const int nz = pf->nz(), nf = pf->nf();
        ASSERT_EQ(pf->nx(), 2 * (n + m));
        ASSERT_EQ(nz, 2 * (n + m) + n + 2 * k);
        ASSERT_EQ(nf, MagmasOutputs(model).size());
        NumDiffPointFunction fd(pf->clone());
        const std::string tag = "n = " + std::to_string(n) + ", m = " + std::to_string(m) + ", k = " + std::to_string(k);
        for (int trial = 0; trial < 2; ++trial) {
          const Point p = random_point(rng, n, m, k, nf);
          Eigen::VectorXd F(nf), Fj(nf), Fv(nf), Ff(nf);
          Eigen::MatrixXd J(nf, nz), Jj(nf, nz), Jf(nf, nz), H(nz, nz), Hf(nz, nz);
          pf->eval(p.z.data(), Fv.data());
          pf->jacobian(p.z.data(), Fj.data(), Jj.data());
          pf->hessian(p.z.data(), p.w.data(), F.data(), J.data(), H.data());
          fd.hessian(p.z.data(), p.w.data(), Ff.data(), Jf.data(), Hf.data());
          ASSERT_TRUE(F.allFinite() && J.allFinite() && H.allFinite()) << tag;
          // The three entry points agree on the value and the Jacobian.
          EXPECT_LT(max_abs(F - Fv), 1e-12 * std::max(1.0, max_abs(Fv))) << tag;
          EXPECT_LT(max_abs(F - Fj), 1e-12 * std::max(1.0, max_abs(Fv))) << tag;
          EXPECT_LT(max_abs(J - Jj), 1e-12 * std::max(1.0, max_abs(J))) << tag;
          // Central differences: O(h^2) truncation, O(eps/h) rounding.
          const double js = std::max(1.0, max_abs(J)), hs = std::max(1.0, max_abs(H));
          EXPECT_LT(max_abs(J - Jf), 1e-6 * js) << tag << ", trial " << trial;
          EXPECT_LT(max_abs(H - Hf), 1e-4 * hs) << tag << ", trial " << trial;
          EXPECT_LT(max_abs(H - H.transpose()), 1e-11 * hs) << tag;
          EXPECT_GT(max_abs(H), 1e-6) << tag << ": a non-trivial Hessian was compared";
        }
        ++systems;
      }
  EXPECT_EQ(systems, 96);
}

TEST(PointFunctionBattery, SecondOrderAdjointEqualsForwardOverForward) {
  std::mt19937 rng(5);
  for (auto [n, m, k] : {std::tuple{1, 0, 0}, std::tuple{2, 3, 2}, std::tuple{4, 1, 3}, std::tuple{3, 2, 1}}) {
    const MagmasModel model = MagmasModel::build(testing::factory_system(n, m, k));
    const Eigen::VectorXd tau = Eigen::VectorXd::Constant(n, 150.0), thr = Eigen::VectorXd::Constant(k, 30.0);
    auto adj = make_magmas_point_function(model, PlanWeights{}, tau, thr, Eigen::VectorXd::Zero(2 * k));
    auto fof = make_magmas_point_function(model, PlanWeights{}, tau, thr, Eigen::VectorXd::Zero(2 * k),
                                          HessianMethod::kForwardOverForward);
    const int nz = adj->nz(), nf = adj->nf();
    const Point p = random_point(rng, n, m, k, nf);
    Eigen::VectorXd F(nf), Fr(nf);
    Eigen::MatrixXd J(nf, nz), Jr(nf, nz), H(nz, nz), Hr(nz, nz);
    adj->hessian(p.z.data(), p.w.data(), F.data(), J.data(), H.data());
    fof->hessian(p.z.data(), p.w.data(), Fr.data(), Jr.data(), Hr.data());
    const double hs = std::max(1.0, max_abs(Hr));
    EXPECT_LT(max_abs(F - Fr), 1e-12 * std::max(1.0, max_abs(Fr)));
    EXPECT_LT(max_abs(J - Jr), 1e-11 * std::max(1.0, max_abs(Jr)));
    EXPECT_LT(max_abs(H - Hr), 1e-11 * hs) << "n = " << n << ", m = " << m << ", k = " << k;
  }
}

TEST(PointFunctionBattery, StateDerivativeIsTheModelsForwardDynamics) {
  // f(x, u) rows nq..nx-1 are lib's qddot with the thrusts as the external force
  // sum_j J_f(x_j)^T f_j; here compared with B(q, theta_ar) lambda of the model's
  // input matrix (a second route: thrust magnitudes and attitudes, eq. (11)/(14)).
  std::mt19937 rng(9);
  const MagmasModel model = MagmasModel::build(testing::factory_system(4, 3, 2));
  const int n = model.n(), m = model.m(), k = model.k(), nq = n + m, nx = 2 * nq;
  auto pf = make_magmas_point_function(model, PlanWeights{}, Eigen::VectorXd::Constant(n, 150.0),
                                       Eigen::VectorXd::Constant(k, 30.0), Eigen::VectorXd::Zero(2 * k));
  const Point p = random_point(rng, n, m, k, pf->nf());
  Eigen::VectorXd F(pf->nf());
  pf->eval(p.z.data(), F.data());
  Eigen::VectorXd q = p.z.head(nq), qd = p.z.segment(nq, nq), u(n + k), theta_ar(k);
  u.head(n) = p.z.segment(nx, n);
  for (int j = 0; j < k; ++j) {
    const double fx = p.z(nx + n + 2 * j), fy = p.z(nx + n + 2 * j + 1);
    u(n + j) = std::hypot(fx, fy);
    theta_ar(j) = std::atan2(-fx, fy);  // f = lambda [-sin; cos](theta_ar)
  }
  MagmasData<double> d(model);
  forward_dynamics(model, d, ConstVectorRef<double>(q), ConstVectorRef<double>(qd), ConstVectorRef<double>(u),
                   ConstVectorRef<double>(theta_ar), ConstVectorRef<double>(Eigen::VectorXd::Zero(nq)));
  EXPECT_LT((F.segment(nq, nq) - d.qddot).cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, d.qddot.cwiseAbs().maxCoeff()));
  EXPECT_LT((F.head(nq) - qd).cwiseAbs().maxCoeff(), 1e-15);
}

}  // namespace
}  // namespace magmas::ocp
