#include "studies/statistics.hpp"

#include <algorithm>
#include <boost/math/special_functions/erf.hpp>
#include <cmath>
#include <random>

namespace magmas::studies {

double quantile_of_sorted(const std::vector<double>& s, double q) {
  if (s.empty()) return 0.0;
  const double h = std::clamp(q, 0.0, 1.0) * static_cast<double>(s.size() - 1);
  const std::size_t i = static_cast<std::size_t>(std::floor(h));
  if (i + 1 >= s.size()) return s.back();
  return s[i] + (h - static_cast<double>(i)) * (s[i + 1] - s[i]);
}

double quantile_of(std::vector<double> sample, double q) {
  std::sort(sample.begin(), sample.end());
  return quantile_of_sorted(sample, q);
}

double normal_quantile(double p) { return std::sqrt(2.0) * boost::math::erf_inv(2.0 * p - 1.0); }

Interval bootstrap_interval(const std::vector<double>& sample, const Statistic& statistic, int resamples,
                            std::uint64_t seed, double level) {
  if (sample.empty()) return {};
  if (sample.size() == 1 || resamples < 1) return {sample.front(), sample.front()};
  std::mt19937_64 rng(seed);
  const std::size_t n = sample.size();
  std::vector<double> draw(n), stats(static_cast<std::size_t>(resamples));
  for (auto& st : stats) {
    // An index in [0, n) by multiply-shift of the top 32 bits (n < 2^32): the same on every
    // platform (the standard's uniform_int_distribution is implementation-defined).
    for (auto& d : draw) d = sample[static_cast<std::size_t>(((rng() >> 32) * static_cast<std::uint64_t>(n)) >> 32)];
    st = statistic(draw);
  }
  std::sort(stats.begin(), stats.end());
  const double a = 0.5 * (1.0 - level);
  return {quantile_of_sorted(stats, a), quantile_of_sorted(stats, 1.0 - a)};
}

Interval wilson_interval(long successes, long n, double level) {
  if (n <= 0) return {0.0, 1.0};
  const double z = normal_quantile(0.5 + 0.5 * level), nn = static_cast<double>(n);
  const double p = static_cast<double>(successes) / nn, z2 = z * z;
  const double centre = (p + z2 / (2.0 * nn)) / (1.0 + z2 / nn);
  const double half = z / (1.0 + z2 / nn) * std::sqrt(p * (1.0 - p) / nn + z2 / (4.0 * nn * nn));
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

}  // namespace magmas::studies
