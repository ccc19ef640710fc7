// magmas::sin_cos (lib/include/magmas/core/sincos.hpp) against long-double libm, the reference:
// its contract is 1 ulp for |x| <= 1e5 rad, libm's answer beyond and for non-finite x.
#include "magmas/core/sincos.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace {

// |a - exact| in units of the last place of the exact value (as a double).
double ulp_error(double a, long double exact) {
  const double e = static_cast<double>(exact);
  const double ulp = std::nextafter(std::abs(e), std::numeric_limits<double>::infinity()) - std::abs(e);
  if (e == 0.0) return a == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
  return static_cast<double>(std::abs(static_cast<long double>(a) - exact) / ulp);
}

struct Worst {
  double sin = 0.0, cos = 0.0;
  void add(double x) {
    double s = 0.0, c = 0.0;
    magmas::sin_cos(x, s, c);
    const long double xl = x;
    sin = std::max(sin, ulp_error(s, std::sin(xl)));
    cos = std::max(cos, ulp_error(c, std::cos(xl)));
  }
};

TEST(SinCos, WithinOneUlpOfLongDoubleLibmOnRandomAngles) {
  std::mt19937_64 rng(20261217);
  for (const double range : {0.8, 4.0, 40.0, 1.0e3, 1.0e5}) {
    std::uniform_real_distribution<double> dist(-range, range);
    Worst w;
    for (int i = 0; i < 200000; ++i) w.add(dist(rng));
    EXPECT_LE(w.sin, 1.0) << "|x| <= " << range;
    EXPECT_LE(w.cos, 1.0) << "|x| <= " << range;
  }
}

TEST(SinCos, WithinOneUlpNearTheMultiplesOfHalfPiWhereTheReductionCancels) {
  // The doubles closest to k pi/2 (k up to 6e4), where sin or cos is tiny and all its bits come
  // from the second split of pi/2; and their neighbours a few thousand ulps away.
  Worst w;
  const long double half_pi = std::acos(-1.0L) / 2.0L;
  for (int k = -63000; k <= 63000; k += 7) {
    if (k == 0) continue;
    const double x = static_cast<double>(k * half_pi);
    const double ulp = std::nextafter(x, 1e6) - x;
    for (int j = -3; j <= 3; ++j) w.add(x + (j * 997) * ulp);
  }
  EXPECT_LE(w.sin, 1.0);
  EXPECT_LE(w.cos, 1.0);
}

TEST(SinCos, SmallAnglesAndSignedZeroAreExact) {
  for (const double x : {0.0, -0.0, 1e-300, -1e-20, 1e-9}) {
    double s = 1.0, c = 0.0;
    magmas::sin_cos(x, s, c);
    EXPECT_EQ(s, std::sin(x)) << x;
    EXPECT_EQ(c, 1.0) << x;
    EXPECT_EQ(std::signbit(s), std::signbit(x)) << x;
  }
}

TEST(SinCos, LargeAndNonFiniteArgumentsAreLibms) {
  for (const double x : {1.0e5 + 1.0, -3.0e7, 1.0e300}) {
    double s = 0.0, c = 0.0;
    magmas::sin_cos(x, s, c);
    EXPECT_EQ(s, std::sin(x)) << x;
    EXPECT_EQ(c, std::cos(x)) << x;
  }
  for (const double x : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                         -std::numeric_limits<double>::infinity()}) {
    double s = 0.0, c = 0.0;
    magmas::sin_cos(x, s, c);
    EXPECT_TRUE(std::isnan(s)) << x;
    EXPECT_TRUE(std::isnan(c)) << x;
  }
}

TEST(SinCos, GenericScalarsTakeTheirOwnSinAndCos) {
  // A float goes through the template (std::sin(float)), not through the double path.
  float s = 0.0f, c = 0.0f;
  magmas::sin_cos(0.5f, s, c);
  EXPECT_EQ(s, std::sin(0.5f));
  EXPECT_EQ(c, std::cos(0.5f));
}

}  // namespace
