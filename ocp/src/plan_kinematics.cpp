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
