#include "magmas/identification/beam_fit.hpp"

#include <ceres/ceres.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include <Eigen/SVD>

#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"

namespace magmas::identification {
namespace {


constexpr double kLogStep = 1e-4;  // central difference of ln(beta L) in ln rhoA

bool has_mass(const std::vector<PointMass>& masses) {
  for (const auto& m : masses)
    if (m.mass > 0.0) return true;
  return false;
}

/// Residuals (f_i - f_meas,i) / sigma_i of one configuration; Jacobian by the analytic
/// EI/rhoA scaling and a central difference of beta_i L in ln rhoA (see the header).
class FrequencyCost final : public ceres::CostFunction {
 public:
  FrequencyCost(double length, const FitConfiguration& config) : length_(length), config_(config) {
    set_num_residuals(static_cast<int>(config.frequencies_hz.size()));
    mutable_parameter_block_sizes()->push_back(2);
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double ei = std::exp(parameters[0][0]), rhoa = std::exp(parameters[0][1]);
    if (!std::isfinite(ei) || !std::isfinite(rhoa) || !(ei > 0.0) || !(rhoa > 0.0)) return false;
    const int k = num_residuals();
    Eigen::VectorXd f;
    try {
      f = model_frequencies_hz({length_, ei, rhoa}, config_.masses, k);
    } catch (const std::exception&) {
      return false;  // Ceres treats the step as unsuccessful and shrinks it
    }
    for (int i = 0; i < k; ++i) residuals[i] = (f[i] - config_.frequencies_hz[i]) / config_.sigma_hz[i];
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::VectorXd dlnbeta = Eigen::VectorXd::Zero(k);
      if (has_mass(config_.masses)) {
        try {
          const auto bp = ModalBeam::build({length_, ei, rhoa * std::exp(kLogStep)}, config_.masses, k).beta();
          const auto bm = ModalBeam::build({length_, ei, rhoa * std::exp(-kLogStep)}, config_.masses, k).beta();
          dlnbeta = (bp.array().log() - bm.array().log()).matrix() / (2.0 * kLogStep);
        } catch (const std::exception&) {
          return false;
        }
      }
      for (int i = 0; i < k; ++i) {
        jacobians[0][2 * i + 0] = 0.5 * f[i] / config_.sigma_hz[i];
        jacobians[0][2 * i + 1] = f[i] * (-0.5 + 2.0 * dlnbeta[i]) / config_.sigma_hz[i];
      }
    }
    return true;
  }

 private:
  double length_;
  const FitConfiguration& config_;
};

/// (rhoA L - m) / sigma.
class BeamMassCost final : public ceres::SizedCostFunction<1, 2> {
 public:
  BeamMassCost(double length, double mass, double sigma) : length_(length), mass_(mass), sigma_(sigma) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double m = std::exp(parameters[0][1]) * length_;
    residuals[0] = (m - mass_) / sigma_;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      jacobians[0][0] = 0.0;
      jacobians[0][1] = m / sigma_;
    }
    return std::isfinite(residuals[0]);
  }

 private:
  double length_, mass_, sigma_;
};

/// (P L^3 / (3 EI) - w) / sigma.
class StaticTipCost final : public ceres::SizedCostFunction<1, 2> {
 public:
  StaticTipCost(double length, const StaticTipDeflection& s) : length_(length), s_(s) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double w = s_.load * length_ * length_ * length_ / (3.0 * std::exp(parameters[0][0]));
    residuals[0] = (w - s_.deflection) / s_.sigma;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      jacobians[0][0] = -w / s_.sigma;
      jacobians[0][1] = 0.0;
    }
    return std::isfinite(residuals[0]);
  }

 private:
  double length_;
  StaticTipDeflection s_;
};

}  // namespace

Eigen::VectorXd model_frequencies_hz(const BeamProperties& beam, const std::vector<PointMass>& masses, int modes) {
  return ModalBeam::build(beam, masses, modes).frequencies_hz();
}

ValidationError BeamFitProblem::validate() const {
  if (!(length > 0.0) || !std::isfinite(length))
    return "length = " + format_number(length, 6) + " m, expected a finite length > 0";
  if (configurations.empty()) return "configurations: none given, expected at least one";
  for (std::size_t c = 0; c < configurations.size(); ++c) {
    const auto& cfg = configurations[c];
    const std::string name = "configurations[" + std::to_string(c) + "]" + (cfg.label.empty() ? "" : " (" + cfg.label + ")");
    const auto k = cfg.frequencies_hz.size();
    if (k < 1 || k > 30) return name + ".frequencies_hz: " + std::to_string(k) + " values, expected 1..30";
    if (cfg.sigma_hz.size() != k)
      return name + ".sigma_hz: " + std::to_string(cfg.sigma_hz.size()) + " values, expected " + std::to_string(k);
    for (Eigen::Index i = 0; i < k; ++i) {
      const double f = cfg.frequencies_hz[i];
      if (!(f > 0.0) || !std::isfinite(f))
        return name + ".frequencies_hz[" + std::to_string(i) + "] = " + format_number(f, 6) + ", expected > 0 Hz";
      if (i > 0 && !(f > cfg.frequencies_hz[i - 1]))
        return name + ".frequencies_hz[" + std::to_string(i) + "] = " + format_number(f, 6) +
                         " Hz, expected increasing frequencies (modes 1, 2, ...)";
      if (!(cfg.sigma_hz[i] > 0.0) || !std::isfinite(cfg.sigma_hz[i]))
        return name + ".sigma_hz[" + std::to_string(i) + "] = " + format_number(cfg.sigma_hz[i], 6) + ", expected > 0 Hz";
    }
    for (std::size_t j = 0; j < cfg.masses.size(); ++j) {
      const auto& m = cfg.masses[j];
      if (!(m.mass >= 0.0) || !std::isfinite(m.mass))
        return name + ".masses[" + std::to_string(j) + "].mass = " + format_number(m.mass, 6) + ", expected >= 0 kg";
      if (!(m.position > 0.0 && m.position <= length))
        return name + ".masses[" + std::to_string(j) + "].position = " + format_number(m.position, 6) +
                         " m, expected in (0, L = " + format_number(length, 6) + "]";
    }
  }
  if (beam_mass && (!(*beam_mass > 0.0) || !std::isfinite(*beam_mass)))
    return "beam_mass = " + format_number(*beam_mass, 6) + " kg, expected > 0";
  if (!(beam_mass_sigma >= 0.0) || !std::isfinite(beam_mass_sigma))
    return "beam_mass_sigma = " + format_number(beam_mass_sigma, 6) + " kg, expected >= 0 (0: 0.1 % of the mass)";
  if (static_tip) {
    const auto& s = *static_tip;
    if (!(s.load != 0.0) || !std::isfinite(s.load)) return "static_tip.load = " + format_number(s.load, 6) + " N, expected non-zero";
    if (!(s.deflection * s.load > 0.0) || !std::isfinite(s.deflection))
      return "static_tip.deflection = " + format_number(s.deflection, 6) + " m, expected non-zero with the sign of the load";
    if (!(s.sigma > 0.0) || !std::isfinite(s.sigma)) return "static_tip.sigma = " + format_number(s.sigma, 6) + " m, expected > 0";
  }
  if (!(max_relative_sigma > 0.0)) return "max_relative_sigma = " + format_number(max_relative_sigma, 6) + ", expected > 0";
  return std::nullopt;
}

namespace {

/// The largest known point mass over all configurations (kg; 0: none).
double reference_mass(const BeamFitProblem& problem) {
  double m_ref = 0.0;
  for (const auto& c : problem.configurations)
    for (const auto& m : c.masses) m_ref = std::max(m_ref, m.mass);
  return m_ref;
}

/// The start of the fit, p = [ln EI, ln rhoA]: for a trial rhoA, the best ln EI is
/// closed-form (f scales with sqrt(EI)), so rhoA is scanned over mass ratios
/// mu = m_ref / (rhoA L) in 1e-3 .. 1e3 (plus the measured beam mass, if any; rhoA = 1
/// without masses: the split is arbitrary anyway) and the trial of least cost kept.
/// Trials where the modal model fails are skipped; p stays zero if all fail.
void starting_point(const BeamFitProblem& problem, double mass_sigma, double m_ref, double p[2]) {
  const double length = problem.length;
  std::vector<double> trial_rhoa;
  if (problem.beam_mass) trial_rhoa.push_back(*problem.beam_mass / length);
  if (m_ref > 0.0)
    for (int j = 0; j <= 24; ++j) trial_rhoa.push_back(m_ref / (length * std::pow(10.0, -3.0 + 0.25 * j)));
  if (trial_rhoa.empty()) trial_rhoa.push_back(1.0);  // bare beams, no mass: the split is arbitrary anyway
  double best = std::numeric_limits<double>::infinity();
  for (double rhoa : trial_rhoa) {
    double sw = 0.0, swl = 0.0;
    std::vector<Eigen::VectorXd> f1;
    try {
      for (const auto& c : problem.configurations)
        f1.push_back(model_frequencies_hz({length, 1.0, rhoa}, c.masses, static_cast<int>(c.frequencies_hz.size())));
    } catch (const std::exception&) {
      continue;
    }
    for (std::size_t c = 0; c < f1.size(); ++c) {
      const auto& cfg = problem.configurations[c];
      for (Eigen::Index i = 0; i < cfg.frequencies_hz.size(); ++i) {
        const double w = std::pow(cfg.frequencies_hz[i] / cfg.sigma_hz[i], 2);  // weight of ln f
        sw += w;
        swl += w * 2.0 * std::log(cfg.frequencies_hz[i] / f1[c][i]);
      }
    }
    const double lnei = swl / sw;
    double cost = 0.0;
    for (std::size_t c = 0; c < f1.size(); ++c) {
      const auto& cfg = problem.configurations[c];
      cost += ((f1[c] * std::exp(0.5 * lnei) - cfg.frequencies_hz).cwiseQuotient(cfg.sigma_hz)).squaredNorm();
    }
    if (problem.beam_mass) cost += std::pow((rhoa * length - *problem.beam_mass) / mass_sigma, 2);
    if (cost < best) {
      best = cost;
      p[0] = lnei;
      p[1] = std::log(rhoa);
    }
  }
}

/// The residual blocks of `problem` on the parameters p = [ln EI, ln rhoA]: one per
/// configuration, the beam mass's and the static tip deflection's if given. Returns
/// the number of residuals.
int add_residuals(const BeamFitProblem& problem, double mass_sigma, double* p, ceres::Problem& ceres_problem) {
  const double length = problem.length;
  int residual_count = 0;
  for (const auto& c : problem.configurations) {
    ceres_problem.AddResidualBlock(new FrequencyCost(length, c), nullptr, p);
    residual_count += static_cast<int>(c.frequencies_hz.size());
  }
  if (problem.beam_mass) {
    ceres_problem.AddResidualBlock(new BeamMassCost(length, *problem.beam_mass, mass_sigma), nullptr, p);
    ++residual_count;
  }
  if (problem.static_tip) {
    ceres_problem.AddResidualBlock(new StaticTipCost(length, *problem.static_tip), nullptr, p);
    ++residual_count;
  }
  return residual_count;
}

/// Solves `ceres_problem` (dense QR, silent, single-threaded, tight tolerances).
ceres::Solver::Summary solve_least_squares(ceres::Problem& ceres_problem) {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  options.max_num_iterations = 100;
  options.function_tolerance = 1e-15;
  options.gradient_tolerance = 1e-14;
  options.parameter_tolerance = 1e-13;
  options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &ceres_problem, &summary);
  return summary;
}

/// The factor of the covariance for chi^2 with dof > 0 degrees of freedom. The stated
/// sigmas are taken at their word unless the scatter contradicts them: chi^2 above its
/// 99 % quantile for dof degrees of freedom (exact for dof <= 10, Wilson-Hilferty beyond)
/// scales the covariance by chi^2 / dof (the measured scatter wins). Scaling by
/// max(1, chi^2 / dof) always would inflate calibrated sigmas: with few residuals
/// chi^2 / dof scatters widely about 1.
double covariance_scale(double chi2, int dof) {
  static constexpr double kChi2Quantile99[] = {6.635, 9.210, 11.345, 13.277, 15.086, 16.812, 18.475, 20.090, 21.666, 23.209};
  const double d = dof;
  const double q = dof <= 10 ? kChi2Quantile99[dof - 1]
                             : d * std::pow(1.0 - 2.0 / (9.0 * d) + 2.3263 * std::sqrt(2.0 / (9.0 * d)), 3);
  return chi2 > q ? chi2 / dof : 1.0;
}

/// The model at the estimate (EI, rhoA): per configuration its frequencies and residuals,
/// and the beam mass's and static deflection's residuals, into `res`. Returns false
/// (with res.converged false and the explanation) when the modal model fails there.
bool residuals_at_estimate(const BeamFitProblem& problem, double ei, double rhoa, BeamFitResult& res) {
  const double length = problem.length;
  try {
    for (const auto& c : problem.configurations) {
      const Eigen::VectorXd f = model_frequencies_hz({length, ei, rhoa}, c.masses, static_cast<int>(c.frequencies_hz.size()));
      res.model_frequencies_hz.push_back(f);
      res.residuals_hz.push_back(f - c.frequencies_hz);
    }
  } catch (const std::exception& e) {
    res.converged = false;
    res.explanation = std::string("the modal model fails at the estimate: ") + e.what();
    return false;
  }
  if (problem.beam_mass) res.beam_mass_residual = rhoa * length - *problem.beam_mass;
  if (problem.static_tip)
    res.static_tip_residual = problem.static_tip->load * length * length * length / (3.0 * ei) - problem.static_tip->deflection;
  return true;
}

constexpr double kMinReciprocalCondition = 1e-14;  // of J^T J, Ceres' default

/// Whether the whitened Jacobian of `ceres_problem` at its parameters has full rank
/// (reciprocal condition of J^T J above kMinReciprocalCondition). Checked first so that
/// ceres::Covariance is not asked for an inverse that does not exist (it would log an
/// error).
bool jacobian_full_rank(ceres::Problem& ceres_problem) {
  ceres::CRSMatrix crs;
  double cost = 0.0;
  ceres_problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, &crs);
  Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r)
    for (int idx = crs.rows[r]; idx < crs.rows[r + 1]; ++idx) jac(r, crs.cols[idx]) = crs.values[idx];
  const Eigen::Vector2d sv = Eigen::JacobiSVD<Eigen::MatrixXd>(jac).singularValues();
  return sv[0] > 0.0 && std::isfinite(sv[0]) && (sv[1] / sv[0]) * (sv[1] / sv[0]) > kMinReciprocalCondition;
}

/// The covariance of the parameter block p (2) of `ceres_problem` into `cov`: the inverse
/// if `full_rank` and Ceres computes it, else the pseudo-inverse (which gives the sigma of
/// the estimable ln(EI/rhoA)), `full_rank` then set false. Returns false if neither can
/// be computed.
bool parameter_covariance(ceres::Problem& ceres_problem, double* p, bool& full_rank,
                          Eigen::Matrix<double, 2, 2, Eigen::RowMajor>& cov) {
  ceres::Covariance::Options cov_options;
  cov_options.algorithm_type = ceres::DENSE_SVD;
  cov_options.min_reciprocal_condition_number = kMinReciprocalCondition;
  cov_options.null_space_rank = 0;
  const std::vector<const double*> blocks = {p};
  if (full_rank) {
    ceres::Covariance full(cov_options);
    full_rank = full.Compute(blocks, &ceres_problem) && full.GetCovarianceBlock(p, p, cov.data());
  }
  if (!full_rank) {
    cov_options.null_space_rank = -1;
    ceres::Covariance pseudo(cov_options);
    if (!(pseudo.Compute(blocks, &ceres_problem) && pseudo.GetCovarianceBlock(p, p, cov.data()))) return false;
  }
  return true;
}

/// The verdict from the covariance `cov` of (ln EI, ln rhoA) (already scaled) at the
/// estimate (ei, rhoa): the sigma of EI/rhoA always; EI, rhoA, their sigmas and
/// correlation only if `full_rank` and both relative sigmas are within
/// max_relative_sigma; the explanation in every case.
void identifiability(const BeamFitProblem& problem, double m_ref, double ei, double rhoa, bool full_rank,
                     const Eigen::Matrix<double, 2, 2, Eigen::RowMajor>& cov, BeamFitResult& res) {
  const double var_ratio = cov(0, 0) + cov(1, 1) - 2.0 * cov(0, 1);  // var(ln EI - ln rhoA)
  res.ratio_sigma = res.ratio_EI_over_rhoA * std::sqrt(std::max(0.0, var_ratio));
  const double s_ei = std::sqrt(std::max(0.0, cov(0, 0))), s_rhoa = std::sqrt(std::max(0.0, cov(1, 1)));
  if (!full_rank) {
    res.explanation =
        "not identifiable: the Jacobian of the residuals in (ln EI, ln rhoA) is rank deficient. Frequencies of a "
        "beam without point masses fix only EI/rhoA (omega_i = (beta_i L)^2 sqrt(EI/(rhoA L^4)), docs/paper-corrections.md C10); "
        "add a configuration with a known point mass, the measured beam mass (--beam-mass) or a static "
        "deflection. Reported: EI/rhoA only.";
    return;
  }
  if (s_ei > problem.max_relative_sigma || s_rhoa > problem.max_relative_sigma) {
    res.explanation = "poorly identifiable: relative 1-sigma of EI " + format_number(s_ei, 6) + ", of rhoA " + format_number(s_rhoa, 6) +
                      " (threshold " + format_number(problem.max_relative_sigma, 6) +
                      "); the known masses are too small against the beam to separate EI from rhoA. Reported: EI/rhoA only.";
    return;
  }
  res.identifiable = true;
  res.EI = ei;
  res.rhoA = rhoa;
  res.EI_sigma = ei * s_ei;
  res.rhoA_sigma = rhoa * s_rhoa;
  res.correlation = cov(0, 1) / (s_ei * s_rhoa);
  res.explanation = "identifiable: EI and rhoA separated by " +
                    std::string(problem.beam_mass ? "the measured beam mass" : "") +
                    std::string(problem.beam_mass && problem.static_tip ? ", " : "") +
                    std::string(problem.static_tip ? "the static tip deflection" : "") +
                    std::string((problem.beam_mass || problem.static_tip) && m_ref > 0.0 ? " and " : "") +
                    std::string(m_ref > 0.0 ? "the known point masses" : "");
}

}  // namespace

BeamFitResult fit_beam(const BeamFitProblem& problem) {
  require_valid(problem.validate());
  const double mass_sigma = problem.beam_mass ? (problem.beam_mass_sigma > 0.0 ? problem.beam_mass_sigma : 1e-3 * *problem.beam_mass) : 0.0;
  const double m_ref = reference_mass(problem);
  double p[2] = {0.0, 0.0};
  starting_point(problem, mass_sigma, m_ref, p);

  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem ceres_problem(problem_options);
  const int residual_count = add_residuals(problem, mass_sigma, p, ceres_problem);
  const ceres::Solver::Summary summary = solve_least_squares(ceres_problem);

  BeamFitResult res;
  res.converged = summary.termination_type == ceres::CONVERGENCE && std::isfinite(p[0]) && std::isfinite(p[1]);
  res.solver_report = summary.BriefReport();
  res.chi2 = 2.0 * summary.final_cost;
  res.dof = residual_count - 2;
  if (res.dof > 0) res.covariance_scale = covariance_scale(res.chi2, res.dof);
  const double ei = std::exp(p[0]), rhoa = std::exp(p[1]);
  res.ratio_EI_over_rhoA = ei / rhoa;
  if (!residuals_at_estimate(problem, ei, rhoa, res)) return res;
  if (!res.converged) {
    res.explanation = "the least-squares fit did not converge: " + res.solver_report;
    return res;
  }

  // Rank of the whitened Jacobian first, then the full covariance; if rank deficient,
  // the pseudo-inverse gives the sigma of the estimable ln(EI/rhoA).
  bool full_rank = jacobian_full_rank(ceres_problem);
  Eigen::Matrix<double, 2, 2, Eigen::RowMajor> cov;
  if (!parameter_covariance(ceres_problem, p, full_rank, cov)) {
    res.explanation = "the covariance cannot be computed at the estimate (Jacobian zero or not finite)";
    return res;
  }
  cov *= res.covariance_scale;
  identifiability(problem, m_ref, ei, rhoa, full_rank, cov, res);
  return res;
}

FitConfiguration configuration_from_spectrum(const SpectrumResult& spectrum, const std::vector<PointMass>& masses,
                                             const std::string& label) {
  FitConfiguration c;
  c.label = label;
  c.masses = masses;
  const auto k = static_cast<Eigen::Index>(spectrum.peaks.size());
  c.frequencies_hz.resize(k);
  c.sigma_hz.resize(k);
  for (Eigen::Index i = 0; i < k; ++i) {
    const ModalPeak& p = spectrum.peaks[static_cast<std::size_t>(i)];
    c.frequencies_hz[i] = p.frequency_hz;
    c.sigma_hz[i] = std::max(p.frequency_sigma_hz, 1e-7 * p.frequency_hz);
  }
  return c;
}

}  // namespace magmas::identification
