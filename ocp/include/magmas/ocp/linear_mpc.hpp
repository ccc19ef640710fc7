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
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "magmas/control/magmas_controllers.hpp"

namespace magmas::ocp {

/// Box-constrained QP  min 1/2 z^T H z + g^T z,  lo <= z <= hi  (H SPD).
struct BoxQpResult {
  enum class Status { kSolved, kMaxIterations, kNotConvex };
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
  int max_iterations = 200;   ///< active-set changes per solve
};

struct LinearMpcStep {
  BoxQpResult::Status status = BoxQpResult::Status::kMaxIterations;
  std::string message;
  Eigen::VectorXd u0;         ///< first move, dim nu (what to apply)
  double objective = 0.0;     ///< value of the cost (including the x0 term)
  int iterations = 0;
  int active = 0;
  bool ok() const { return status == BoxQpResult::Status::kSolved; }
};

/// Condensed linear MPC with the DARE terminal cost. Not thread safe (keeps
/// the warm start). All dimensions are checked at construction.
class LinearMpc {
 public:
  /// Throws NumericalError on inconsistent sizes, and if the DARE has no
  /// stabilising solution (its message names why).
  LinearMpc(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
            const LinearMpcSettings& settings = {});

  /// One MPC step from x0 (dim nx) with move bounds u_lo <= u_i <= u_hi (dim nu
  /// each; +-inf allowed). Warm-starts from the previous step's plan shifted.
  LinearMpcStep step(const Eigen::VectorXd& x0, const Eigen::VectorXd& u_lo, const Eigen::VectorXd& u_hi);
  /// Forget the warm start (e.g. after a reset of the plant).
  void reset_warm_start();

  const Eigen::MatrixXd& terminal_cost() const { return P_; }  ///< DARE solution
  const Eigen::MatrixXd& lqr_gain() const { return K_; }       ///< discrete LQR gain, u = -K x
  const Eigen::MatrixXd& hessian() const { return H_; }        ///< condensed H (N nu square)
  const Eigen::VectorXd& plan() const { return U_; }           ///< last U, dim N nu
  int nx() const { return static_cast<int>(A_.rows()); }
  int nu() const { return static_cast<int>(B_.cols()); }
  int horizon() const { return settings_.horizon; }

 private:
  Eigen::MatrixXd A_, B_, Q_, R_, P_, K_;
  LinearMpcSettings settings_;
  Eigen::MatrixXd H_, F_, Phi_, Gamma_, Qbar_;
  Eigen::VectorXd U_, lo_, hi_, g_, z0_, Phix_, HU_;
  BoxQpWorkspace ws_;
  BoxQpResult qp_;
  bool warm_ = false;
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
/// Not implemented (said so in the README): rate limits on lambda (a box on the
/// increments is not a box on U) and soft bounds on the tip deflection (need
/// slack variables and general constraints, not a box QP).
/// Solve time of every tick is kept (steady_clock, s) for the benchmark.
struct SampledLawSettings {
  enum class Kind { kMpc, kLqr, kDiscreteLqr };
  Kind kind = Kind::kMpc;
  double rate = 100.0;       ///< Hz, > 0
  int horizon = 50;          ///< MPC horizon N, steps
  int max_iterations = 200;  ///< active-set changes per MPC solve
  int delay_steps = 0;       ///< 0 or 1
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
};

}  // namespace magmas::ocp
