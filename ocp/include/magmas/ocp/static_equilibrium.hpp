#pragma once
/// \file static_equilibrium.hpp
/// Static equilibrium of the MAGMaS under the paper's feedforward (15): the
/// rest state and controls of an arm pose (used for the plan's x_0, u_0 and guess).
#include <Eigen/Core>

#include "magmas/model/magmas_model.hpp"

namespace magmas::ocp {

/// Static equilibrium of the paper's feedforward (15) at arm angles theta (dim n):
/// q = (theta, delta) (dim n+m) and u = (tau, f) (dim n + 2k). Needs m >= 1, k >= 1.
struct StaticEquilibrium {
  Eigen::VectorXd q, u;
};
StaticEquilibrium static_equilibrium(const MagmasModel& model, const Eigen::VectorXd& theta);

}  // namespace magmas::ocp
