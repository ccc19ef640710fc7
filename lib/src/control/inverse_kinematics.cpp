// Damped-least-squares inverse kinematics of the rigid load (inverse_kinematics.hpp).
#include "magmas/control/inverse_kinematics.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"

namespace magmas::control {

namespace {

/// y(theta) and its Jacobian (3 x n) for the task point at `lever`.
void task_point(const MagmasModel& model, const Eigen::VectorXd& theta, double lever, Eigen::Vector3d& y,
                Eigen::MatrixXd& J) {
  const int n = model.n();
  // Absolute link angles and joint positions; the task point is p_e + lever e_l.
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  double acc = 0.0;
  // Column j: d y / d theta_j = S (y - p_j) for the position, 1 for the angle.
  Eigen::Matrix2Xd joints(2, n);
  for (int i = 0; i < n; ++i) {
    joints.col(i) = p;
    acc += theta(i);
    p += model.link_length()(i) * Eigen::Vector2d(std::cos(acc), std::sin(acc));
  }
  const double th_l = acc + model.clamp_angle();
  p += lever * Eigen::Vector2d(std::cos(th_l), std::sin(th_l));
  y << p, th_l;
  J.resize(3, n);
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector2d r = p - joints.col(j);
    J(0, j) = -r.y();
    J(1, j) = r.x();
    J(2, j) = 1.0;
  }
}

void clamp_into(Eigen::VectorXd& theta, const IkOptions& opt) {
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    if (opt.lower.size() > 0) theta(i) = std::max(theta(i), opt.lower(i));
    if (opt.upper.size() > 0) theta(i) = std::min(theta(i), opt.upper(i));
  }
}

}  // namespace

double wrap_angle_into(double a, double ref, double lo, double hi) {
  const double turn = 2.0 * M_PI;
  double c = ref + std::remainder(a - ref, turn);
  if (c < lo) {
    const double up = c + turn * std::ceil((lo - c) / turn);
    if (up <= hi) c = up;
  } else if (c > hi) {
    const double down = c - turn * std::ceil((c - hi) / turn);
    if (down >= lo) c = down;
  }
  return c;
}

Eigen::Vector3d rigid_task_point(const MagmasModel& model, const Eigen::VectorXd& theta, double lever) {
  if (theta.size() != model.n())
    throw InputError("rigid_task_point: theta has size " + std::to_string(theta.size()) + ", expected n = " +
                     std::to_string(model.n()));
  Eigen::Vector3d y;
  Eigen::MatrixXd J;
  task_point(model, theta, lever, y, J);
  return y;
}

IkResult rigid_inverse_kinematics(const MagmasModel& model, const Eigen::Vector3d& target,
                                  const Eigen::VectorXd& start, const IkOptions& opt) {
  const int n = model.n();
  auto check_size = [&](const Eigen::VectorXd& v, const char* name, bool optional) {
    if ((optional && v.size() == 0) || v.size() == n) return;
    throw InputError(std::string("inverse kinematics: ") + name + " has size " + std::to_string(v.size()) +
                     ", expected n = " + std::to_string(n));
  };
  check_size(start, "start", false);
  check_size(opt.lower, "lower", true);
  check_size(opt.upper, "upper", true);
  check_size(opt.posture, "posture", true);
  if (!target.allFinite() || !start.allFinite())
    throw InputError("inverse kinematics: the target (" + format_number(target(0)) + ", " +
                     format_number(target(1)) + ", " + format_number(target(2)) + ") or the start is not finite");
  if (!(opt.angle_weight >= 0.0) || !(opt.damping > 0.0) || !(opt.tolerance > 0.0) || opt.max_iterations < 1 ||
      !(opt.posture_gain >= 0.0 && opt.posture_gain <= 1.0))
    throw InputError("inverse kinematics: options need angle_weight >= 0, damping > 0, tolerance > 0, "
                     "max_iterations >= 1 and posture_gain in [0, 1]");
  const bool use_angle = opt.angle_weight > 0.0;
  const int r = use_angle ? 3 : 2;

  IkResult res;
  res.theta = start;
  for (int i = 0; i < n; ++i) {
    const double lo = opt.lower.size() ? opt.lower(i) : -INFINITY, hi = opt.upper.size() ? opt.upper(i) : INFINITY;
    if (std::isfinite(lo) || std::isfinite(hi)) res.theta(i) = wrap_angle_into(start(i), start(i), lo, hi);
  }
  clamp_into(res.theta, opt);
  const Eigen::VectorXd posture = opt.posture.size() ? opt.posture : res.theta;

  Eigen::Vector3d y;
  Eigen::MatrixXd J3;
  auto error = [&](const Eigen::VectorXd& th, Eigen::VectorXd& e, Eigen::MatrixXd& J) {
    task_point(model, th, opt.lever, y, J3);
    e.resize(r);
    e(0) = target(0) - y(0);
    e(1) = target(1) - y(1);
    if (use_angle) e(2) = opt.angle_weight * std::remainder(target(2) - y(2), 2.0 * M_PI);
    J = J3.topRows(r);
    if (use_angle) J.row(2) *= opt.angle_weight;
  };
  Eigen::VectorXd e, e_try, theta_try, step;
  Eigen::MatrixXd J, J_try, A(r, r);
  int used = 0;
  // Levenberg-Marquardt on the task alone from theta (in place); returns |e|.
  auto solve_task = [&](Eigen::VectorXd& theta, int budget) {
    error(theta, e, J);
    double mu = opt.damping, err = e.norm();
    for (int it = 0; it < budget && err > opt.tolerance; ++it, ++used) {
      A.noalias() = J * J.transpose();
      A.diagonal().array() += mu * mu;
      step = J.transpose() * A.ldlt().solve(e);
      theta_try = theta + step;
      clamp_into(theta_try, opt);
      error(theta_try, e_try, J_try);
      const double err_try = e_try.norm();
      if (err_try < err) {
        theta = theta_try;
        e = e_try;
        J = J_try;
        err = err_try;
        mu = std::max(0.5 * mu, 1e-9);
      } else {
        mu *= 4.0;
        if (mu > 1e6) break;  // no descent direction left (a bound or a singular reach)
      }
    }
    return err;
  };
  double err = solve_task(res.theta, opt.max_iterations);
  // Posture (redundant arms): projected steps along the task's null space toward
  // the posture, each followed by a re-projection onto the task; a step is kept
  // if the re-projection converges and the posture distance drops, else halved.
  if (err <= opt.tolerance && opt.posture_gain > 0.0 && n > r) {
    double gain = opt.posture_gain;
    Eigen::VectorXd candidate;
    for (int outer = 0; outer < opt.max_iterations && gain > 1e-6; ++outer) {
      error(res.theta, e, J);
      A.noalias() = J * J.transpose();
      A.diagonal().array() += 1e-12;
      const Eigen::VectorXd dp = gain * (posture - res.theta);
      const Eigen::VectorXd dn = dp - J.transpose() * A.ldlt().solve(J * dp);
      if (dn.norm() < 1e-10) break;
      candidate = res.theta + dn;
      clamp_into(candidate, opt);
      const double err_c = solve_task(candidate, 50);
      if (err_c <= opt.tolerance && (candidate - posture).norm() < (res.theta - posture).norm() - 1e-14) {
        res.theta = candidate;
        gain = std::min(2.0 * gain, 1.0);
      } else {
        gain *= 0.5;
      }
    }
    err = solve_task(res.theta, 1);
  }
  res.iterations = used;
  res.residual = err;
  res.converged = err <= opt.tolerance;
  if (!res.converged) {
    const Eigen::Vector3d reached = rigid_task_point(model, res.theta, opt.lever);
    res.message = "the rigid-load pose (" + format_number(target(0), 5) + " m, " + format_number(target(1), 5) +
                  " m" + (use_angle ? ", " + format_number(target(2), 5) + " rad" : std::string()) +
                  ") is not reached: the closest pose inside the joint bounds is (" + format_number(reached(0), 5) +
                  " m, " + format_number(reached(1), 5) + " m, " + format_number(reached(2), 5) +
                  " rad), residual " + format_number(err, 3) + " m";
  }
  return res;
}

}  // namespace magmas::control
