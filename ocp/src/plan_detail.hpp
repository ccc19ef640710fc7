#pragma once
// Helpers shared by the MAGMaS planner's sources (not installed): angle
// wrapping and the check of the system sizes the planner supports.
#include <cmath>
#include <string>

#include "magmas/core/error.hpp"
#include "magmas/model/magmas_model.hpp"

namespace magmas::ocp::detail {

inline double wrap_angle(double a) { return std::remainder(a, 2.0 * M_PI); }

/// The representative of angle a (mod 2 pi) closest to ref, moved by whole turns
/// into [lo, hi] if one fits there (rad). Otherwise the one closest to ref.
inline double wrap_into(double a, double ref, double lo, double hi) {
  const double turn = 2.0 * M_PI;
  double c = ref + wrap_angle(a - ref);
  if (c < lo) {
    const double up = c + turn * std::ceil((lo - c) / turn);
    if (up <= hi) c = up;
  } else if (c > hi) {
    const double down = c - turn * std::ceil((c - hi) / turn);
    if (down >= lo) c = down;
  }
  return c;
}

inline void check_plan_sizes(const MagmasModel& model, const std::string& what) {
  const int n = model.n(), m = model.m(), k = model.k();
  if (n == 3 && k == 1 && (m == 1 || m == 2)) return;
  throw InputError(what + ": the planner supports n = 3 joints, k = 1 aerial robot and m = 1 or 2 modes "
                   "(its AD kernels and the 3-link inverse kinematics of its guess); this system has n = " +
                   std::to_string(n) + ", k = " + std::to_string(k) + ", m = " + std::to_string(m));
}

}  // namespace magmas::ocp::detail
