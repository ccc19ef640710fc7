#pragma once
/// \file decay_fit.hpp
/// Time-domain refinement of a free decay's modes: the record's channels c = 1..C are fitted
/// by the free-decay model
///
///   y_c(t) = sum_i e^{-zeta_i w_i t} (a_ci cos(w_d,i t) + b_ci sin(w_d,i t)) + offset_c,
///   w_d,i = w_i sqrt(1 - zeta_i^2),
///
/// (the paper's A_ci cos(w_d,i t + phi_ci) written linearly: A = |(a, -b)|), with the
/// frequencies w_i and damping ratios zeta_i shared by all channels and the amplitudes, phases
/// and offset per channel. Nonlinear least squares (Ceres, Levenberg-Marquardt, analytic
/// Jacobian; the unknowns are the decay rate sigma_i = zeta_i w_i and w_d,i), started from the
/// spectrum's peaks (spectrum.hpp) with the amplitudes by linear least squares given those
/// poles (the variable-projection inner step). Each channel is first scaled by its RMS (mean
/// removed); after a first solve each channel's residual variance s_c^2 weighs it (1/s_c^2) in
/// a second, so channels of different noise count as they should.
///
/// Uncertainty: the Gauss-Newton covariance of the weighted fit, s^2 (J^T W J)^{-1}, restricted
/// to the shared unknowns by eliminating each channel's (Schur complement), mapped to (f_n, zeta)
/// by the Jacobian of f_n = |s| / (2 pi), zeta = sigma / |s|. It is calibrated for white noise
/// and a record that the model describes (checked by Monte Carlo in the tests); coloured noise
/// or unmodelled modes make it too small.
///
/// Honest fallback: the fit's values are kept only if Ceres converged to a usable solution,
/// every mode stays underdamped (0 < zeta < 1), no frequency moved from the spectrum's by more
/// than `max_shift_bins` record bins (1 / (N dt)) or by more than `max_shift_sigmas` combined sigmas, and the
/// residual is not larger than the spectrum's poles give; otherwise `accepted` is false, the
/// caller keeps the spectrum's values and `message` says why.
/// Units: SI (s, Hz).
#include <string>
#include <vector>

#include "magmas/identification/spectrum.hpp"
#include "magmas/identification/vibration_record.hpp"

namespace magmas::identification {

struct DecayFitOptions {
  double max_shift_bins = 2.0;  ///< largest accepted move of a frequency from the spectrum's, record bins (> 0)
  /// Largest accepted move in combined sigmas (the start's frequency_sigma_hz and the fit's); 0: no
  /// such test (use 0 when the start's sigmas are the spectrum's local-fit ones, far too small).
  double max_shift_sigmas = 5.0;
  int max_iterations = 100;     ///< Ceres iterations per solve (>= 1)
};

/// One mode of the time-domain fit.
struct DecayFitMode {
  double frequency_hz = 0.0;         ///< natural frequency f_n, Hz
  double frequency_sigma_hz = 0.0;   ///< 1-sigma of f_n (Gauss-Newton covariance), Hz
  double damped_frequency_hz = 0.0;  ///< f_d, Hz
  double damping_ratio = 0.0;        ///< zeta
  double damping_sigma = 0.0;        ///< 1-sigma of zeta
};

struct DecayFitResult {
  bool accepted = false;            ///< the fit's values may replace the spectrum's (see the file comment)
  std::string message;              ///< Ceres' brief report and, if not accepted, why
  std::vector<DecayFitMode> modes;  ///< as many as the start peaks (empty if the first solve failed)
  double initial_rms = 0.0;  ///< residual RMS / channel RMS at the spectrum's poles (amplitudes fitted)
  double final_rms = 0.0;    ///< residual RMS / channel RMS of the fit
  int iterations = 0;               ///< Ceres iterations (both solves)
};

/// Fits the free-decay model to `record` (all channels, from its first sample) starting from
/// `start` (the spectrum's peaks of this record, its modes 1..K). Does not throw on a failed
/// fit (accepted = false, message); throws InputError for an empty start or a record with fewer
/// samples than unknowns.
DecayFitResult fit_free_decay(const VibrationRecord& record, const std::vector<ModalPeak>& start,
                              const DecayFitOptions& options = {});

}  // namespace magmas::identification
