#pragma once
/// \file collocation.hpp
/// Direct collocation of an optimal control problem (collocation_problem.hpp),
/// solved by Ipopt: the solver options, the starting point, the result.
///
/// Derivatives: the Jacobian and the Hessian of the Lagrangian are exact and
/// sparse, assembled from the per-point blocks of the PointFunction; their
/// sparsity patterns are fixed at construction from the structure of the
/// per-point blocks (probed once, see CollocationNlpStructure) and never change.
/// Options: exact Hessian (default) or Ipopt's limited-memory quasi-Newton.
/// Ipopt: MUMPS only (the build's only working solver; never user-selectable).
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "magmas/core/error.hpp"
#include "magmas/ocp/collocation_problem.hpp"
#include "magmas/ocp/constraint_violation.hpp"
#include "magmas/ocp/point_function.hpp"

namespace magmas::ocp {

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
  /// MUMPS's fill-reducing ordering of the KKT matrix (Ipopt's mumps_pivot_order): "amd"
  /// (default), "qamd", "amf", "pord", "scotch" or "auto" (MUMPS chooses; it picks AMF here).
  /// On the shipped plan task at N = 400 AMD has 0.64 M factor entries and 21 Mflop a
  /// factorisation against AMF's 0.82 M and 37 Mflop (README, "Plan", Speed).
  std::string mumps_ordering = "amd";
  /// MUMPS's scaling of the KKT matrix (Ipopt's mumps_scaling, MUMPS ICNTL(8)): 0 none
  /// (default), 77 automatic (Ipopt's default), or -2, 1, 3, 4, 7, 8 as in the MUMPS manual. MUMPS's
  /// automatic scaling costs this NLP's solves their accuracy: Ipopt's iterative
  /// refinement then needs 3.6 solves a factorisation instead of 1.6 at N = 400 (README, "Plan", Speed).
  int mumps_scaling = 0;
  /// Called after each Ipopt iteration with its number, the objective and the primal
  /// infeasibility (max constraint violation, problem units); empty: not called. For progress
  /// lines of long solves (`magmas plan` prints one every few seconds on stderr). It must not throw.
  std::function<void(int iteration, double objective, double infeasibility)> on_iteration;
  /// Empty when every field holds, else the message naming the option, its value and
  /// what is expected (solve_collocation throws it as InputError).
  [[nodiscard]] ValidationError validate() const;
};

/// Primal (and optionally dual) starting point, in the layout of the NLP.
struct CollocationGuess {
  Eigen::MatrixXd states;    ///< nx x P
  Eigen::MatrixXd controls;  ///< nu x P
  double final_time = 0.0;   ///< s (used if free final time)
  // Optional multipliers for a warm start (sizes of a previous solve of the same NLP).
  Eigen::VectorXd lambda, z_lower, z_upper;
};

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

/// Solves the NLP. `f` is cloned (the caller's stays untouched). Numerical
/// failure (infeasible, iteration limit, ...) is reported in the result, never thrown;
/// misuse (sizes) throws InputError.
CollocationResult solve_collocation(const CollocationProblem& problem, const PointFunction& f,
                                    const CollocationGuess& guess, const SolverOptions& options = {});

}  // namespace magmas::ocp
