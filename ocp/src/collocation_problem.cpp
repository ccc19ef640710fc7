#include "magmas/ocp/collocation_problem.hpp"

#include <cmath>
#include <string>

#include "magmas/core/error.hpp"

namespace magmas::ocp {

const char* to_string(Transcription t) {
  return t == Transcription::kTrapezoidal ? "trapezoidal" : "hermite-simpson";
}

ValidationError CollocationGrid::validate() const {
  if (intervals < 1 || intervals > kMaxIntervals)
    return "intervals = " + std::to_string(intervals) + ", expected 1.." + std::to_string(kMaxIntervals);
  if (!(final_time > 0.0) || !std::isfinite(final_time))
    return "final_time = " + std::to_string(final_time) + " s, expected > 0";
  if (free_final_time && !(final_time_min > 0.0 && final_time_min <= final_time_max && std::isfinite(final_time_max)))
    return "free final time bounds [" + std::to_string(final_time_min) + ", " + std::to_string(final_time_max) +
           "] s, expected 0 < min <= max < inf";
  return std::nullopt;
}

ValidationError validate(const CollocationProblem& pb, const PointFunction& f) {
  const int nx = f.nx(), nu = f.nu(), nf = f.nf();
  auto fail = [](const std::string& m) -> ValidationError { return "collocation problem: " + m; };
  if (nf < nx + 1) return fail("the point function has nf = " + std::to_string(nf) + " outputs, expected >= nx + 1");
  if (auto e = pb.CollocationGrid::validate()) return fail(*e);
  auto check_size = [&](const Eigen::VectorXd& v, int n, const char* name) -> ValidationError {
    if (v.size() != 0 && v.size() != n)
      return fail(std::string(name) + " has size " + std::to_string(v.size()) + ", expected " + std::to_string(n) +
                  " (or empty)");
    return std::nullopt;
  };
  if (auto e = check_size(pb.x_lower, nx, "x_lower")) return e;
  if (auto e = check_size(pb.x_upper, nx, "x_upper")) return e;
  if (auto e = check_size(pb.u_lower, nu, "u_lower")) return e;
  if (auto e = check_size(pb.u_upper, nu, "u_upper")) return e;
  if (auto e = check_size(pb.x_initial, nx, "x_initial")) return e;
  if (auto e = check_size(pb.x_final, nx, "x_final")) return e;
  if (auto e = check_size(pb.u_initial, nu, "u_initial")) return e;
  if (auto e = check_size(pb.smoothness, nu, "smoothness")) return e;
  for (Eigen::Index i = 0; i < pb.smoothness.size(); ++i)
    if (!(pb.smoothness(i) >= 0.0)) return fail("smoothness[" + std::to_string(i) + "] must be >= 0");
  const int P = pb.points();
  const TrackingCost& tc = pb.tracking;
  if (auto e = check_size(tc.state_weight, nx, "tracking.state_weight")) return e;
  if (auto e = check_size(tc.control_weight, nu, "tracking.control_weight")) return e;
  if (auto e = check_size(tc.terminal_weight, nx, "tracking.terminal_weight")) return e;
  for (const Eigen::VectorXd* v : {&tc.state_weight, &tc.control_weight, &tc.terminal_weight})
    for (Eigen::Index i = 0; i < v->size(); ++i)
      if (!((*v)(i) >= 0.0) || !std::isfinite((*v)(i))) return fail("tracking weights must be finite and >= 0");
  auto check_ref = [&](const Eigen::MatrixXd& r, int rows, const char* name) -> ValidationError {
    if (r.size() != 0 && (r.rows() != rows || r.cols() != P || !r.allFinite()))
      return fail(std::string(name) + " is " + std::to_string(r.rows()) + " x " + std::to_string(r.cols()) +
                  ", expected " + std::to_string(rows) + " x " + std::to_string(P) + " finite values (or empty)");
    return std::nullopt;
  };
  if (auto e = check_ref(tc.state_reference, nx, "tracking.state_reference")) return e;
  if (auto e = check_ref(tc.control_reference, nu, "tracking.control_reference")) return e;
  if (!tc.empty() && pb.free_final_time) return fail("a tracking cost needs a fixed final time");
  for (size_t i = 0; i < pb.point_constraints.size(); ++i) {
    const PointConstraint& c = pb.point_constraints[i];
    if (c.point < 0 || c.point >= P || c.output < 0 || c.output >= nf || !(c.lower <= c.upper))
      return fail("point_constraints[" + std::to_string(i) + "] = (point " + std::to_string(c.point) + ", output " +
           std::to_string(c.output) + ", [" + std::to_string(c.lower) + ", " + std::to_string(c.upper) +
           "]) expected point < " + std::to_string(P) + ", output < " + std::to_string(nf) + ", lower <= upper");
  }
  return std::nullopt;
}

}  // namespace magmas::ocp
