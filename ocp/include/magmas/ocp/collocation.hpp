#pragma once
/// \file collocation.hpp
/// Direct collocation of an optimal control problem, solved by Ipopt.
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
///
/// Derivatives: the Jacobian and the Hessian of the Lagrangian are exact and
/// sparse, assembled from the per-point blocks of the PointFunction; their
/// sparsity patterns are fixed at construction from the structure of the
/// per-point blocks (probed once, see CollocationNlpStructure) and never change.
/// Options: exact Hessian (default) or Ipopt's limited-memory quasi-Newton.
/// Ipopt: MUMPS only (the build's only working solver; never user-selectable).
#include <Eigen/Core>
#include <memory>
#include <string>
#include <utility>
#include <vector>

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

/// Everything that defines the NLP except the point function.
struct CollocationProblem {
  Transcription transcription = Transcription::kHermiteSimpson;
  int intervals = 50;  ///< N >= 1

  // Horizon: fixed (T = final_time) or free in [final_time_min, final_time_max].
  bool free_final_time = false;
  double final_time = 1.0;                      ///< s: the fixed T, or the initial guess of a free T
  double final_time_min = 0.0, final_time_max = 0.0;  ///< s, used only if free
  double time_weight = 0.0;                     ///< w_T (1/s of cost), minimum time if > 0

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

struct SolverOptions {
  bool exact_hessian = true;   ///< false: hessian_approximation limited-memory
  int max_iterations = 500;
  double tolerance = 1e-8;     ///< Ipopt tol (scaled NLP error)
  double constraint_tolerance = 1e-8;  ///< Ipopt constr_viol_tol (unscaled, problem units)
  double max_wall_time_s = 600.0;
  int print_level = 0;         ///< Ipopt print_level, 0 = silent
  /// "gradient-based" (default), "none", "equilibration-based" is not in 3.11.
  std::string nlp_scaling_method = "gradient-based";
  /// "monotone" (default, fastest on the MAGMaS tasks) or "adaptive".
  std::string mu_strategy = "monotone";
  bool warm_start = false;     ///< use the multipliers of the initial guess (warm_start_init_point)
};

/// Primal (and optionally dual) starting point, in the layout of the NLP.
struct CollocationGuess {
  Eigen::MatrixXd states;    ///< nx x P
  Eigen::MatrixXd controls;  ///< nu x P
  double final_time = 0.0;   ///< s (used if free final time)
  // Optional multipliers for a warm start (sizes of a previous solve of the same NLP).
  Eigen::VectorXd lambda, z_lower, z_upper;
};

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

struct CollocationResult {
  bool success = false;          ///< Ipopt Solve_Succeeded or Solved_To_Acceptable_Level
  int ipopt_status = 0;          ///< Ipopt::ApplicationReturnStatus as int
  std::string status;            ///< clear message, e.g. "Infeasible_Problem_Detected: ..."
  int iterations = 0;
  double objective = 0.0;
  double constraint_violation = 0.0;  ///< max |g - bounds| (unscaled)
  double max_defect = 0.0;            ///< max |defect| over the collocation constraints
  double solve_time_s = 0.0;          ///< wall clock of Ipopt's OptimizeTNLP
  double final_time = 0.0;            ///< s
  Eigen::VectorXd time;               ///< dim P, s
  Eigen::MatrixXd states;             ///< nx x P
  Eigen::MatrixXd controls;           ///< nu x P
  Eigen::MatrixXd outputs;            ///< nf x P: F(z_p) at the solution
  CollocationGuess as_guess() const;  ///< the solution as a warm start (with multipliers)
  Eigen::VectorXd lambda, z_lower, z_upper;  ///< final multipliers
  /// Only when !success: the largest (at most 5) constraint violations of the
  /// returned point above the constraint tolerance, largest scaled first
  /// (rank_violations). Empty after a failure means the returned point is
  /// feasible: the solver stopped for another reason (iterations, time, optimality).
  std::vector<ConstraintViolation> largest_violations;
  Transcription transcription = Transcription::kHermiteSimpson;
};

/// Checks `problem` against the point function's sizes; throws InputError naming the field.
void validate(const CollocationProblem& problem, const PointFunction& f);

/// Solves the NLP. `f` is cloned (the caller's stays untouched). Numerical
/// failure (infeasible, iteration limit, ...) is reported in the result, never thrown;
/// misuse (sizes) throws InputError.
CollocationResult solve_collocation(const CollocationProblem& problem, const PointFunction& f,
                                    const CollocationGuess& guess, const SolverOptions& options = {});

/// Control at time t (s, clamped to [0, T]) as the transcription implies:
/// piecewise linear (trapezoidal) or piecewise quadratic (Hermite-Simpson).
/// `u` (dim nu) is overwritten; no allocation.
void interpolate_control(const CollocationResult& r, double t, Eigen::Ref<Eigen::VectorXd> u);
/// State at time t (s, clamped to [0, T]) as the transcription implies, from the
/// states and the derivatives f = r.outputs.topRows(nx): on each interval the
/// quadratic x_k + f_k s + (f_{k+1} - f_k) s^2 / (2h) (trapezoidal), or the cubic
/// Hermite through (x_k, f_k), (x_{k+1}, f_{k+1}) (Hermite-Simpson). `x` (dim nx)
/// is overwritten; no allocation.
void interpolate_state(const CollocationResult& r, double t, Eigen::Ref<Eigen::VectorXd> x);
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

/// Structure of the NLP, exposed for tests: sizes, the sparsity patterns, and
/// the raw TNLP-style evaluations (used to check derivatives by finite differences).
class CollocationNlpStructure {
 public:
  CollocationNlpStructure(const CollocationProblem& problem, const PointFunction& f);
  ~CollocationNlpStructure();
  CollocationNlpStructure(const CollocationNlpStructure&) = delete;
  CollocationNlpStructure& operator=(const CollocationNlpStructure&) = delete;

  int variables() const;
  int constraints() const;
  int jacobian_nonzeros() const;
  int hessian_nonzeros() const;  ///< lower triangle
  const std::vector<int>& jacobian_rows() const;
  const std::vector<int>& jacobian_cols() const;
  const std::vector<int>& hessian_rows() const;
  const std::vector<int>& hessian_cols() const;

  double objective(const Eigen::VectorXd& w);
  Eigen::VectorXd objective_gradient(const Eigen::VectorXd& w);
  Eigen::VectorXd constraint_values(const Eigen::VectorXd& w);
  Eigen::VectorXd jacobian_values(const Eigen::VectorXd& w);  ///< in pattern order
  Eigen::VectorXd hessian_values(const Eigen::VectorXd& w, double sigma, const Eigen::VectorXd& lambda);
  /// Packs a guess into the decision vector.
  Eigen::VectorXd pack(const CollocationGuess& guess) const;

  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace magmas::ocp
