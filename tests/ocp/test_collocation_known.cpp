// Collocation against problems with closed-form optima (minimum-energy double
// integrator, scalar LQR) and the convergence order of both transcriptions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "magmas/core/error.hpp"
#include "magmas/ocp/collocation.hpp"
#include "magmas/ocp/collocation_nlp_structure.hpp"
#include "magmas/ocp/open_loop_replay.hpp"

namespace magmas::ocp {
namespace {

/// Double integrator: x = (position, velocity), u = acceleration; l = u^2.
struct DoubleIntegrator {
  template <class S>
  void operator()(const Eigen::Matrix<S, Eigen::Dynamic, 1>& z, Eigen::Matrix<S, Eigen::Dynamic, 1>& F) const {
    F(0) = z(1);
    F(1) = z(2);
    F(2) = z(2) * z(2);
  }
};

/// Scalar LQR xdot = u, l = x^2 + u^2, x(0) = 1, x(T) = 0: x* = sinh(T-t)/sinh T, J* = coth T.
struct ScalarLqr {
  template <class S>
  void operator()(const Eigen::Matrix<S, Eigen::Dynamic, 1>& z, Eigen::Matrix<S, Eigen::Dynamic, 1>& F) const {
    F(0) = z(1);
    F(1) = z(0) * z(0) + z(1) * z(1);
  }
};

/// Pendulum x = (angle, rate), xdot = (rate, -sin(angle) + u), l = u^2 (nonlinear, smooth).
struct Pendulum {
  template <class S>
  void operator()(const Eigen::Matrix<S, Eigen::Dynamic, 1>& z, Eigen::Matrix<S, Eigen::Dynamic, 1>& F) const {
    using std::sin;
    F(0) = z(1);
    F(1) = -sin(z(0)) + z(2);
    F(2) = z(2) * z(2);
  }
};

CollocationProblem double_integrator_problem(Transcription tr, int N, double T) {
  CollocationProblem pb;
  pb.transcription = tr;
  pb.intervals = N;
  pb.final_time = T;
  pb.x_initial = Eigen::Vector2d(0.0, 0.0);
  pb.x_final = Eigen::Vector2d(1.0, 0.0);
  return pb;
}

CollocationGuess zero_guess(const CollocationProblem& pb, int nx, int nu) {
  CollocationGuess g;
  g.states = Eigen::MatrixXd::Zero(nx, pb.points());
  g.controls = Eigen::MatrixXd::Zero(nu, pb.points());
  g.final_time = pb.final_time;
  return g;
}

class KnownSolution : public ::testing::TestWithParam<Transcription> {};

TEST_P(KnownSolution, MinimumEnergyDoubleIntegratorMatchesClosedForm) {
  const double T = 2.0;
  const AdPointFunction<DoubleIntegrator> f(DoubleIntegrator{}, 2, 1, 3);
  const CollocationProblem pb = double_integrator_problem(GetParam(), 20, T);
  const CollocationResult r = solve_collocation(pb, f, zero_guess(pb, 2, 1));
  ASSERT_TRUE(r.success) << r.status;
  // u*(t) = 6/T^2 - 12 t/T^3, J* = 12/T^3: the optimum is a cubic in x, linear in u,
  // which both transcriptions represent exactly.
  // Hermite-Simpson represents it exactly (cubic states); the trapezoidal rule
  // integrates the velocity with a linear quadrature, so its discrete optimum is
  // O(h^2) off in the states (and O(h) in the end controls, a known boundary effect).
  const bool hs = GetParam() == Transcription::kHermiteSimpson;
  const double tol_x = hs ? 1e-7 : 2e-3, tol_u = hs ? 1e-6 : 0.07, tol_j = hs ? 1e-7 : 0.02;
  for (int p = 0; p < pb.points(); ++p) {
    const double t = r.time(p);
    EXPECT_NEAR(r.controls(0, p), 6.0 / (T * T) - 12.0 * t / (T * T * T), tol_u) << "t = " << t;
    EXPECT_NEAR(r.states(0, p), 3.0 * t * t / (T * T) - 2.0 * t * t * t / (T * T * T), tol_x) << "t = " << t;
  }
  EXPECT_NEAR(r.objective, 12.0 / (T * T * T), tol_j);
  EXPECT_LT(r.max_defect, 1e-8);
  EXPECT_GT(r.iterations, 0);
}

TEST_P(KnownSolution, ConvergenceOrderOnScalarLqr) {
  const double T = 2.0;
  const AdPointFunction<ScalarLqr> f(ScalarLqr{}, 1, 1, 2);
  const int expected_order = GetParam() == Transcription::kTrapezoidal ? 2 : 4;
  std::vector<double> err;
  for (int N : {4, 8, 16, 32}) {
    CollocationProblem pb;
    pb.transcription = GetParam();
    pb.intervals = N;
    pb.final_time = T;
    pb.x_initial = Eigen::VectorXd::Constant(1, 1.0);
    pb.x_final = Eigen::VectorXd::Constant(1, 0.0);
    const CollocationResult r = solve_collocation(pb, f, zero_guess(pb, 1, 1));
    ASSERT_TRUE(r.success) << r.status;
    double e = 0.0;
    for (int p = 0; p < pb.points(); ++p)
      e = std::max(e, std::abs(r.states(0, p) - std::sinh(T - r.time(p)) / std::sinh(T)));
    e = std::max(e, std::abs(r.objective - 1.0 / std::tanh(T)));
    err.push_back(e);
  }
  for (size_t i = 1; i < err.size(); ++i) {
    const double order = std::log2(err[i - 1] / err[i]);
    EXPECT_GT(order, expected_order - 0.3) << "N doubling " << i << ": errors " << err[i - 1] << " -> " << err[i];
    EXPECT_LT(order, expected_order + 0.7) << "N doubling " << i;
  }
}

TEST_P(KnownSolution, ReplayErrorShrinksWithN) {
  // Open-loop replay of the planned control through RK4 with the transcription's
  // interpolation: the plan's own discretisation error must vanish as N grows.
  const AdPointFunction<Pendulum> f0(Pendulum{}, 2, 1, 3);
  std::vector<double> err;
  for (int N : {5, 10, 20, 40}) {
    const CollocationProblem pb = double_integrator_problem(GetParam(), N, 3.0);
    const CollocationResult r = solve_collocation(pb, f0, zero_guess(pb, 2, 1));
    ASSERT_TRUE(r.success) << r.status;
    auto f = f0.clone();
    const ReplayResult rr = replay_open_loop(r, *f, 20, -1);
    err.push_back(rr.final_state_error);
  }
  for (size_t i = 1; i < err.size(); ++i) EXPECT_LT(err[i], 0.5 * err[i - 1]) << err[i - 1] << " -> " << err[i];
}

TEST_P(KnownSolution, FreeFinalTimeMinimumTimeDoubleIntegrator) {
  // Minimum time with |u| <= 1 from rest to rest over distance 1: bang-bang, T* = 2.
  const AdPointFunction<DoubleIntegrator> f(DoubleIntegrator{}, 2, 1, 3);
  CollocationProblem pb = double_integrator_problem(GetParam(), 40, 3.0);
  pb.free_final_time = true;
  pb.final_time_min = 0.5;
  pb.final_time_max = 10.0;
  pb.time_weight = 1.0;
  // Cost T + int u^2 dt: for a duration T the minimum effort is 12/T^3, so
  // T* = argmin T + 12/T^3 = 36^(1/4) = sqrt(6), where |u*| = 6/T*^2 = 1 just
  // would just touch a bound |u| <= 1 (left out: a bound active with a zero
  // multiplier at the optimum only slows the interior point down).
  const CollocationResult r = solve_collocation(pb, f, zero_guess(pb, 2, 1));
  ASSERT_TRUE(r.success) << r.status;
  const bool hs = GetParam() == Transcription::kHermiteSimpson;
  EXPECT_NEAR(r.final_time, std::sqrt(6.0), hs ? 1e-5 : 2e-3);
  EXPECT_NEAR(r.objective, std::sqrt(6.0) + 12.0 / std::pow(6.0, 1.5), hs ? 1e-6 : 5e-3);
  EXPECT_NEAR(r.controls(0, 0), 1.0, hs ? 1e-3 : 0.05);
}

/// xdot = u and no running cost of its own: the cost is all in the tracking term.
struct SingleIntegrator {
  template <class S>
  void operator()(const Eigen::Matrix<S, Eigen::Dynamic, 1>& z, Eigen::Matrix<S, Eigen::Dynamic, 1>& F) const {
    F(0) = z(1);
    F(1) = S(0.0) * z(0);
  }
};

TEST_P(KnownSolution, TrackingCostMatchesClosedFormLq) {
  // min int_0^T (x - r)^2 + u^2 dt, xdot = u, x(0) = x0, x(T) free, r constant:
  // y = x - r obeys y' = u, the optimum is u = -tanh(T - t) y,
  // y(t) = y0 cosh(T - t) / cosh T, J* = tanh(T) y0^2 (Riccati, free end).
  const double T = 2.0, r = 0.5, x0 = 1.5;
  const AdPointFunction<SingleIntegrator> f(SingleIntegrator{}, 1, 1, 2);
  CollocationProblem pb;
  pb.transcription = GetParam();
  pb.intervals = 40;
  pb.final_time = T;
  pb.x_initial = Eigen::VectorXd::Constant(1, x0);
  pb.tracking.state_weight = Eigen::VectorXd::Ones(1);
  pb.tracking.control_weight = Eigen::VectorXd::Ones(1);
  pb.tracking.state_reference = Eigen::MatrixXd::Constant(1, pb.points(), r);
  const CollocationResult sol = solve_collocation(pb, f, zero_guess(pb, 1, 1));
  ASSERT_TRUE(sol.success) << sol.status;
  const bool hs = GetParam() == Transcription::kHermiteSimpson;
  const double y0 = x0 - r;
  EXPECT_NEAR(sol.objective, std::tanh(T) * y0 * y0, hs ? 1e-6 : 1.5e-3);  // trapezoidal: O(h^2), h = 0.05
  for (int p = 0; p < pb.points(); ++p)
    EXPECT_NEAR(sol.states(0, p) - r, y0 * std::cosh(T - sol.time(p)) / std::cosh(T), hs ? 1e-6 : 1e-3)
        << "t = " << sol.time(p);
  // A terminal weight Wf adds Wf y(T)^2: the Riccati end value becomes P(T) = Wf,
  // P(0) = (Wf + tanh T) / (1 + Wf tanh T).
  pb.tracking.terminal_weight = Eigen::VectorXd::Constant(1, 3.0);
  const CollocationResult sol2 = solve_collocation(pb, f, zero_guess(pb, 1, 1));
  ASSERT_TRUE(sol2.success) << sol2.status;
  EXPECT_NEAR(sol2.objective, (3.0 + std::tanh(T)) / (1.0 + 3.0 * std::tanh(T)) * y0 * y0, hs ? 1e-6 : 1.5e-3);
}

TEST_P(KnownSolution, TrackingCostDerivativesMatchFiniteDifferences) {
  const AdPointFunction<Pendulum> f(Pendulum{}, 2, 1, 3);
  CollocationProblem pb = double_integrator_problem(GetParam(), 6, 1.5);
  pb.tracking.state_weight = Eigen::Vector2d(2.0, 0.5);
  pb.tracking.control_weight = Eigen::VectorXd::Constant(1, 0.3);
  pb.tracking.terminal_weight = Eigen::Vector2d(4.0, 1.0);
  std::srand(7);  // Eigen's Random draws from std::rand: fixed seed
  pb.tracking.state_reference = Eigen::MatrixXd::Random(2, pb.points());
  pb.tracking.control_reference = Eigen::MatrixXd::Random(1, pb.points());
  CollocationNlpStructure s(pb, f);
  const Eigen::VectorXd w = Eigen::VectorXd::Random(s.variables());
  const Eigen::VectorXd g = s.objective_gradient(w);
  const Eigen::VectorXd lambda = Eigen::VectorXd::Zero(s.constraints());
  const Eigen::VectorXd hv = s.hessian_values(w, 1.0, lambda);
  Eigen::MatrixXd Hfd = Eigen::MatrixXd::Zero(s.variables(), s.variables());
  const double e = 1e-6;
  for (int i = 0; i < s.variables(); ++i) {
    Eigen::VectorXd wp = w, wm = w;
    wp(i) += e;
    wm(i) -= e;
    EXPECT_NEAR(g(i), (s.objective(wp) - s.objective(wm)) / (2 * e), 1e-6) << "gradient " << i;
    Hfd.col(i) = (s.objective_gradient(wp) - s.objective_gradient(wm)) / (2 * e);
  }
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(s.variables(), s.variables());
  for (int k = 0; k < s.hessian_nonzeros(); ++k) {
    H(s.hessian_rows()[k], s.hessian_cols()[k]) += hv(k);
    if (s.hessian_rows()[k] != s.hessian_cols()[k]) H(s.hessian_cols()[k], s.hessian_rows()[k]) += hv(k);
  }
  EXPECT_LT((H - Hfd).cwiseAbs().maxCoeff(), 1e-5);
}

INSTANTIATE_TEST_SUITE_P(Transcriptions, KnownSolution,
                         ::testing::Values(Transcription::kTrapezoidal, Transcription::kHermiteSimpson),
                         [](const ::testing::TestParamInfo<Transcription>& pi) { return pi.param == Transcription::kTrapezoidal ? "Trapezoidal" : "HermiteSimpson"; });

TEST(CollocationInput, BadProblemThrowsNamingTheField) {
  const AdPointFunction<DoubleIntegrator> f(DoubleIntegrator{}, 2, 1, 3);
  CollocationProblem pb = double_integrator_problem(Transcription::kTrapezoidal, 0, 1.0);
  try {
    solve_collocation(pb, f, zero_guess(double_integrator_problem(Transcription::kTrapezoidal, 1, 1.0), 2, 1));
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("intervals"), std::string::npos) << e.what();
  }
  pb.intervals = 4;
  pb.x_lower = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(solve_collocation(pb, f, zero_guess(pb, 2, 1)), InputError);
  pb.x_lower.resize(0);
  pb.tracking.state_weight = Eigen::Vector2d(1.0, -1.0);
  EXPECT_THROW(solve_collocation(pb, f, zero_guess(pb, 2, 1)), InputError);
  pb.tracking.state_weight = Eigen::Vector2d(1.0, 1.0);
  pb.tracking.state_reference = Eigen::MatrixXd::Zero(2, 3);  // 5 points expected
  try {
    solve_collocation(pb, f, zero_guess(pb, 2, 1));
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tracking.state_reference"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace magmas::ocp
