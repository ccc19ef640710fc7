#include "magmas/control/trajectory.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "magmas/control/inverse_kinematics.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/sincos.hpp"

namespace magmas::control {

PoseReference EightShapedTrajectory::operator()(double t) const {
  const double a = amplitude_;
  double s1, c1, sh, ch;  // [sin; cos](t), [sin; cos](t / 2)
  sin_cos(t, s1, c1);
  sin_cos(0.5 * t, sh, ch);
  PoseReference r;
  r.pose = nominal_ + a * Eigen::Vector3d(0.1 * s1, 0.1 * ch, 0.2 * sh);
  r.velocity = a * Eigen::Vector3d(0.1 * c1, -0.05 * sh, 0.1 * ch);
  r.acceleration = a * Eigen::Vector3d(-0.1 * s1, -0.025 * ch, -0.05 * sh);
  return r;
}

MinimumJerkTrajectory::MinimumJerkTrajectory(const Eigen::Vector3d& start, const Eigen::Vector3d& goal,
                                             double duration)
    : start_(start), goal_(goal), T_(duration) {
  if (!(duration > 0.0)) throw InputError("minimum-jerk trajectory: duration must be > 0 s");
}

PoseReference MinimumJerkTrajectory::operator()(double t) const {
  const double tau = std::clamp(t / T_, 0.0, 1.0);
  const bool inside = t > 0.0 && t < T_;
  const double s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
  const double ds = inside ? 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / T_ : 0.0;
  const double dds = inside ? 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (T_ * T_) : 0.0;
  PoseReference r;
  r.pose = start_ + s * (goal_ - start_);
  r.velocity = ds * (goal_ - start_);
  r.acceleration = dds * (goal_ - start_);
  return r;
}

PoseReference end_effector_from_rigid_tip(const MagmasModel& model, const PoseReference& tip) {
  const double L = model.load_length();
  const double th = tip.pose.z(), w = tip.velocity.z(), al = tip.acceleration.z();
  double s, c;
  sin_cos(th, s, c);
  const Eigen::Vector2d e(c, s), n(-s, c);
  PoseReference r;
  r.pose.head<2>() = tip.pose.head<2>() - L * e;
  r.pose.z() = th - model.clamp_angle();
  // d/dt (L e) = L w n ; d2/dt2 (L e) = L al n - L w^2 e.
  r.velocity.head<2>() = tip.velocity.head<2>() - L * w * n;
  r.velocity.z() = w;
  r.acceleration.head<2>() = tip.acceleration.head<2>() - L * al * n + L * w * w * e;
  r.acceleration.z() = al;
  return r;
}

Eigen::Vector3d rigid_tip_from_end_effector(const MagmasModel& model, const Eigen::Vector3d& xi) {
  const double th = xi.z() + model.clamp_angle();
  double s, c;
  sin_cos(th, s, c);
  return {xi.x() + model.load_length() * c, xi.y() + model.load_length() * s, th};
}

Eigen::Vector3d inverse_kinematics_3link(const MagmasModel& model, const Eigen::Vector3d& xi, int elbow) {
  if (model.n() != 3) {
    throw InputError("inverse kinematics: the arm has " + std::to_string(model.n()) +
                     " links; the paper's workspace control needs a non-redundant 3-link arm");
  }
  const double l1 = model.link_length()[0], l2 = model.link_length()[1], l3 = model.link_length()[2];
  const double xw = xi.x() - l3 * std::cos(xi.z()), yw = xi.y() - l3 * std::sin(xi.z());
  const double r2 = xw * xw + yw * yw;
  const double c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
  if (!(c2 >= -1.0 && c2 <= 1.0)) {
    std::ostringstream os;
    os << "inverse kinematics: end-effector pose (" << xi.x() << ", " << xi.y() << ", " << xi.z()
       << ") is out of reach: the wrist is " << std::sqrt(r2) << " m from the base, the first two links reach ["
       << std::abs(l1 - l2) << ", " << l1 + l2 << "] m";
    throw InputError(os.str());
  }
  const double t2 = (elbow >= 0 ? -1.0 : 1.0) * std::acos(c2);
  const double t1 = std::atan2(yw, xw) - std::atan2(l2 * std::sin(t2), l1 + l2 * std::cos(t2));
  return {t1, t2, xi.z() - t1 - t2};
}

Eigen::VectorXd arm_posture(const MagmasModel& model, const Eigen::Vector3d& xi, int elbow) {
  const int n = model.n();
  if (n < 2) throw InputError("arm posture: the arm has " + std::to_string(n) + " links, expected >= 2");
  const auto& l = model.link_length();
  const double xw = xi.x() - l(n - 1) * std::cos(xi.z());
  const double yw = xi.y() - l(n - 1) * std::sin(xi.z());
  const int N = n - 1;  // links of the arc
  double lbar = 0.0;
  for (int i = 0; i < N; ++i) lbar += l(i) / N;
  const double d = std::hypot(xw, yw);
  // chord(beta) = lbar sin(N beta / 2) / sin(beta / 2) falls from N lbar (beta = 0) to 0 (beta = 2 pi / N).
  const auto chord = [&](double b) { return b < 1e-12 ? N * lbar : lbar * std::sin(0.5 * N * b) / std::sin(0.5 * b); };
  double lo = 0.0, hi = 2.0 * M_PI / N;
  if (N > 1 && d < N * lbar) {
    for (int it = 0; it < 100; ++it) {
      const double mid = 0.5 * (lo + hi);
      (chord(mid) > d ? lo : hi) = mid;
    }
  }
  const double beta = N > 1 && d < N * lbar ? 0.5 * (lo + hi) : 0.0;
  const double s = elbow >= 0 ? 1.0 : -1.0;
  Eigen::VectorXd theta(n);
  theta(0) = std::atan2(yw, xw) + s * 0.5 * (N - 1) * beta;
  for (int i = 1; i < N; ++i) theta(i) = -s * beta;
  theta(n - 1) = xi.z() - theta.head(N).sum();
  return theta;
}

Eigen::VectorXd arm_inverse_kinematics(const MagmasModel& model, const Eigen::Vector3d& xi, int elbow,
                                       const Eigen::VectorXd& seed) {
  const int n = model.n();
  if (n < 3)
    throw InputError("inverse kinematics: the arm has " + std::to_string(n) +
                     " links; an end-effector pose (x, y, theta) has three degrees of freedom, n >= 3 are needed");
  if (n == 3) return inverse_kinematics_3link(model, xi, elbow);
  if (seed.size() != 0 && seed.size() != n)
    throw InputError("inverse kinematics: the seed has " + std::to_string(seed.size()) + " joint angles, expected " +
                     std::to_string(n));
  IkOptions o;
  o.lever = 0.0;
  o.angle_weight = 1.0;
  o.posture = arm_posture(model, xi, elbow);
  const IkResult r = rigid_inverse_kinematics(model, Eigen::Vector3d(xi.x(), xi.y(), xi.z() + model.clamp_angle()),
                                              seed.size() == n ? seed : o.posture, o);
  if (!r.converged) {
    std::ostringstream os;
    os << "inverse kinematics: end-effector pose (" << xi.x() << ", " << xi.y() << ", " << xi.z()
       << ") not reached by the " << n << "-link arm (residual " << r.residual << " m after " << r.iterations
       << " iterations" << (r.message.empty() ? "" : ": " + r.message) << ")";
    throw InputError(os.str());
  }
  return r.theta;
}

Eigen::VectorXd minimum_norm_joint_rates(const Eigen::Ref<const Eigen::MatrixXd>& J, const Eigen::Vector3d& xi_dot) {
  const Eigen::Matrix3d JJt = J * J.transpose();
  return J.transpose() * JJt.llt().solve(xi_dot);
}

}  // namespace magmas::control
