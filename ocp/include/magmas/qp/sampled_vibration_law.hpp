#pragma once
/// \file sampled_vibration_law.hpp
/// A vibration law of the linear dynamics (16) sampled at its own rate: the
/// linear MPC (linear_mpc.hpp) or an LQR gain of (19) as a control::VibrationLaw.
#include <Eigen/Core>
#include <limits>
#include <memory>
#include <vector>

#include "magmas/control/magmas_controllers.hpp"
#include "magmas/core/error.hpp"
#include "magmas/qp/linear_mpc.hpp"

namespace magmas::ocp {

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
  /// Empty when every field holds, else the message naming the field, its value and
  /// what is expected (the constructor of SampledVibrationLaw throws it as InputError).
  [[nodiscard]] ValidationError validate() const;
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
