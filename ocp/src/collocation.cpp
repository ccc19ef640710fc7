// Solving the collocation NLP with Ipopt (collocation.hpp).
#include "magmas/ocp/collocation.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include "collocation_nlp_impl.hpp"
#include "collocation_tnlp.hpp"
#include "magmas/core/error.hpp"

namespace magmas::ocp {

using detail::CollocationTnlp;

namespace {

std::string status_message(Ipopt::ApplicationReturnStatus st) {
  using namespace Ipopt;
  switch (st) {
    case Solve_Succeeded: return "Solve_Succeeded: optimal solution found";
    case Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level: solution acceptable (tolerance not reached)";
    case Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected: the constraints cannot be satisfied (restoration converged to a "
             "point of locally minimal infeasibility)";
    case Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small: no progress possible";
    case Diverging_Iterates: return "Diverging_Iterates: the iterates diverge (unbounded problem?)";
    case User_Requested_Stop: return "User_Requested_Stop";
    case Feasible_Point_Found: return "Feasible_Point_Found";
    case Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded: raise max_iterations or improve the guess";
    case Restoration_Failed: return "Restoration_Failed: could not reduce the constraint violation (likely infeasible)";
    case Error_In_Step_Computation: return "Error_In_Step_Computation: the linear solver failed";
    case Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom: more equality constraints than free variables";
    case Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Invalid_Option: return "Invalid_Option";
    case Invalid_Number_Detected: return "Invalid_Number_Detected: a NaN or Inf in a model evaluation";
    case Unrecoverable_Exception: return "Unrecoverable_Exception";
    case NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Insufficient_Memory: return "Insufficient_Memory";
    case Internal_Error: return "Internal_Error";
  }
  return "Unknown Ipopt status " + std::to_string(static_cast<int>(st));
}

void set_option(Ipopt::SmartPtr<Ipopt::IpoptApplication>& app, const std::string& key, const std::string& value) {
  if (!app->Options()->SetStringValue(key, value))
    throw InputError("Ipopt option " + key + " = '" + value + "' was rejected");
}
void set_option(Ipopt::SmartPtr<Ipopt::IpoptApplication>& app, const std::string& key, double value) {
  if (!app->Options()->SetNumericValue(key, value))
    throw InputError("Ipopt option " + key + " = " + std::to_string(value) + " was rejected");
}
void set_option(Ipopt::SmartPtr<Ipopt::IpoptApplication>& app, const std::string& key, int value) {
  if (!app->Options()->SetIntegerValue(key, value))
    throw InputError("Ipopt option " + key + " = " + std::to_string(value) + " was rejected");
}

/// Ipopt's mumps_pivot_order (MUMPS ICNTL(7)) of an ordering name, -1 if unknown. METIS (5)
/// is not offered: Debian's MUMPS is built without it.
int mumps_ordering_code(const std::string& name) {
  if (name == "amd") return 0;
  if (name == "amf") return 2;
  if (name == "scotch") return 3;
  if (name == "pord") return 4;
  if (name == "qamd") return 6;
  if (name == "auto") return 7;
  return -1;
}

}  // namespace

ValidationError SolverOptions::validate() const {
  if (nlp_scaling_method != "gradient-based" && nlp_scaling_method != "none")
    return "solver option nlp_scaling_method = '" + nlp_scaling_method + "', expected gradient-based or none";
  if (mu_strategy != "monotone" && mu_strategy != "adaptive")
    return "solver option mu_strategy = '" + mu_strategy + "', expected monotone or adaptive";
  if (mumps_ordering_code(mumps_ordering) < 0)
    return std::string("solver option mumps_ordering = '") + mumps_ordering +
           "', expected amd, qamd, amf, pord, scotch or auto";
  const int sc = mumps_scaling;
  if (!(sc == -2 || sc == 0 || sc == 1 || sc == 3 || sc == 4 || sc == 7 || sc == 8 || sc == 77))
    return std::string("solver option mumps_scaling = ") + std::to_string(sc) +
           ", expected one of -2, 0, 1, 3, 4, 7, 8, 77";
  if (max_iterations < 0)
    return "solver option max_iterations = " + std::to_string(max_iterations) + ", expected >= 0";
  return std::nullopt;
}

CollocationGuess CollocationResult::as_guess() const {
  CollocationGuess g;
  g.states = states;
  g.controls = controls;
  g.final_time = final_time;
  g.lambda = lambda;
  g.z_lower = z_lower;
  g.z_upper = z_upper;
  return g;
}

CollocationResult solve_collocation(const CollocationProblem& problem, const PointFunction& f,
                                    const CollocationGuess& guess, const SolverOptions& options) {
  require_valid(options.validate());

  CollocationNlpStructure structure(problem, f);
  CollocationNlpStructure::Impl& s = structure.impl();
  Eigen::VectorXd w0 = s.pack(guess);

  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  set_option(app, "sb", std::string("yes"));
  set_option(app, "print_level", options.print_level);
  set_option(app, "linear_solver", std::string("mumps"));  // the only working solver of the Debian build
  // MUMPS workspace: Ipopt's default over-allocates 1000 % of MUMPS's estimate,
  // and the page faults of that allocation at every factorisation cost 40 % of
  // the CPU time at N = 200 (measured: 2.9 -> 1.8 s, user + sys, shipped task);
  // neutral at N <= 100. Ipopt enlarges it by itself if MUMPS runs short.
  set_option(app, "mumps_mem_percent", 100);
  // The KKT matrix is banded in time (the variables are stored point by point, a defect
  // row touches two or three neighbouring points, a path row one). AMD keeps its fill
  // at 0.64 M entries (shipped task, N = 400; MUMPS's own choice, AMF: 0.82 M) and,
  // without MUMPS's automatic scaling, one refinement step suffices: the search
  // direction costs 1.6x less at N = 400, the whole solve 1.3-1.5x (README, "Plan", Speed).
  set_option(app, "mumps_pivot_order", mumps_ordering_code(options.mumps_ordering));
  set_option(app, "mumps_scaling", options.mumps_scaling);
  set_option(app, "hessian_approximation", std::string(options.exact_hessian ? "exact" : "limited-memory"));
  set_option(app, "tol", options.tolerance);
  set_option(app, "constr_viol_tol", options.constraint_tolerance);
  set_option(app, "max_iter", options.max_iterations);
  set_option(app, "max_cpu_time", options.max_wall_time_s);
  set_option(app, "nlp_scaling_method", options.nlp_scaling_method);
  set_option(app, "mu_strategy", options.mu_strategy);
  const bool warm = options.warm_start && guess.lambda.size() == s.ncon && guess.z_lower.size() == s.nvar;
  if (warm) {
    set_option(app, "warm_start_init_point", std::string("yes"));
    set_option(app, "warm_start_bound_push", 1e-9);
    set_option(app, "warm_start_mult_bound_push", 1e-9);
    set_option(app, "mu_init", 1e-6);
  }

  CollocationResult r;
  r.transcription = problem.transcription;
  Ipopt::ApplicationReturnStatus st = app->Initialize();
  if (st != Ipopt::Solve_Succeeded) {
    r.ipopt_status = static_cast<int>(st);
    r.status = "Ipopt initialisation failed: " + status_message(st);
    return r;
  }
  Ipopt::SmartPtr<CollocationTnlp> tnlp = new CollocationTnlp(s, w0, guess, warm);
  tnlp->on_iteration_ = options.on_iteration;
  const auto t0 = std::chrono::steady_clock::now();
  st = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(tnlp)));
  r.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.ipopt_status = static_cast<int>(st);
  r.status = status_message(st);
  if (!tnlp->eval_error_.empty()) r.status += " (last model evaluation error: " + tnlp->eval_error_ + ")";
  r.success = st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level;
  r.iterations = tnlp->iterations_;
  if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics(); Ipopt::IsValid(stats))
    r.iterations = stats->IterationCount();
  const Eigen::VectorXd x = tnlp->finalized_ ? tnlp->x_ : w0;
  if (tnlp->finalized_) {
    r.lambda = tnlp->lambda_;
    r.z_lower = tnlp->zl_;
    r.z_upper = tnlp->zu_;
  }
  try {
    r.objective = s.objective(x.data());
    r.max_defect = s.max_defect(x.data());
    r.constraint_violation = s.constraint_violation(x.data());
    // A failed solve names what it could not satisfy (above Ipopt's own tolerance).
    if (!r.success) r.largest_violations = s.violations(x.data(), 5, options.constraint_tolerance);
  } catch (const std::exception& e) {
    r.success = false;
    r.status += " (final point not evaluable: " + std::string(e.what()) + ")";
    r.objective = r.max_defect = r.constraint_violation = std::numeric_limits<double>::quiet_NaN();
  }
  r.final_time = s.T(x.data());
  const int P = s.P;
  r.time.resize(P);
  r.states.resize(s.nx, P);
  r.controls.resize(s.nu, P);
  r.outputs.resize(s.nf, P);
  for (int p = 0; p < P; ++p) {
    r.time(p) = r.final_time * p / (P - 1);
    r.states.col(p) = x.segment(s.var(p, 0), s.nx);
    r.controls.col(p) = x.segment(s.var(p, s.nx), s.nu);
    try {
      s.fn->eval(x.data() + s.var(p, 0), r.outputs.col(p).data());
    } catch (const std::exception&) {
      r.outputs.col(p).setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  }
  return r;
}

}  // namespace magmas::ocp
