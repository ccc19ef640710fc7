#pragma once
/// \file plan_warnings.hpp
/// Warnings of a converged plan: facts that question its accuracy or optimality.
#include <string>
#include <vector>

#include "magmas/model/magmas_model.hpp"
#include "magmas/ocp/collocation.hpp"
#include "magmas/ocp/plan_task.hpp"

namespace magmas::ocp {

/// A fact about a converged plan that questions its accuracy or optimality.
/// code: "grid_resolution" (h omega_max > 2, h the spacing of the collocation
/// points: T/N trapezoidal, T/(2N) Hermite-Simpson; the highest mode is sampled
/// fewer than pi times per period), "final_time_on_bound" (a free T ended within
/// 1e-5 relative of horizon.min or horizon.max: the optimum may lie beyond it),
/// "large_final_deflection" (no target.tip_deflection and |w(L)| at T above
/// 0.05 L, where the small-deflection Euler-Bernoulli model is no longer accurate);
/// plan() adds "replay_failed" when the simulator replay with the ReplayFeedback does
/// not end with status kSuccess (blow-up, or kInaccurate: its energy balance is off).
struct PlanWarning {
  std::string code, message;
};
/// Warnings of a solved task (`s`: its solution; the grid warning needs only the task).
std::vector<PlanWarning> plan_warnings(const MagmasModel& model, const PlanTask& task, const CollocationResult& s);
/// h omega_max of the task's grid (see PlanWarning), dimensionless.
double grid_omega_h(const MagmasModel& model, const PlanTask& task);

}  // namespace magmas::ocp
