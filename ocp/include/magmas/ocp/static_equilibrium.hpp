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
///  - k >= 1, m = 0 (rigid load): zero thrust, the arm holds the load and the
///    robots. Why not the thrusts that minimise the arm's holding torque |tau|
///    (least squares in the 2k thrust components): with no deflection to cancel,
///    the minimiser also relieves the links' weight through thrusts along the load,
///    far beyond a robot's limit: 89 N for one 1 kg robot at the tip of the paper's
///    arm at its start pose (tip (3.0, 0.2) m, horizontal), 126 N and 56 N for two,
///    against the paper robot's thrust_max 3 m g = 29.4 N (measured with
///    tests/support/model_factory.hpp systems), so the start pose would be refused.
///    Zero is unique, continuous along the guess, inside every robot's bounds when
///    thrust_min = 0 (the default; a positive thrust_min is refused at the start,
///    naming bounds.thrust_min), and the plan's optimiser decides how the robots help
///    during the motion (the cost's reference f^s = 0: thrust costs effort).
///  - k = 0: no thrust; the deflection is the static one under gravity,
///    K delta = -g_delta (K = diag(omega^2), MagmasModel::stiffness_diag).
/// Throws InputError if theta has the wrong size, NumericalError if (15) cannot
/// zero the tip deflection (a robot at a node of every mode).
StaticEquilibrium static_equilibrium(const MagmasModel& model, const Eigen::VectorXd& theta);

}  // namespace magmas::ocp
