#pragma once
/// \file static_equilibrium.hpp
/// Static equilibrium of the MAGMaS at an arm pose: the rest state and the
/// holding controls the plan uses for x_0, u_0, its guess and the cost's
/// reference thrust f^s (magmas_plan.hpp).
#include <Eigen/Core>

#include "magmas/model/magmas_model.hpp"

namespace magmas::ocp {

/// q = (theta, delta) (dim n+m, rad and modal coordinates) and u = (tau (N m, dim n),
/// f_1, ..., f_k (world-frame thrust forces (fx, fy), N, dim 2k)), with
/// qddot(q, 0, u) = 0 (lib's forward_dynamics, the thrusts as the external force
/// sum_j J_f(x_j)^T f_j, as in the plan's point function).
struct StaticEquilibrium {
  Eigen::VectorXd q, u;
};

/// The static equilibrium at arm angles theta (dim n), any n >= 1, m >= 0, k >= 0.
/// Which thrusts hold the pose (the arm torques then balance the rest exactly,
/// tau = g_theta(q) - (sum_j J_f(x_j)^T f_j)_theta):
///  - k >= 1, m >= 1: the paper's feedforward (15): thrusts normal to the load
///    (theta_ar_j = theta_bar_l), the least-norm magnitudes lambda that zero the
///    static tip deflection (control::gravity_deflection_feedforward, k robots),
///    delta = K^-1 (Phi_r lambda - g_delta), so w(L) = 0.
///  - k >= 1, m = 0 (rigid load): the thrusts that minimise the arm's holding
///    torque |tau|_2 (linear least squares in the 2k thrust components, the
///    least-norm minimiser when k robots can zero it: 2k >= n). Why not zero: with
///    a rigid load (15) has no deflection to cancel, and the robots' only role at
///    rest is to unload the arm, which is what they do in the flexible case too
///    (at the tip, (15) carries about the robot's weight and half the load's);
///    zero thrust would leave each robot's own weight on the arm (29 N m on joint 1
///    for the paper's robot at 3 m) and make the cost's reference f^s = 0 pull the
///    plan away from using them. Caveat: the least-squares thrust also offsets the
///    links' weight, so it can exceed a weak robot's thrust_max (the planner then
///    refuses the start pose, naming bounds.thrust_max).
///  - k = 0: no thrust; the deflection is the static one under gravity,
///    K delta = -g_delta (K = diag(omega^2), MagmasModel::stiffness_diag).
/// Throws InputError if theta has the wrong size, NumericalError if (15) cannot
/// zero the tip deflection (a robot at a node of every mode).
StaticEquilibrium static_equilibrium(const MagmasModel& model, const Eigen::VectorXd& theta);

}  // namespace magmas::ocp
