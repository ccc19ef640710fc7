#pragma once
/// \file constraint_violation.hpp
/// A violated constraint of a collocation NLP point, for diagnoses of failed solves.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "magmas/ocp/collocation_problem.hpp"
#include "magmas/ocp/point_function.hpp"

namespace magmas::ocp {

/// One violated constraint of a returned point (CollocationResult::largest_violations).
/// kinds: "defect" (a collocation defect row: the named state's equation on the
/// interval [time_begin, time_end]; Hermite-Simpson has a midpoint and a Simpson
/// row per interval), "path" (a PointConstraint at one point, time_begin = time_end),
/// "bound" (a variable bound: a box, or a fixed initial/terminal value).
struct ConstraintViolation {
  std::string kind;
  std::string name;   ///< e.g. "Simpson defect of delta_2", "thrust bound of robot 1",
                      ///< "terminal condition thetadot_1", "upper bound of theta_2"
  double time_begin = 0.0, time_end = 0.0;  ///< s
  double value = 0.0;           ///< the constraint's value (defect: its residual), its units
  double lower = 0.0, upper = 0.0;  ///< its bounds (defect: 0, 0)
  double amount = 0.0;          ///< max(lower - value, value - upper) > 0, its units
  double scaled = 0.0;          ///< amount / scale: the ranking key
  /// "Simpson defect of delta_2 on [1.20, 1.26] s: 3.1e-02" style text.
  std::string describe() const;
};

/// Every violation of `w` (the packed decision vector) above `threshold` (scaled),
/// largest scaled first, at most `count`.
std::vector<ConstraintViolation> rank_violations(const CollocationProblem& problem, const PointFunction& f,
                                                 const Eigen::VectorXd& w, int count, double threshold = 0.0);

}  // namespace magmas::ocp
