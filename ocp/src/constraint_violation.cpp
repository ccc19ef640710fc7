#include "magmas/ocp/constraint_violation.hpp"

#include <cstdio>
#include <string>

#include "collocation_nlp_impl.hpp"
#include "magmas/core/error.hpp"

namespace magmas::ocp {

std::string ConstraintViolation::describe() const {
  char buf[96];
  if (time_end > time_begin)
    std::snprintf(buf, sizeof buf, " on [%.3f, %.3f] s", time_begin, time_end);
  else
    std::snprintf(buf, sizeof buf, " at t = %.3f s", time_begin);
  char val[160];
  if (kind == "defect")
    std::snprintf(val, sizeof val, ": residual %.3g", value);
  else
    std::snprintf(val, sizeof val, ": %.6g outside [%.6g, %.6g] by %.3g", value, lower, upper, amount);
  return name + buf + val;
}

std::vector<ConstraintViolation> rank_violations(const CollocationProblem& problem, const PointFunction& f,
                                                 const Eigen::VectorXd& w, int count, double threshold) {
  CollocationNlpStructure structure(problem, f);
  if (w.size() != structure.variables())
    throw InputError("rank_violations: the decision vector has " + std::to_string(w.size()) +
                     " entries, expected " + std::to_string(structure.variables()));
  return structure.impl().violations(w.data(), count, threshold);
}

}  // namespace magmas::ocp
