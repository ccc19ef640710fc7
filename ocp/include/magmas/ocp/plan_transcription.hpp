#pragma once
/// \file plan_transcription.hpp
/// Transcription of a planning task into a collocation problem: bounds, the
/// MAGMaS point function, the boundary conditions and the initial guess
/// (the decisions listed in magmas_plan.hpp).
#include <memory>

#include "magmas/model/magmas_model.hpp"
#include "magmas/ocp/collocation.hpp"
#include "magmas/ocp/plan_task.hpp"
#include "magmas/ocp/point_function.hpp"
#include "magmas/ocp/static_equilibrium.hpp"

namespace magmas::ocp {

/// A transcribed task: the problem, the point function and the initial guess.
struct TranscribedTask {
  CollocationProblem problem;
  std::unique_ptr<PointFunction> point_function;
  CollocationGuess guess;
  StaticEquilibrium initial;
};
/// Throws InputError (naming the task file and key) on a task the system cannot
/// do before any solve: an unreachable initial or target pose, bounds of the
/// wrong size, an initial hold thrust above thrust_max, a start pose or target
/// below bounds.min_height, sizes other than n = 3, k = 1, m in {1, 2}.
TranscribedTask transcribe(const MagmasModel& model, const PlanTask& task);

}  // namespace magmas::ocp
