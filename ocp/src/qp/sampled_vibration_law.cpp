// SampledVibrationLaw: linear MPC (or its LQR limits) of (16) as the vibration
// law of the paper's controller 1, at its own rate with zero-order hold.
#include "magmas/qp/sampled_vibration_law.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "magmas/control/linear_system.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"

namespace magmas::ocp {

const char* to_string(SampledLawSettings::Kind kind) {
  switch (kind) {
    case SampledLawSettings::Kind::kMpc: return "linear MPC";
    case SampledLawSettings::Kind::kLqr: return "LQR (19), saturated";
    case SampledLawSettings::Kind::kDiscreteLqr: return "discrete LQR, saturated";
  }
  return "?";
}

ValidationError SampledLawSettings::validate() const {
  if (!(std::isfinite(rate) && rate > 0.0))
    return "vibration law: rate = " + format_number(rate) + " Hz, expected a finite rate > 0";
  if (horizon < 1) return "vibration law: horizon = " + std::to_string(horizon) + ", expected >= 1";
  if (delay_steps != 0 && delay_steps != 1)
    return "vibration law: delay_steps = " + std::to_string(delay_steps) + ", expected 0 or 1";
  if (max_iterations < 1)
    return "vibration law: max_iterations = " + std::to_string(max_iterations) + ", expected >= 1";
  if (std::isnan(rate_limit) || rate_limit < 0.0)
    return "vibration law: rate_limit = " + format_number(rate_limit) +
           " N/s, expected >= 0 (+inf = off)";
  if (std::isnan(tip_deflection_max) || tip_deflection_max < 0.0)
    return "vibration law: tip_deflection_max = " + format_number(tip_deflection_max) +
           " m, expected >= 0 (+inf = off)";
  if (!(std::isfinite(soft_linear_weight) && soft_linear_weight >= 0.0))
    return "vibration law: soft_linear_weight = " + format_number(soft_linear_weight) + ", expected >= 0";
  if (!(std::isfinite(soft_quadratic_weight) && soft_quadratic_weight > 0.0))
    return "vibration law: soft_quadratic_weight = " + format_number(soft_quadratic_weight) +
                     ", expected > 0";
  return std::nullopt;
}

SampledVibrationLaw::SampledVibrationLaw(const MagmasModel& model, const control::ControlGains& gains,
                                         const SampledLawSettings& s)
    : settings_(s) {
  require_valid(s.validate());
  const control::VibrationLqrProblem p = control::vibration_lqr_problem(model, gains);
  if (s.kind == SampledLawSettings::Kind::kLqr) {
    const control::LqrResult r = control::lqr(p.F, p.G, p.Q, p.R);
    if (!r.ok()) throw NumericalError("vibration law: LQR of (16) failed: " + r.message);
    K_ = r.K;
  } else {
    const double dt = 1.0 / s.rate;
    const control::DiscreteSystem d = control::zoh_discretise(p.F, p.G, dt);
    LinearMpcSettings ms;
    ms.horizon = s.horizon;
    ms.max_iterations = s.max_iterations;
    if (s.kind == SampledLawSettings::Kind::kMpc) {
      ms.rate_limit = s.rate_limit;
      ms.dt = dt;
      ms.output_max = s.tip_deflection_max;
      ms.soft_linear_weight = s.soft_linear_weight;
      ms.soft_quadratic_weight = s.soft_quadratic_weight;
    }
    // The tip deflection w(L) = Phi(L)^T (delta - delta_e) = [0, Phi(L)^T] x.
    const int m = static_cast<int>(model.phi_tip().size());
    Eigen::MatrixXd c = Eigen::MatrixXd::Zero(1, 2 * m);
    c.rightCols(m) = model.phi_tip().transpose();
    mpc_ = std::make_unique<LinearMpc>(d.Ad, d.Bd, p.Q * dt, p.R * dt, ms, c);
    K_ = mpc_->lqr_gain();
    if (s.kind == SampledLawSettings::Kind::kDiscreteLqr) mpc_.reset();
  }
  const Eigen::Index k = p.G.cols();
  u_held_ = Eigen::VectorXd::Zero(k);
  u_next_ = Eigen::VectorXd::Zero(k);
  lo_.resize(k);
  hi_.resize(k);
  solve_seconds_.reserve(1 << 14);
}

void SampledVibrationLaw::operator()(double t, const Eigen::VectorXd& x, const Eigen::VectorXd& lambda_ff,
                                     const Eigen::VectorXd& lambda_min, const Eigen::VectorXd& lambda_max,
                                     Eigen::VectorXd& lambda) {
  if (x.size() != K_.cols() || lambda_ff.size() != K_.rows())
    throw NumericalError("vibration law: x has size " + std::to_string(x.size()) + ", lambda_ff " +
                         std::to_string(lambda_ff.size()) + "; expected " + std::to_string(K_.cols()) + " and " +
                         std::to_string(K_.rows()));
  if (!started_) {
    started_ = true;
    next_tick_ = t;
    tick_ = 0;
  }
  const double t0 = next_tick_ - static_cast<double>(tick_) / settings_.rate;
  if (t >= next_tick_ - 1e-9) {
    const auto c0 = std::chrono::steady_clock::now();
    Eigen::VectorXd u;
    if (mpc_) {
      lo_ = lambda_min - lambda_ff;
      hi_ = lambda_max - lambda_ff;
      // lambda_ff outside the bounds (a bound below the feedforward): the nearest feasible move box.
      lo_ = lo_.cwiseMin(hi_);
      const LinearMpcStep st = mpc_->step(x, lo_, hi_);
      qp_iterations_ += st.iterations;
      if (!st.ok()) ++failures_;
      max_slack_ = std::max(max_slack_, st.max_slack);
      if (st.rate_relaxed) ++rate_relaxed_;
      u = st.u0;
    } else {
      u = -K_ * x;
    }
    solve_seconds_.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count());
    if (settings_.delay_steps == 1) {
      u_held_ = u_next_;
      u_next_ = u;
    } else {
      u_held_ = u;
    }
    ++tick_;
    next_tick_ = t0 + static_cast<double>(tick_) / settings_.rate;
  }
  lambda = lambda_ff + u_held_;
  if (mpc_) lambda = lambda.cwiseMax(lambda_min).cwiseMin(lambda_max);
}

control::VibrationLaw SampledVibrationLaw::as_law() {
  return [this](double t, const Eigen::VectorXd& x, const Eigen::VectorXd& lff, const Eigen::VectorXd& lo,
                const Eigen::VectorXd& hi, Eigen::VectorXd& lambda) { (*this)(t, x, lff, lo, hi, lambda); };
}

}  // namespace magmas::ocp
