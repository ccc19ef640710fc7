#pragma once
/// \file collocation_problem.hpp
/// The optimal control problem of a direct collocation (collocation.hpp):
/// transcription, horizon, bounds, path constraints and cost terms.
///
///
/// Transcriptions (uniform grid, N intervals, h = T / N, t_k = k h):
///  - Trapezoidal (Betts 2010, Sec. 4.5.2): nodes z_k = (x_k, u_k), k = 0..N,
///        x_{k+1} - x_k - h/2 (f_k + f_{k+1}) = 0,
///    controls piecewise linear between nodes, cost by the trapezoidal rule.
///    Second order.
///  - Hermite-Simpson, separated form (Hargraves & Paris 1987; Betts 2010,
///    Sec. 4.5.4): nodes and midpoints z_c = (x_c, u_c) are all variables,
///        x_c - (x_k + x_{k+1})/2 - h/8 (f_k - f_{k+1}) = 0,
///        x_{k+1} - x_k - h/6 (f_k + 4 f_c + f_{k+1}) = 0,
///    controls piecewise quadratic through u_k, u_c, u_{k+1}, cost by Simpson's
///    rule. Fourth order for smooth solutions. The separated form keeps every
///    f evaluation a function of one point, so derivatives stay per-point
///    blocks (point_function.hpp).
///  Points are stored in time order: trapezoidal p = k; Hermite-Simpson p = 2k
///  for node k and 2k+1 for the midpoint of interval k (P = N+1 or 2N+1 points).
///
/// Decision vector: [z_0, ..., z_{P-1}, T] (T only with free final time),
/// nz = nx + nu per point.
///
/// Objective: w_T T + (T/N) sum_p beta_p l(z_p) + sum_p sum_i s_i (u_{p+1,i} - u_{p,i})^2 / dt0
///            + the optional least-squares tracking term (TrackingCost, fixed T only),
/// with beta_p the quadrature weights of the transcription, dt0 = T_guess/(P-1)
/// a FIXED nominal spacing (so that the smoothness term is quadratic and
/// independent of T; with free final time it is a penalty on control increments).
///
/// Constraints: the defects above, and point-output constraints
/// lo <= F_o(z_p) <= hi on any output o of the point function at any point p
/// (path constraints on every point, boundary conditions on one).
#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "magmas/core/error.hpp"
#include "magmas/ocp/point_function.hpp"

namespace magmas::ocp {

enum class Transcription { kTrapezoidal, kHermiteSimpson };
const char* to_string(Transcription t);

/// lo <= F_output(z_point) <= hi. point in [0, P-1] (time-ordered points).
struct PointConstraint {
  PointConstraint() = default;
  PointConstraint(int point_, int output_, double lower_, double upper_, std::string name_ = {}, double scale_ = 1.0)
      : point(point_), output(output_), lower(lower_), upper(upper_), name(std::move(name_)), scale(scale_) {}
  int point = 0;
  int output = 0;
  double lower = 0.0, upper = 0.0;
  /// For diagnoses (ConstraintViolation): what the row means, e.g. "thrust bound of
  /// robot 1" (empty: "output <o>"), and the scale (> 0, output units per problem
  /// unit) by which its violation is divided when violations are ranked, e.g.
  /// 2 thrust_max for |f|^2 <= thrust_max^2 (a violation then reads in N).
  std::string name;
  double scale = 1.0;
};

/// Least-squares tracking of a reference, quadratic in the decision variables
/// (so its derivatives are exact constants; used by the nonlinear MPC):
///     (T/N) sum_p beta_p [ sum_i Wx_i (x_p,i - xr_p,i)^2 + sum_i Wu_i (u_p,i - ur_p,i)^2 ]
///   + sum_i Wf_i (x_{P-1},i - xr_{P-1},i)^2,
/// beta_p the transcription's quadrature weights (the integral of the weighted
/// squared error). Diagonal weights >= 0: state_weight dim nx, control_weight
/// dim nu, terminal_weight dim nx (empty = 0); references nx x P and nu x P at the
/// time-ordered points (empty = 0). Fixed final time only.
struct TrackingCost {
  Eigen::VectorXd state_weight, control_weight, terminal_weight;
  Eigen::MatrixXd state_reference, control_reference;
  bool empty() const { return state_weight.size() == 0 && control_weight.size() == 0 && terminal_weight.size() == 0; }
};

/// The time grid of a collocation: the transcription, N intervals and the horizon T
/// (fixed, or free in [final_time_min, final_time_max] with the cost w_T T). Shared by
/// CollocationProblem (its base) and the planning task (PlanTask::grid), so that each
/// default lives here once.
struct CollocationGrid {
  Transcription transcription = Transcription::kHermiteSimpson;
  int intervals = 50;  ///< N >= 1

  // Horizon: fixed (T = final_time) or free in [final_time_min, final_time_max].
  bool free_final_time = false;
  double final_time = 1.0;                      ///< s: the fixed T, or the initial guess of a free T
  double final_time_min = 0.0, final_time_max = 0.0;  ///< s, used only if free
  double time_weight = 0.0;                     ///< w_T (1/s of cost), minimum time if > 0

  /// Largest N accepted: the NLP has about N (2 nx + nu) variables for Hermite-Simpson, and
  /// beyond a few thousand intervals a grid is a typo rather than a plan.
  static constexpr int kMaxIntervals = 5000;
  /// The one check of the grid: intervals in 1..kMaxIntervals, final_time > 0 and finite,
  /// and for a free final time 0 < final_time_min <= final_time_max < inf.
  [[nodiscard]] ValidationError validate() const;
};

/// Everything that defines the NLP except the point function: the grid, then the
/// bounds, boundary values, path constraints and cost terms.
struct CollocationProblem : CollocationGrid {

  // Box bounds on every point (dim nx / nu; +-inf allowed, 2e19 is Ipopt's infinity).
  Eigen::VectorXd x_lower, x_upper, u_lower, u_upper;
  // Boundary values on the first/last node: NaN entries are free.
  Eigen::VectorXd x_initial, x_final;
  /// Control values fixed on the first node (NaN entries free, empty = all free).
  Eigen::VectorXd u_initial;

  /// Weights s_i >= 0 of the control-increment (smoothness) term, dim nu (empty = 0).
  Eigen::VectorXd smoothness;

  std::vector<PointConstraint> point_constraints;

  TrackingCost tracking;  ///< optional, see TrackingCost

  /// Names of the states (dim nx) and controls (dim nu) for diagnoses, e.g.
  /// "theta_1", "tau_2" (empty: "x_<i>", "u_<i>", 1-based).
  std::vector<std::string> state_names, control_names;

  /// Number of points P for the transcription and N.
  int points() const { return transcription == Transcription::kTrapezoidal ? intervals + 1 : 2 * intervals + 1; }
  /// Index of node k (0..N) among the points.
  int node_point(int k) const { return transcription == Transcription::kTrapezoidal ? k : 2 * k; }
};

/// Checks `problem` against the point function's sizes: empty when it holds, else the
/// message naming the field, its value and what is expected.
[[nodiscard]] ValidationError validate(const CollocationProblem& problem, const PointFunction& f);

}  // namespace magmas::ocp
