#pragma once
/// \file linear_mpc.hpp
/// Linear MPC of the vibration dynamics (16) under thrust bounds.
///
/// Plant: the zero-order-hold discretisation x_{i+1} = A x_i + B u_i of (16) at
/// the MPC rate (control::zoh_discretise), x = [delta'; delta - delta_e]
/// (dim nx = 2m), u = lambda - lambda_ff (thrust deviation from the
/// feedforward (15), N, dim nu = k).
///
/// Problem at every step, horizon N:
///     min_U  sum_{i<N} (x_i^T Q x_i + u_i^T R u_i) + x_N^T P x_N
///     s.t.   u_lo <= u_i <= u_hi  (i = 0..N-1),     x_0 given,
/// with Q, R the LQR's weights and P the discrete Riccati solution (DARE), so
/// that without active bounds the first move is exactly the discrete LQR's
/// u_0 = -K x_0 (tested to 1e-6): MPC differs from LQR only where bounds bind.
///
/// Solver. The states are eliminated (condensed form): X = Phi x0 + Gamma U,
/// so the problem is a dense box-constrained QP in U (dim N nu)
///     min 1/2 U^T H U + (F x0)^T U,   lo <= U <= hi,
/// H = 2 (Gamma^T Qbar Gamma + Rbar) and F = 2 Gamma^T Qbar Phi built once.
/// It is solved by a primal active-set method for box constraints (Cholesky of
/// the free block per iteration, finite termination, warm-started from the
/// previous solution shifted by one step). Why our own: Debian 12 packages no
/// QP solver (DEPS.md), and for N = 50, m = 2 one step costs microseconds,
/// where an Ipopt solve of the same QP costs milliseconds (bench_mpc).
///
/// Optional constraints (LinearMpcSettings, both off by default; then the box
/// QP above is the whole story):
///  - rate limit on the move: |u_i - u_{i-1}| <= rate_limit * dt per channel,
///    i = 0..N-1, u_{-1} = the previously applied move (the last u0 this object
///    returned, or set_previous_move()). For i = 0 it narrows the box of u_0;
///    if that window misses the thrust box (the bounds moved), u_0 is put on the
///    box edge nearest to it (LinearMpcStep::rate_relaxed): the thrust bounds are
///    physical, the rate limit yields. For i >= 1 they are rows of A.
///  - soft bound on the tip deflection: |c^T x_i| <= w_max + s_i, s_i >= 0,
///    i = 1..N, penalty sum rho1 s_i + rho2 s_i^2 in the cost, c the output row
///    (1 x nx) given to the constructor (for (16): w(L) = Phi(L)^T (delta -
///    delta_e) = [0, Phi(L)^T] x, as the feedforward (15) makes Phi(L)^T delta_e = 0).
///    The slacks keep the QP feasible whatever x0. rho1 makes the penalty exact
///    (s = 0 whenever the hard bound is feasible) once it exceeds the hard
///    bound's largest multiplier (Fletcher, Practical Methods of Optimization,
///    ch. 12); rho2 > 0 keeps H strictly convex.
/// With either on, the QP in z = [s; U] (slacks first: their bounds s >= 0,
/// active at the start, then cost no factor update, dense_qp.hpp) has general
/// rows and is solved by the Goldfarb-Idnani dual active-set method
/// (solve_dense_qp), with H factored once here and the previous active set,
/// shifted by one step (the last step's constraints repeated, the first rate
/// row becoming the window of u_0), as the warm start. Measured (bench_mpc,
/// N = 50, m = 2, 20 N/s and |w(L)| <= 30 mm after a kick): 0.2 ms per step warm
/// (7.5 active-set changes), 2-4 ms cold, Ipopt on the same QP 40-50 ms.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "magmas/control/magmas_controllers.hpp"
#include "magmas/ocp/dense_qp.hpp"

namespace magmas::ocp {

/// Box-constrained QP  min 1/2 z^T H z + g^T z,  lo <= z <= hi  (H SPD).
struct BoxQpResult {
  using Status = QpStatus;  ///< kSolved, kMaxIterations or kNotConvex (kInfeasible: only the general QP)
  Status status = Status::kMaxIterations;
  std::string message;
  Eigen::VectorXd z;   ///< solution
  int iterations = 0;  ///< active-set changes
  int active = 0;      ///< bounds active at the solution
  bool ok() const { return status == Status::kSolved; }
};

/// Work buffers of solve_box_qp, sized for n variables once; reusing one makes
/// a solve allocation-free (the free block is factored in place).
struct BoxQpWorkspace {
  explicit BoxQpWorkspace(Eigen::Index n = 0) { resize(n); }
  void resize(Eigen::Index n);
  Eigen::VectorXi state;      ///< 0 free, -1 at lo, +1 at hi
  Eigen::VectorXi free_idx;   ///< indices of the free variables (first nf entries)
  Eigen::MatrixXd HFF;        ///< free block of H, factored in place (top-left nf x nf)
  Eigen::VectorXd rhs, zF;
};

/// Primal active-set solver of the box QP, warm-started from `z0` (projected
/// onto the box). Dimensions: H n x n symmetric positive definite, g, lo, hi,
/// z0 dim n, lo <= hi. Throws NumericalError on bad sizes, NaN or lo > hi.
/// `result.z` must have size n (it is overwritten); `ws` is resized if needed.
void solve_box_qp(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                  const Eigen::VectorXd& hi, const Eigen::VectorXd& z0, int max_iterations, BoxQpWorkspace& ws,
                  BoxQpResult& result);
/// Convenience form with its own (allocated) workspace.
BoxQpResult solve_box_qp(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                         const Eigen::VectorXd& hi, const Eigen::VectorXd& z0, int max_iterations = 200);

/// Data of the linear MPC. Q nx x nx symmetric PSD, R nu x nu symmetric PD.
struct LinearMpcSettings {
  int horizon = 50;           ///< N, steps
  int max_iterations = 200;   ///< active-set changes per solve (the general QP: at least 10 (n + m))
  /// Rate limit on each move channel, units of u per s (N/s for thrust); +inf = off.
  double rate_limit = std::numeric_limits<double>::infinity();
  double dt = 0.0;            ///< s, the MPC period (the plant's sampling time); > 0 when rate_limit is finite
  /// Soft bound w_max on |c^T x_i| (m for the tip deflection); +inf = off (needs the output row c).
  double output_max = std::numeric_limits<double>::infinity();
  /// rho1, cost per unit of slack (per m): exact penalty when above the hard bound's multipliers.
  /// Default 1e6: far above the multipliers measured on the paper's load with the LQR's Q, R
  /// (221 where a 0.7x-peak bound can be met, test_mpc_options.cpp; the sampled law's Q dt, R dt
  /// scale them by dt = 0.01). At 1e4 the same bound was already violated (multiplier 5.7e4 > rho1).
  double soft_linear_weight = 1e6;
  double soft_quadratic_weight = 1e6;  ///< rho2 > 0, cost per unit of slack squared (per m^2)
};

struct LinearMpcStep {
  BoxQpResult::Status status = BoxQpResult::Status::kMaxIterations;
  std::string message;
  Eigen::VectorXd u0;         ///< first move, dim nu (what to apply)
  double objective = 0.0;     ///< value of the cost (including the x0 term and the slack penalty)
  int iterations = 0;
  int active = 0;
  double max_slack = 0.0;     ///< largest s_i of the soft output bound (0 when off)
  bool rate_relaxed = false;  ///< the rate window of u_0 missed the box: u_0 put on the nearest box edge
  bool ok() const { return status == BoxQpResult::Status::kSolved; }
};

/// Condensed linear MPC with the DARE terminal cost. Not thread safe (keeps
/// the warm start). All dimensions are checked at construction.
class LinearMpc {
 public:
  /// Throws NumericalError on inconsistent sizes, and if the DARE has no
  /// stabilising solution (its message names why); InputError on a bad
  /// rate_limit, dt, output_max or soft weight (names the field and value).
  /// `output` is the row c (1 x nx) of the soft bound, required when
  /// settings.output_max is finite, ignored otherwise.
  LinearMpc(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
            const LinearMpcSettings& settings = {}, const Eigen::MatrixXd& output = Eigen::MatrixXd());

  /// One MPC step from x0 (dim nx) with move bounds u_lo <= u_i <= u_hi (dim nu
  /// each; +-inf allowed). Warm-starts from the previous step's plan shifted.
  /// With a rate limit, u_{-1} is the previous move (see set_previous_move);
  /// the returned u0 becomes the next step's previous move.
  LinearMpcStep step(const Eigen::VectorXd& x0, const Eigen::VectorXd& u_lo, const Eigen::VectorXd& u_hi);
  /// Forget the warm start (e.g. after a reset of the plant); keeps the previous move.
  void reset_warm_start();
  /// The move applied before the next step (dim nu); 0 (the feedforward) at construction.
  void set_previous_move(const Eigen::VectorXd& u);
  /// Whether the step solves the general QP (rate limit or soft bound on).
  bool general_constraints() const { return general_; }
  /// The general QP of the last step (z = [s; U]): for tests against the reference solver.
  const DenseQpHessian& general_hessian() const { return Hg_; }
  const Eigen::MatrixXd& general_rows() const { return Ag_; }        ///< A (rows: rate limits, then soft bounds)
  const Eigen::VectorXd& general_gradient() const { return gg_; }    ///< g of the last step
  const Eigen::VectorXd& general_lower() const { return lo_g_; }     ///< lo of the last step
  const Eigen::VectorXd& general_upper() const { return hi_g_; }     ///< hi of the last step
  const Eigen::VectorXd& general_row_lower() const { return bl_; }   ///< bl of the last step
  const Eigen::VectorXd& general_row_upper() const { return bu_; }   ///< bu of the last step
  const DenseQpResult& general_result() const { return gqp_; }       ///< the last general solve

  const Eigen::MatrixXd& terminal_cost() const { return P_; }  ///< DARE solution
  const Eigen::MatrixXd& lqr_gain() const { return K_; }       ///< discrete LQR gain, u = -K x
  const Eigen::MatrixXd& hessian() const { return H_; }        ///< condensed H (N nu square)
  const Eigen::VectorXd& plan() const { return U_; }           ///< last U, dim N nu
  const Eigen::VectorXd& slacks() const { return S_; }         ///< last s, dim N (0 without soft bound)
  int nx() const { return static_cast<int>(A_.rows()); }
  int nu() const { return static_cast<int>(B_.cols()); }
  int horizon() const { return settings_.horizon; }
  const LinearMpcSettings& settings() const { return settings_; }

 private:
  void build_general(const Eigen::MatrixXd& output);
  void solve_general(const Eigen::VectorXd& x0, const Eigen::VectorXd& u_lo, const Eigen::VectorXd& u_hi,
                     LinearMpcStep& s);

  Eigen::MatrixXd A_, B_, Q_, R_, P_, K_;
  LinearMpcSettings settings_;
  Eigen::MatrixXd H_, F_, Phi_, Gamma_, Qbar_;
  Eigen::VectorXd U_, S_, lo_, hi_, g_, z0_, Phix_, HU_, u_prev_;
  BoxQpWorkspace ws_;
  BoxQpResult qp_;
  bool warm_ = false;
  // General QP (rate limit / soft bound): z = [s (ns); U], rows [rate (nrate); soft (2 ns)].
  bool general_ = false;
  int ns_ = 0, nrate_ = 0;
  DenseQpHessian Hg_;
  Eigen::MatrixXd Ag_, cPhi_;  ///< cPhi_ row i-1 = c^T A^i (dim N x nx)
  Eigen::VectorXd gg_, lo_g_, hi_g_, bl_, bu_;
  DenseQpWorkspace gws_;
  DenseQpResult gqp_;
  std::vector<QpConstraint> warm_set_;
  Eigen::VectorXi slack_was_active_;
  DenseQpOptions gopt_;
};

/// The same box QP solved by Ipopt (interior point, MUMPS), the reference
/// solver of issue 7: bounds as variable bounds, no constraints, dense lower
/// triangle of H as the constant Hessian (`hessian_constant`, `jac_c_constant`,
/// `jac_d_constant`), `tol` = `tolerance`, output silenced. z0 is the starting
/// point (Ipopt pushes it into the interior). Status kSolved only when Ipopt
/// reports Solve_Succeeded; `iterations` = Ipopt's iteration count.
BoxQpResult solve_box_qp_ipopt(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                               const Eigen::VectorXd& hi, const Eigen::VectorXd& z0, double tolerance = 1e-10);

/// A vibration law of (16) sampled at its own rate: the move u = lambda - lambda_ff
/// is computed at the ticks t_j = j / rate and held until the next (ZOH),
/// lambda = clamp(lambda_ff(t) + u_held, lambda_min, lambda_max) in between for
/// MPC (lambda_ff moves between ticks), unclamped for the LQR gain (the
/// simulator saturates it: "LQR with saturation").
///  - kMpc: LinearMpc on (16) discretised at the rate (ZOH), weights Q dt, R dt
///    (the Riemann sum of the continuous cost of (19)), DARE terminal cost,
///    move bounds [lambda_min - lambda_ff, lambda_max - lambda_ff] at the tick.
///  - kLqr: u = -K x, K = the continuous LQR gain of (19) (at rate 1 kHz this
///    is exactly the paper's controller 1, tested against the built-in path).
///  - kDiscreteLqr: u = -K_d x, the discrete LQR of the MPC's problem (what
///    MPC reproduces without active bounds), at the rate.
/// delay_steps = 1 applies the move computed at tick j at tick j + 1 (one step
/// of computation/measurement delay); the first tick then applies u = 0.
/// Optional MPC constraints (kMpc only; the LQR kinds are the unconstrained
/// baselines and ignore them), both off by default:
///  - rate_limit (N/s): |u_j - u_{j-1}| <= rate_limit / rate between ticks, on
///    the move u = lambda - lambda_ff of every robot (the feedforward's own
///    slow variation is not limited); u_{-1} = 0 (the feedforward) at the
///    first tick. Hard, except when the thrust bounds moved out of reach
///    (the bounds win, LinearMpc::step's rate_relaxed).
///  - tip_deflection_max (m): soft bound |w(L)| <= w_max on the predicted tip
///    deflection w(L) = Phi(L)^T (delta - delta_e) (the feedforward (15) sets
///    Phi(L)^T delta_e = 0) at the N predicted states, slack penalty
///    soft_linear_weight * s + soft_quadratic_weight * s^2 per step in the cost
///    of the MPC (whose stage cost is (x'Qx + u'Ru) dt). The defaults make the
///    bound exact when it can be met (tests: test_mpc_options.cpp).
/// Solve time of every tick is kept (steady_clock, s) for the benchmark.
struct SampledLawSettings {
  enum class Kind { kMpc, kLqr, kDiscreteLqr };
  Kind kind = Kind::kMpc;
  double rate = 100.0;       ///< Hz, > 0
  int horizon = 50;          ///< MPC horizon N, steps
  int max_iterations = 200;  ///< active-set changes per MPC solve
  int delay_steps = 0;       ///< 0 or 1
  double rate_limit = std::numeric_limits<double>::infinity();          ///< N/s per robot, >= 0; +inf = off
  double tip_deflection_max = std::numeric_limits<double>::infinity();  ///< m, >= 0; +inf = off
  double soft_linear_weight = LinearMpcSettings{}.soft_linear_weight;       ///< rho1, per m
  double soft_quadratic_weight = LinearMpcSettings{}.soft_quadratic_weight; ///< rho2 > 0, per m^2
};
const char* to_string(SampledLawSettings::Kind kind);

class SampledVibrationLaw {
 public:
  /// Throws InputError on a bad rate/horizon/delay (names the field and value),
  /// NumericalError if the LQR/DARE fails.
  SampledVibrationLaw(const MagmasModel& model, const control::ControlGains& gains, const SampledLawSettings& s);
  /// The control::VibrationLaw signature. Ticks are detected from t (the first
  /// call is a tick; then every 1/rate s, to 1e-9 s).
  void operator()(double t, const Eigen::VectorXd& x, const Eigen::VectorXd& lambda_ff,
                  const Eigen::VectorXd& lambda_min, const Eigen::VectorXd& lambda_max, Eigen::VectorXd& lambda);
  /// A control::VibrationLaw calling this object (which must outlive it).
  control::VibrationLaw as_law();

  const SampledLawSettings& settings() const { return settings_; }
  const std::vector<double>& solve_seconds() const { return solve_seconds_; }  ///< per tick
  long qp_iterations() const { return qp_iterations_; }  ///< summed over ticks (MPC)
  int failures() const { return failures_; }              ///< MPC ticks that fell back to saturated LQR
  double max_slack() const { return max_slack_; }         ///< largest tip-bound slack over the ticks, m
  int rate_relaxed() const { return rate_relaxed_; }      ///< ticks whose rate window missed the thrust box
  const Eigen::MatrixXd& gain() const { return K_; }      ///< the LQR gain in use (kLqr, kDiscreteLqr)
  const LinearMpc* mpc() const { return mpc_.get(); }

 private:
  SampledLawSettings settings_;
  std::unique_ptr<LinearMpc> mpc_;
  Eigen::MatrixXd K_;
  Eigen::VectorXd u_held_, u_next_, lo_, hi_;
  double next_tick_ = 0.0;
  long tick_ = 0;
  bool started_ = false;
  std::vector<double> solve_seconds_;
  long qp_iterations_ = 0;
  int failures_ = 0;
  double max_slack_ = 0.0;
  int rate_relaxed_ = 0;
};

}  // namespace magmas::ocp
