// Static equilibrium of an arm pose (static_equilibrium.hpp).
#include "magmas/ocp/static_equilibrium.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <string>

#include "magmas/control/magmas_controllers.hpp"
#include "magmas/core/error.hpp"
#include "magmas/model/dynamics.hpp"

namespace magmas::ocp {

StaticEquilibrium static_equilibrium(const MagmasModel& model, const Eigen::VectorXd& theta) {
  const int n = model.n(), m = model.m(), k = model.k(), nq = n + m;
  if (theta.size() != n)
    throw InputError("static_equilibrium: theta has size " + std::to_string(theta.size()) + ", expected n = " +
                     std::to_string(n));
  StaticEquilibrium eq;
  eq.q = Eigen::VectorXd::Zero(nq);
  eq.q.head(n) = theta;
  eq.u = Eigen::VectorXd::Zero(n + 2 * k);
  MagmasData<double> d(model);
  // g_delta = g cos(theta_l) a does not depend on delta: evaluate at delta = 0.
  compute_gravity(model, d, ConstVectorRef<double>(eq.q));
  const double th_l = d.theta_bar_l;
  if (m > 0 && k > 0) {
    // (15): thrust normal to the load (theta_ar = theta_bar_l): B_delta = Phi_r (eq. 14).
    Eigen::VectorXd lambda(k), delta(m);
    control::gravity_deflection_feedforward(model, d.gravity.tail(m), model.phi_robot(), lambda, delta);
    eq.q.tail(m) = delta;
    for (int j = 0; j < k; ++j) {
      eq.u(n + 2 * j) = -lambda(j) * std::sin(th_l);
      eq.u(n + 2 * j + 1) = lambda(j) * std::cos(th_l);
    }
  } else if (m > 0) {
    eq.q.tail(m) = -d.gravity.tail(m).cwiseQuotient(model.stiffness_diag());
  }  // m = 0: zero thrust (static_equilibrium.hpp says why), the arm holds it all.
  // Arm torques: tau = g_theta(q) - (sum_j J_f(x_j)^T f_j)_theta at the final q.
  compute_gravity(model, d, ConstVectorRef<double>(eq.q));
  const Eigen::VectorXd gq = d.gravity;
  Eigen::VectorXd tauf = Eigen::VectorXd::Zero(nq);
  for (int j = 0; j < k; ++j)
    add_load_point_force(model, d, ConstVectorRef<double>(eq.q), model.robot_position()(j), eq.u(n + 2 * j),
                         eq.u(n + 2 * j + 1), tauf);
  eq.u.head(n) = gq.head(n) - tauf.head(n);
  return eq;
}

}  // namespace magmas::ocp
