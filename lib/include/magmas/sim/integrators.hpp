#pragma once
/// \file integrators.hpp
/// Explicit Runge-Kutta integrators for x' = f(t, x), generic over the state
/// dimension and the right-hand side.
///
///  - Rk4: the classical fixed-step 4th-order method (Hairer, Norsett, Wanner,
///    "Solving ODEs I", Table II.1.2). Global error O(h^4).
///  - DormandPrince45: the embedded 5(4) pair of Dormand and Prince (1980),
///    "A family of embedded Runge-Kutta formulae", J. Comp. Appl. Math. 6;
///    coefficients as in Hairer I, Table II.5.2 (local extrapolation: the
///    5th-order solution is propagated, the 4th-order one only estimates the
///    error), FSAL, with the PI step-size controller of Gustafsson (1991) in the
///    form of Hairer's DOPRI5 code (Hairer I, Sec. II.4, eq. (4.13)):
///        h_new = h * clamp(safety * err^-(0.2 - 0.75 beta) * err_old^beta, 0.2, 10).
///    The error is the RMS norm of e_i / (atol + rtol max(|x_i|, |x_new_i|)),
///    a step is accepted when err <= 1.
///
/// Both integrators land exactly on the requested end time of `integrate`
/// (the last step is shortened): this is how a caller makes sure no step
/// straddles a discontinuity of f (a controller tick, a force-pulse edge).
/// The adaptive one keeps its step-size proposal across calls, so splitting an
/// interval does not cost accuracy, only a re-evaluation of f at the start of
/// each call (f may have changed between calls, so FSAL is not carried across).
///
/// Right-hand side contract: `f(double t, const State& x, State& xdot)` writes
/// dx/dt into xdot (already sized) and must not resize it.
///
/// Why not Boost.Odeint: its controlled steppers resize their internal state
/// through its resizer machinery and its integrate_* drivers cannot be told to
/// stop exactly on externally scheduled events without extra copies; owning
/// the ~150 lines keeps every buffer allocated once, in the constructor, and
/// returns numerical failure as a status instead of an exception.
///
/// No allocation after construction: step/integrate reuse the member buffers.
/// Units are those of the caller (the simulator uses SI, t in s).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "magmas/core/error.hpp"

namespace magmas::sim {

/// Why an adaptive integration stopped.
enum class IntegrationStatus {
  kSuccess,        ///< reached the end time
  kStepTooSmall,   ///< the controller asked for h < h_min (stiffness, singularity)
  kMaxSteps,       ///< more than max_steps attempted steps in one integrate() call
  kNonFinite,      ///< f returned NaN/Inf or the error estimate was not finite
};

inline const char* to_string(IntegrationStatus s) {
  switch (s) {
    case IntegrationStatus::kSuccess: return "success";
    case IntegrationStatus::kStepTooSmall: return "step size below h_min";
    case IntegrationStatus::kMaxSteps: return "too many steps";
    case IntegrationStatus::kNonFinite: return "non-finite derivative or error estimate";
  }
  return "unknown";
}

/// Options of DormandPrince45. `validate()` returns the message naming the
/// field, its value and what is expected (empty: valid).
struct AdaptiveOptions {
  double rtol = 1e-8;          ///< relative tolerance, > 0
  double atol = 1e-10;         ///< absolute tolerance (state units), > 0
  double h_initial = 0.0;      ///< first step, s; 0: Hairer's automatic guess
  double h_min = 1e-14;        ///< smallest accepted step, s, > 0
  double h_max = 0.1;          ///< largest step, s, >= h_min
  long max_steps = 1000000;    ///< attempted steps per integrate() call
  double safety = 0.9;         ///< step-size safety factor, in (0, 1)
  double beta = 0.04;          ///< PI controller memory exponent (0: plain I controller), in [0, 0.2)

  [[nodiscard]] ValidationError validate() const {
    auto bad = [](const char* key, double v, const char* what) {
      return std::string("AdaptiveOptions.") + key + " = " + std::to_string(v) + ": expected " + what;
    };
    if (!(rtol > 0.0 && std::isfinite(rtol))) return bad("rtol", rtol, "a positive number");
    if (!(atol > 0.0 && std::isfinite(atol))) return bad("atol", atol, "a positive number");
    if (!(h_initial >= 0.0 && std::isfinite(h_initial)))
      return bad("h_initial", h_initial, "a number >= 0 (0: automatic)");
    if (!(h_min > 0.0)) return bad("h_min", h_min, "a positive number");
    if (!(h_max >= h_min && std::isfinite(h_max))) return bad("h_max", h_max, "a finite number >= h_min");
    if (max_steps < 1) return bad("max_steps", static_cast<double>(max_steps), "at least 1");
    if (!(safety > 0.0 && safety < 1.0)) return bad("safety", safety, "a number in (0, 1)");
    if (!(beta >= 0.0 && beta < 0.2)) return bad("beta", beta, "a number in [0, 0.2)");
    return std::nullopt;
  }
};

/// Outcome of one DormandPrince45::integrate call.
struct AdaptiveResult {
  IntegrationStatus status = IntegrationStatus::kSuccess;
  double t = 0.0;         ///< time reached (the end time on success), s
  long accepted = 0;      ///< accepted steps
  long rejected = 0;      ///< rejected steps
  long evaluations = 0;   ///< calls of f
  bool ok() const { return status == IntegrationStatus::kSuccess; }
};

namespace detail {
inline void require_dim(const char* who, Eigen::Index expected, Eigen::Index got) {
  if (expected != got)
    throw InputError(std::string(who) + ": state has dimension " + std::to_string(got) + ", expected " +
                     std::to_string(expected) + " (the dimension given at construction)");
}
}  // namespace detail

/// Classical RK4, fixed step. `State` is an Eigen column vector type
/// (fixed or dynamic size).
template <typename State = Eigen::VectorXd>
class Rk4 {
 public:
  /// dim: state dimension (>= 0; for fixed-size State it must equal its size).
  explicit Rk4(Eigen::Index dim) : k1_(dim), k2_(dim), k3_(dim), k4_(dim), tmp_(dim) {}

  Eigen::Index dim() const { return k1_.size(); }

  /// One step of size h from (t, x), x overwritten with x(t + h). 4 calls of f.
  template <typename F>
  void step(F& f, double t, State& x, double h) {
    f(t, x, k1_);
    tmp_ = x + (0.5 * h) * k1_;
    f(t + 0.5 * h, tmp_, k2_);
    tmp_ = x + (0.5 * h) * k2_;
    f(t + 0.5 * h, tmp_, k3_);
    tmp_ = x + h * k3_;
    f(t + h, tmp_, k4_);
    x += (h / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
  }

  /// Steps of size h from t0 to exactly t1 (the last one shortened if h does
  /// not divide t1 - t0; one shorter than 1e-9 h is merged into its
  /// predecessor). Returns the number of steps. Throws InputError on h <= 0,
  /// t1 < t0 or a state of the wrong dimension.
  template <typename F>
  long integrate(F& f, double t0, double t1, State& x, double h) {
    detail::require_dim("Rk4::integrate", dim(), x.size());
    if (!(h > 0.0 && std::isfinite(h))) throw InputError("Rk4::integrate: step h = " + std::to_string(h) + ", expected > 0");
    if (!(t1 >= t0)) throw InputError("Rk4::integrate: end time " + std::to_string(t1) + " < start time " + std::to_string(t0));
    long steps = 0;
    double t = t0;
    while (t < t1) {
      const bool last = t + h * (1.0 + 1e-9) >= t1;
      const double hs = last ? t1 - t : h;
      step(f, t, x, hs);
      t = last ? t1 : t + hs;
      ++steps;
    }
    return steps;
  }

 private:
  State k1_, k2_, k3_, k4_, tmp_;
};

/// Dormand-Prince 5(4) with PI step control; see the file comment.
template <typename State = Eigen::VectorXd>
class DormandPrince45 {
 public:
  DormandPrince45(Eigen::Index dim, AdaptiveOptions options = {})
      : opt_(options), k1_(dim), k2_(dim), k3_(dim), k4_(dim), k5_(dim), k6_(dim), k7_(dim), y_(dim), err_(dim) {
    require_valid(opt_.validate());
    h_ = opt_.h_initial;
  }

  Eigen::Index dim() const { return k1_.size(); }
  const AdaptiveOptions& options() const { return opt_; }
  /// The step the controller proposes for the next call, s (0 before the first call).
  double proposed_step() const { return h_; }
  /// Forget the step-size history (e.g. after a jump of the state).
  void reset() {
    h_ = opt_.h_initial;
    err_old_ = 1e-4;
  }

  /// Integrates from t0 to exactly t1, x overwritten. On failure x holds the
  /// last accepted state and result.t its time. Throws InputError on t1 < t0
  /// or a wrong state dimension (misuse); numerical failure is the status.
  template <typename F>
  AdaptiveResult integrate(F& f, double t0, double t1, State& x) {
    detail::require_dim("DormandPrince45::integrate", dim(), x.size());
    if (!(t1 >= t0)) throw InputError("DormandPrince45::integrate: end time " + std::to_string(t1) +
                                      " < start time " + std::to_string(t0));
    AdaptiveResult r;
    r.t = t0;
    if (t1 == t0) return r;
    f(t0, x, k1_);
    ++r.evaluations;
    if (!k1_.allFinite()) {
      r.status = IntegrationStatus::kNonFinite;
      return r;
    }
    if (h_ <= 0.0) {
      h_ = initial_step(f, t0, x, t1 - t0);
      ++r.evaluations;
    }
    double t = t0;
    long attempts = 0;
    while (t < t1) {
      if (++attempts > opt_.max_steps) {
        r.status = IntegrationStatus::kMaxSteps;
        break;
      }
      double h = std::min(h_, opt_.h_max);
      const bool last = t + h * (1.0 + 1e-9) >= t1;
      if (last) h = t1 - t;
      const double err = attempt(f, t, x, h);
      r.evaluations += 6;
      if (!std::isfinite(err)) {
        // A NaN from f inside the step: shrink and retry, unless already tiny.
        if (h <= opt_.h_min) {
          r.status = IntegrationStatus::kNonFinite;
          break;
        }
        h_ = 0.25 * h;
        ++r.rejected;
        continue;
      }
      // PI controller (Hairer's DOPRI5, eq. (4.13) of Hairer I, Sec. II.4).
      const double expo = 0.2 - 0.75 * opt_.beta;
      const double fac11 = std::pow(std::max(err, 1e-300), expo);
      if (err <= 1.0) {
        double fac = fac11 / std::pow(err_old_, opt_.beta) / opt_.safety;
        fac = std::clamp(fac, 0.1, 5.0);  // h_new / h in [0.2, 10]
        err_old_ = std::max(err, 1e-4);
        x = y_;
        k1_ = k7_;  // FSAL
        t = last ? t1 : t + h;
        ++r.accepted;
        // A shortened last step says nothing about the natural step size:
        // keep the larger of the old proposal and the new one.
        const double h_next = h / fac;
        h_ = last ? std::max(h_, h_next) : h_next;
      } else {
        h_ = h / std::min(5.0, fac11 / opt_.safety);
        ++r.rejected;
        if (h_ < opt_.h_min) {
          r.status = IntegrationStatus::kStepTooSmall;
          break;
        }
      }
    }
    r.t = t;
    return r;
  }

 private:
  // One trial step of size h from (t, x) with k1_ = f(t, x): fills y_ (5th
  // order), k7_ = f(t + h, y_), and returns the scaled error norm.
  template <typename F>
  double attempt(F& f, double t, const State& x, double h) {
    // Butcher tableau, Hairer I, Table II.5.2.
    constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
    constexpr double a21 = 1.0 / 5;
    constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
    constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
    constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561, a54 = -212.0 / 729;
    constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                     a65 = -5103.0 / 18656;
    constexpr double a71 = 35.0 / 384, a73 = 500.0 / 1113, a74 = 125.0 / 192, a75 = -2187.0 / 6784,
                     a76 = 11.0 / 84;
    // e = b5 - b4 (error weights).
    constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                     e6 = 22.0 / 525, e7 = -1.0 / 40;
    y_ = x + h * a21 * k1_;
    f(t + c2 * h, y_, k2_);
    y_ = x + h * (a31 * k1_ + a32 * k2_);
    f(t + c3 * h, y_, k3_);
    y_ = x + h * (a41 * k1_ + a42 * k2_ + a43 * k3_);
    f(t + c4 * h, y_, k4_);
    y_ = x + h * (a51 * k1_ + a52 * k2_ + a53 * k3_ + a54 * k4_);
    f(t + c5 * h, y_, k5_);
    y_ = x + h * (a61 * k1_ + a62 * k2_ + a63 * k3_ + a64 * k4_ + a65 * k5_);
    f(t + h, y_, k6_);
    y_ = x + h * (a71 * k1_ + a73 * k3_ + a74 * k4_ + a75 * k5_ + a76 * k6_);
    f(t + h, y_, k7_);
    err_ = h * (e1 * k1_ + e3 * k3_ + e4 * k4_ + e5 * k5_ + e6 * k6_ + e7 * k7_);
    if (err_.size() == 0) return 0.0;
    double sum = 0.0;
    for (Eigen::Index i = 0; i < err_.size(); ++i) {
      const double sc = opt_.atol + opt_.rtol * std::max(std::abs(x[i]), std::abs(y_[i]));
      const double e = err_[i] / sc;
      sum += e * e;
    }
    return std::sqrt(sum / static_cast<double>(err_.size()));
  }

  // Hairer's starting step (Hairer I, Sec. II.4, "Starting step size"),
  // using k1_ = f(t, x); one extra call of f. Uses k2_ and y_ as scratch.
  template <typename F>
  double initial_step(F& f, double t, const State& x, double span) {
    auto norm = [&](const State& v) {
      if (v.size() == 0) return 0.0;
      double s = 0.0;
      for (Eigen::Index i = 0; i < v.size(); ++i) {
        const double e = v[i] / (opt_.atol + opt_.rtol * std::abs(x[i]));
        s += e * e;
      }
      return std::sqrt(s / static_cast<double>(v.size()));
    };
    const double d0 = norm(x), d1 = norm(k1_);
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    h0 = std::min(h0, span);
    y_ = x + h0 * k1_;
    f(t + h0, y_, k2_);
    err_ = k2_ - k1_;
    const double d2 = norm(err_) / h0;
    const double dm = std::max(d1, d2);
    const double h1 = dm <= 1e-15 ? std::max(1e-6, h0 * 1e-3) : std::pow(0.01 / dm, 0.2);
    double h = std::min(100.0 * h0, h1);
    if (!std::isfinite(h) || h <= 0.0) h = 1e-6;
    return std::clamp(h, opt_.h_min, opt_.h_max);
  }

  AdaptiveOptions opt_;
  State k1_, k2_, k3_, k4_, k5_, k6_, k7_, y_, err_;
  double h_ = 0.0;
  double err_old_ = 1e-4;
};

}  // namespace magmas::sim
