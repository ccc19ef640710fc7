#pragma once
/// \file open_loop_replay.hpp
/// Open-loop replay of a collocation solution by RK4 on its own point function.
#include <Eigen/Core>

#include "magmas/ocp/collocation.hpp"
#include "magmas/ocp/point_function.hpp"

namespace magmas::ocp {

/// Open-loop replay of the planned controls: RK4 on xdot = f(x, u(t)) with the
/// transcription's control interpolation and `substeps` RK4 steps per
/// interval, from the planned x_0. Reports the final-state error and the
/// largest difference of output `compare_output` (e.g. tip deflection) between
/// the replay and the plan at the plan's points.
struct ReplayResult {
  double final_state_error = 0.0;     ///< |x_replay(T) - x_N|_inf
  double max_output_difference = 0.0; ///< max_p |y_replay(t_p) - y_plan(t_p)| of compare_output
  Eigen::VectorXd time;               ///< replay grid, s
  Eigen::MatrixXd states;             ///< nx x steps+1
};
ReplayResult replay_open_loop(const CollocationResult& plan, PointFunction& f, int substeps, int compare_output);

}  // namespace magmas::ocp
