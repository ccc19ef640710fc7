// MAGMaS planning (magmas_plan.hpp): transcribe, solve, replay.
#include "magmas/ocp/magmas_plan.hpp"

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

PlanReport plan(const MagmasModel& model, const PlanTask& task, const CollocationResult* warm,
                double replay_control_rate) {
  TranscribedTask tt = transcribe(model, task);
  CollocationGuess guess = tt.guess;
  SolverOptions opt = task.solver;
  if (warm != nullptr && warm->states.cols() == guess.states.cols() && warm->states.rows() == guess.states.rows()) {
    guess = warm->as_guess();
    opt.warm_start = true;
  }
  PlanReport rep;
  rep.solution = solve_collocation(tt.problem, *tt.point_function, guess, opt);
  const MagmasOutputs out(model);
  const CollocationResult& s = rep.solution;
  rep.max_tip_deflection = s.outputs.row(out.tip_deflection).cwiseAbs().maxCoeff();
  rep.peak_thrust_per_robot = Eigen::VectorXd::Zero(model.k());
  for (int j = 0; j < model.k(); ++j) {
    rep.peak_thrust_per_robot(j) = std::sqrt(std::max(0.0, s.outputs.row(out.thrust_sq0 + j).maxCoeff()));
    rep.peak_thrust = std::max(rep.peak_thrust, rep.peak_thrust_per_robot(j));
  }
  rep.peak_torque = s.controls.topRows(model.n()).cwiseAbs().maxCoeff();
  if (!s.success) {
    rep.outcome = "failure";
    rep.diagnosis = "no plan: " + s.status + "; constraint violation " + format_number(s.constraint_violation, 3) +
                    ", largest defect " + format_number(s.max_defect, 3);
    if (s.largest_violations.empty()) {
      rep.diagnosis += "; the returned point satisfies every constraint (to " +
                       format_number(task.solver.constraint_tolerance, 2) + "): the solver stopped before optimality";
    } else {
      rep.diagnosis += "; largest violations: ";
      for (size_t i = 0; i < s.largest_violations.size(); ++i)
        rep.diagnosis += (i ? "; " : "") + s.largest_violations[i].describe();
    }
    const double tip_err = std::hypot(s.outputs(out.tip_x, s.time.size() - 1) - task.target_tip(0),
                                      s.outputs(out.tip_y, s.time.size() - 1) - task.target_tip(1));
    if (tip_err > 1e-3) rep.diagnosis += "; the final tip misses the target by " + format_number(tip_err, 3) + " m";
    for (int j = 0; j < model.k(); ++j) {
      if (rep.peak_thrust_per_robot(j) > task.thrust_max(j) * (1.0 + 1e-6))
        rep.diagnosis += "; aerial robot " + std::to_string(j + 1) + " would need more than its thrust_max = " +
                         format_number(task.thrust_max(j), 5) + " N (" + format_number(rep.peak_thrust_per_robot(j), 5) +
                         " N)";
      const double low = std::sqrt(std::max(0.0, s.outputs.row(out.thrust_sq0 + j).minCoeff()));
      if (task.thrust_min(j) > 0.0 && low < task.thrust_min(j) * (1.0 - 1e-6))
        rep.diagnosis += "; aerial robot " + std::to_string(j + 1) + " would need less than its thrust_min = " +
                         format_number(task.thrust_min(j), 5) + " N (" + format_number(low, 5) + " N)";
    }
    return rep;
  }
  rep.replay = replay_in_simulator(model, s, replay_control_rate, ReplayFeedback::stabilising());
  rep.open_loop = replay_in_simulator(model, s, replay_control_rate);
  rep.replayed = true;
  rep.warnings = plan_warnings(model, task, s);
  // The replay is the plan's independent check: a replay that did not run cleanly
  // (blow-up, or an energy balance the simulator does not trust) checks nothing.
  if (!rep.replay.simulation.ok())
    rep.warnings.push_back({"replay_failed", "the simulator replay (with the joint PD) ended with status " +
                                                 std::string(sim::to_string(rep.replay.simulation.status)) + ": " +
                                                 rep.replay.simulation.message +
                                                 "; the plan is not confirmed by simulation"});
  rep.outcome = rep.warnings.empty() ? "success" : "success_with_warnings";
  return rep;
}

}  // namespace magmas::ocp
