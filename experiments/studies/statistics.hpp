#pragma once
/// \file statistics.hpp
/// Sample statistics with confidence intervals for the robustness sweeps (sweep.hpp):
/// quantiles, the percentile bootstrap and the Wilson score interval of a proportion.
///
/// Every random choice comes from an explicit seed, so a summary is a function of its
/// records only. The coverage of both intervals is checked by Monte Carlo in
/// tests/studies/test_statistics.cpp (95 % intervals cover the true value 92-98 % of the time
/// on the sample sizes a sweep has).
#include <cstdint>
#include <functional>
#include <vector>

namespace magmas::studies {

/// A two-sided interval [lo, hi].
struct Interval {
  double lo = 0.0, hi = 0.0;
};

/// The q-quantile (q in [0, 1]) of a sorted, non-empty sample, interpolated linearly between
/// order statistics (Hyndman-Fan type 7, numpy's default): q = 0.5 is the median.
double quantile_of_sorted(const std::vector<double>& sorted, double q);
/// The same of an unsorted sample (copied); 0 for an empty one.
double quantile_of(std::vector<double> sample, double q);

/// A statistic of a sample; it may reorder its argument (e.g. to sort it).
using Statistic = std::function<double(std::vector<double>&)>;

/// The percentile-bootstrap interval at `level` (0.95: the 2.5 % and 97.5 % quantiles of the
/// statistic over `resamples` resamples with replacement of `sample`), from a generator
/// seeded with `seed`. A sample of one value gives [value, value]; an empty one [0, 0].
/// Cost: resamples x (size + the statistic's cost).
Interval bootstrap_interval(const std::vector<double>& sample, const Statistic& statistic, int resamples,
                            std::uint64_t seed, double level = 0.95);

/// The Wilson score interval of a proportion, successes out of n trials, at `level`
/// (two-sided normal quantile). Unlike the bootstrap it is not degenerate at 0 or n
/// successes (0 failures in 50 runs: [0, 7.1 %]). n = 0 gives [0, 1].
Interval wilson_interval(long successes, long n, double level = 0.95);

/// The standard normal quantile Phi^-1(p), p in (0, 1).
double normal_quantile(double p);

}  // namespace magmas::studies
