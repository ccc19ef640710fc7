#include "magmas/ocp/plan_kinematics.hpp"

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

Eigen::Vector3d rigid_tip_inverse_kinematics(const MagmasModel& model, const Eigen::Vector3d& tip, int elbow) {
  control::PoseReference r;
  r.pose = tip;
  return control::inverse_kinematics_3link(model, control::end_effector_from_rigid_tip(model, r).pose, elbow);
}

control::IkResult plan_tip_inverse_kinematics(const MagmasModel& model, const Eigen::Vector3d& tip,
                                              const Eigen::VectorXd& seed, const Eigen::VectorXd& lower,
                                              const Eigen::VectorXd& upper, const Eigen::VectorXd& posture,
                                              int elbow) {
  const int n = model.n();
  control::IkOptions opt;
  opt.lever = model.load_length();
  opt.angle_weight = plan_controls_tip_angle(model) ? 1.0 : 0.0;
  opt.lower = lower;
  opt.upper = upper;
  opt.posture = posture;
  Eigen::VectorXd start = seed;
  if (n == 3) {
    try {
      const Eigen::Vector3d th = rigid_tip_inverse_kinematics(model, tip, elbow);
      for (int i = 0; i < n; ++i) start(i) = control::wrap_angle_into(th(i), seed(i), lower(i), upper(i));
    } catch (const InputError&) {
      // Out of the closed form's reach: the damped least squares from the seed.
    }
  }
  return control::rigid_inverse_kinematics(model, tip, start, opt);
}

Eigen::VectorXd plan_ik_seed(const MagmasModel& model, const Eigen::Vector3d& tip, int elbow) {
  const int n = model.n();
  const Eigen::VectorXd& l = model.link_length();
  // n >= 3: the pose's wrist (joint n) w = tip - L e(theta_bar_l) - l_n e(theta_bar_l - theta_l)
  // is the goal of the chain of links 1..n-1, and joint n sets the angle: exact when that
  // chain reaches w. n < 3 (no angle): the goal is the tip, the chain all n links and the
  // load (rigid, at the clamp angle).
  const bool angle = plan_controls_tip_angle(model);
  const int links = angle ? n - 1 : n;
  const double a_link = tip(2) - model.clamp_angle();
  const Eigen::Vector2d goal =
      angle ? Eigen::Vector2d(tip.head<2>() -
                              model.load_length() * Eigen::Vector2d(std::cos(tip(2)), std::sin(tip(2))) -
                              l(n - 1) * Eigen::Vector2d(std::cos(a_link), std::sin(a_link)))
            : Eigen::Vector2d(tip.head<2>());
  Eigen::VectorXd th = Eigen::VectorXd::Zero(n);
  // The chain's end with joints 2..links bent by beta each on the elbow side.
  auto chain_end = [&](double beta) {
    Eigen::Vector2d p = Eigen::Vector2d::Zero();
    double acc = 0.0;
    for (int i = 0; i < links; ++i) {
      acc += i == 0 ? 0.0 : -elbow * beta;
      p += l(i) * Eigen::Vector2d(std::cos(acc), std::sin(acc));
    }
    if (!angle) p += model.load_length() * Eigen::Vector2d(std::cos(acc + model.clamp_angle()),
                                                            std::sin(acc + model.clamp_angle()));
    return p;
  };
  // Bisection on beta for |chain end| = |goal| (the chord shortens as the chain curls,
  // up to beta = 2 pi / segments), from a small bend off the straight singularity.
  const int segments = links + (angle ? 0 : 1);
  double lo = segments > 1 ? 0.3 / (segments - 1) : 0.0, hi = segments > 1 ? std::min(0.9 * M_PI, 2 * M_PI / segments) : 0.0;
  if (segments > 1 && chain_end(lo).norm() > goal.norm()) {
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (chain_end(mid).norm() > goal.norm() ? lo : hi) = mid;
    }
  }
  if (links > 1) th.segment(1, links - 1).setConstant(-elbow * lo);
  const Eigen::Vector2d y = chain_end(lo);
  th(0) = std::atan2(goal(1), goal(0)) - std::atan2(y(1), y(0));  // turn the chain onto the goal
  if (angle) th(n - 1) = a_link - th.head(n - 1).sum();
  return th;
}

Eigen::MatrixXd rigid_tip_jacobian(const MagmasModel& model, const Eigen::VectorXd& theta) {
  const int n = model.n();
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq());
  q.head(n) = theta;
  MagmasData<double> d(model);
  Eigen::MatrixXd J(3, n);
  end_effector_jacobian(model, d, ConstVectorRef<double>(q), J);
  // tip = p_e + L (cos, sin)(theta_bar_l), d theta_bar_l / d theta_i = 1.
  const double L = model.load_length(), th_l = d.theta_bar_l;
  J.row(0) -= L * std::sin(th_l) * J.row(2);
  J.row(1) += L * std::cos(th_l) * J.row(2);
  return J;
}

std::vector<HeightPoint> height_points(const MagmasModel& model) {
  static const char* const kJoint[] = {"elbow", "wrist"};
  std::vector<HeightPoint> hp;
  const int n = model.n();
  for (int i = 1; i <= n; ++i)
    hp.push_back({i == n ? std::string("end effector (clamp)")
                         : n == 3 ? std::string(kJoint[i - 1]) : "joint " + std::to_string(i + 1),
                  i, 0.0});
  const double L = model.load_length();
  for (int q = 1; q <= 4; ++q)
    hp.push_back({q == 4 ? std::string("load tip") : "load at x = " + format_number(q * L / 4.0, 4) + " m", -1,
                  q * L / 4.0});
  for (int j = 0; j < model.k(); ++j)
    hp.push_back({"robot " + std::to_string(j + 1) + " attachment (x = " + format_number(model.robot_position()(j), 4) +
                      " m)",
                  -1, model.robot_position()(j)});
  return hp;
}

}  // namespace magmas::ocp
