#pragma once
/// \file actuator_limits.hpp
/// Actuator saturation of the MAGMaS input u = [tau (n), N m; lambda (k), N] of
/// eq. (10): the joint torque tau_i is clamped to [-torque_limit_i,
/// torque_limit_i] (MagmasModel::torque_limit(), +infinity where the system has
/// no limit, so the clamp is then the identity) and the thrust lambda_j to
/// [thrust_min_j, thrust_max_j] (MagmasModel::thrust_min(), thrust_max()).
/// The one definition of "the applied input": the simulator applies it, and
/// whoever needs the applied value of a command uses it (or sim::Observer,
/// which reports what the simulator applied).
#include <algorithm>

#include "magmas/model/magmas_model.hpp"

namespace magmas {

/// Input channel `c` of u = [tau; lambda] (0 <= c < n + k) with value `v`
/// (finite) after saturation: std::clamp(v, -torque_limit_c, torque_limit_c)
/// for a joint (c < n), std::clamp(v, thrust_min_j, thrust_max_j) for robot
/// j = c - n. Returns `v` itself (bit for bit) when it is within the limits.
inline double saturate_input(const MagmasModel& model, int c, double v) {
  const int n = model.n();
  if (c < n) return std::clamp(v, -model.torque_limit()(c), model.torque_limit()(c));
  return std::clamp(v, model.thrust_min()(c - n), model.thrust_max()(c - n));
}

}  // namespace magmas
