#pragma once
/// \file rti_mpc.hpp
/// Real-time nonlinear MPC of the whole MAGMaS: the real-time iteration (RTI) of
/// M. Diehl, H. G. Bock and J. P. Schloeder, "A real-time iteration scheme for
/// nonlinear optimization in optimal feedback control", SIAM J. Control Optim. 43(5)
/// (2005) 1714-1736, on the nonlinear MPC's own NLP (mpc_tracking_problem.hpp: the
/// same cost, thrust-norm bounds, torque limits and reference as nonlinear_mpc.hpp),
/// transcribed by trapezoidal collocation (collocation_problem.hpp).
///
/// One tick = one sequential-quadratic-programming step, split in two phases:
///  - preparation (before the measurement): shift the previous solution by one tick
///    (interpolated, the last point held), evaluate the dynamics f and their Jacobians
///    at every point (forward AD of lib's templated dynamics, fixed-capacity
///    derivatives), linearise the defects and the thrust norms, write the QP
///    stage-wise (below), condense it and factor its Hessian and the previous active
///    set (ocp_qp_condensing.hpp): everything that does not need x0;
///  - feedback (measurement in, first control out): dx0 = x0 - xbar_0 enters the QP's
///    gradient and row bounds, the dense dual active-set QP is solved from the
///    prepared working set, and u_0 = ubar_0 + du_0 is applied at once. The full
///    step is then taken on the whole trajectory (no line search, as in Diehl et al.:
///    the contraction relies on the small change of the problem between ticks).
/// Iterated at a fixed x0 (iterate()), the same steps are a full-step SQP that
/// converges to the NLP's solution, i.e. to what NonlinearMpc's Ipopt returns for
/// the same problem (tested to 1e-6).
///
/// Hessian: Gauss-Newton. The cost is a sum of squares linear in the points'
/// variables, so its Gauss-Newton Hessian is its exact Hessian; what it omits is
/// the curvature of the constraints weighted by their multipliers (Bock's generalised
/// Gauss-Newton). One convex part of it is added: -2 y I on the thrust block of an
/// active upper thrust bound (|f|^2 <= thrust_max^2, multiplier y <= 0 of the last QP);
/// without it the linearised annulus leaves the thrust direction free and full steps
/// cycle. The defects' and the lower bounds' curvature stay out, so the SQP converges
/// linearly where they matter (measured rate 0.55 with active lower bounds). The exact
/// Hessian of the Lagrangian is not offered: it is indefinite in general and the
/// dense QP needs a convex one.
///
/// The QP stage-wise. Trapezoidal defects d_p = x_{p+1} - x_p - h/2 (f_p + f_{p+1})
/// linearised at (xbar, ubar) with A_p, B_p = df/dx, df/du read
///     (I - h/2 A_{p+1}) dx_{p+1} - h/2 B_{p+1} du_{p+1} = (I + h/2 A_p) dx_p + h/2 B_p du_p - dbar_p.
/// x_{p+1} depends on u_{p+1}: with the stage state xi_p = (I - h/2 A_p) dx_p - h/2 B_p du_p
/// (xi_0 = dx_0) the QP is an OCP QP with state dim nx and input dim nu at every stage:
///     xi_{p+1} = (I + h/2 A_p) E_p xi_p + ((I + h/2 A_p) F_p + h/2 B_p) du_p - dbar_p,
///     dx_p = E_p xi_p + F_p du_p,  E_p = (I - h/2 A_p)^-1, F_p = E_p h/2 B_p  (E_0 = I, F_0 = 0),
/// the tracking cost on dx_p written in (xi_p, du_p) (cross terms S_p), the thrust rows
/// |fbar_j|^2 + 2 fbar_j^T df_j in [thrust_min_j^2, thrust_max_j^2] on du_p, the torque
/// limits as bounds on du_p. Requires I - h/2 A_p invertible: h below 2 / (the largest
/// real eigenvalue of A), true unless an open-loop instability is faster than 40 1/s
/// at h = 50 ms (otherwise prepare() throws NumericalError naming the point and 2/h).
///
/// Optional constraints of the linear MPC (RtiSettings): the soft bound on the tip
/// deflection |w(L)| = |Phi(L)^T delta| <= w_max + s_p at every point p >= 1, slack
/// penalty rho1 s + rho2 s^2 integrated with the trapezoidal weights, the slacks as
/// extra inputs of the stages (an exact penalty for rho1 above the bound's multiplier);
/// and a rate limit on the thrust magnitudes, |f_p| - |f_{p-1}| linearised between points,
/// with the previous point's thrust increment as extra stage state (and at p = 0 the last
/// commanded force f_prev - fbar_0 as part of x0).
///
/// Between ticks the plan is applied as NonlinearMpc does (PlannedControls: the
/// interpolated controls plus a joint PD on the deviation from the predicted joint
/// trajectory; the commanded thrust clamped to the bounds). delay_ticks = 1 applies
/// the plan of tick j from tick j + 1 (one tick of computation delay).
/// Sizes: n >= 3, m >= 1, k >= 1 (those of mpc_tracking_problem.hpp).
#include <Eigen/Core>
#include <Eigen/LU>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "magmas/control/magmas_controllers.hpp"
#include "magmas/core/error.hpp"
#include "magmas/ocp/collocation.hpp"
#include "magmas/ocp/mpc_tracking_problem.hpp"
#include "magmas/ocp/plan_replay.hpp"
#include "magmas/qp/ocp_qp.hpp"
#include "magmas/qp/ocp_qp_condensing.hpp"
#include "magmas/sim/simulator.hpp"

namespace magmas::ocp {

struct RtiSettings {
  double rate = 100.0;            ///< Hz, real-time iterations per second (> 0)
  double control_rate = 1000.0;   ///< Hz, the rate compute() is called at (>= rate)
  double horizon = 1.0;           ///< s, Th (> 0)
  int intervals = 20;             ///< N (2..500), trapezoidal collocation
  NmpcWeights weights;            ///< of the tracking cost (those of the nonlinear MPC)
  ReplayFeedback inner{200.0, 20.0};  ///< joint PD between ticks
  int elbow = 1;                  ///< IK branch of the reference
  int delay_ticks = 0;            ///< 0, or 1: the plan of tick j is applied from tick j + 1
  /// SQP iterations of the first tick (from the reference as guess), to this step tolerance.
  int initial_iterations = 30;
  double initial_tolerance = 1e-8;
  int qp_max_iterations = 0;      ///< active-set changes per QP (0: the dense QP's default)
  /// Soft bound w_max on |w(L)| (m); +inf = off. Weights per m and per m^2 of slack (per s).
  double tip_deflection_max = std::numeric_limits<double>::infinity();
  double soft_linear_weight = 1e6;
  double soft_quadratic_weight = 1e6;
  /// Rate limit on each robot's thrust magnitude |f_j|, N/s; +inf = off. Linearised rows
  /// between consecutive points (|f_p| - |f_{p-1}| within rate_limit h) and, at the first
  /// point, |f_0| within rate_limit / control_rate of the last command (what a rate-limited
  /// actuator allows at the next control tick); the direction is free.
  double rate_limit = std::numeric_limits<double>::infinity();
  /// Empty when every field holds, else the message naming the field, its value and
  /// what is expected (the constructor of RtiMpc throws it as InputError).
  [[nodiscard]] ValidationError validate() const;
};

/// One real-time iteration, for the statistics.
struct RtiTick {
  double time = 0.0;                 ///< s, simulation time of the tick
  double preparation_seconds = 0.0;  ///< wall time of the preparation that served this tick (0 at the first)
  /// Wall time from the measurement to the updated plan (the QP and the step; the first
  /// tick: the whole initial SQP).
  double feedback_seconds = 0.0;
  int qp_iterations = 0;             ///< active-set changes of the QP (the first tick: SQP iterations)
  bool success = false;              ///< the QP solved
  double max_slack = 0.0;            ///< m, largest tip-bound slack of the plan (0 when off)
  std::string status;                ///< the QP's message
};

/// Where the last preparation spent its time (wall, s): shift and reference, the dynamics'
/// Jacobians, the stage-wise QP, the condensing (with the factor of H and of the working set).
struct RtiPreparationTimes {
  double reference = 0.0, linearise = 0.0, build_qp = 0.0, condense = 0.0;
};

/// Result of iterate(): a full-step SQP at a fixed initial state.
struct RtiIterateResult {
  bool converged = false;
  int iterations = 0;
  double step_norm = 0.0;   ///< |dz|_inf of the last step
  double max_defect = 0.0;  ///< max |d_p|_inf at the returned trajectory
  std::string message;
};

class RtiMpc final : public sim::Controller {
 public:
  using Reference = MpcTrackingProblem::Reference;
  /// Keeps a reference to `model`. Throws InputError on a bad setting (naming it and its value)
  /// or a system outside n >= 3, m >= 1, k >= 1.
  RtiMpc(const MagmasModel& model, const control::ControlGains& gains, Reference reference,
         const RtiSettings& settings = {});
  ~RtiMpc() override;
  RtiMpc(const RtiMpc&) = delete;
  RtiMpc& operator=(const RtiMpc&) = delete;

  void compute(double t, const sim::SimState& state, sim::Command& u) override;

  // The phases, for tests and benchmarks (compute() calls them at the ticks).
  /// Start (or restart) at time t from `state`: the reference as guess, iterated to
  /// convergence (initial_iterations, initial_tolerance); prepares the next tick.
  RtiIterateResult initialise(double t, const sim::SimState& state);
  /// Preparation for the tick at time t: shift the plan to t, linearise, condense, factor.
  void prepare(double t);
  /// Feedback at the prepared tick: solve the QP for the measured state, update the plan.
  /// Returns the QP's success.
  bool feedback(const sim::SimState& state);
  /// Full-step SQP iterations at the fixed time t and state (no shift).
  RtiIterateResult iterate(double t, const sim::SimState& state, int max_iterations, double tolerance);

  const RtiSettings& settings() const { return settings_; }
  const MpcTrackingProblem& tracking() const { return track_; }
  /// The current iterate (plan time 0 = plan_origin()); outputs.topRows(nx) = f at the points.
  const CollocationResult& plan() const { return plan_; }
  double plan_origin() const { return origin_; }
  const std::vector<RtiTick>& ticks() const { return ticks_; }
  int failures() const { return failures_; }
  /// Median (preparation + feedback) time / period (> 1: slower than real time).
  double real_time_factor() const;
  /// The reference state and control at time t (x dim 2(n+m), u dim n+2k).
  void reference_at(double t, Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> u) const;
  /// The stage-wise QP of the last preparation (for tests against other QP solvers).
  const OcpQp& qp() const { return qp_; }
  /// The solution of the last QP.
  const OcpQpSolution& qp_solution() const { return sol_; }
  const RtiPreparationTimes& preparation_times() const { return prep_times_; }

  struct Linearisation;  ///< the per-point Jacobian evaluator (rti_mpc.cpp)

 private:
  void linearise();
  void build_qp();
  void apply_step();
  void activate();

  const MagmasModel& model_;
  RtiSettings settings_;
  MpcTrackingProblem track_;
  std::unique_ptr<Linearisation> lin_;
  CollocationResult plan_;     ///< the iterate: states, controls, f at the points (outputs)
  CollocationResult applied_;  ///< the plan being applied (= plan_ without delay)
  double origin_ = 0.0, applied_origin_ = 0.0;
  bool pending_ = false;
  OcpQp qp_;
  CondensedOcpQp condensed_;
  OcpQpSolution sol_;
  std::vector<QpConstraint> guess_;
  std::vector<Eigen::MatrixXd> E_, F_;  ///< dx_p = E_p xi_p + F_p du_p
  std::vector<Eigen::MatrixXd> jac_;    ///< df/d(x, u) at the points, nx x (nx + nu)
  /// Scratch of linearise() and build_qp(), sized once (no allocation per tick).
  struct Work {
    Eigen::VectorXd z, qx, e, qdiag;
    Eigen::MatrixXd I, Np, WE, WF;
    Eigen::PartialPivLU<Eigen::MatrixXd> lu;
  } work_;
  double max_defect_ = 0.0, step_norm_ = 0.0;
  Eigen::MatrixXd fbar_;                ///< nx x P, f at the linearisation point
  Eigen::MatrixXd ubar_shift_, xbar_shift_;
  double prep_seconds_ = 0.0;
  RtiPreparationTimes prep_times_;
  bool prepared_ = false, started_ = false;
  double first_tick_ = 0.0;
  long tick_count_ = 0;
  std::unique_ptr<PlannedControls> apply_;
  std::vector<RtiTick> ticks_;
  int failures_ = 0;
  double max_slack_ = 0.0;
  Eigen::VectorXd last_force_, u_cmd_;  ///< N, the last commanded thrust forces (rate limit), dim 2k
  bool have_last_force_ = false;
};

}  // namespace magmas::ocp
