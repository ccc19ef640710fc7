// The taped second-order adjoint (second_order_adjoint.hpp) against closed-form
// Hessians of every primitive, and on the MAGMaS point function against the
// independent nested forward AD (forward-over-forward) and central differences.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "magmas/io/system_file.hpp"
#include "magmas/ocp/magmas_plan.hpp"
#include "magmas/ocp/numdiff_point_function.hpp"
#include "magmas/ocp/point_function.hpp"

namespace magmas::ocp {
namespace {

/// Uses every primitive of AdjointScalar: F0 = sin(a) b / c + sqrt(a^2 + b^2),
/// F1 = atan2(b, a) cos(c) - exp(a b) + log(c), F2 = a (constant-free, linear).
struct AllOps {
  template <class S>
  void operator()(const Eigen::Matrix<S, Eigen::Dynamic, 1>& z, Eigen::Matrix<S, Eigen::Dynamic, 1>& F) const {
    using std::atan2;
    using std::cos;
    using std::exp;
    using std::log;
    using std::sin;
    using std::sqrt;
    const S a = z(0), b = z(1), c = z(2);
    F(0) = sin(a) * b / c + sqrt(a * a + b * b);
    F(1) = atan2(b, a) * cos(c) - exp(a * b) + log(c) - S(2.0) * (-b);
    F(2) = a;
  }
};

/// Closed-form Hessians of F0 and F1 above.
Eigen::Matrix3d hessian_f0(double a, double b, double c) {
  const double r = std::hypot(a, b), r3 = r * r * r;
  Eigen::Matrix3d H;
  H(0, 0) = -std::sin(a) * b / c + b * b / r3;
  H(1, 1) = a * a / r3;
  H(2, 2) = 2.0 * std::sin(a) * b / (c * c * c);
  H(0, 1) = H(1, 0) = std::cos(a) / c - a * b / r3;
  H(0, 2) = H(2, 0) = -std::cos(a) * b / (c * c);
  H(1, 2) = H(2, 1) = -std::sin(a) / (c * c);
  return H;
}
Eigen::Matrix3d hessian_f1(double a, double b, double c) {
  const double r2 = a * a + b * b, r4 = r2 * r2, th = std::atan2(b, a), e = std::exp(a * b);
  const double t_a = -b / r2, t_b = a / r2;                                            // d atan2(b, a)
  const double t_aa = 2.0 * a * b / r4, t_bb = -2.0 * a * b / r4, t_ab = (b * b - a * a) / r4;
  Eigen::Matrix3d H;
  H(0, 0) = t_aa * std::cos(c) - b * b * e;
  H(1, 1) = t_bb * std::cos(c) - a * a * e;
  H(2, 2) = -th * std::cos(c) - 1.0 / (c * c);
  H(0, 1) = H(1, 0) = t_ab * std::cos(c) - (1.0 + a * b) * e;
  H(0, 2) = H(2, 0) = -t_a * std::sin(c);
  H(1, 2) = H(2, 1) = -t_b * std::sin(c);
  return H;
}

TEST(SecondOrderAdjoint, PrimitivesMatchClosedFormHessians) {
  AdPointFunction<AllOps> f(AllOps{}, 1, 2, 3);
  AdPointFunction<AllOps> fof(AllOps{}, 1, 2, 3, HessianMethod::kForwardOverForward);
  EXPECT_EQ(f.tangent_capacity(), 4);  // nz = 3 in the smallest fixed capacity
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Vector3d z(uni(rng), uni(rng), 1.5 + uni(rng) * 0.5);
    const Eigen::Vector3d w(0.7 + uni(rng), -1.3 + uni(rng), 2.0);
    Eigen::Vector3d F;
    Eigen::Matrix3d J, H;
    f.hessian(z.data(), w.data(), F.data(), J.data(), H.data());
    const Eigen::Matrix3d expected = w(0) * hessian_f0(z(0), z(1), z(2)) + w(1) * hessian_f1(z(0), z(1), z(2));
    EXPECT_LT((H - expected).cwiseAbs().maxCoeff(), 1e-12) << "trial " << trial << "\n" << H << "\n" << expected;
    // jacobian() alone gives the same rows; nested forward AD the same J and H.
    Eigen::Vector3d F1, F2;
    Eigen::Matrix3d J1, J2, H2;
    f.jacobian(z.data(), F1.data(), J1.data());
    EXPECT_LT((J - J1).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((F - F1).cwiseAbs().maxCoeff(), 1e-15);
    fof.hessian(z.data(), w.data(), F2.data(), J2.data(), H2.data());
    EXPECT_LT((J - J2).cwiseAbs().maxCoeff(), 1e-13);
    EXPECT_LT((H - H2).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_EQ(J(2, 0), 1.0);
  }
}

TEST(SecondOrderAdjoint, ConstantOutputsAndNoActiveTape) {
  // A variable operation with no active tape is a programming error, reported.
  EXPECT_THROW(AdjointScalar::input(1.0), std::logic_error);
  // Constants never touch a tape.
  const AdjointScalar c = sin(AdjointScalar(0.5)) * AdjointScalar(2.0);
  EXPECT_EQ(c.index(), -1);
  EXPECT_DOUBLE_EQ(c.value(), 2.0 * std::sin(0.5));
}

TEST(SecondOrderAdjoint, MagmasPointMatchesForwardOverForwardAndFiniteDifferences) {
  const SystemConfig cfg = io::load_system(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  const MagmasModel model = MagmasModel::build(cfg);
  const Eigen::VectorXd tau_max = Eigen::VectorXd::Constant(3, 150.0), thrust_max = Eigen::VectorXd::Constant(1, 30.0);
  const Eigen::Vector2d fs(-1.0, 12.0);
  auto adj = make_magmas_point_function(model, PlanWeights{}, tau_max, thrust_max, fs);
  auto fof = make_magmas_point_function(model, PlanWeights{}, tau_max, thrust_max, fs, HessianMethod::kForwardOverForward);
  NumDiffPointFunction fd(fof->clone());
  const int nz = adj->nz(), nf = adj->nf();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int trial = 0; trial < 3; ++trial) {
    Eigen::VectorXd z(nz), w(nf), F(nf), Fr(nf), Ff(nf);
    for (int i = 0; i < nz; ++i) z(i) = uni(rng);
    z.segment(3, 2) *= 0.02;     // modal amplitudes
    z.segment(10, 3) *= 50.0;    // torques, N m
    z(13) = 3.0 * uni(rng);      // thrust force, N
    z(14) = 12.0 + 3.0 * uni(rng);
    for (int o = 0; o < nf; ++o) w(o) = uni(rng);
    Eigen::MatrixXd J(nf, nz), Jr(nf, nz), Jf(nf, nz), H(nz, nz), Hr(nz, nz), Hf(nz, nz);
    adj->hessian(z.data(), w.data(), F.data(), J.data(), H.data());
    fof->hessian(z.data(), w.data(), Fr.data(), Jr.data(), Hr.data());
    fd.hessian(z.data(), w.data(), Ff.data(), Jf.data(), Hf.data());
    const double scale = std::max(1.0, Hr.cwiseAbs().maxCoeff());
    EXPECT_LT((F - Fr).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, Fr.cwiseAbs().maxCoeff()));
    EXPECT_LT((J - Jr).cwiseAbs().maxCoeff(), 1e-11 * std::max(1.0, Jr.cwiseAbs().maxCoeff()));
    EXPECT_LT((H - Hr).cwiseAbs().maxCoeff(), 1e-11 * scale) << "trial " << trial;
    EXPECT_LT((H - H.transpose()).cwiseAbs().maxCoeff(), 1e-11 * scale);
    EXPECT_LT((H - Hf).cwiseAbs().maxCoeff(), 1e-4 * scale) << "trial " << trial;
    EXPECT_GT(Hr.cwiseAbs().maxCoeff(), 1e-3);  // a non-trivial Hessian was compared
  }
}

}  // namespace
}  // namespace magmas::ocp
