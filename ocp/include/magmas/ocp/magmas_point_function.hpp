#pragma once
/// \file magmas_point_function.hpp
/// The MAGMaS point function of the collocation (point_function.hpp): the
/// flexible dynamics (10) f = (qdot, qddot), the running cost and the outputs the
/// plan constrains, with their indices (MagmasOutputs; layout: magmas_plan.hpp).
#include <memory>

#include <Eigen/Core>
#include "magmas/model/magmas_model.hpp"
#include "magmas/ocp/plan_task.hpp"
#include "magmas/ocp/point_function.hpp"

namespace magmas::ocp {

/// The MAGMaS point function (outputs above). torque_max dim n, thrust_max dim k
/// (cost scales), f_static dim 2k. `method`: how the exact Hessian is computed
/// (point_function.hpp; the default is the fast second-order adjoint).
std::unique_ptr<PointFunction> make_magmas_point_function(
    const MagmasModel& model, const PlanWeights& w, const Eigen::VectorXd& torque_max,
    const Eigen::VectorXd& thrust_max, const Eigen::VectorXd& f_static,
    HessianMethod method = HessianMethod::kSecondOrderAdjoint);

/// Output indices of the MAGMaS point function.
struct MagmasOutputs {
  int nx, cost, tip_x, tip_y, tip_angle, thrust_sq0, tip_deflection, load_angle, height0, heights;
  explicit MagmasOutputs(const MagmasModel& m)
      : nx(2 * m.nq()), cost(nx), tip_x(nx + 1), tip_y(nx + 2), tip_angle(nx + 3), thrust_sq0(nx + 4),
        tip_deflection(nx + 4 + m.k()), load_angle(nx + 5 + m.k()), height0(nx + 6 + m.k()),
        heights(m.n() + 4 + m.k()) {}
  /// Number of outputs.
  int size() const { return height0 + heights; }
};

}  // namespace magmas::ocp
