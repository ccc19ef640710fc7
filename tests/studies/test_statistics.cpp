// The confidence intervals of the sweep summaries (studies/statistics.hpp): against closed
// forms, numpy's quantile definition, an exact binomial coverage and a Monte Carlo coverage.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "studies/statistics.hpp"

namespace magmas::studies {
namespace {

TEST(Statistics, QuantileIsNumpysLinearInterpolation) {
  // numpy.quantile([1, 2, 3, 4], [0, 0.5, 0.9, 1]) = [1, 2.5, 3.7, 4].
  const std::vector<double> x{4.0, 1.0, 3.0, 2.0};
  EXPECT_DOUBLE_EQ(quantile_of(x, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(quantile_of(x, 0.5), 2.5);
  EXPECT_NEAR(quantile_of(x, 0.9), 3.7, 1e-12);
  EXPECT_DOUBLE_EQ(quantile_of(x, 1.0), 4.0);
  EXPECT_DOUBLE_EQ(quantile_of({7.0}, 0.3), 7.0);
  EXPECT_DOUBLE_EQ(quantile_of({}, 0.5), 0.0);
}

TEST(Statistics, NormalQuantileMatchesTheTable) {
  EXPECT_NEAR(normal_quantile(0.975), 1.959963985, 1e-9);
  EXPECT_NEAR(normal_quantile(0.5), 0.0, 1e-15);
  EXPECT_NEAR(normal_quantile(0.05), -1.644853627, 1e-9);
}

TEST(Statistics, WilsonIntervalMatchesItsClosedFormAndIsNotDegenerate) {
  // 0 of n: [0, z^2 / (n + z^2)].
  const double z = normal_quantile(0.975);
  const Interval zero = wilson_interval(0, 50);
  EXPECT_DOUBLE_EQ(zero.lo, 0.0);
  EXPECT_NEAR(zero.hi, z * z / (50 + z * z), 1e-12);
  const Interval all = wilson_interval(50, 50);
  EXPECT_NEAR(all.lo, 50 / (50 + z * z), 1e-12);
  EXPECT_DOUBLE_EQ(all.hi, 1.0);
  const Interval none = wilson_interval(0, 0);
  EXPECT_EQ(none.lo, 0.0);
  EXPECT_EQ(none.hi, 1.0);
}

// The exact coverage of the 95 % Wilson interval: the sum over k of the binomial probability
// of k successes whose interval contains p. No sampling: a deterministic check.
TEST(Statistics, WilsonIntervalCoversAtItsLevelExactly) {
  for (const long n : {20L, 100L, 500L})
    for (const double p : {0.02, 0.1, 0.3, 0.5}) {
      double coverage = 0.0;
      for (long k = 0; k <= n; ++k) {
        const double log_pmf = std::lgamma(n + 1.0) - std::lgamma(k + 1.0) - std::lgamma(n - k + 1.0) +
                               k * std::log(p) + (n - k) * std::log1p(-p);
        const Interval ci = wilson_interval(k, n);
        if (ci.lo <= p && p <= ci.hi) coverage += std::exp(log_pmf);
      }
      // Wilson's coverage oscillates around the nominal level (Brown, Cai, DasGupta 2001).
      EXPECT_GT(coverage, 0.90) << "n = " << n << ", p = " << p;
      EXPECT_LT(coverage, 0.995) << "n = " << n << ", p = " << p;
    }
}

// Monte Carlo: the bootstrap interval of the median of a skewed distribution covers the
// true median at about its level on the sample sizes of a sweep.
TEST(Statistics, BootstrapIntervalOfTheMedianIsCalibrated) {
  const Statistic median = [](std::vector<double>& x) { return quantile_of(x, 0.5); };
  const double true_median = std::log(2.0);  // of Exp(1)
  std::mt19937_64 rng(20261217);
  std::exponential_distribution<double> exp1(1.0);
  const int trials = 300;
  int covered = 0;
  double width = 0.0;
  for (int t = 0; t < trials; ++t) {
    std::vector<double> x(120);
    for (auto& v : x) v = exp1(rng);
    const Interval ci = bootstrap_interval(x, median, 500, 1000 + static_cast<std::uint64_t>(t));
    covered += ci.lo <= true_median && true_median <= ci.hi;
    width += ci.hi - ci.lo;
  }
  const double coverage = static_cast<double>(covered) / trials;
  // 300 trials: a 95 % interval's coverage estimate has a standard error of 1.3 %.
  EXPECT_GT(coverage, 0.90);
  EXPECT_LT(coverage, 0.99);
  // Not trivially wide: the asymptotic 95 % width of the median of Exp(1), n = 120, is
  // 2 * 1.96 / (2 f(m) sqrt(n)) = 0.358 (f(m) = 1/2).
  EXPECT_NEAR(width / trials, 0.358, 0.08);
}

TEST(Statistics, BootstrapIsAFunctionOfItsSeed) {
  const Statistic mean = [](std::vector<double>& x) {
    double s = 0.0;
    for (double v : x) s += v;
    return s / static_cast<double>(x.size());
  };
  const std::vector<double> x{1, 5, 2, 8, 3, 9, 4};
  const Interval a = bootstrap_interval(x, mean, 400, 3), b = bootstrap_interval(x, mean, 400, 3);
  EXPECT_EQ(a.lo, b.lo);
  EXPECT_EQ(a.hi, b.hi);
  EXPECT_LT(a.lo, 32.0 / 7.0);
  EXPECT_GT(a.hi, 32.0 / 7.0);
  const Interval one = bootstrap_interval({2.5}, mean, 400, 3);
  EXPECT_EQ(one.lo, 2.5);
  EXPECT_EQ(one.hi, 2.5);
}

}  // namespace
}  // namespace magmas::studies
