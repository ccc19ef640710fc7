#include "magmas/ocp/static_equilibrium.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include "magmas/control/magmas_controllers.hpp"
#include "magmas/control/trajectory.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/model/dynamics.hpp"

namespace magmas::ocp {

StaticEquilibrium static_equilibrium(const MagmasModel& model, const Eigen::VectorXd& theta) {
  const int n = model.n(), m = model.m(), k = model.k();
  if (theta.size() != n)
    throw InputError("static_equilibrium: theta has size " + std::to_string(theta.size()) + ", expected n = " +
                     std::to_string(n));
  if (m < 1 || k < 1)
    throw InputError("static_equilibrium: needs a flexible load (m >= 1) and an aerial robot (k >= 1); the "
                     "system has m = " + std::to_string(m) + ", k = " + std::to_string(k));
  StaticEquilibrium eq;
  eq.q = Eigen::VectorXd::Zero(n + m);
  eq.q.head(n) = theta;
  MagmasData<double> d(model);
  // g_delta = g cos(theta_l) a does not depend on delta: evaluate at delta = 0.
  compute_gravity(model, d, ConstVectorRef<double>(eq.q));
  const double th_l = d.theta_bar_l;
  // Thrust perpendicular to the load (theta_ar = theta_bar_l): B_delta = Phi_r (eq. 14).
  Eigen::VectorXd lambda(k), delta(m);
  control::gravity_deflection_feedforward(model, d.gravity.tail(m), model.phi_robot(), lambda, delta);
  eq.q.tail(m) = delta;
  compute_gravity(model, d, ConstVectorRef<double>(eq.q));
  const Eigen::VectorXd gq = d.gravity;
  Eigen::VectorXd tauf = Eigen::VectorXd::Zero(n + m);
  eq.u.resize(n + 2 * k);
  for (int j = 0; j < k; ++j) {
    const double fx = -lambda(j) * std::sin(th_l), fy = lambda(j) * std::cos(th_l);
    eq.u(n + 2 * j) = fx;
    eq.u(n + 2 * j + 1) = fy;
    add_load_point_force(model, d, ConstVectorRef<double>(eq.q), model.robot_position()(j), fx, fy, tauf);
  }
  eq.u.head(n) = gq.head(n) - tauf.head(n);
  return eq;
}

}  // namespace magmas::ocp
