// Integrators against known solutions: x' = -x (e^-t), the harmonic
// oscillator (closed form, energy), order of convergence, tolerance met.
#include <gtest/gtest.h>

#include <cmath>

#include "magmas/core/error.hpp"
#include "magmas/sim/integrators.hpp"

namespace {

using magmas::sim::AdaptiveOptions;
using magmas::sim::DormandPrince45;
using magmas::sim::IntegrationStatus;
using magmas::sim::Rk4;
using Vec = Eigen::VectorXd;

struct Decay {
  long calls = 0;
  void operator()(double, const Vec& x, Vec& xd) {
    ++calls;
    xd = -x;
  }
};

// x'' = -w^2 x as (x, v).
struct Oscillator {
  double w = 2.0;
  void operator()(double, const Vec& x, Vec& xd) const {
    xd[0] = x[1];
    xd[1] = -w * w * x[0];
  }
};

double rk4_decay_error(double h) {
  Rk4<> rk(1);
  Decay f;
  Vec x(1);
  x[0] = 1.0;
  rk.integrate(f, 0.0, 1.0, x, h);
  return std::abs(x[0] - std::exp(-1.0));
}

TEST(Rk4, DecayMatchesExponential) {
  EXPECT_LT(rk4_decay_error(1e-2), 1e-9);
}

TEST(Rk4, FourthOrderConvergence) {
  // Error ratio 2^4 = 16 when h halves (asymptotically).
  const double e1 = rk4_decay_error(0.1), e2 = rk4_decay_error(0.05), e3 = rk4_decay_error(0.025);
  EXPECT_NEAR(e1 / e2, 16.0, 1.0);
  EXPECT_NEAR(e2 / e3, 16.0, 0.5);
}

TEST(Rk4, LandsExactlyOnEndTime) {
  // h does not divide the span: the last step is shortened; the result is
  // still the 4th-order accurate value at t1 = 0.73.
  Rk4<> rk(1);
  Decay f;
  Vec x(1);
  x[0] = 1.0;
  const long steps = rk.integrate(f, 0.0, 0.73, x, 0.1);
  EXPECT_EQ(steps, 8);
  EXPECT_EQ(f.calls, 32);
  EXPECT_NEAR(x[0], std::exp(-0.73), 1e-6);
}

TEST(Rk4, HarmonicOscillatorEnergy) {
  // RK4 on the oscillator multiplies the energy by |R(i w h)|^2 per step with
  // 1 - |R|^2 = (wh)^6/72 - ...: check the drift against that prediction.
  Oscillator f;
  Rk4<> rk(2);
  Vec x(2);
  x << 1.0, 0.0;
  const double h = 0.01;
  const long steps = rk.integrate(f, 0.0, 10.0, x, h);
  const double e0 = 0.5 * f.w * f.w, e = 0.5 * x[1] * x[1] + 0.5 * f.w * f.w * x[0] * x[0];
  const double z = f.w * h;
  const double predicted = std::pow(1.0 - std::pow(z, 6) / 72.0, static_cast<double>(steps));
  EXPECT_NEAR(e / e0, predicted, 1e-12);
  EXPECT_NEAR(x[0], std::cos(f.w * 10.0), 1e-7);
}

TEST(Rk4, FixedSizeStateWorks) {
  using V2 = Eigen::Vector2d;
  Rk4<V2> rk(2);
  auto f = [](double, const V2& x, V2& xd) { xd << x[1], -x[0]; };
  V2 x(1.0, 0.0);
  rk.integrate(f, 0.0, M_PI, x, 1e-3);
  EXPECT_NEAR(x[0], -1.0, 1e-10);
  EXPECT_NEAR(x[1], 0.0, 1e-10);
}

TEST(Rk4, WrongInputThrows) {
  Rk4<> rk(2);
  Oscillator f;
  Vec x3(3), x2 = Vec::Zero(2);
  EXPECT_THROW(rk.integrate(f, 0.0, 1.0, x3, 0.1), magmas::InputError);
  EXPECT_THROW(rk.integrate(f, 0.0, 1.0, x2, 0.0), magmas::InputError);
  EXPECT_THROW(rk.integrate(f, 1.0, 0.0, x2, 0.1), magmas::InputError);
}

TEST(DormandPrince45, DecayMeetsTolerance) {
  for (double tol : {1e-4, 1e-7, 1e-10}) {
    AdaptiveOptions o;
    o.rtol = tol;
    o.atol = tol;
    DormandPrince45<> dp(1, o);
    Decay f;
    Vec x(1);
    x[0] = 1.0;
    const auto r = dp.integrate(f, 0.0, 5.0, x);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r.t, 5.0);
    // The global error of a stable decay is bounded by about the local
    // tolerance times a modest factor; it also shrinks with the tolerance.
    EXPECT_LT(std::abs(x[0] - std::exp(-5.0)), 10.0 * tol) << "tol " << tol;
    EXPECT_GT(r.accepted, 0);
  }
}

TEST(DormandPrince45, OscillatorMeetsToleranceAndConservesEnergy) {
  AdaptiveOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  DormandPrince45<> dp(2, o);
  Oscillator f;
  Vec x(2);
  x << 1.0, 0.0;
  const auto r = dp.integrate(f, 0.0, 20.0, x);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(x[0], std::cos(40.0), 1e-8);
  EXPECT_NEAR(x[1], -2.0 * std::sin(40.0), 2e-8);
  const double e = 0.5 * x[1] * x[1] + 2.0 * x[0] * x[0];
  EXPECT_NEAR(e / 2.0, 1.0, 1e-8);
}

TEST(DormandPrince45, FifthOrderLocalError) {
  // Tolerance-work relation of a 5th-order local error control:
  // steps ~ tol^(-1/5).
  long steps[2];
  const double tols[2] = {1e-6, 1e-11};
  for (int i = 0; i < 2; ++i) {
    AdaptiveOptions o;
    o.rtol = o.atol = tols[i];
    DormandPrince45<> dp(2, o);
    Oscillator f;
    Vec x(2);
    x << 1.0, 0.0;
    steps[i] = dp.integrate(f, 0.0, 10.0, x).accepted;
  }
  // tol ratio 1e5 -> step ratio 10 for a 5th-order local error control.
  const double ratio = static_cast<double>(steps[1]) / static_cast<double>(steps[0]);
  EXPECT_GT(ratio, 7.0);
  EXPECT_LT(ratio, 14.0);
}

TEST(DormandPrince45, SplittingIntoPiecesKeepsAccuracy) {
  // Landing exactly on 1000 break points (as the simulator does at controller
  // ticks) must give the same answer as one call, within the tolerance.
  AdaptiveOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  DormandPrince45<> whole(2, o), pieces(2, o);
  Oscillator f;
  Vec a(2), b(2);
  a << 1.0, 0.0;
  b = a;
  ASSERT_TRUE(whole.integrate(f, 0.0, 5.0, a).ok());
  double t = 0.0;
  for (int i = 1; i <= 1000; ++i) {
    const double t1 = 5.0 * i / 1000.0;
    ASSERT_TRUE(pieces.integrate(f, t, t1, b).ok());
    t = t1;
  }
  EXPECT_NEAR(a[0], b[0], 1e-8);
  EXPECT_NEAR(b[0], std::cos(10.0), 1e-8);
}

TEST(DormandPrince45, NonFiniteDerivativeIsStatus) {
  DormandPrince45<> dp(1);
  auto f = [](double t, const Vec& x, Vec& xd) { xd[0] = t > 0.5 ? std::nan("") : x[0]; };
  Vec x(1);
  x[0] = 1.0;
  const auto r = dp.integrate(f, 0.0, 1.0, x);
  EXPECT_EQ(r.status, IntegrationStatus::kNonFinite);
  EXPECT_LE(r.t, 0.5);
  EXPECT_TRUE(std::isfinite(x[0]));
}

TEST(DormandPrince45, SingularityStopsWithStatus) {
  // x' = x^2, x(0) = 1 blows up at t = 1.
  AdaptiveOptions o;
  o.h_min = 1e-10;
  DormandPrince45<> dp(1, o);
  auto f = [](double, const Vec& x, Vec& xd) { xd[0] = x[0] * x[0]; };
  Vec x(1);
  x[0] = 1.0;
  const auto r = dp.integrate(f, 0.0, 2.0, x);
  // It must fail near the singularity (relative error control lets it creep
  // to within ~1e-9 of t = 1, where x ~ 1e150 and then overflows), and leave
  // the last accepted, finite state.
  EXPECT_FALSE(r.ok());
  EXPECT_GT(r.t, 0.99);
  EXPECT_LT(r.t, 1.0 + 1e-6);
  EXPECT_TRUE(std::isfinite(x[0]));
}

TEST(DormandPrince45, BadOptionsAndSizesThrow) {
  AdaptiveOptions o;
  o.rtol = -1.0;
  EXPECT_THROW(DormandPrince45<>(1, o), magmas::InputError);
  o = AdaptiveOptions{};
  o.h_max = 1e-20;
  EXPECT_THROW(DormandPrince45<>(1, o), magmas::InputError);
  DormandPrince45<> dp(2);
  Oscillator f;
  Vec x(3);
  EXPECT_THROW(dp.integrate(f, 0.0, 1.0, x), magmas::InputError);
  Vec y = Vec::Zero(2);
  EXPECT_THROW(dp.integrate(f, 1.0, 0.0, y), magmas::InputError);
}

}  // namespace
