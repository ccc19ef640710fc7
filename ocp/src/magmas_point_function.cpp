// The MAGMaS point function (magmas_point_function.hpp): the functor of
// magmas_point_functor.hpp differentiated by the size-generic AdPointFunction.
#include "magmas/ocp/magmas_point_function.hpp"

#include <string>

#include "magmas/core/error.hpp"
#include "magmas_point_functor.hpp"

namespace magmas::ocp {

std::unique_ptr<PointFunction> make_magmas_point_function(const MagmasModel& model, const PlanWeights& w,
                                                          const Eigen::VectorXd& torque_max,
                                                          const Eigen::VectorXd& thrust_max,
                                                          const Eigen::VectorXd& f_static,
                                                          HessianMethod method) {
  const int n = model.n(), k = model.k();
  if (torque_max.size() != n || thrust_max.size() != k || f_static.size() != 2 * k)
    throw InputError("make_magmas_point_function: torque_max has size " + std::to_string(torque_max.size()) +
                     ", thrust_max " + std::to_string(thrust_max.size()) + ", f_static " +
                     std::to_string(f_static.size()) + "; expected n = " + std::to_string(n) + ", k = " +
                     std::to_string(k) + ", 2k");
  using Functor = detail::MagmasFunctor<double, AdjointScalar, ForwardAD2>;
  using Fn = AdPointFunction<Functor>;
  const MagmasOutputs out(model);
  return std::make_unique<Fn>(Functor(std::make_shared<const MagmasModel>(model), w, torque_max,
                                                   thrust_max, f_static),
                              out.nx, n + 2 * k, out.size(), method);
}

}  // namespace magmas::ocp
