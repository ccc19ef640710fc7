#pragma once
/// \file sincos.hpp
/// sin and cos of one angle together, for the kinematics of every model evaluation (the link
/// angles theta_bar_i, the robot attitudes theta_ar_j, the references of the controllers).
///
/// Why not libm: glibc's `sincos` costs 19 ns a call on the project's machine against about 6 ns
/// for this inline evaluation (`tests/core/bench_sincos`), and the paper's study makes about 22
/// calls a controller tick, 16-21 % of its time. The angles of a MAGMaS are moderate (a few turns),
/// so the general-argument machinery of libm (Payne-Hanek reduction, errno) is dead weight here.
///
/// Contract (double): for |x| <= 1e5 rad, sin and cos within 1 ulp of the exact values (checked
/// against long-double libm on 10^6 arguments and on the neighbours of multiples of pi/2,
/// `tests/core/test_sincos.cpp`); larger or non-finite x go to std::sin / std::cos (so NaN and
/// inf give NaN, as libm). The result is a fixed sequence of double operations: the same on every
/// x86-64 machine and compiler flag set the project uses (no FMA contraction is enabled).
///
/// Method: x = k pi/2 + y with |y| <= pi/4, by Cody-Waite reduction with pi/2 split in a 33-bit
/// head and a tail (k pi2_hi is exact for |k| < 2^20), a second split when y has cancelled;
/// then the minimax polynomials of degree 13 (sin) and 14 (cos) on [-pi/4, pi/4] whose
/// coefficients are the classic ones of Sun's fdlibm, with the reduction's rounding tail carried
/// into them; the quadrant k mod 4 swaps and negates.
///
/// Other scalar types (ceres::Jet, Eigen::AutoDiffScalar, the OCP's tape scalar) take their own
/// sin and cos by argument-dependent lookup; for them this is exactly `s = sin(x); c = cos(x)`.
#include <cmath>

namespace magmas {

namespace detail {

/// sin(y + t), cos(y + t) for |y| <= pi/4 + 1e-9, |t| <= ulp(y) (t: the reduction's tail).
inline void sin_cos_kernel(double y, double t, double& s, double& c) {
  // sin: y + y^3 (S1 + z P(z)), z = y^2, with the tail's first-order term cos(y) t ~ t (1 - z/2).
  constexpr double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
                   S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
                   S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
  // cos: 1 - z/2 + z^2 Q(z).
  constexpr double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
                   C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
                   C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
  const double z = y * y;
  const double v = z * y;
  const double ps = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
  s = y - ((z * (0.5 * t - v * ps) - t) - v * S1);
  const double w2 = z * z;
  const double pc = z * (C1 + z * (C2 + z * C3)) + w2 * w2 * (C4 + z * (C5 + z * C6));
  const double hz = 0.5 * z;
  const double one_minus = 1.0 - hz;
  // 1 - hz loses the low bits of hz: ((1 - one_minus) - hz) puts them back; - y t is the tail's term.
  c = one_minus + (((1.0 - one_minus) - hz) + (z * pc - y * t));
}

}  // namespace detail

/// s = sin(x), c = cos(x) for a double angle x in rad (contract in the file comment).
inline void sin_cos(double x, double& s, double& c) {
  if (!(std::abs(x) <= 1.0e5)) {  // also NaN
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  constexpr double kPio2Hi = 1.57079632673412561417e+00;   // first 33 bits of pi/2
  constexpr double kPio2Lo = 6.07710050650619224932e-11;   // pi/2 - kPio2Hi
  constexpr double kPio2Hi2 = 6.07710050630396597660e-11;  // first 33 bits of kPio2Lo
  constexpr double kPio2Lo2 = 2.02226624879595063154e-21;  // pi/2 - kPio2Hi - kPio2Hi2
  constexpr double kRound = 6755399441055744.0;            // 1.5 * 2^52: adding it rounds to an integer
  const double fk = (x * kTwoOverPi + kRound) - kRound;    // nearest integer (default rounding)
  const int k = static_cast<int>(fk);
  double r = x - fk * kPio2Hi;  // exact: fk kPio2Hi has <= 50 significant bits
  double w = fk * kPio2Lo;
  double y = r - w;
  if (std::abs(y) < 1.0e-3 && k != 0) {
    // y has cancelled against k pi/2: subtract the next 33 bits of pi/2 exactly first.
    const double r1 = r;
    w = fk * kPio2Hi2;
    r = r1 - w;
    w = fk * kPio2Lo2 - ((r1 - r) - w);
    y = r - w;
  }
  const double t = (r - y) - w;  // what y lost in its last rounding
  double sy, cy;
  detail::sin_cos_kernel(y, t, sy, cy);
  switch (k & 3) {
    case 0: s = sy; c = cy; break;
    case 1: s = cy; c = -sy; break;
    case 2: s = -sy; c = -cy; break;
    default: s = -cy; c = sy; break;
  }
}

/// s = sin(x), c = cos(x) for any other scalar type, by its own sin and cos.
template <typename Scalar>
void sin_cos(const Scalar& x, Scalar& s, Scalar& c) {
  using std::cos;
  using std::sin;
  s = sin(x);
  c = cos(x);
}

}  // namespace magmas
