#include "magmas/ocp/plan_warnings.hpp"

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
#include "magmas/ocp/magmas_point_function.hpp"

namespace magmas::ocp {

double grid_omega_h(const MagmasModel& model, const PlanTask& task) {
  if (model.m() == 0) return 0.0;
  const double spacing = task.grid.transcription == Transcription::kTrapezoidal ? task.grid.final_time / task.grid.intervals
                                                                          : task.grid.final_time / (2.0 * task.grid.intervals);
  return spacing * model.omega().maxCoeff();
}

std::vector<PlanWarning> plan_warnings(const MagmasModel& model, const PlanTask& task, const CollocationResult& s) {
  std::vector<PlanWarning> w;
  // The grid of the solved horizon (a free T changes it).
  PlanTask solved = task;
  if (s.final_time > 0.0) solved.grid.final_time = s.final_time;
  const double oh = grid_omega_h(model, solved);
  if (oh > 2.0) {
    const int need = static_cast<int>(std::ceil(
        solved.grid.final_time * model.omega().maxCoeff() / (task.grid.transcription == Transcription::kTrapezoidal ? 2.0 : 4.0)));
    w.push_back({"grid_resolution",
                 "the grid cannot resolve mode " + std::to_string(model.m()) + " (omega = " +
                     format_number(model.omega().maxCoeff(), 4) + " rad/s): h omega = " + format_number(oh, 3) +
                     " > 2 with h = " + format_number(oh / model.omega().maxCoeff(), 4) +
                     " s between collocation points; intervals >= " + std::to_string(need) + " resolve it"});
  }
  if (task.grid.free_final_time && s.final_time > 0.0) {
    const double tol = 1e-5 * std::max(1.0, s.final_time);
    for (auto [bound, key] : {std::pair<double, const char*>{task.grid.final_time_min, "horizon.min"},
                              std::pair<double, const char*>{task.grid.final_time_max, "horizon.max"}})
      if (std::abs(s.final_time - bound) <= tol)
        w.push_back({"final_time_on_bound", "the free final time ended on its bound " + std::string(key) + " = " +
                                                format_number(bound, 6) + " s: the optimum may lie beyond it"});
  }
  const MagmasOutputs out(model);
  if (!task.target_tip_deflection && s.outputs.rows() == out.size() && s.outputs.cols() > 0) {
    const double wT = s.outputs(out.tip_deflection, s.outputs.cols() - 1), lim = 0.05 * model.load_length();
    if (!(std::abs(wT) <= lim))
      w.push_back({"large_final_deflection",
                   "the plan ends with a tip deflection w(L) = " + format_number(1e3 * wT, 4) + " mm, above 0.05 L = " +
                       format_number(1e3 * lim, 4) + " mm, where the small-deflection beam model is no longer "
                       "accurate; " +
                       (model.k() > 0 ? std::string("set target.tip_deflection (e.g. 0) to fix it")
                                      : std::string("with no aerial robot it is the static deflection under "
                                                    "gravity: a stiffer or lighter load reduces it"))});
  }
  return w;
}

}  // namespace magmas::ocp
