#pragma once
/// \file beam_fit.hpp
/// Identification of the load's bending stiffness EI and linear density rhoA from
/// measured natural frequencies (paper Sec. V; docs/paper-corrections.md C7, C8, C10), by weighted least
/// squares with Ceres against lib's modal model magmas::ModalBeam (eqs. (2)-(8)).
///
/// Unknowns p = (ln EI, ln rhoA): positive by construction, and the frequency model is
/// nearly linear in them. Residuals, each divided by its 1-sigma:
///   - per configuration c (its own known point masses) and mode i = 1..K_c:
///       f_i(EI, rhoA; masses_c) - f_meas,c,i                             [Hz]
///   - optional measured beam mass: rhoA L - m_beam                           [kg]
///   - optional static tip deflection under a known extra tip load P:
///       P L^3 / (3 EI) - w_tip                                               [m]
///     (cantilever formula; w_tip is the deflection added by P, so the
///     beam's and the tip mass's own weight do not enter).
///
/// Derivatives (analytic scaling + numeric mass-ratio dependence): with
/// mu_k = m_k / (rhoA L), omega_i = (beta_i L)^2 sqrt(EI / (rhoA L^4)) and beta_i L
/// depends on the mu_k (and positions) only, so exactly
///   d ln f_i / d ln EI   = 1/2,
///   d ln f_i / d ln rhoA = -1/2 + 2 d ln(beta_i L) / d ln rhoA,
/// the last term by a central difference of ModalBeam's beta_i L in ln rhoA (step 1e-4;
/// exactly 0 without point masses). This keeps the exact rank deficiency of the
/// bare-beam case (the two Jacobian columns are then exactly opposite) that a
/// numeric differentiation of both parameters would blur into a spurious split.
///
/// Covariance: ceres::Covariance (DENSE_SVD) of p, multiplied by chi^2/dof when
/// dof > 0 and chi^2 exceeds its 99 % quantile (the measured scatter, if significantly
/// larger than the stated sigmas, wins; a calibrated sigma is not inflated by the
/// wide scatter of chi^2/dof about 1 with few residuals);
/// sigma_EI = EI sigma_lnEI (first order), correlation of (ln EI, ln rhoA).
///
/// Identifiability (docs/paper-corrections.md C10): frequencies of bare-beam configurations fix only
/// EI / rhoA. identifiable = false when the covariance is rank deficient
/// (ceres::Covariance fails) or either relative 1-sigma exceeds
/// `max_relative_sigma`; then EI and rhoA are NOT reported (no arbitrary split), only
/// the ratio EI / rhoA (m^4/s^2) with its 1-sigma (from the pseudo-inverse
/// covariance, whose ln EI - ln rhoA direction is estimable) and an explanation.
/// Units: SI (m, kg, N m^2, kg/m, Hz).
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "magmas/beam/modal_beam.hpp"
#include "magmas/core/error.hpp"
#include "magmas/identification/spectrum.hpp"

namespace magmas::identification {

/// One test configuration: the beam with its known point masses, and the measured
/// natural frequencies of its modes 1..K (increasing).
struct FitConfiguration {
  std::string label;                ///< e.g. the record's file name, for messages/outputs
  std::vector<PointMass> masses;    ///< known point masses (tip mass, aerial robot)
  Eigen::VectorXd frequencies_hz;   ///< f_meas, Hz, dim K >= 1
  Eigen::VectorXd sigma_hz;         ///< 1-sigma per frequency, Hz, dim K, > 0
};

struct StaticTipDeflection {
  double load = 0.0;        ///< P, N, extra tip load (non-zero)
  double deflection = 0.0;  ///< w_tip added by P, m (same sign as P)
  double sigma = 0.0;       ///< 1-sigma, m, > 0
};

struct BeamFitProblem {
  double length = 0.0;                          ///< L, m, > 0
  std::vector<FitConfiguration> configurations; ///< >= 1
  std::optional<double> beam_mass;              ///< measured rhoA L, kg
  double beam_mass_sigma = 0.0;                 ///< kg (0: 0.1 % of beam_mass)
  std::optional<StaticTipDeflection> static_tip;
  double max_relative_sigma = 0.5;              ///< identifiability threshold on sigma/value
  /// The message naming the field (configurations[c].frequencies_hz[i], ...), its value and
  /// what is expected at the first violation; empty when valid (fit_beam throws it).
  [[nodiscard]] ValidationError validate() const;
};

struct BeamFitResult {
  bool converged = false;          ///< Ceres reported convergence
  std::string solver_report;       ///< Ceres' brief report
  bool identifiable = false;
  std::string explanation;         ///< why (not) identifiable, in words
  double ratio_EI_over_rhoA = 0.0; ///< m^4/s^2, always estimated
  double ratio_sigma = 0.0;        ///< 1-sigma of the ratio
  std::optional<double> EI, EI_sigma, rhoA, rhoA_sigma;  ///< only when identifiable
  std::optional<double> correlation;                    ///< corr(ln EI, ln rhoA)
  std::vector<Eigen::VectorXd> model_frequencies_hz;    ///< per configuration, at the estimate
  std::vector<Eigen::VectorXd> residuals_hz;            ///< model - measured, per configuration
  std::optional<double> beam_mass_residual;             ///< kg
  std::optional<double> static_tip_residual;            ///< m
  double chi2 = 0.0;               ///< sum of squared normalised residuals
  int dof = 0;                     ///< residuals - 2
  double covariance_scale = 1.0;   ///< chi2 / dof if chi2 > its 99 % quantile, else 1: applied to the covariance
};

/// Fits EI and rhoA. Misuse throws InputError; a failed solve or covariance is reported
/// in the result (converged / identifiable / explanation).
BeamFitResult fit_beam(const BeamFitProblem& problem);

/// The configuration of a record's spectrum: its modes' frequencies, their 1-sigma
/// (floored at 1e-7 of the frequency: a noiseless record's scatter vanishes, and the
/// fit's weights must stay finite) and the known point masses.
FitConfiguration configuration_from_spectrum(const SpectrumResult& spectrum, const std::vector<PointMass>& masses,
                                             const std::string& label = "");

/// The measured natural frequencies of the modal model of `beam` with `masses`
/// (modes 1..K), Hz: the forward model of the fit, exposed for tests and tools.
Eigen::VectorXd model_frequencies_hz(const BeamProperties& beam, const std::vector<PointMass>& masses, int modes);

}  // namespace magmas::identification
