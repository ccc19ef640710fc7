// Time-domain fit of damped sinusoids to a free decay (decay_fit.hpp).
#include "magmas/identification/decay_fit.hpp"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>

#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"

namespace magmas::identification {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

/// The model's basis at the poles `shared` = [sigma_1, wd_1, ...]: column 2i is e^{-sigma t} cos,
/// 2i+1 e^{-sigma t} sin, the last the offset; N x (2K + 1).
Eigen::MatrixXd basis(const double* shared, int modes, int n, double dt) {
  Eigen::MatrixXd b(n, 2 * modes + 1);
  for (int i = 0; i < modes; ++i)
    for (int k = 0; k < n; ++k) {
      const double t = k * dt, e = std::exp(-shared[2 * i] * t);
      b(k, 2 * i) = e * std::cos(shared[2 * i + 1] * t);
      b(k, 2 * i + 1) = e * std::sin(shared[2 * i + 1] * t);
    }
  b.col(2 * modes).setOnes();
  return b;
}

/// Residuals w (model - y) of one channel and their Jacobians with respect to the shared poles
/// (N x 2K) and the channel's linear unknowns (N x (2K + 1)).
class ChannelCost final : public ceres::CostFunction {
 public:
  ChannelCost(const double* y, int n, double dt, int modes, double weight)
      : y_(y), n_(n), dt_(dt), modes_(modes), weight_(weight) {
    set_num_residuals(n);
    mutable_parameter_block_sizes()->push_back(2 * modes);
    mutable_parameter_block_sizes()->push_back(2 * modes + 1);
  }
  bool Evaluate(double const* const* p, double* r, double** jac) const override {
    const double* s = p[0];
    const double* a = p[1];
    for (int k = 0; k < n_; ++k) {
      const double t = k * dt_;
      double v = a[2 * modes_];
      for (int i = 0; i < modes_; ++i) {
        const double e = std::exp(-s[2 * i] * t), c = std::cos(s[2 * i + 1] * t), sn = std::sin(s[2 * i + 1] * t);
        const double ai = a[2 * i], bi = a[2 * i + 1];
        const double m = e * (ai * c + bi * sn);
        v += m;
        if (jac && jac[0]) {
          jac[0][k * 2 * modes_ + 2 * i] = weight_ * (-t * m);
          jac[0][k * 2 * modes_ + 2 * i + 1] = weight_ * (t * e * (-ai * sn + bi * c));
        }
        if (jac && jac[1]) {
          jac[1][k * (2 * modes_ + 1) + 2 * i] = weight_ * e * c;
          jac[1][k * (2 * modes_ + 1) + 2 * i + 1] = weight_ * e * sn;
        }
      }
      if (jac && jac[1]) jac[1][k * (2 * modes_ + 1) + 2 * modes_] = weight_;
      r[k] = weight_ * (v - y_[k]);
    }
    return std::all_of(r, r + n_, [](double x) { return std::isfinite(x); });
  }

 private:
  const double* y_;
  int n_;
  double dt_;
  int modes_;
  double weight_;
};

/// One weighted Levenberg-Marquardt solve from `shared`, `lin` (modified in place).
ceres::Solver::Summary solve(const Eigen::MatrixXd& y, double dt, int modes, const std::vector<double>& weight,
                             std::vector<double>& shared, std::vector<Eigen::VectorXd>& lin, int max_iterations) {
  ceres::Problem::Options po;
  ceres::Problem problem(po);
  for (Eigen::Index c = 0; c < y.cols(); ++c)
    problem.AddResidualBlock(new ChannelCost(y.col(c).data(), static_cast<int>(y.rows()), dt, modes,
                                             weight[static_cast<std::size_t>(c)]),
                             nullptr, shared.data(), lin[static_cast<std::size_t>(c)].data());
  for (int i = 0; i < modes; ++i) problem.SetParameterLowerBound(shared.data(), 2 * i + 1, 0.0);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.max_num_iterations = max_iterations;
  so.function_tolerance = 1e-14;
  so.parameter_tolerance = 1e-14;
  so.gradient_tolerance = 1e-16;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  return summary;
}

}  // namespace

DecayFitResult fit_free_decay(const VibrationRecord& record, const std::vector<ModalPeak>& start,
                              const DecayFitOptions& options) {
  const int modes = static_cast<int>(start.size());
  const int n = record.samples(), nc = record.channels();
  const double dt = record.sample_interval;
  if (modes == 0) throw InputError(record.source + ": time-domain fit: no start peaks, expected the spectrum's modes");
  if (nc == 0 || n < 2 * (2 * modes + 1) + 2 * modes)
    throw InputError(record.source + ": time-domain fit: " + std::to_string(n) + " samples x " + std::to_string(nc) +
                     " channels, expected at least " + std::to_string(2 * (2 * modes + 1) + 2 * modes) +
                     " samples and one channel");
  DecayFitResult out;
  // Channels: mean removed, scaled by their RMS (as the spectrum does); the offset unknown stays.
  Eigen::MatrixXd y = record.signals;
  for (int c = 0; c < nc; ++c) {
    const double rms = std::sqrt((y.col(c).array() - y.col(c).mean()).square().mean());
    if (rms > 0.0) y.col(c) /= rms;
  }
  std::vector<double> shared(static_cast<std::size_t>(2 * modes));
  for (int i = 0; i < modes; ++i) {
    const double w = kTwoPi * start[static_cast<std::size_t>(i)].frequency_hz;
    const double z = std::clamp(start[static_cast<std::size_t>(i)].damping_ratio, 0.0, 0.99);
    shared[static_cast<std::size_t>(2 * i)] = z * w;
    shared[static_cast<std::size_t>(2 * i + 1)] = w * std::sqrt(1.0 - z * z);
  }
  const std::vector<double> shared0 = shared;
  // Linear unknowns at the spectrum's poles (variable projection's inner least squares).
  std::vector<Eigen::VectorXd> lin(static_cast<std::size_t>(nc));
  {
    const Eigen::MatrixXd b = basis(shared.data(), modes, n, dt);
    const auto qr = b.colPivHouseholderQr();
    for (int c = 0; c < nc; ++c) {
      lin[static_cast<std::size_t>(c)] = qr.solve(y.col(c));
    }
  }
  const double dof_per_channel = n - (2 * modes + 1) - 2.0 * modes / nc;
  // Solve 1: unit weights; solve 2: weights 1 / s_c from solve 1's residuals.
  std::vector<double> weight(static_cast<std::size_t>(nc), 1.0);
  ceres::Solver::Summary s1 = solve(y, dt, modes, weight, shared, lin, options.max_iterations);
  out.iterations = static_cast<int>(s1.iterations.size());
  if (!s1.IsSolutionUsable()) {
    out.message = std::string("time-domain fit failed (") + s1.BriefReport() + "); the spectrum's values kept";
    return out;
  }
  const Eigen::MatrixXd bfit = basis(shared.data(), modes, n, dt);
  for (int c = 0; c < nc; ++c) {
    const double rc = (bfit * lin[static_cast<std::size_t>(c)] - y.col(c)).squaredNorm();
    weight[static_cast<std::size_t>(c)] = 1.0 / std::sqrt(std::max(rc / dof_per_channel, 1e-24));
  }
  ceres::Solver::Summary s2 = solve(y, dt, modes, weight, shared, lin, options.max_iterations);
  out.iterations += static_cast<int>(s2.iterations.size());
  // Residual RMS (weighted) at the start poles and at the fit; the covariance's Schur complement.
  const Eigen::MatrixXd b0 = basis(shared0.data(), modes, n, dt);
  const Eigen::MatrixXd b = basis(shared.data(), modes, n, dt);
  double wrss0 = 0.0, wrss = 0.0, rss0 = 0.0, rss = 0.0;
  Eigen::MatrixXd schur = Eigen::MatrixXd::Zero(2 * modes, 2 * modes);
  Eigen::MatrixXd js(n, 2 * modes);
  for (int c = 0; c < nc; ++c) {
    const double w = weight[static_cast<std::size_t>(c)];
    const Eigen::VectorXd l0 = b0.colPivHouseholderQr().solve(y.col(c));
    const double r0 = (b0 * l0 - y.col(c)).squaredNorm();
    rss0 += r0;
    wrss0 += w * w * r0;
    const Eigen::VectorXd& l = lin[static_cast<std::size_t>(c)];
    const Eigen::VectorXd res = b * l - y.col(c);
    rss += res.squaredNorm();
    wrss += w * w * res.squaredNorm();
    for (int i = 0; i < modes; ++i)
      for (int k = 0; k < n; ++k) {
        const double t = k * dt;
        const double e = std::exp(-shared[static_cast<std::size_t>(2 * i)] * t);
        const double cs = std::cos(shared[static_cast<std::size_t>(2 * i + 1)] * t);
        const double sn = std::sin(shared[static_cast<std::size_t>(2 * i + 1)] * t);
        js(k, 2 * i) = w * (-t * e * (l[2 * i] * cs + l[2 * i + 1] * sn));
        js(k, 2 * i + 1) = w * (t * e * (-l[2 * i] * sn + l[2 * i + 1] * cs));
      }
    const Eigen::MatrixXd jl = w * b;
    const Eigen::MatrixXd d = jl.transpose() * jl;
    const Eigen::MatrixXd bc = js.transpose() * jl;
    schur += js.transpose() * js - bc * d.ldlt().solve(bc.transpose());
  }
  const double dof = static_cast<double>(n) * nc - (2 * modes + 1) * nc - 2 * modes;
  out.initial_rms = std::sqrt(rss0 / (static_cast<double>(n) * nc));
  out.final_rms = std::sqrt(rss / (static_cast<double>(n) * nc));
  const double scale = wrss / dof;  // ~1 after the weighting
  const Eigen::MatrixXd cov = scale * schur.ldlt().solve(Eigen::MatrixXd::Identity(2 * modes, 2 * modes));
  out.message = std::string("time-domain fit: ") + s2.BriefReport();
  std::string why;
  if (!s2.IsSolutionUsable()) why = "the weighted solve failed";
  if (!(wrss <= wrss0 * (1.0 + 1e-9))) why = "its residual is larger than the spectrum's poles give";
  const double bin_hz = 1.0 / (n * dt);
  for (int i = 0; i < modes; ++i) {
    const double sg = shared[static_cast<std::size_t>(2 * i)], wd = shared[static_cast<std::size_t>(2 * i + 1)];
    const double w = std::hypot(sg, wd);
    DecayFitMode m;
    m.frequency_hz = w / kTwoPi;
    m.damped_frequency_hz = wd / kTwoPi;
    m.damping_ratio = w > 0.0 ? sg / w : 0.0;
    // d(w, zeta) / d(sigma, wd)
    Eigen::Matrix2d g;
    g << sg / w, wd / w, wd * wd / (w * w * w), -sg * wd / (w * w * w);
    const Eigen::Matrix2d cs = g * cov.block(2 * i, 2 * i, 2, 2) * g.transpose();
    m.frequency_sigma_hz = std::sqrt(std::max(cs(0, 0), 0.0)) / kTwoPi;
    m.damping_sigma = std::sqrt(std::max(cs(1, 1), 0.0));
    const auto& p = start[static_cast<std::size_t>(i)];
    const double shift = std::abs(m.frequency_hz - p.frequency_hz);
    if (why.empty() && !(std::isfinite(m.frequency_hz) && std::isfinite(m.frequency_sigma_hz) && m.damping_ratio > 0.0 &&
                         m.damping_ratio < 1.0))
      why = std::string("mode ") + std::to_string(i + 1) + " is not an underdamped decay (zeta " + format_number(m.damping_ratio, 4) + ")";
    if (why.empty() && (shift > options.max_shift_bins * bin_hz ||
                        (options.max_shift_sigmas > 0.0 && p.frequency_sigma_hz > 0.0 &&
                         shift > options.max_shift_sigmas * std::hypot(p.frequency_sigma_hz, m.frequency_sigma_hz))))
      why = std::string("mode ") + std::to_string(i + 1) + " moved " + format_number(shift, 4) + " Hz from the spectrum's " +
            format_number(p.frequency_hz, 8) + " Hz (record bin " + format_number(bin_hz, 4) + " Hz)";
    out.modes.push_back(m);
  }
  out.accepted = why.empty();
  if (!out.accepted) out.message += std::string("; not used: ") + why + "; the spectrum's values kept";
  return out;
}

}  // namespace magmas::identification
