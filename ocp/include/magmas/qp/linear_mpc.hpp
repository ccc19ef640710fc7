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
#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "magmas/core/error.hpp"
#include "magmas/qp/box_qp.hpp"
#include "magmas/qp/dense_qp.hpp"

namespace magmas::ocp {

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
  /// Empty when every field holds (the soft weights are checked only with a finite
  /// output_max), else the message naming the field, its value and what is expected.
  [[nodiscard]] ValidationError validate() const;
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

}  // namespace magmas::ocp
