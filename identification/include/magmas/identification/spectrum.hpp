#pragma once
/// \file spectrum.hpp
/// Modal peaks of a free-decay (hammer-tap) vibration record: the measured
/// frequencies of the paper's Sec. V ("vibration excitation and FFT analysis").
///
/// Pipeline (analyse_spectrum), per channel c of the record (N samples, step dt):
///  1. detrend: subtract the least-squares line (static offset and drift);
///  2. normalise by the channel's RMS, so channels in different units (deflection,
///     strain, acceleration) weigh alike;
///  3. exponential window w_n = exp(-n dt / tau), tau = N dt / ln(1 / window_end).
///     Why: a free decay is already a decaying signal. A Hann window is zero at t = 0,
///     exactly where a fast-decaying (high, strongly damped) mode lives, and erases it;
///     a rectangular window truncates the record and leaks (sinc sidelobes, -13 dB,
///     that look like modes). The exponential window keeps the start, forces the end
///     towards zero (less truncation leakage, less late noise), and its effect is
///     exact and removable: it multiplies every pole z = exp(s dt) by exp(-dt / tau),
///     i.e. adds 1/tau to every decay rate, which step 6 subtracts again;
///  4. zero-pad to the next power of two >= pad_factor N (interpolates the spectrum;
///     resolution stays 1/(N dt)); real FFT (FFTW, r2c, in place). A long record, whose
///     padded length would exceed max_padded_length (2^22 points: beyond ~1e6 samples), is
///     not padded: it is cropped to the largest 2-3-5-7-smooth length N' <= N (FFTW's fast
///     lengths; N' >= 0.99 N above 10^5 samples, the window is then ~0.05 there anyway) and
///     transformed at N' points. Why: a 10 min record at 10 kHz padded 4x is a 2^25-point FFT
///     whose arrays take 2 GiB; unpadded, its peaks still span several record bins (a peak's
///     half-power half width is zeta f T + ln(1/window_end)/(2 pi) bins), and the local fit
///     of step 6 is exact on any grid (with M = N' its truncation term u^N Q merges into P).
///     Only the power summed over the channels is kept for the whole band; each channel's
///     complex bins are kept only around the peaks' fit bands (a second FFT per channel);
///  5. peaks: local maxima of the channel-summed power P(f), averaged over one record
///     bin (pad_factor padded bins: this fills the nulls between a rectangular window's
///     sinc sidelobes and the wiggles of zero padding), in [min_frequency,
///     max_frequency] that are (a) above noise_floor_factor times the noise floor
///     (the median of P over the band: robust because peaks cover few bins) and
///     (b) prominent: P_peak >= prominence_factor * max(left, right valley), the valley
///     on each side being the minimum of P down to the next higher peak or the band
///     edge. (b) rejects leakage ripples and noise wiggles on a peak's flank. The
///     first `modes` accepted peaks in frequency are the modes 1..K;
///  6. sub-bin refinement by a local rational fit (frequency-domain Prony / Levy). The
///     finite DFT (N samples, u = exp(-i w dt)) of one windowed real damped sinusoid
///     plus the windowed residual line of the detrend is exactly
///        X(u) = N(u) / D(u) + L(u) / W(u),  D = 1 + a1 u + a2 u^2,  W = (1 - z_w u)^2,
///     z_w = exp(-dt/tau) known, N and L of degree 1 plus u^N times degree 1 (truncation).
///     Hence X W D = P(u) + u^N Q(u) (deg 3 each) is linear in the unknowns (a1, a2
///     shared by all channels; P, Q per channel, written in the local variable
///     v = (u - u_0)/h with complex coefficients, P one degree higher to absorb the
///     smooth tails of neighbouring modes). Least squares over the bins of the peak
///     (twice the half-power band, at least +-fit_half_width bins, within the valleys);
///     the poles z solve z^2 + a1 z + a2 = 0 and s = ln(z)/dt + 1/tau. D is solved for
///     in the form e0 + e1 w + w^2, w = (1 - u)/kappa, kappa = |1 - u_0| (the same real
///     polynomial, normalised otherwise): in powers of u, D's coefficients cancel to
///     |1 - z|^2 ~ (2 pi f dt)^2 (1e-8 for a 0.5 Hz mode at 10 kHz: 8 digits lost; a 10 min,
///     10 kHz record's mode 1 came out 0.4759 +- 0.0054 Hz, now 0.471728 +- 2e-7 Hz), in w
///     they are O(1). Exact for a
///     single mode (any damping, phase, truncation) up to noise and the other modes:
///     accurate to a small fraction of a bin. Should the fit fail (no complex pole
///     pair in the band), the peak falls back to a parabola on log power and the
///     half-power bandwidth (damping), with one padded bin as frequency uncertainty;
///  7. per peak: natural frequency f_n = |s| / (2 pi) (the undamped frequency of the
///     modal model, not the damped f_d = Im s / (2 pi)), damping ratio zeta = -Re s / |s|
///     (the window's 1/tau removed);
///  8. which peaks are modes: of the refined peaks (the first modes + kExtraPeaks
///     accepted ones, kExtraPeaks = 10), a peak is NOT a mode if
///       - it provably does not decay (a mains line, a rotating machine): even at the
///         upper 2-sigma bound of its damping, (zeta + 2 sigma_zeta) omega_n T <
///         -ln(1 - min_decay), its amplitude falls by less than min_decay over the record
///         (a weak mode whose damping is merely uncertain stays a mode);
///       - it sits at an integer multiple k of a lower peak's damped frequency within 3
///         combined sigma (a harmonic of a clipped or otherwise nonlinear sensor), k = 2..5
///         on every record and k = 2..20 when a channel is clipped (a clean cantilever's
///         f2 / f1 is 6.3 .. 15 with a tip mass: near some k > 5 within the errors of a
///         short record), unless a frequency of `predicted_modes_hz` lies there;
///     the first `modes` remaining peaks are modes 1..K;
///  9. 1-sigma uncertainties of f_n and zeta by a parametric bootstrap. Why not the
///     local fit's residual: the rational fit's unknowns multiply the noisy spectrum
///     (errors in the variables), neighbouring bins of the zero-padded, windowed
///     spectrum are correlated, and the fit sees only the bins of its band, so the
///     classical s^2 (A^T A)^{-1} is 10-35x too small. The bootstrap measures the
///     estimator itself: the record is modelled in the time domain as a line plus every
///     refined peak's damped sinusoid (poles from step 6, amplitudes and phases per
///     channel by linear least squares), the residual RMS per channel is taken as white
///     noise, and `bootstrap_replicas` records model + noise (seed `bootstrap_seed`
///     mixed with a hash of the record, see there) go through steps 1-4 and 6 with the same peak bands;
///     sigma^2 = variance of the replicas' estimates + (their mean - the estimate)^2
///     (the estimator's bias on this record). It holds for short, strongly damped or
///     multi-channel records alike, since it re-runs exactly what the record went
///     through; its own relative error is about 1 / sqrt(2 R) (13 % at R = 30).
///     bootstrap_replicas = 0 keeps the local fit's sigma (cheap, too small).
///     A long, unpadded record (step 4) is bootstrapped in its fit bands only, each
///     replica O(bins of the bands), not a full-length record: replica = the record's
///     band spectrum + noise of the record's level in the band (the fit's residual per
///     channel, divided by the share tr((I - H) Sigma) of the noise that the local model
///     does not absorb, Sigma the correlation the exponential window gives neighbouring
///     bins; the noise taken white over the band +- 256 bins) with that correlation (white
///     draws convolved with the window's DFT), through step 6 again; sigma about the
///     record's own estimate (a noise-addition bootstrap: fit(X + N) - fit(X) spreads as
///     fit(model + noise) - model to first order). Monte Carlo coverage of 2 sigma on 300 s
///     records: 0.95-0.96 (tests/identification/test_uncertainty.cpp).
///
/// Record checks (warnings in SpectrumResult::warnings; see also find_excitations):
///   - clipping: a channel with >= 4 samples at its maximum or at its minimum (within
///     1e-6 of its range) has flat tops (a saturated sensor or amplifier);
///   - a second excitation (a double hammer tap): find_excitations() on the record,
///     with the lowest peak found; if one is found, the last free decay (from just
///     after the last excitation) is analysed instead, or, if it is too short, an
///     InputError names the times.
///
/// Units: SI (s, Hz). The record is assumed to start at or after the excitation (a
/// pre-trigger segment is detected as an excitation and cut off).
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "magmas/core/error.hpp"
#include "magmas/identification/vibration_record.hpp"

namespace magmas::identification {

/// The most channels analyse_spectrum takes (more are refused, InputError, with the estimate
/// below, before any work). Its cost is linear in the channels (the local fits of step 6 and
/// the bootstrap model's Gauss-Newton eliminate the per-channel unknowns, see there), but
/// each channel costs an FFT per replica and its spectrum's memory: a record of 1000 samples
/// x 60 channels takes 0.45 s and 21 MB (it took 186 s when the fits were dense, ~C^3).
inline constexpr int kMaxSpectrumChannels = 64;

/// The estimate behind that limit: time (s, one core) and memory (bytes) of analyse_spectrum
/// on `samples` x `channels` with `bootstrap_replicas` replicas, from measurements on this
/// project's 2-core machine (2.5e-7 s and 130 bytes per sample, channel and replica /
/// sample and channel): an order of magnitude, not a promise.
struct SpectrumCost {
  double seconds = 0.0;
  double bytes = 0.0;
};
SpectrumCost spectrum_cost(int channels, int samples, int bootstrap_replicas);

struct SpectrumOptions {
  int modes = 2;                    ///< K, the number of modes to find (>= 1)
  double min_frequency = 0.0;       ///< Hz, band searched for peaks (0: from 3 bins)
  double max_frequency = 0.0;       ///< Hz (0: 0.8 x Nyquist)
  double window_end = 0.05;         ///< exponential window's value at the record's end, in (0, 1]
  int pad_factor = 4;               ///< zero-padding: FFT length >= pad_factor N (>= 1)
  /// The longest padded FFT (points): a record whose padded length (the power of 2 >=
  /// pad_factor N) exceeds it is not padded; its FFT length is the smallest 2-3-5-7-smooth
  /// number >= N (see step 4), 16 .. 2^30.
  int max_padded_length = 1 << 22;
  double noise_floor_factor = 30.0; ///< a peak must exceed this x the median power (>= 1)
  double prominence_factor = 4.0;   ///< a peak must exceed this x its higher valley (> 1)
  int fit_half_width = 4;           ///< minimum half width of the local fit, in padded bins (>= 2)
  double min_cycles = 5.0;          ///< a mode needs this many periods in the record (> 0)
  /// A peak whose amplitude falls by less than this fraction over the record even at the
  /// upper 2-sigma bound of its damping is a line, not a mode; in [0, 1) (0: no line test).
  double min_decay = 0.05;
  int bootstrap_replicas = 30;      ///< replicas of the bootstrap of step 9 (0: local-fit sigma), 0..1000
  /// Seed of the bootstrap's noise (std::mt19937_64), mixed with a hash of the record's samples:
  /// reproducible for one record, independent draws for different records.
  std::uint64_t bootstrap_seed = 1;
  bool detect_excitations = true;   ///< look for a second excitation and analyse the last free decay
  /// Frequencies (Hz) where the model predicts modes: a peak near one of them (3 sigma,
  /// or 2 record bins) is not discarded as a harmonic of a lower mode.
  std::vector<double> predicted_modes_hz;
  /// The message naming the option out of its range, its value and the range; empty when
  /// valid (analyse_spectrum throws it).
  [[nodiscard]] ValidationError validate() const;
};

/// One mode found in the record.
struct ModalPeak {
  double frequency_hz = 0.0;        ///< natural (undamped) frequency f_n, Hz
  double frequency_sigma_hz = 0.0;  ///< 1-sigma of f_n, Hz
  double damped_frequency_hz = 0.0; ///< f_d = f_n sqrt(1 - zeta^2), Hz
  double damping_ratio = 0.0;       ///< zeta (exponential window removed), -
  double damping_sigma = 0.0;       ///< 1-sigma of zeta
  double peak_frequency_hz = 0.0;   ///< the FFT bin of the maximum (before refinement), Hz
  double peak_to_floor = 0.0;       ///< peak power / noise floor, -
  double prominence = 0.0;          ///< peak power / higher valley, -
};

struct SpectrumResult {
  Eigen::VectorXd frequency_hz;     ///< padded FFT bins 0 .. M/2, Hz
  Eigen::VectorXd power;            ///< channel-summed |X|^2 of the windowed normalised signals
  double noise_floor = 0.0;         ///< median of `power` over the band
  double bin_width_hz = 0.0;        ///< 1 / (N dt): the record's resolution, Hz
  double padded_bin_hz = 0.0;       ///< 1 / (M dt), Hz
  double window_decay_rate = 0.0;   ///< 1/tau, 1/s (added to every mode's decay by the window)
  std::vector<ModalPeak> peaks;     ///< the first K modes, increasing frequency
  std::vector<double> rejected_hz;  ///< local maxima rejected as ripples/noise (for figures)
  std::vector<double> lines_hz;     ///< peaks that do not decay (not modes), Hz
  std::vector<double> harmonics_hz; ///< peaks at an integer multiple of a lower peak (not modes), Hz
  std::vector<std::string> clipped_channels;  ///< channels with flat tops
  std::vector<double> excitation_times_s;     ///< later excitations found (record time, s)
  double analysed_from_s = 0.0;     ///< record time of the first analysed sample, s
  int analysed_samples = 0;         ///< samples analysed (the whole record, or its last free decay)
  int bootstrap_replicas = 0;       ///< replicas behind the sigmas (0: local-fit sigma)
  std::vector<std::string> warnings;  ///< what the checks found, in words (empty: nothing)
};

/// A later excitation of a free-decay record (see find_excitations).
struct Excitation {
  double time_s = 0.0;        ///< estimated time of the excitation (record time), s
  double decay_from_s = 0.0;  ///< the record is a free decay again from this time, s
  int decay_from_index = 0;   ///< the sample at decay_from_s
  std::string channel;        ///< the channel (or "<name> (first difference)") whose energy jumped most
  double energy_ratio = 0.0;  ///< its window energy / the lowest earlier window energy
};

/// Excitations after the record's start. A free decay's short-time energy never
/// rises; a tap makes it jump. Per channel (mean removed) and per first difference of
/// a channel (where the higher modes, re-excited by a tap long after they decayed,
/// weigh (2 sin(pi f dt))^2 more than mode 1), the mean square over windows
/// of W = max(64 samples, 2 / lowest_frequency_hz) (two periods of the lowest mode, so
/// that a mode's own oscillation averages out) with hop W/4 is compared with the
/// lowest earlier window since the last excitation: a ratio above `jump_factor`
/// (power; 4 = twice the amplitude) is an excitation within that window's last hop.
/// Empty if the record is shorter than 4 windows. Precondition: lowest_frequency_hz > 0.
std::vector<Excitation> find_excitations(const VibrationRecord& record, double lowest_frequency_hz,
                                         double jump_factor = 4.0);

/// One free decay of a record (see free_decay_windows): samples [from_index, to_index).
struct FreeDecayWindow {
  int from_index = 0, to_index = 0;
  double from_s = 0.0, to_s = 0.0;  ///< record time of the first sample and of the end, s
  /// The excitation that starts it (record time, s); NaN for the record's start.
  double excitation_s = 0.0;
  bool used = false;                ///< a free decay to analyse
  std::string note;                 ///< why it is not used (empty when used)
};

/// The free decays of a record: find_excitations(record, lowest_frequency_hz, jump_factor)
/// gives the taps; each decay runs from just after a tap (decay_from_index) to two hops of the
/// detector (2 W/4 samples) before the end of the window that detected the next tap (its
/// energy jump begins within the last hop, a weak tap's a hop earlier), or to the record's end. The part before the first tap is a free decay
/// (the record started at or after a tap) only if there is no later tap, or if it decays:
/// its first window's mean square (W samples, mean removed) is >= twice its lowest
/// window's on some channel; otherwise it is a pre-trigger segment (not used, noted). A tap
/// inside the first detector window (find_excitations cannot see it: no earlier window) is
/// found by the short-time energy over hops of W/4 in the first 2 W samples: if the first
/// hops have less than 1/jump_factor of the largest hop energy, the first window starts at
/// the first hop that has more (its excitation_s). A
/// window shorter than `min_duration_s` or 16 samples is not used (noted). Returns the
/// windows in time order (at least one; possibly none used).
std::vector<FreeDecayWindow> free_decay_windows(const VibrationRecord& record, double lowest_frequency_hz,
                                                double min_duration_s, double jump_factor = 4.0);

/// The samples [from, to) of a record as a record (same source, channels and step).
VibrationRecord record_slice(const VibrationRecord& record, int from, int to);

/// Fewer modes than asked were found (analyse_spectrum): the InputError carries what
/// was found, so that a caller can tell why (aliasing, a band too narrow).
class FewerModesError : public InputError {
 public:
  FewerModesError(const std::string& message, std::vector<double> found, double band_max, double nyquist)
      : InputError(message), found_hz(std::move(found)), band_max_hz(band_max), nyquist_hz(nyquist) {}
  std::vector<double> found_hz;  ///< the modes found, Hz (increasing)
  double band_max_hz = 0.0;      ///< top of the band searched, Hz
  double nyquist_hz = 0.0;       ///< fs / 2, Hz
};

/// The large buffers of analyse_spectrum (FFTW plan and in-place buffer, the detection
/// work arrays, the bootstrap's model and replica: about 10 MB for a 60 s record at 1 kHz
/// with two channels), kept between calls (an unpadded long record's detection scratch is
/// released as soon as used: there memory, not speed, binds). Why: allocating and first touching that much memory
/// costs several times the FFTs themselves (page faults); a caller analysing many
/// records (a sweep, a monitor, the benchmark) passes one workspace, resized when the
/// record length changes. Not thread-safe: one workspace per thread.
class SpectrumWorkspace {
 public:
  SpectrumWorkspace();
  ~SpectrumWorkspace();
  SpectrumWorkspace(SpectrumWorkspace&&) noexcept;
  SpectrumWorkspace& operator=(SpectrumWorkspace&&) noexcept;
  SpectrumWorkspace(const SpectrumWorkspace&) = delete;
  SpectrumWorkspace& operator=(const SpectrumWorkspace&) = delete;
  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
  friend void analyse_spectrum(const VibrationRecord&, const SpectrumOptions&, SpectrumWorkspace&, SpectrumResult&);
};

/// Finds the first `options.modes` modes of a free-decay record (all channels used).
/// Throws InputError naming record.source for: invalid options, a record too short to
/// resolve the modes (fewer than min_cycles periods, or a peak within 3 bins of DC), no
/// peak above the noise floor, fewer modes than asked (FewerModesError, listing those
/// found and the lines and harmonics discarded), a second excitation leaving too short a
/// free decay (naming the times).
SpectrumResult analyse_spectrum(const VibrationRecord& record, const SpectrumOptions& options);

/// The same into `result` (its vectors' storage reused), with `workspace`'s buffers.
void analyse_spectrum(const VibrationRecord& record, const SpectrumOptions& options, SpectrumWorkspace& workspace,
                      SpectrumResult& result);

}  // namespace magmas::identification
