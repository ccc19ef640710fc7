#pragma once
// Helpers shared by the MAGMaS planner's sources (not installed): angle
// wrapping and the check of the system sizes the planner supports.
#include <cmath>
#include <string>

#include "magmas/core/error.hpp"
#include "magmas/model/magmas_model.hpp"

namespace magmas::ocp::detail {

inline double wrap_angle(double a) { return std::remainder(a, 2.0 * M_PI); }

/// The sizes of the MAGMaS point function (magmas_point_function.cpp compiles its AD
/// kernels for them): n >= 1 joints, m <= kMaxPlanModes modes, k <= kMaxPlanRobots robots.
inline constexpr int kMaxPlanModes = 10;
inline constexpr int kMaxPlanRobots = 4;

/// Throws InputError naming the sizes unless n >= 1, 0 <= m <= 10 and 0 <= k <= 4.
inline void check_plan_sizes(const MagmasModel& model, const std::string& what) {
  const int n = model.n(), m = model.m(), k = model.k();
  if (n >= 1 && m >= 0 && m <= kMaxPlanModes && k >= 0 && k <= kMaxPlanRobots) return;
  throw InputError(what + ": the planner supports n >= 1 joints, m = 0.." + std::to_string(kMaxPlanModes) +
                   " load modes and k = 0.." + std::to_string(kMaxPlanRobots) +
                   " aerial robots (the range its derivatives, guess and battery tests cover); this system has n = " +
                   std::to_string(n) + ", m = " + std::to_string(m) + ", k = " + std::to_string(k));
}

}  // namespace magmas::ocp::detail
