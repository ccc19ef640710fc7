#include "magmas/identification/spectrum.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <exception>
#include <limits>
#include <memory>
#include <mutex>
#include <numbers>
#include <random>
#include <sstream>

#include <Eigen/QR>

#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/identification/large_buffer.hpp"

namespace magmas::identification {
namespace {


using cd = std::complex<double>;
/// The samples analysed (n x C): the record's, or their first rows (a long record cropped
/// to a 2-3-5-7-smooth length, see start_analysis), without a copy.
using Signals = Eigen::Ref<const Eigen::MatrixXd>;
constexpr double kPi = std::numbers::pi;

/// RAII owner of an FFTW r2c plan and its aligned buffer, transformed in place (one
/// buffer of n/2 + 1 complex numbers: the input's n reals, then the output; half the
/// memory of separate arrays). FFTW's planner is not thread-safe (its execution is):
/// plan creation is serialised by a mutex.
class RealFft {
 public:
  explicit RealFft(int n) : n_(n) {
    out_ = fftw_alloc_complex(static_cast<std::size_t>(n / 2 + 1));
    in_ = reinterpret_cast<double*>(out_);
    if (out_ == nullptr) throw NumericalError("FFTW: cannot allocate " + std::to_string(n) + " points");
    advise_huge_pages(out_, static_cast<std::size_t>(n / 2 + 1) * sizeof(fftw_complex));
    static std::mutex planner_mutex;
    std::lock_guard<std::mutex> lock(planner_mutex);
    plan_ = fftw_plan_dft_r2c_1d(n, in_, out_, FFTW_ESTIMATE);
    if (plan_ == nullptr) throw NumericalError("FFTW: cannot plan a real FFT of " + std::to_string(n) + " points");
  }
  ~RealFft() {
    if (plan_ != nullptr) fftw_destroy_plan(plan_);
    fftw_free(out_);
  }
  RealFft(const RealFft&) = delete;
  RealFft& operator=(const RealFft&) = delete;
  int size() const { return n_; }
  double* input() { return in_; }  // n reals, overwritten by execute(): refill before each call
  void execute() { fftw_execute(plan_); }
  cd output(int k) const { return {out_[k][0], out_[k][1]}; }

 private:
  int n_;
  double* in_ = nullptr;
  fftw_complex* out_ = nullptr;
  fftw_plan plan_ = nullptr;
};

/// RAII owner of an FFTW c2r plan (the inverse of RealFft, unnormalised: x_j =
/// sum_k X_k e^{+2 pi i j k / n} over the full Hermitian spectrum), in place like RealFft.
class InverseRealFft {
 public:
  explicit InverseRealFft(int n) : n_(n) {
    in_ = fftw_alloc_complex(static_cast<std::size_t>(n / 2 + 1));
    out_ = reinterpret_cast<double*>(in_);
    if (in_ == nullptr) throw NumericalError("FFTW: cannot allocate " + std::to_string(n) + " points");
    advise_huge_pages(in_, static_cast<std::size_t>(n / 2 + 1) * sizeof(fftw_complex));
    static std::mutex planner_mutex;
    std::lock_guard<std::mutex> lock(planner_mutex);
    plan_ = fftw_plan_dft_c2r_1d(n, in_, out_, FFTW_ESTIMATE);
    if (plan_ == nullptr) throw NumericalError("FFTW: cannot plan an inverse real FFT of " + std::to_string(n) + " points");
  }
  ~InverseRealFft() {
    if (plan_ != nullptr) fftw_destroy_plan(plan_);
    fftw_free(in_);
  }
  InverseRealFft(const InverseRealFft&) = delete;
  InverseRealFft& operator=(const InverseRealFft&) = delete;
  int size() const { return n_; }
  void set(int k, cd value) {
    in_[k][0] = value.real();
    in_[k][1] = value.imag();
  }
  void execute() { fftw_execute(plan_); }  // c2r overwrites its input: set every bin before each call
  double output(int j) const { return out_[j]; }

 private:
  int n_;
  fftw_complex* in_ = nullptr;
  double* out_ = nullptr;
  fftw_plan plan_ = nullptr;
};

/// Natural frequency (rad/s) and damping ratio of a pole pair, with the window's decay
/// rate removed, and the Jacobian d(omega_n, zeta)/d(the denominator's two coefficients).
struct PoleMap {
  bool ok = false;
  double omega_n = 0.0, zeta = 0.0, omega_d = 0.0;
  Eigen::Matrix2d jacobian = Eigen::Matrix2d::Zero();
};

/// The pole map of the mode's denominator written in w = (1 - u) / kappa (the fit's, see
/// rational_fit): D ~ e0 + e1 w + w^2, whose complex root w_r gives the pole z = 1 / (1 -
/// kappa w_r), computed without cancellation (|z| and arg z from kappa w_r directly). The
/// Jacobian d(omega_n, zeta)/d(e0, e1) by central differences.
PoleMap pole_map_delta(double e0, double e1, double kappa, double dt, double window_rate) {
  auto map = [&](double f0, double f1, PoleMap& m) {
    const double disc = 4.0 * f0 - f1 * f1;
    if (!(disc > 0.0) || !(kappa > 0.0)) return false;
    const double wr = -0.5 * f1 * kappa, wi = 0.5 * std::sqrt(disc) * kappa;  // kappa w_r, Im > 0
    // u_r = 1 - kappa w_r; z = 1 / u_r: ln|z| = -ln|u_r|, arg z = -arg u_r.
    const double re = -0.5 * std::log1p(-2.0 * wr + wr * wr + wi * wi) / dt + window_rate;
    const double im = std::atan2(wi, 1.0 - wr) / dt;
    const double wn = std::hypot(re, im);
    if (!(wn > 0.0) || !(im > 0.0) || !std::isfinite(wn)) return false;
    m.omega_n = wn;
    m.omega_d = im;
    m.zeta = -re / wn;
    return true;
  };
  PoleMap m;
  if (!map(e0, e1, m)) return m;
  const double h0 = 1e-6 * std::max(std::abs(e0), 1e-12), h1 = 1e-6 * std::max(std::abs(e1), 1e-6 * std::sqrt(std::abs(e0)));
  PoleMap p0, m0, p1, m1;
  if (!map(e0 + h0, e1, p0) || !map(e0 - h0, e1, m0) || !map(e0, e1 + h1, p1) || !map(e0, e1 - h1, m1)) return m;
  m.jacobian << (p0.omega_n - m0.omega_n) / (2 * h0), (p1.omega_n - m1.omega_n) / (2 * h1), (p0.zeta - m0.zeta) / (2 * h0),
      (p1.zeta - m1.zeta) / (2 * h1);
  m.ok = true;
  return m;
}

struct ValleyEntry {
  int idx, seg_arg;  // seg_arg: arg-min of P over (previous entry, idx]
};

/// Steps 1-4 for every channel of `signals` (n x C): detrend, normalise by the RMS,
/// window exp(-window_rate k dt) (computed on the fly, never stored), zero-pad to
/// fft.size(), r2c FFT; then sink(c, fft) reads the channel's bins (fft.output(k)). A
/// channel that is constant after detrending carries no vibration: its spectrum is zero
/// and the sink is not called. Returns the number of channels that are not constant.
template <class Sink>
int channel_spectra(const Signals& signals, double window_rate, double dt, RealFft& fft, Sink&& sink) {
  const int n = static_cast<int>(signals.rows()), channels = static_cast<int>(signals.cols());
  const int m = fft.size();
  const double nbar = 0.5 * (n - 1), snn = static_cast<double>(n) * (static_cast<double>(n) * n - 1.0) / 12.0;
  int live_channels = 0;
  for (int c = 0; c < channels; ++c) {
    const auto x = signals.col(c);
    const double mean = x.mean();
    double sxn = 0.0;
    for (int i = 0; i < n; ++i) sxn += (i - nbar) * (x[i] - mean);
    const double slope = sxn / snn;
    double* in = fft.input();
    double ss = 0.0;
    for (int i = 0; i < n; ++i) {
      in[i] = x[i] - mean - slope * (i - nbar);
      ss += in[i] * in[i];
    }
    const double rms = std::sqrt(ss / n);
    if (!(rms > 0.0)) continue;  // a constant channel carries no vibration
    ++live_channels;
    for (int i = 0; i < n; ++i) in[i] *= std::exp(-window_rate * i * dt) / rms;
    std::fill(in + n, in + m, 0.0);
    fft.execute();
    sink(c, fft);
  }
  return live_channels;
}

/// The channels' complex spectra on the padded bins [first, first + bins.rows()) around
/// one peak's fit band (what steps 6-7 read): the whole spectrum is never stored.
struct BandSpectrum {
  int first = 0;
  Eigen::MatrixXcd bins;  // rows: bins first.., columns: channels
  cd at(int k, int c) const { return bins(k - first, c); }
};

/// The padded bins of one peak's local fit (step 6), chosen on the record's spectrum
/// and reused unchanged for the bootstrap replicas.
struct PeakBand {
  int k0 = 0;      // the raw power maximum
  int lo = 0, hi = 0;  // fit band, padded bins
  int hl = 0, hr = 0;  // half-power half widths, padded bins
};

// The local rational model of step 6. With W(u) = (1 - z_w u)^2 the windowed residual
// line of the detrend (a double pole at z_w = exp(-dt/tau), known) and
// D(u) = 1 + a1 u + a2 u^2 the mode, X = N/D + L/W, hence X W D = P(v) + u^N Q(v),
// deg P = deg Q = 3 (+ kExtraDegree in P), linear in (a1, a2) and the polynomial
// coefficients. P and Q are written in the well-conditioned local variable
// v = (u - u_0)/h over the fit band with complex coefficients (a superset of the exact
// real-coefficient model); the extra degree absorbs the slowly varying tails of the
// neighbouring modes.
constexpr int kExtraDegree = 1;
constexpr int kDegP = 3 + kExtraDegree, kDegQ = 3;
constexpr int kPerChannel = 2 * (kDegP + 1) + 2 * (kDegQ + 1);  // real unknowns of P and Q per channel

/// Step 6: the least squares of X W D - P(v) - u^N Q(v) = 0 (real and imaginary parts)
/// on the padded bins lo .. hi of every channel of `spectra` (FFT length m of an n-sample
/// record; `zw` the window's pole), unknowns theta = [a1, a2, then per channel the real and
/// imaginary parts of P's and Q's coefficients], solved by eliminating the per-channel
/// unknowns (variable projection, exact): the columns of P and Q, L (2 nb x kPerChannel),
/// are the same for every channel, so with the projector Pi = I - L L^+ onto their
/// complement, (a1, a2) minimise sum_c |Pi (S_c a - y_c)|^2 (S_c the two columns of a1, a2,
/// y_c = -X W), a 2 x 2 system M a = b: cost linear in the channels (a dense solve of all
/// unknowns at once costs C^3). If L and M have full rank: the pole map of (a1, a2) into
/// `pm` and their covariance, s^2 x pad x M^-1 (the (a1, a2) block of s^2 pad (A^T A)^-1),
/// s^2 the residual variance over (equations - unknowns) and `pad` the oversampling of the
/// padded bins, into `cov`; else both are left unchanged.
void rational_fit(const BandSpectrum& spectra, int lo, int hi, int n, int m, cd zw, double pad, double dt,
                  double window_rate, PoleMap& pm, Eigen::Matrix2d& cov, Eigen::VectorXd* bin_variance = nullptr) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  const int channels = static_cast<int>(spectra.bins.cols());
  const int nb = hi - lo + 1;
  const cd u_lo = std::polar(1.0, -kTwoPi * lo / m), u_hi = std::polar(1.0, -kTwoPi * hi / m);
  const cd u0 = std::polar(1.0, -kTwoPi * 0.5 * (lo + hi) / m);
  const double hv = std::max(0.5 * std::abs(u_hi - u_lo), 1e-300);
  const double kappa = std::max(std::abs(1.0 - u0), 1e-300);
  // m == n (an unpadded record): u^N = 1 on the bins, so u^N Q merges into P.
  const int per_channel = m == n ? 2 * (kDegP + 1) : kPerChannel;
  Eigen::MatrixXd l(2 * nb, per_channel);
  std::vector<cd> us(static_cast<std::size_t>(nb)), ws(static_cast<std::size_t>(nb));  // w = (1 - u) / kappa, X's factor W
  for (int k = lo, row = 0; k <= hi; ++k, row += 2) {
    const cd u = std::polar(1.0, -kTwoPi * k / m);
    const cd un = std::polar(1.0, -kTwoPi * static_cast<double>((static_cast<long long>(k) * n) % m) / m);  // u^N, exact phase
    const cd v = (u - u0) / hv;
    us[static_cast<std::size_t>(k - lo)] = (1.0 - u) / kappa;
    ws[static_cast<std::size_t>(k - lo)] = (1.0 - zw * u) * (1.0 - zw * u);
    int col = 0;
    auto put = [&](cd value) {
      l(row, col) = value.real();
      l(row + 1, col) = value.imag();
      ++col;
    };
    cd vj = 1.0;
    for (int j = 0; j <= kDegP; ++j, vj *= v) {
      put(-vj);
      put(-cd(0.0, 1.0) * vj);
    }
    vj = un;
    for (int j = 0; j <= kDegQ && m != n; ++j, vj *= v) {
      put(-vj);
      put(-cd(0.0, 1.0) * vj);
    }
  }
  const Eigen::VectorXd lscale = l.colwise().norm().transpose().cwiseMax(1e-300);
  const Eigen::MatrixXd ls = l * lscale.cwiseInverse().asDiagonal();
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(ls);
  if (qr.rank() < per_channel) return;
  Eigen::Matrix2d mm = Eigen::Matrix2d::Zero();
  Eigen::Vector2d bb = Eigen::Vector2d::Zero();
  double yy = 0.0;
  Eigen::MatrixXd block(2 * nb, 3);  // [S_c, y_c]
  auto projected = [&](int c) {  // Pi [S_c, y_c]
    for (int k = lo, row = 0; k <= hi; ++k, row += 2) {
      const std::size_t i = static_cast<std::size_t>(k - lo);
      const cd xw = spectra.at(k, c) * ws[i];
      const cd s2 = xw * us[i], y = -s2 * us[i];
      block(row, 0) = xw.real();
      block(row + 1, 0) = xw.imag();
      block(row, 1) = s2.real();
      block(row + 1, 1) = s2.imag();
      block(row, 2) = y.real();
      block(row + 1, 2) = y.imag();
    }
    return Eigen::MatrixXd(block - ls * qr.solve(block));
  };
  for (int c = 0; c < channels; ++c) {
    const Eigen::MatrixXd r = projected(c);
    mm.noalias() += r.leftCols(2).transpose() * r.leftCols(2);
    bb.noalias() += r.leftCols(2).transpose() * r.col(2);
    yy += r.col(2).squaredNorm();
  }
  const double det = mm(0, 0) * mm(1, 1) - mm(0, 1) * mm(1, 0);
  if (!(mm(0, 0) > 0.0 && mm(1, 1) > 0.0 && det > 1e-13 * mm(0, 0) * mm(1, 1))) return;
  Eigen::Matrix2d minv;
  minv << mm(1, 1) / det, -mm(0, 1) / det, -mm(1, 0) / det, mm(0, 0) / det;
  const Eigen::Vector2d theta = minv * bb;
  const int equations = 2 * nb * channels, unknowns = 2 + per_channel * channels;
  const double dof = std::max(1, equations - unknowns);
  const double s2 = std::max(0.0, yy - theta.dot(bb)) / dof;
  cov = s2 * pad * minv;
  pm = pole_map_delta(theta[0], theta[1], kappa, dt, window_rate);
  if (bin_variance == nullptr) return;
  // Per channel, the noise variance of one bin of X: the equations' residual e = (X -
  // model) W D (D = a1 + a2 w + w^2) has E|e|^2 = sigma^2 tr((I - H) Sigma), H the projector
  // onto P's columns and Sigma the covariance of unit-variance bin noise times W D, whose
  // bins the exponential window correlates: E[n_k n_l^*] = rho(k - l) = (1 - q) / (1 - q
  // e^{-2 pi i (k - l) / n}), q = exp(-2 window_rate dt) (circular complex noise: 2 x 2 real
  // blocks [[Re, -Im], [Im, Re]] / 2). Without the correlation this is the usual
  // equations - unknowns; with it the polynomials absorb more of the (smooth) noise.
  std::vector<cd> wd(static_cast<std::size_t>(nb));
  for (int i = 0; i < nb; ++i) {
    const cd w = us[static_cast<std::size_t>(i)];
    wd[static_cast<std::size_t>(i)] = ws[static_cast<std::size_t>(i)] * (theta[0] + theta[1] * w + w * w);
  }
  // Sigma is not formed (2 nb x 2 nb): tr Sigma = sum |WD|^2 and, z_j the j-th column of
  // H's orthonormal basis as a complex vector, b_j^T Sigma b_j = Re(z_j^H C z_j) / 2 with
  // C_ab = WD_a conj(WD_b) rho(a - b), i.e. y^H Rho y / 2 for y = conj(WD) z.
  const double q = std::exp(-2.0 * window_rate * dt);
  std::vector<cd> rho(static_cast<std::size_t>(2 * nb - 1));
  for (int d = -(nb - 1); d <= nb - 1; ++d)
    rho[static_cast<std::size_t>(d + nb - 1)] = q < 1.0 ? (1.0 - q) / (1.0 - q * std::polar(1.0, -kTwoPi * d / n)) : cd(d == 0 ? 1.0 : 0.0, 0.0);
  double total = 0.0;
  for (const cd& x : wd) total += std::norm(x);
  const Eigen::MatrixXd basis = qr.householderQ() * Eigen::MatrixXd::Identity(2 * nb, per_channel);
  double absorbed = 0.0;
  std::vector<cd> y(static_cast<std::size_t>(nb));
  for (int j = 0; j < per_channel; ++j) {
    for (int i = 0; i < nb; ++i)
      y[static_cast<std::size_t>(i)] = cd(basis(2 * i, j), basis(2 * i + 1, j)) * std::conj(wd[static_cast<std::size_t>(i)]);
    cd form = 0.0;
    for (int i = 0; i < nb; ++i) {
      cd row = 0.0;
      for (int k = 0; k < nb; ++k) row += rho[static_cast<std::size_t>(i - k + nb - 1)] * y[static_cast<std::size_t>(k)];
      form += std::conj(y[static_cast<std::size_t>(i)]) * row;
    }
    absorbed += 0.5 * form.real();
  }
  const double kept = std::max(total - absorbed, 1e-300 * total);
  bin_variance->setZero(channels);
  for (int c = 0; c < channels; ++c) {
    const Eigen::MatrixXd r = projected(c);
    (*bin_variance)[c] = (r.leftCols(2) * theta - r.col(2)).squaredNorm() / kept;
  }
}

/// Step 7, fallback (the local model does not hold, e.g. two modes within the band):
/// parabola on log power around b.k0 for the frequency, half-power bandwidth for the
/// damping, uncertainties of one padded bin and of the bandwidth's resolution. Sets
/// every frequency, damping and sigma field of `peak`.
void fallback_peak(const BandSpectrum& spectra, const PeakBand& b, int bins, double padded_bin_hz, double window_rate,
                   ModalPeak& peak) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  const int k0 = std::clamp(b.k0, 1, bins - 2);
  auto power = [&](int k) { return std::max(spectra.bins.row(k - spectra.first).cwiseAbs2().sum(), 1e-300); };
  const double l0 = std::log(power(k0 - 1)), l1 = std::log(power(k0)), l2 = std::log(power(k0 + 1));
  const double denom = l0 - 2 * l1 + l2;
  const double shift = denom < 0.0 ? std::clamp(0.5 * (l0 - l2) / denom, -0.5, 0.5) : 0.0;
  const double fd = (k0 + shift) * padded_bin_hz;
  const double bandwidth_hz = (b.hl + b.hr + 1) * padded_bin_hz;  // -3 dB width of the Lorentzian
  const double sigma_total = kPi * bandwidth_hz;                   // decay rate, 1/s
  const double decay = std::max(0.0, sigma_total - window_rate);
  const double wn = std::hypot(kTwoPi * fd, decay);
  peak.frequency_hz = wn / kTwoPi;
  peak.damped_frequency_hz = fd;
  peak.damping_ratio = decay / wn;
  peak.frequency_sigma_hz = padded_bin_hz;
  peak.damping_sigma = kPi * padded_bin_hz / wn + peak.damping_ratio * 0.5;
}

/// Steps 6-7 on one band of `spectra` (bins x C of an n-sample record, FFT length m):
/// frequency, damping and the local-fit sigmas (see the header), or the fallback when
/// the fit is rank deficient or its pole lies outside the band or has a damping ratio
/// outside (-0.05, 1).
ModalPeak fit_peak(const BandSpectrum& spectra, const PeakBand& b, int n, int m, double dt, double window_rate,
                   Eigen::VectorXd* bin_variance = nullptr) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  const int channels = static_cast<int>(spectra.bins.cols());
  const double padded_bin_hz = 1.0 / (m * dt);
  const double pad = static_cast<double>(m) / n;
  const int unknowns = 2 + kPerChannel * channels;
  const cd zw = std::exp(-window_rate * dt);
  const int lo = b.lo, hi = b.hi, nb = hi - lo + 1;
  ModalPeak peak;
  peak.peak_frequency_hz = b.k0 * padded_bin_hz;
  PoleMap pm;
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  if (bin_variance != nullptr) bin_variance->resize(0);
  if (2 * nb * channels > unknowns && 2 * nb > kPerChannel) rational_fit(spectra, lo, hi, n, m, zw, pad, dt, window_rate, pm, cov, bin_variance);
  const double f_lo = lo * padded_bin_hz, f_hi = hi * padded_bin_hz;
  if (pm.ok && pm.omega_d / kTwoPi >= f_lo && pm.omega_d / kTwoPi <= f_hi && pm.zeta > -0.05 && pm.zeta < 1.0) {
    const Eigen::Matrix2d c2 = pm.jacobian * cov * pm.jacobian.transpose();
    peak.frequency_hz = pm.omega_n / kTwoPi;
    peak.damped_frequency_hz = pm.omega_d / kTwoPi;
    peak.damping_ratio = pm.zeta;
    peak.frequency_sigma_hz = std::sqrt(std::max(0.0, c2(0, 0))) / kTwoPi;
    peak.damping_sigma = std::sqrt(std::max(0.0, c2(1, 1)));
  } else {
    fallback_peak(spectra, b, m / 2 + 1, padded_bin_hz, window_rate, peak);
    if (bin_variance != nullptr) bin_variance->resize(0);
  }
  return peak;
}

// The time-domain model of a record for the bootstrap (step 9): per channel, a line
// plus one damped sinusoid exp(s_i t) (C cos + S sin) per peak, s_i = -a_i + i w_i
// shared by the channels; decay[i] = a_i (1/s), omega[i] = w_i (rad/s).

/// Visits visit(k, row) for every sample k of an n-sample record, `row` the model's
/// basis at t_k = k dt: [1, the time scaled to [-1, 1], then Re z_i, Im z_i per peak],
/// z_i = exp(s_i t_k), generated by a complex recursion (one multiplication per sample
/// and peak).
template <class Visit>
void visit_basis(int n, double dt, const std::vector<double>& decay, const std::vector<double>& omega, Visit&& visit) {
  const int p = static_cast<int>(decay.size()), cols = 2 + 2 * p;
  Eigen::VectorXd row(cols);
  std::vector<cd> z(static_cast<std::size_t>(p), cd(1.0, 0.0)), step(static_cast<std::size_t>(p));
  for (int i = 0; i < p; ++i)
    step[static_cast<std::size_t>(i)] = std::exp(cd(-decay[static_cast<std::size_t>(i)] * dt, omega[static_cast<std::size_t>(i)] * dt));
  for (int k = 0; k < n; ++k) {
    row[0] = 1.0;
    row[1] = 2.0 * k / std::max(1, n - 1) - 1.0;
    for (int i = 0; i < p; ++i) {
      const cd zi = z[static_cast<std::size_t>(i)];
      row[2 + 2 * i] = zi.real();
      row[3 + 2 * i] = zi.imag();
    }
    visit(k, row);
    for (int i = 0; i < p; ++i) z[static_cast<std::size_t>(i)] *= step[static_cast<std::size_t>(i)];
  }
}

/// The solution of the normal equations ata x = atb, solved on scaled columns (unit
/// diagonal of ata: the basis is nearly orthogonal) by column-pivoted QR.
Eigen::MatrixXd solve_scaled(const Eigen::MatrixXd& ata, const Eigen::MatrixXd& atb) {
  const Eigen::VectorXd d = ata.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  return Eigen::MatrixXd(d.asDiagonal() *
                         Eigen::ColPivHouseholderQR<Eigen::MatrixXd>(d.asDiagonal() * ata * d.asDiagonal())
                             .solve(d.asDiagonal() * atb));
}

/// The model's coefficients (2 + 2 peaks x C) for fixed poles: linear least squares
/// on `signals` (n x C).
Eigen::MatrixXd linear_coefficients(const Signals& signals, double dt, const std::vector<double>& decay,
                                    const std::vector<double>& omega) {
  const int n = static_cast<int>(signals.rows()), channels = static_cast<int>(signals.cols());
  const int cols = 2 + 2 * static_cast<int>(decay.size());
  Eigen::MatrixXd ata = Eigen::MatrixXd::Zero(cols, cols), atx = Eigen::MatrixXd::Zero(cols, channels);
  visit_basis(n, dt, decay, omega, [&](int k, const Eigen::VectorXd& row) {
    ata.selfadjointView<Eigen::Lower>().rankUpdate(row);
    atx.noalias() += row * signals.row(k);
  });
  ata = ata.selfadjointView<Eigen::Lower>();
  return solve_scaled(ata, atx);
}

/// Sum over samples and channels of the squared residual of `signals` against the model.
double residual_ss(const Signals& signals, double dt, const std::vector<double>& decay,
                   const std::vector<double>& omega, const Eigen::MatrixXd& coef) {
  double ss = 0.0;
  visit_basis(static_cast<int>(signals.rows()), dt, decay, omega,
              [&](int k, const Eigen::VectorXd& row) { ss += (signals.row(k) - row.transpose() * coef).squaredNorm(); });
  return ss;
}

/// One Gauss-Newton step on the unknowns [coef(:, 0); ...; coef(:, C-1); a_1, w_1, ...],
/// from the derivatives d/da_i = -t (C Re z + S Im z), d/dw_i = t (S Re z - C Im z).
/// The normal matrix is an arrow: the coefficients' block B = sum_k row_k row_k^T is the
/// same for every channel, E_c couples channel c's coefficients with the poles, D the
/// poles among themselves; the step is solved by the Schur complement
/// (D - sum_c E_c^T B^-1 E_c) dp = r_p - sum_c E_c^T B^-1 r_c, dcoef_c = B^-1 (r_c - E_c dp):
/// cost linear in the channels (the dense normal matrix costs C^3).
/// Returns the step (not necessarily finite).
Eigen::VectorXd gauss_newton_step(const Signals& signals, double dt, const std::vector<double>& decay,
                                  const std::vector<double>& omega, const Eigen::MatrixXd& coef) {
  const int n = static_cast<int>(signals.rows()), channels = static_cast<int>(signals.cols());
  const int p = static_cast<int>(decay.size()), cols = 2 + 2 * p;
  const int q = cols * channels + 2 * p;
  Eigen::MatrixXd bmat = Eigen::MatrixXd::Zero(cols, cols), dmat = Eigen::MatrixXd::Zero(2 * p, 2 * p);
  Eigen::MatrixXd e = Eigen::MatrixXd::Zero(cols, 2 * p * channels);  // [E_0, E_1, ...]
  Eigen::MatrixXd rc = Eigen::MatrixXd::Zero(cols, channels);
  Eigen::VectorXd rp = Eigen::VectorXd::Zero(2 * p), g(2 * p);
  visit_basis(n, dt, decay, omega, [&](int k, const Eigen::VectorXd& row) {
    const double t = k * dt;
    bmat.selfadjointView<Eigen::Lower>().rankUpdate(row);
    for (int c = 0; c < channels; ++c) {
      for (int i = 0; i < p; ++i) {
        const double cc = coef(2 + 2 * i, c), sc = coef(3 + 2 * i, c);
        const double re = row[2 + 2 * i], im = row[3 + 2 * i];
        g[2 * i] = -t * (cc * re + sc * im);
        g[2 * i + 1] = t * (sc * re - cc * im);
      }
      const double r = signals(k, c) - row.dot(coef.col(c));
      e.middleCols(2 * p * c, 2 * p).noalias() += row * g.transpose();
      dmat.selfadjointView<Eigen::Lower>().rankUpdate(g);
      rc.col(c) += r * row;
      rp += r * g;
    }
  });
  bmat = bmat.selfadjointView<Eigen::Lower>();
  dmat = dmat.selfadjointView<Eigen::Lower>();
  // B^-1 applied to [E_0 .. E_C-1, r_0 .. r_C-1] at once (scaled, pivoted QR).
  Eigen::MatrixXd rhs(cols, 2 * p * channels + channels);
  rhs << e, rc;
  const Eigen::MatrixXd binv_rhs = solve_scaled(bmat, rhs);
  Eigen::MatrixXd schur = dmat;
  Eigen::VectorXd srhs = rp;
  for (int c = 0; c < channels; ++c) {
    const auto ec = e.middleCols(2 * p * c, 2 * p);
    schur.noalias() -= ec.transpose() * binv_rhs.middleCols(2 * p * c, 2 * p);
    srhs.noalias() -= ec.transpose() * binv_rhs.col(2 * p * channels + c);
  }
  Eigen::VectorXd delta(q);
  const Eigen::VectorXd dp = p > 0 ? Eigen::VectorXd(solve_scaled(schur, srhs)) : Eigen::VectorXd();
  for (int c = 0; c < channels; ++c)
    delta.segment(c * cols, cols) = binv_rhs.col(2 * p * channels + c) - binv_rhs.middleCols(2 * p * c, 2 * p) * dp;
  delta.tail(2 * p) = dp;
  return delta;
}

/// Gauss-Newton on coef, decay and omega jointly (variable-projection quality: the poles
/// at the time-domain least-squares optimum), at most kGaussNewtonIterations steps; a
/// step that is not finite or does not lower the residual is not taken and ends the
/// iteration, as does a relative gain below 1e-10.
void refine_poles(const Signals& signals, double dt, Eigen::MatrixXd& coef, std::vector<double>& decay,
                  std::vector<double>& omega) {
  const int channels = static_cast<int>(signals.cols());
  const int p = static_cast<int>(decay.size()), cols = 2 + 2 * p;
  constexpr int kGaussNewtonIterations = 2;
  double ss = residual_ss(signals, dt, decay, omega, coef);
  for (int iter = 0; iter < kGaussNewtonIterations && p > 0; ++iter) {
    const Eigen::VectorXd delta = gauss_newton_step(signals, dt, decay, omega, coef);
    if (!delta.allFinite()) break;
    const Eigen::MatrixXd coef_old = coef;
    const std::vector<double> decay_old = decay, omega_old = omega;
    for (int c = 0; c < channels; ++c) coef.col(c) += delta.segment(c * cols, cols);
    for (int i = 0; i < p; ++i) {
      decay[static_cast<std::size_t>(i)] += delta[cols * channels + 2 * i];
      omega[static_cast<std::size_t>(i)] += delta[cols * channels + 2 * i + 1];
    }
    const double ss_new = residual_ss(signals, dt, decay, omega, coef);
    if (!(ss_new < ss)) {  // no progress: keep the previous model
      coef = coef_old;
      decay = decay_old;
      omega = omega_old;
      break;
    }
    const bool converged = ss - ss_new < 1e-10 * ss;
    ss = ss_new;
    if (converged) break;
  }
}

/// The time-domain model of `signals` (n x C, step dt) with one damped sinusoid per peak
/// of `peaks`. Start: the peaks' poles, linear least squares for the coefficients; then
/// refine_poles. Why: with the poles of step 6, off by their own error, a strong mode
/// leaves a residual of Lorentzian tails well above the noise around it, which the
/// bootstrap would count as noise. Returns the fitted signals (n x C) in `model` and the
/// model's natural frequency (Hz) and damping ratio per peak in `truth` (the bootstrap's
/// truth).
void time_domain_model(const Signals& signals, double dt, const std::vector<ModalPeak>& peaks,
                       Eigen::MatrixXd& model, std::vector<std::pair<double, double>>& truth) {
  const int n = static_cast<int>(signals.rows()), channels = static_cast<int>(signals.cols());
  const int p = static_cast<int>(peaks.size());
  std::vector<double> decay(static_cast<std::size_t>(p)), omega(static_cast<std::size_t>(p));
  for (int i = 0; i < p; ++i) {
    const auto& pk = peaks[static_cast<std::size_t>(i)];
    decay[static_cast<std::size_t>(i)] = std::max(0.0, pk.damping_ratio) * 2.0 * kPi * pk.frequency_hz;
    omega[static_cast<std::size_t>(i)] = 2.0 * kPi * pk.damped_frequency_hz;
  }
  Eigen::MatrixXd coef = linear_coefficients(signals, dt, decay, omega);  // cols x channels
  refine_poles(signals, dt, coef, decay, omega);
  model.resize(n, channels);
  visit_basis(n, dt, decay, omega,
              [&](int k, const Eigen::VectorXd& row) { model.row(k).noalias() = row.transpose() * coef; });
  truth.clear();
  for (int i = 0; i < p; ++i) {
    const double wn = std::hypot(decay[static_cast<std::size_t>(i)], omega[static_cast<std::size_t>(i)]);
    truth.emplace_back(wn / (2.0 * kPi), decay[static_cast<std::size_t>(i)] / wn);
  }
}

/// The bootstrap's seed for one record: `seed` mixed with a hash (FNV-1a) of the samples'
/// bits. Why: with one fixed seed every record would get the same noise draws, so the
/// replicas' own sampling error of sigma (~1 / sqrt(2 R)) would be common to all records
/// instead of averaging out over them (measured: a Monte Carlo over 60 records then covered
/// 0.82 instead of 0.93); the same record with the same seed still gives the same result.
std::uint64_t record_seed(const Signals& signals, std::uint64_t seed) {
  std::uint64_t h = 1469598103934665603ull ^ seed;
  for (Eigen::Index c = 0; c < signals.cols(); ++c) {  // column by column: a cropped record's are apart
    const auto* bytes = reinterpret_cast<const unsigned char*>(signals.col(c).data());
    const std::size_t size = static_cast<std::size_t>(signals.rows()) * sizeof(double);
    for (std::size_t i = 0; i < size; ++i) h = (h ^ bytes[i]) * 1099511628211ull;
  }
  // splitmix64 finaliser: neighbouring hashes give unrelated mt19937_64 states.
  h += 0x9e3779b97f4a7c15ull;
  h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ull;
  h = (h ^ (h >> 27)) * 0x94d049bb133111ebull;
  return h ^ (h >> 31);
}

/// Flat tops: >= 4 samples at the channel's maximum or minimum (within 1e-6 of its range).
bool looks_clipped(const Eigen::Ref<const Eigen::VectorXd>& x, int& at_max, int& at_min) {
  const double hi = x.maxCoeff(), lo = x.minCoeff(), tol = 1e-6 * (hi - lo);
  at_max = at_min = 0;
  if (!(hi > lo)) return false;
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    at_max += x[k] >= hi - tol;
    at_min += x[k] <= lo + tol;
  }
  return at_max >= 4 || at_min >= 4;
}

}  // namespace

/// Every large buffer of analyse_spectrum (see SpectrumWorkspace in the header).
struct SpectrumWorkspace::Impl {
  std::unique_ptr<RealFft> fft;  // re-planned when the FFT length changes
  std::vector<BandSpectrum> spectra, replica_spectra;  // per refined peak, its fit band's bins
  Eigen::MatrixXd model, replica;  // the bootstrap's time-domain model and one replica, n x channels
  Eigen::MatrixXd residual_magnitude;  // |DFT| / n of the model's residual, n/2 + 1 x channels
  std::unique_ptr<RealFft> short_fft;  // unpadded, length n
  std::unique_ptr<InverseRealFft> short_inverse;
  Eigen::VectorXd p, prefix;
  std::vector<double> band;
  std::vector<int> left_valley, right_valley;
  std::vector<ValleyEntry> stack;
};

SpectrumWorkspace::SpectrumWorkspace() : impl_(std::make_unique<Impl>()) {}
SpectrumWorkspace::~SpectrumWorkspace() = default;
SpectrumWorkspace::SpectrumWorkspace(SpectrumWorkspace&&) noexcept = default;
SpectrumWorkspace& SpectrumWorkspace::operator=(SpectrumWorkspace&&) noexcept = default;

ValidationError SpectrumOptions::validate() const {
  auto bad = [](const std::string& name, double v, const std::string& expected) {
    return "spectrum option " + name + " = " + format_number(v, 6) + ", expected " + expected;
  };
  if (modes < 1 || modes > 30) return bad("modes", modes, "1..30");
  if (!(min_frequency >= 0.0) || !std::isfinite(min_frequency)) return bad("min_frequency", min_frequency, ">= 0 Hz");
  if (!(max_frequency >= 0.0) || !std::isfinite(max_frequency)) return bad("max_frequency", max_frequency, ">= 0 Hz (0: 0.8 Nyquist)");
  if (max_frequency > 0.0 && max_frequency <= min_frequency) return bad("max_frequency", max_frequency, "> min_frequency");
  if (!(window_end > 0.0 && window_end <= 1.0)) return bad("window_end", window_end, "in (0, 1]");
  if (pad_factor < 1 || pad_factor > 64) return bad("pad_factor", pad_factor, "1..64");
  if (max_padded_length < 16 || max_padded_length > (1 << 30)) return bad("max_padded_length", max_padded_length, "16..2^30");
  if (!(noise_floor_factor >= 1.0) || !std::isfinite(noise_floor_factor)) return bad("noise_floor_factor", noise_floor_factor, ">= 1");
  if (!(prominence_factor > 1.0) || !std::isfinite(prominence_factor)) return bad("prominence_factor", prominence_factor, "> 1");
  if (fit_half_width < 2 || fit_half_width > 1000) return bad("fit_half_width", fit_half_width, "2..1000");
  if (!(min_cycles > 0.0) || !std::isfinite(min_cycles)) return bad("min_cycles", min_cycles, "> 0");
  if (!(min_decay >= 0.0 && min_decay < 1.0)) return bad("min_decay", min_decay, "in [0, 1)");
  if (bootstrap_replicas < 0 || bootstrap_replicas > 1000) return bad("bootstrap_replicas", bootstrap_replicas, "0..1000");
  for (double f : predicted_modes_hz)
    if (!(f > 0.0) || !std::isfinite(f)) return bad("predicted_modes_hz[]", f, "> 0 Hz");
  return std::nullopt;
}

std::vector<Excitation> find_excitations(const VibrationRecord& record, double lowest_frequency_hz, double jump_factor) {
  if (!(lowest_frequency_hz > 0.0) || !std::isfinite(lowest_frequency_hz) || !(jump_factor > 1.0))
    throw InputError(record.source + ": find_excitations needs lowest_frequency_hz > 0 (found " +
                     format_number(lowest_frequency_hz, 6) + ") and jump_factor > 1 (found " + format_number(jump_factor, 6) + ")");
  const int n = record.samples(), channels = record.channels();
  const double dt = record.sample_interval;
  const int w = std::max(64, static_cast<int>(std::ceil(2.0 / (lowest_frequency_hz * dt))));
  std::vector<Excitation> found;
  if (n < 4 * w || channels < 1) return found;
  const int hop = std::max(1, w / 4);
  // Series 2c: channel c, mean removed; 2c + 1: its first difference, in which the
  // higher modes weigh (2 sin(pi f dt))^2 more than mode 1: a tap re-excites them long
  // after they have decayed, while mode 1, still ringing, may hide the tap in the
  // channel itself. Prefix sums of the squares: window energies in O(1). Only the prefix
  // sums at the windows' starts (j hop) and ends (j hop + w) are kept (n / hop rows, not n).
  const int series = 2 * channels;
  const int starts = (n - w) / hop + 1;  // windows [j hop, j hop + w), j < starts
  Eigen::MatrixXd at_start(starts, series), at_end(starts, series);
  for (int c = 0; c < channels; ++c) {
    // In units of the channel's largest magnitude: energies of 1e305 amplitudes stay finite.
    const double peak = record.signals.col(c).cwiseAbs().maxCoeff();
    const double scale = peak > 0.0 ? 1.0 / peak : 1.0;
    const double mean = (record.signals.col(c) * scale).mean();
    double level = 0.0, diff = 0.0;  // the prefix sums up to (excluding) sample k
    for (int k = 0; k <= n; ++k) {
      if (k % hop == 0 && k / hop < starts) {
        at_start(k / hop, 2 * c) = level;
        at_start(k / hop, 2 * c + 1) = diff;
      }
      if (k >= w && (k - w) % hop == 0 && (k - w) / hop < starts) {
        at_end((k - w) / hop, 2 * c) = level;
        at_end((k - w) / hop, 2 * c + 1) = diff;
      }
      if (k == n) break;
      level += std::pow(record.signals(k, c) * scale - mean, 2);
      const double d = k > 0 ? (record.signals(k, c) - record.signals(k - 1, c)) * scale : 0.0;
      diff += d * d;
    }
  }
  auto energy = [&](int start, int c) { return (at_end(start / hop, c) - at_start(start / hop, c)) / w; };
  std::vector<double> lowest(static_cast<std::size_t>(series), std::numeric_limits<double>::infinity());
  int segment_start = 0;
  for (int start = 0; start + w <= n; start += hop) {
    if (start < segment_start) continue;
    int best_c = -1;
    double best_ratio = 0.0;
    for (int c = 0; c < series; ++c) {
      const double e = energy(start, c);
      const double low = lowest[static_cast<std::size_t>(c)];
      if (std::isfinite(low) && e > jump_factor * low && e / std::max(low, 1e-300) > best_ratio) {
        best_ratio = e / std::max(low, 1e-300);
        best_c = c;
      }
    }
    if (best_c >= 0) {
      Excitation ex;
      ex.time_s = record.start_time + (start + w - 0.5 * hop) * dt;
      ex.decay_from_index = std::min(n - 1, start + w);
      ex.decay_from_s = record.start_time + ex.decay_from_index * dt;
      const int ch = best_c / 2;
      ex.channel = (ch < static_cast<int>(record.channel_names.size()) ? record.channel_names[static_cast<std::size_t>(ch)]
                                                                      : "channel " + std::to_string(ch + 1)) +
                   (best_c % 2 == 1 ? " (first difference)" : "");
      ex.energy_ratio = best_ratio;
      found.push_back(ex);
      segment_start = ex.decay_from_index;
      std::fill(lowest.begin(), lowest.end(), std::numeric_limits<double>::infinity());
      continue;
    }
    for (int c = 0; c < series; ++c)
      lowest[static_cast<std::size_t>(c)] =
          std::min(lowest[static_cast<std::size_t>(c)], energy(start, c));
  }
  return found;
}

SpectrumCost spectrum_cost(int channels, int samples, int bootstrap_replicas) {
  const double cells = static_cast<double>(std::max(1, channels)) * std::max(1, samples);
  return {2.5e-7 * cells * (1.0 + std::max(0, bootstrap_replicas)), 130.0 * cells};
}

VibrationRecord record_slice(const VibrationRecord& record, int from, int to) {
  if (from < 0 || to > record.samples() || to <= from)
    throw InputError(record.source + ": record_slice [" + std::to_string(from) + ", " + std::to_string(to) +
                     ") outside the record's 0.." + std::to_string(record.samples()) + " samples");
  VibrationRecord r;
  r.source = record.source;
  r.channel_names = record.channel_names;
  r.sample_interval = record.sample_interval;
  r.start_time = record.start_time + from * record.sample_interval;
  r.signals = record.signals.middleRows(from, to - from);
  return r;
}

std::vector<FreeDecayWindow> free_decay_windows(const VibrationRecord& record, double lowest_frequency_hz,
                                                double min_duration_s, double jump_factor) {
  const std::vector<Excitation> ex = find_excitations(record, lowest_frequency_hz, jump_factor);
  const int n = record.samples();
  const double dt = record.sample_interval;
  const int w = std::max(64, static_cast<int>(std::ceil(2.0 / (lowest_frequency_hz * dt))));
  const int hop = std::max(1, w / 4);
  std::vector<FreeDecayWindow> windows;
  auto add = [&](int from, int to, double excitation_s) {
    FreeDecayWindow d;
    d.from_index = from;
    d.to_index = std::max(from, to);
    d.from_s = record.start_time + from * dt;
    d.to_s = record.start_time + d.to_index * dt;
    d.excitation_s = excitation_s;
    d.used = true;
    const double length = (d.to_index - d.from_index) * dt;
    if (d.to_index - d.from_index < 16 || length < min_duration_s) {
      d.used = false;
      d.note = "too short: " + format_number(length, 4) + " s, expected >= " + format_number(min_duration_s, 4) + " s";
    }
    windows.push_back(d);
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // A window ends two detector hops before the next tap's detection: the tap began in the
  // last hop of the window that detected it (or, if weak, a hop earlier).
  add(0, ex.empty() ? n : std::max(0, ex.front().decay_from_index - 2 * hop), nan);
  // A tap within the first detector window (the record starts shortly before it): the
  // short-time energy (hops of W/4, half a period of the lowest mode: a mode's own
  // oscillation averages out) stays below 1/jump_factor of its maximum over the first 2 W
  // samples until the tap; the free decay starts at the first hop that reaches it.
  {
    FreeDecayWindow& first = windows.front();
    const int h = hop, span = std::min(first.to_index, 2 * w);
    std::vector<double> energy;
    for (int a = 0; a + h <= span; a += h) {
      double e = 0.0;
      for (int c = 0; c < record.channels(); ++c) {
        const double peak = record.signals.col(c).head(span).cwiseAbs().maxCoeff();
        if (!(peak > 0.0)) continue;
        const Eigen::VectorXd x = record.signals.col(c).head(span) / peak;
        const double mean = x.mean();
        e += (x.segment(a, h).array() - mean).square().mean();
      }
      energy.push_back(e);
    }
    if (!energy.empty()) {
      const double top = *std::max_element(energy.begin(), energy.end());
      const auto onset = std::find_if(energy.begin(), energy.end(), [&](double e) { return e * jump_factor >= top; });
      if (onset != energy.begin() && onset != energy.end()) {
        first.from_index = static_cast<int>(onset - energy.begin()) * h;
        first.from_s = record.start_time + first.from_index * dt;
        first.excitation_s = first.from_s;
        const double length = (first.to_index - first.from_index) * dt;
        if (first.to_index - first.from_index < 16 || length < min_duration_s) {
          first.used = false;
          first.note = "too short: " + format_number(length, 4) + " s, expected >= " + format_number(min_duration_s, 4) + " s";
        }
      }
    }
  }
  if (!ex.empty() && std::isnan(windows.front().excitation_s)) {
    // Does the part before the first tap decay? First window vs its lowest window.
    FreeDecayWindow& first = windows.front();
    double best = 0.0;
    const int len = first.to_index;
    if (first.used && len >= 2 * w) {
      for (int c = 0; c < record.channels(); ++c) {
        const double peak = record.signals.col(c).head(len).cwiseAbs().maxCoeff();
        if (!(peak > 0.0)) continue;
        const Eigen::VectorXd x = record.signals.col(c).head(len) / peak;
        const double mean = x.mean();
        auto energy = [&](int a) { return (x.segment(a, w).array() - mean).square().mean(); };
        const double e0 = energy(0);
        double lowest = e0;
        for (int a = hop; a + w <= len; a += hop) lowest = std::min(lowest, energy(a));
        if (lowest > 0.0) best = std::max(best, e0 / lowest);
      }
      if (!(best >= 2.0)) {
        first.used = false;
        first.note = "before the first excitation and not decaying (first / lowest window energy " + format_number(best, 3) +
                     " < 2): a pre-trigger segment";
      }
    } else if (first.used) {
      first.used = false;
      first.note = "before the first excitation, too short to tell whether it decays";
    }
  }
  if (!ex.empty()) {
    for (std::size_t i = 0; i < ex.size(); ++i) {
      const int to = i + 1 < ex.size() ? ex[i + 1].decay_from_index - 2 * hop : n;
      add(ex[i].decay_from_index, to, ex[i].time_s);
    }
  }
  return windows;
}

namespace {

/// The grid of one analysis: the record's size and sample interval (s), its duration
/// (s), the window's decay rate (1/s), the zero-padded FFT length m (the power of 2
/// >= pad_factor n) with its bins and actual oversampling pad = m / n, and (set by
/// band_limits, step 5) the Nyquist frequency, the band's upper frequency fmax (Hz) and
/// its padded bins kmin .. kmax.
struct DecayGrid {
  int n = 0, channels = 0;
  double dt = 0.0, duration = 0.0, window_rate = 0.0;
  int m = 1, bins = 0;
  double pad = 0.0;
  double nyquist = 0.0, fmax = 0.0;
  int kmin = 0, kmax = 0;
};

/// A prominent peak of step 5: its padded bin, the valleys bounding it and its
/// prominence (its detection power over the higher valley's).
struct Candidate {
  int k, left_valley, right_valley;
  double prominence;
};

/// Step 8's outcome: indices into the refined peaks of the modes and of the lines, the
/// description of the peaks discarded, and how many peaks were looked at (0 .. examined-1).
struct Classification {
  std::vector<int> modes_idx, lines_idx;
  std::string discarded;
  int examined = 0;
};

/// The largest n' <= n whose prime factors are 2, 3, 5 and 7 (FFTW's fast lengths; above
/// 10^5, 7-smooth numbers lie within 1 % of each other).
long long smooth_length_below(long long n) {
  for (long long k = std::max(1LL, n);; --k) {
    long long r = k;
    for (long long f : {2LL, 3LL, 5LL, 7LL})
      while (r % f == 0) r /= f;
    if (r == 1) return k;
  }
}

/// Clears every output of `res` for an analysis of `record`, sets its window decay rate
/// and bin widths, and returns the grid (band not yet set).
DecayGrid start_analysis(const VibrationRecord& record, const SpectrumOptions& options, SpectrumResult& res) {
  DecayGrid g;
  g.n = record.samples();
  g.channels = record.channels();
  g.dt = record.sample_interval;
  long long m = 1;
  while (m < static_cast<long long>(options.pad_factor) * g.n) m *= 2;
  if (m > options.max_padded_length) {  // a long record: cropped to a fast length, not padded (see the header)
    g.n = static_cast<int>(smooth_length_below(g.n));
    m = g.n;
  }
  const int n = g.n;
  const double dt = g.dt;
  res.warnings.clear();
  res.peaks.clear();
  res.rejected_hz.clear();
  res.lines_hz.clear();
  res.harmonics_hz.clear();
  res.noise_floor = 0.0;
  res.analysed_samples = n;
  res.analysed_from_s = record.start_time;
  res.bootstrap_replicas = 0;
  const double duration = n * dt;
  const double window_rate = options.window_end < 1.0 ? std::log(1.0 / options.window_end) / duration : 0.0;
  g.duration = duration;
  g.window_rate = window_rate;
  g.m = static_cast<int>(m);
  g.bins = g.m / 2 + 1;
  g.pad = static_cast<double>(m) / n;
  res.window_decay_rate = window_rate;
  res.bin_width_hz = 1.0 / duration;
  res.padded_bin_hz = 1.0 / (m * dt);
  return g;
}

/// Steps 1-4: channel_spectra on the m-point ws.fft (re-planned when m changes), the
/// padded frequency axis (Hz) and the power summed over the channels into `res` (the
/// channels' complex spectra are not kept: band_spectra recomputes the bins the fits
/// need). Returns the number of channels that are not constant.
int record_spectra(const Signals& signals, const DecayGrid& g, SpectrumWorkspace::Impl& ws, SpectrumResult& res) {
  const int m = g.m, bins = g.bins;
  if (!ws.fft || ws.fft->size() != m) ws.fft = std::make_unique<RealFft>(m);
  res.frequency_hz.resize(bins);
  advise_huge_pages(res.frequency_hz.data(), static_cast<std::size_t>(bins) * sizeof(double));
  for (int k = 0; k < bins; ++k) res.frequency_hz[k] = k * res.padded_bin_hz;
  res.power.resize(bins);
  advise_huge_pages(res.power.data(), static_cast<std::size_t>(bins) * sizeof(double));
  res.power.setZero();
  return channel_spectra(signals, g.window_rate, g.dt, *ws.fft, [&](int, const RealFft& fft) {
    for (int k = 0; k < bins; ++k) res.power[k] += std::norm(fft.output(k));
  });
}

/// Steps 1-4 again on `signals` (the record or a replica), keeping only the bins of the
/// first `count` bands (their fit band, the raw maximum, one bin either side) into `out`.
void band_spectra(const Signals& signals, const DecayGrid& g, const std::vector<PeakBand>& bands, int count,
                  SpectrumWorkspace::Impl& ws, std::vector<BandSpectrum>& out) {
  const int channels = static_cast<int>(signals.cols());
  out.resize(static_cast<std::size_t>(count));
  for (int j = 0; j < count; ++j) {
    const PeakBand& b = bands[static_cast<std::size_t>(j)];
    BandSpectrum& s = out[static_cast<std::size_t>(j)];
    s.first = std::max(0, std::min(b.lo, b.k0) - 1);
    const int last = std::min(g.bins - 1, std::max(b.hi, b.k0) + 1);
    s.bins.setZero(last - s.first + 1, channels);
  }
  channel_spectra(signals, g.window_rate, g.dt, *ws.fft, [&](int c, const RealFft& fft) {
    for (BandSpectrum& s : out)
      for (int r = 0; r < static_cast<int>(s.bins.rows()); ++r) s.bins(r, c) = fft.output(s.first + r);
  });
}

/// Step 5, band: the Nyquist frequency, fmax (max_frequency capped at Nyquist, default
/// 0.8 Nyquist) and the padded bins kmin (>= 3 record bins and >= min_frequency) .. kmax
/// (<= fmax and <= bins - 3) into `g`. Throws InputError if fewer than 8 bins remain.
void band_limits(const std::string& src, const SpectrumOptions& options, const SpectrumResult& res, DecayGrid& g) {
  const double dt = g.dt, pad = g.pad, duration = g.duration;
  const int bins = g.bins;
  const double nyquist = 0.5 / dt;
  const double fmax = options.max_frequency > 0.0 ? std::min(options.max_frequency, nyquist) : 0.8 * nyquist;
  const int kmin = std::max(static_cast<int>(std::ceil(3.0 * pad)),
                            static_cast<int>(std::ceil(options.min_frequency / res.padded_bin_hz)));
  const int kmax = std::min(bins - 3, static_cast<int>(std::floor(fmax / res.padded_bin_hz)));
  if (kmax - kmin < 8)
    throw InputError(src + ": record too short to resolve the modes: " + format_number(duration, 6) + " s gives bins of " +
                     format_number(res.bin_width_hz, 6) + " Hz, leaving " + std::to_string(std::max(0, kmax - kmin)) +
                     " bins in the band " + format_number(kmin * res.padded_bin_hz, 6) + " .. " + format_number(fmax, 6) + " Hz");
  g.nyquist = nyquist;
  g.fmax = fmax;
  g.kmin = kmin;
  g.kmax = kmax;
}

/// Step 5, noise floor: the median of `power` over the bins kmin .. kmax (`band`: scratch).
double median_power(const Eigen::VectorXd& power, int kmin, int kmax, std::vector<double>& band) {
  band.assign(power.data() + kmin, power.data() + kmax + 1);
  auto mid = band.begin() + static_cast<std::ptrdiff_t>(band.size() / 2);
  std::nth_element(band.begin(), mid, band.end());
  return *mid;
}

/// Step 5, detection power: `power` averaged over one record bin (round(pad) padded
/// bins) into `p` (same size; `prefix`: scratch). This fills the nulls between a
/// rectangular window's sinc sidelobes (which would otherwise look like prominent peaks)
/// and the interpolation wiggles of zero padding, while a mode's main lobe (>= 2 record
/// bins wide) keeps its shape.
void detection_power(const Eigen::VectorXd& power, double pad, Eigen::VectorXd& prefix, Eigen::VectorXd& p) {
  const int bins = static_cast<int>(power.size());
  p.resize(bins);
  const int w = std::max(1, static_cast<int>(std::lround(pad)));
  const int h0 = w / 2;
  prefix.resize(bins + 1);
  prefix[0] = 0.0;
  for (int k = 0; k < bins; ++k) prefix[k + 1] = prefix[k] + power[k];
  for (int k = 0; k < bins; ++k) {
    const int a = std::max(0, k - h0), b = std::min(bins, k - h0 + w);
    p[k] = (prefix[b] - prefix[a]) / (b - a);
  }
}

/// Step 5, valleys in linear time: for every bin k in kmin .. kmax, the arg-minimum of
/// `p` between k and the nearest strictly higher bin on each side (or the band edge)
/// into left_valley[k] and right_valley[k] (both resized to p's size, -1 outside the
/// band), by a monotonic stack (`stack`: scratch) whose entries carry the minimum of the
/// segment they close (a naive walk is quadratic: every noise wiggle on a long tail walks
/// to the band's end).
void find_valleys(const Eigen::VectorXd& p, int kmin, int kmax, std::vector<ValleyEntry>& stack,
                  std::vector<int>& left_valley, std::vector<int>& right_valley) {
  const int bins = static_cast<int>(p.size());
  left_valley.assign(static_cast<std::size_t>(bins), -1);
  right_valley.assign(static_cast<std::size_t>(bins), -1);
  stack.reserve(static_cast<std::size_t>(kmax - kmin + 1));
  for (int dir = 0; dir < 2; ++dir) {
    stack.clear();
    auto& valley = dir == 0 ? left_valley : right_valley;
    for (int step = 0; step <= kmax - kmin; ++step) {
      const int k = dir == 0 ? kmin + step : kmax - step;
      int arg = -1;
      while (!stack.empty() && p[stack.back().idx] <= p[k]) {
        if (arg < 0 || p[stack.back().seg_arg] < p[arg]) arg = stack.back().seg_arg;
        stack.pop_back();
      }
      valley[static_cast<std::size_t>(k)] = arg < 0 ? k : arg;
      stack.push_back({k, arg < 0 || p[k] < p[arg] ? k : arg});
    }
  }
}

/// Step 5, prominent peaks: the local maxima k of `p` in (kmin, kmax) above
/// noise_floor_factor x res.noise_floor whose prominence p[k] / max(p at its valleys) is
/// >= prominence_factor, in increasing frequency. The other maxima above the floor go
/// to res.rejected_hz (at most 1000).
std::vector<Candidate> prominent_peaks(const Eigen::VectorXd& p, const std::vector<int>& left_valley,
                                       const std::vector<int>& right_valley, const SpectrumOptions& options, int kmin,
                                       int kmax, SpectrumResult& res) {
  std::vector<Candidate> accepted;
  for (int k = kmin + 1; k < kmax; ++k) {
    if (!(p[k] > p[k - 1] && p[k] >= p[k + 1])) continue;
    if (!(p[k] > options.noise_floor_factor * res.noise_floor)) continue;
    const int lv = left_valley[static_cast<std::size_t>(k)], rv = right_valley[static_cast<std::size_t>(k)];
    const double prominence = p[k] / std::max({p[lv], p[rv], 1e-300});
    if (prominence >= options.prominence_factor)
      accepted.push_back({k, lv, rv, prominence});
    else if (res.rejected_hz.size() < 1000)
      res.rejected_hz.push_back(k * res.padded_bin_hz);
  }
  return accepted;
}

/// Step 5's verdict on the peaks `accepted` of the detection power `p`: throws
/// InputError when power below the band (under 3 periods in the record) exceeds the
/// floor and every accepted peak (the record is too short for the lowest modes: said so
/// rather than "no peak" or "fewer peaks"), or when no peak was accepted.
void check_detection(const std::string& src, const Eigen::VectorXd& p, const std::vector<Candidate>& accepted,
                     const SpectrumOptions& options, const DecayGrid& g, const SpectrumResult& res) {
  const int kmin = g.kmin;
  const double duration = g.duration, fmax = g.fmax;
  const double below = p.segment(1, std::max(1, kmin - 1)).maxCoeff();
  if (static_cast<int>(accepted.size()) < options.modes && below > options.noise_floor_factor * res.noise_floor &&
      (accepted.empty() || below > p[accepted.front().k]))
    throw InputError(src + ": record too short to resolve the modes: the strongest content lies below " +
                     format_number(kmin * res.padded_bin_hz, 6) + " Hz (3 periods of the " + format_number(duration, 6) +
                     " s record); record longer (>= " + format_number(options.min_cycles, 6) + " periods of the lowest mode)");
  if (accepted.empty())
    throw InputError(src + ": no peak above the noise floor (" + format_number(options.noise_floor_factor, 6) +
                     " x median power " + format_number(res.noise_floor, 6) + ") with prominence >= " +
                     format_number(options.prominence_factor, 6) + " in " + format_number(kmin * res.padded_bin_hz, 6) + " .. " + format_number(fmax, 6) +
                     " Hz");
}

/// Steps 6-7 on the first `refined` peaks of `accepted`: the fit band (around the raw
/// power maximum within one record bin of the candidate: at least fit_half_width, twice
/// the half-power half width and the bins the rational fit needs, within the valleys)
/// and the local fit (fit_peak) on `spectra`, with the peak's height over the noise floor
/// and its prominence. Appends the bands to `bands` and the peaks to `peaks`.
void refine_peaks(const std::vector<Candidate>& accepted, int refined, const Signals& signals,
                  const Eigen::VectorXd& p, const SpectrumOptions& options, const DecayGrid& g, SpectrumWorkspace::Impl& ws,
                  const SpectrumResult& res, std::vector<PeakBand>& bands, std::vector<ModalPeak>& peaks) {
  const int n = g.n, channels = g.channels, m = g.m, bins = g.bins;
  const double dt = g.dt, window_rate = g.window_rate, pad = g.pad;
  const Eigen::VectorXd& raw = res.power;
  for (int j = 0; j < refined; ++j) {
    const auto& cand = accepted[static_cast<std::size_t>(j)];
    PeakBand b;
    b.k0 = cand.k;  // the raw maximum near the smoothed one
    for (int k = std::max(1, cand.k - static_cast<int>(pad)); k <= std::min(bins - 2, cand.k + static_cast<int>(pad)); ++k)
      if (raw[k] > raw[b.k0]) b.k0 = k;
    while (b.k0 - b.hl - 1 > cand.left_valley && raw[b.k0 - b.hl - 1] > 0.5 * raw[b.k0]) ++b.hl;
    while (b.k0 + b.hr + 1 < cand.right_valley && raw[b.k0 + b.hr + 1] > 0.5 * raw[b.k0]) ++b.hr;
    const int unknowns = 2 + 24 * channels;  // the rational fit's, see fit_peak
    const int min_bins = (unknowns + 2 * channels) / (2 * channels) + 4;  // >= 4 redundant equations per channel
    const int half = std::max({options.fit_half_width, 2 * std::max(b.hl, b.hr) + 1, (min_bins + 1) / 2});
    b.lo = std::max({b.k0 - half, cand.left_valley, 1});
    b.hi = std::min({b.k0 + half, cand.right_valley, bins - 1});
    bands.push_back(b);
  }
  band_spectra(signals, g, bands, refined, ws, ws.spectra);
  for (int j = 0; j < refined; ++j) {
    const auto& cand = accepted[static_cast<std::size_t>(j)];
    ModalPeak peak = fit_peak(ws.spectra[static_cast<std::size_t>(j)], bands[static_cast<std::size_t>(j)], n, m, dt, window_rate);
    peak.peak_to_floor = p[cand.k] / std::max(res.noise_floor, 1e-300);
    peak.prominence = cand.prominence;
    peaks.push_back(peak);
  }
}

/// Step 9, the replicas' noise level: per channel, the level of |DFT| / n of the
/// residual signals - ws.model (n x C) into ws.residual_magnitude (n/2 + 1 x C, zero at
/// DC); plans ws.short_fft (unless ws.fft has length n) and ws.short_inverse (length n) when
/// needed. The replicas'
/// noise is Gaussian with the residual's spectral level, bin by bin (coloured noise), not
/// white noise of the residual's RMS: a mode that was not refined (too weak or too damped
/// to be a prominent peak) stays in the residual, and as white noise it would flood every
/// peak's band. The level is a running median of |R_k| over +-kLevelHalfWidth unpadded
/// bins (x 1.2011: median to RMS of a Rayleigh magnitude): the residual of a refined mode
/// whose pole is off by its error is narrow (a few bins at the mode) and would otherwise
/// be counted as noise exactly where it matters.
void residual_level(const Signals& signals, SpectrumWorkspace::Impl& ws) {
  const int n = static_cast<int>(signals.rows()), channels = static_cast<int>(signals.cols());
  Eigen::MatrixXd& magnitude = ws.residual_magnitude;
  const int half_bins = n / 2 + 1;
  magnitude.resize(half_bins, channels);
  // An unpadded record's FFT has this length already: no second plan and buffer.
  const bool reuse = ws.fft && ws.fft->size() == n;
  if (reuse) ws.short_fft.reset();
  else if (!ws.short_fft || ws.short_fft->size() != n) ws.short_fft = std::make_unique<RealFft>(n);
  RealFft& fft = reuse ? *ws.fft : *ws.short_fft;
  if (!ws.short_inverse || ws.short_inverse->size() != n) ws.short_inverse = std::make_unique<InverseRealFft>(n);
  for (int c = 0; c < channels; ++c) {
    double* in = fft.input();
    for (int i = 0; i < n; ++i) in[i] = signals(i, c) - ws.model(i, c);
    fft.execute();
    std::vector<double> abs_r(static_cast<std::size_t>(half_bins));
    for (int k = 0; k < half_bins; ++k) abs_r[static_cast<std::size_t>(k)] = std::abs(fft.output(k)) / n;
    constexpr int kLevelHalfWidth = 16;
    std::vector<double> win;
    for (int k = 0; k < half_bins; ++k) {
      const int a = std::max(1, k - kLevelHalfWidth), b = std::min(half_bins - 1, k + kLevelHalfWidth);
      win.assign(abs_r.begin() + a, abs_r.begin() + b + 1);
      const auto mid = win.begin() + static_cast<std::ptrdiff_t>(win.size() / 2);
      std::nth_element(win.begin(), mid, win.end());
      magnitude(k, c) = 1.2011 * *mid;
    }
    magnitude(0, c) = 0.0;  // the detrend removes the mean anyway
  }
}

/// Step 9, one replica: ws.model (n x C) plus, per channel, Gaussian noise of spectral
/// level ws.residual_magnitude, drawn from `rng` bin by bin and brought to the time
/// domain by ws.short_inverse, into ws.replica (n x C, sized by the caller).
void draw_replica(int n, int channels, std::mt19937_64& rng, std::normal_distribution<double>& normal,
                  SpectrumWorkspace::Impl& ws) {
  const int half_bins = n / 2 + 1;
  const Eigen::MatrixXd& magnitude = ws.residual_magnitude;
  for (int c = 0; c < channels; ++c) {
    InverseRealFft& inv = *ws.short_inverse;
    for (int k = 0; k < half_bins; ++k) {
      // Complex Gaussian of RMS magnitude(k); the real bins (DC, and Nyquist for
      // even n) a real Gaussian.
      const bool real_bin = k == 0 || (n % 2 == 0 && k == n / 2);
      const double re = normal(rng), im = real_bin ? 0.0 : normal(rng);
      inv.set(k, real_bin ? cd(magnitude(k, c) * re, 0.0) : magnitude(k, c) * std::sqrt(0.5) * cd(re, im));
    }
    inv.execute();
    for (int k = 0; k < n; ++k) ws.replica(k, c) = ws.model(k, c) + inv.output(k);
  }
}

/// The median of `y` (the upper one for an even size).
double median_of(std::vector<double> y) {
  const auto mid = y.begin() + static_cast<std::ptrdiff_t>(y.size() / 2);
  std::nth_element(y.begin(), mid, y.end());
  return *mid;
}

/// Step 9, one estimate's sigma from its replicas `v`: replicas whose local fit failed
/// (the fallback) or locked onto something else are outliers that would dominate a
/// plain variance: those beyond 5 robust sigmas (1.4826 x the median absolute
/// deviation) of the median are dropped, then sqrt(variance + (mean - model_value)^2).
double replica_sigma(const Eigen::VectorXd& v, double model_value) {
  std::vector<double> x(v.data(), v.data() + v.size());
  const double med = median_of(x);
  std::vector<double> dev(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) dev[i] = std::abs(x[i] - med);
  const double robust = 1.4826 * median_of(dev);
  double sum = 0.0, sum2 = 0.0;
  int kept = 0;
  for (double xi : x)
    if (std::abs(xi - med) <= 5.0 * robust) {
      sum += xi;
      sum2 += xi * xi;
      ++kept;
    }
  const double mean = sum / std::max(1, kept);
  const double var = kept > 1 ? std::max(0.0, sum2 - kept * mean * mean) / (kept - 1) : 0.0;
  return std::sqrt(var + (mean - model_value) * (mean - model_value));
}

/// Step 9, the sigmas from the replicas' estimates f, z (replicas x peaks; a NaN column:
/// the peak keeps its local-fit sigma) about `truth`, the bootstrap-t scaled
/// replica_sigma. Sets res.bootstrap_replicas.
void replica_sigmas(const Eigen::MatrixXd& f, const Eigen::MatrixXd& z, const std::vector<std::pair<double, double>>& truth,
                    std::vector<ModalPeak>& peaks, SpectrumResult& res) {
  const int r = static_cast<int>(f.rows());
  // 2 sigma as the bootstrap-t interval: the replicas' variance has r - 1 degrees of
  // freedom, so the Gaussian 2 is replaced by Student's t quantile at 97.72 %
  // (Cornish-Fisher: t = z + (z^3 + z) / (4 nu) + (5 z^5 + 16 z^3 + 3 z) / (96 nu^2)).
  const double nu = std::max(1, r - 1);
  const double t_over_z = (2.0 + 10.0 / (4.0 * nu) + 294.0 / (96.0 * nu * nu)) / 2.0;
  for (int j = 0; j < static_cast<int>(f.cols()); ++j) {
    if (std::isnan(f(0, j))) continue;
    auto& pk = peaks[static_cast<std::size_t>(j)];
    pk.frequency_sigma_hz = t_over_z * replica_sigma(f.col(j), truth[static_cast<std::size_t>(j)].first);
    pk.damping_sigma = t_over_z * replica_sigma(z.col(j), truth[static_cast<std::size_t>(j)].second);
  }
  res.bootstrap_replicas = r;
}

/// Step 9 for a long, unpadded record (m = n): `r` replicas of the first `count` fit bands
/// only, O(bins near the peaks) each instead of a full-length record through the FFT.
/// Replica = the record's band spectrum X_k + noise N_k (a noise-addition bootstrap: the
/// spread of fit(X + N) about fit(X) is that of fit(model + noise) about the model's values
/// to first order), N_k of the record's noise level in the band (fit_peak's bin_variance,
/// per channel; the noise taken white over the band +- kKernelHalfWidth bins) with the
/// correlation the exponential window gives neighbouring bins: N_k = sigma_c sum_d g_{k-d}
/// K_d, g unit complex Gaussians, K_d the window's DFT 1 / (1 - exp(-window_rate dt) e^{-2 pi
/// i d / n}) for |d| <= kKernelHalfWidth normalised to unit energy (its tail beyond, ~1/d,
/// holds < 0.3 % of it). Fills f, z (r x count) with the replicas' estimates; a peak whose
/// own fit fell back gets a NaN column.
void band_replicas(int count, const DecayGrid& g, const std::vector<PeakBand>& bands, std::mt19937_64& rng,
                   std::normal_distribution<double>& normal, int r, SpectrumWorkspace::Impl& ws, Eigen::MatrixXd& f,
                   Eigen::MatrixXd& z) {
  constexpr int kKernelHalfWidth = 256;
  const int n = g.n, m = g.m, half = kKernelHalfWidth;
  std::vector<cd> kernel(static_cast<std::size_t>(2 * half + 1), cd(0.0, 0.0));
  const double zr = std::exp(-g.window_rate * g.dt);
  if (zr < 1.0) {
    double energy = 0.0;
    for (int d = -half; d <= half; ++d) {
      const cd kd = 1.0 / (1.0 - zr * std::polar(1.0, -2.0 * kPi * d / n));
      kernel[static_cast<std::size_t>(d + half)] = kd;
      energy += std::norm(kd);
    }
    for (cd& kd : kernel) kd /= std::sqrt(energy);
  } else {
    kernel[static_cast<std::size_t>(half)] = 1.0;  // no window: independent bins
  }
  Eigen::VectorXd variance;
  std::vector<cd> draws;
  for (int j = 0; j < count; ++j) {
    const BandSpectrum& s = ws.spectra[static_cast<std::size_t>(j)];
    const PeakBand& b = bands[static_cast<std::size_t>(j)];
    fit_peak(s, b, n, m, g.dt, g.window_rate, &variance);
    if (variance.size() == 0) {
      f.col(j).setConstant(std::numeric_limits<double>::quiet_NaN());
      z.col(j).setConstant(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    const int rows = static_cast<int>(s.bins.rows()), channels = static_cast<int>(s.bins.cols());
    BandSpectrum replica = s;
    draws.resize(static_cast<std::size_t>(rows + 2 * half));
    for (int rep = 0; rep < r; ++rep) {
      for (int c = 0; c < channels; ++c) {
        for (cd& d : draws) {
          const double re = normal(rng), im = normal(rng);
          d = std::sqrt(0.5) * cd(re, im);
        }
        const double sigma = std::sqrt(std::max(0.0, variance[c]));
        for (int row = 0; row < rows; ++row) {
          cd noise = 0.0;
          for (int d = -half; d <= half; ++d) noise += draws[static_cast<std::size_t>(row - d + half)] * kernel[static_cast<std::size_t>(d + half)];
          replica.bins(row, c) = s.bins(row, c) + sigma * noise;
        }
      }
      const ModalPeak q = fit_peak(replica, b, n, m, g.dt, g.window_rate);
      f(rep, j) = q.frequency_hz;
      z(rep, j) = q.damping_ratio;
    }
  }
}

/// Step 9, the parametric bootstrap of peaks 0 .. count-1 (their fits dominate the
/// cost: only those that step 8 may need are done first): bootstrap_replicas replicas
/// (draw_replica, seeded by record_seed of `signals`), each through steps 1-4 and
/// fit_peak on the record's `bands`; each peak's frequency and damping sigmas become
/// the bootstrap-t scaled replica_sigma about the model's values `truth`. Sets
/// res.bootstrap_replicas. Needs ws.model (time_domain_model) and residual_level; does
/// nothing without replicas or peaks.
void bootstrap_sigmas(int count, const Signals& signals, const SpectrumOptions& options, const DecayGrid& g,
                      const std::vector<PeakBand>& bands, const std::vector<std::pair<double, double>>& truth,
                      SpectrumWorkspace::Impl& ws, std::vector<ModalPeak>& peaks, SpectrumResult& res) {
  if (options.bootstrap_replicas <= 0 || count <= 0) return;
  const int n = g.n, channels = g.channels, m = g.m;
  const double dt = g.dt, window_rate = g.window_rate;
  std::mt19937_64 rng(record_seed(signals, options.bootstrap_seed));
  std::normal_distribution<double> normal(0.0, 1.0);
  const int r = options.bootstrap_replicas;
  Eigen::MatrixXd f(r, count), z(r, count);
  if (m == n) {  // a long, unpadded record: its replicas perturb only the fit bands
    band_replicas(count, g, bands, rng, normal, r, ws, f, z);
    std::vector<std::pair<double, double>> own;
    for (int j = 0; j < count; ++j) own.emplace_back(peaks[static_cast<std::size_t>(j)].frequency_hz, peaks[static_cast<std::size_t>(j)].damping_ratio);
    replica_sigmas(f, z, own, peaks, res);
    return;
  }
  ws.replica.resize(n, channels);
  for (int rep = 0; rep < r; ++rep) {
    draw_replica(n, channels, rng, normal, ws);
    band_spectra(ws.replica, g, bands, count, ws, ws.replica_spectra);
    for (int j = 0; j < count; ++j) {
      const ModalPeak q = fit_peak(ws.replica_spectra[static_cast<std::size_t>(j)], bands[static_cast<std::size_t>(j)], n, m,
                                   dt, window_rate);
      f(rep, j) = q.frequency_hz;
      z(rep, j) = q.damping_ratio;
    }
  }
  replica_sigmas(f, z, truth, peaks, res);
}

/// Whether `pk` lies within max(3 sigma, 2 record bins) of one of the predicted modes.
bool near_prediction(const ModalPeak& pk, const SpectrumOptions& options, const SpectrumResult& res) {
  for (double fp : options.predicted_modes_hz)
    if (std::abs(pk.frequency_hz - fp) <= std::max(3.0 * pk.frequency_sigma_hz, 2.0 * res.bin_width_hz)) return true;
  return false;
}

/// Step 8, harmonics: whether `pk` lies at k x the damped frequency of one of the
/// peaks `lower` (indices into `peaks`) within 3 sigma, away from the predicted modes;
/// if so, appends it to res.harmonics_hz and its description to `discarded`.
bool is_harmonic(const ModalPeak& pk, const std::vector<ModalPeak>& peaks, const std::vector<int>& lower,
                 const SpectrumOptions& options, SpectrumResult& res, std::string& discarded) {
  for (int i : lower) {
    const ModalPeak& base = peaks[static_cast<std::size_t>(i)];
    const double ratio = pk.damped_frequency_hz / base.damped_frequency_hz;
    const int k = static_cast<int>(std::lround(ratio));
    // Low orders (2..5) are checked on every record: a beam's next mode is never that close to
    // an integer multiple within the estimates' error unless something is nonlinear. Orders up
    // to 20 only when a channel is clipped: a clean cantilever with a tip mass has
    // f2 / f1 = 6.3 .. 15, where a 3-sigma test against k f1 (whose error grows with k) would
    // otherwise reject real second modes of short records (seen at 14 x f1).
    if (k < 2 || k > (res.clipped_channels.empty() ? 5 : 20)) continue;
    const double tol = 3.0 * std::hypot(pk.frequency_sigma_hz, k * base.frequency_sigma_hz);
    if (std::abs(pk.damped_frequency_hz - k * base.damped_frequency_hz) <= tol && !near_prediction(pk, options, res)) {
      res.harmonics_hz.push_back(pk.frequency_hz);
      discarded += (discarded.empty() ? "" : "; ") + format_number(pk.frequency_hz, 6) + " Hz = " + std::to_string(k) + " x " +
                   format_number(base.damped_frequency_hz, 6) + " Hz (a harmonic, not a mode)";
      return true;
    }
  }
  return false;
}

/// Step 8: which of the first `refined` peaks are modes, in increasing frequency until
/// options.modes are found. A peak that provably does not decay over the record's
/// `duration` (s) is a line, one at an integer multiple of a lower mode or line a
/// harmonic (is_harmonic), the others are modes. Rewrites `cls`, res.lines_hz and
/// res.harmonics_hz.
void classify_peaks(const std::vector<ModalPeak>& peaks, int refined, const SpectrumOptions& options, double duration,
                    SpectrumResult& res, Classification& cls) {
  std::vector<int>& modes_idx = cls.modes_idx;
  std::vector<int>& lines_idx = cls.lines_idx;
  std::string& discarded = cls.discarded;
  modes_idx.clear();
  lines_idx.clear();
  discarded.clear();
  res.lines_hz.clear();
  res.harmonics_hz.clear();
  cls.examined = 0;
  for (int j = 0; j < refined && static_cast<int>(modes_idx.size()) < options.modes; ++j) {
    cls.examined = j + 1;
    const ModalPeak& pk = peaks[static_cast<std::size_t>(j)];
    // ln(amplitude ratio) over T at the upper 2-sigma bound of the damping: a line is a peak that
    // provably does not decay. A weak mode of a short record (zeta = 0.01 +- 0.011, say) is
    // consistent with no decay but just as much with a strong one: it stays a mode.
    const double decay = (pk.damping_ratio + 2.0 * pk.damping_sigma) * 2.0 * kPi * pk.frequency_hz * duration;
    if (options.min_decay > 0.0 && decay < -std::log(1.0 - options.min_decay)) {
      res.lines_hz.push_back(pk.frequency_hz);
      lines_idx.push_back(j);
      discarded += (discarded.empty() ? "" : "; ") + format_number(pk.frequency_hz, 6) + " Hz does not decay (zeta = " +
                   format_number(pk.damping_ratio, 6) + " +- " + format_number(pk.damping_sigma, 6) + ": a line, not a mode)";
      continue;
    }
    std::vector<int> lower = modes_idx;
    lower.insert(lower.end(), lines_idx.begin(), lines_idx.end());
    if (!is_harmonic(pk, peaks, lower, options, res, discarded)) modes_idx.push_back(j);
  }
}

/// Step 8's verdict: throws FewerModesError (the modes found, the band, the peaks
/// discarded) when fewer than options.modes modes were found.
void require_modes(const std::string& src, const std::vector<ModalPeak>& peaks, const Classification& cls,
                   const SpectrumOptions& options, const DecayGrid& g, const SpectrumResult& res) {
  const std::vector<int>& modes_idx = cls.modes_idx;
  const std::string& discarded = cls.discarded;
  const int kmin = g.kmin;
  const double fmax = g.fmax, nyquist = g.nyquist;
  if (static_cast<int>(modes_idx.size()) < options.modes) {
    std::string found;
    std::vector<double> found_hz;
    for (int i : modes_idx) {
      found_hz.push_back(peaks[static_cast<std::size_t>(i)].frequency_hz);
      found += (found.empty() ? "" : ", ") + format_number(found_hz.back(), 6);
    }
    throw FewerModesError(src + ": found " + std::to_string(modes_idx.size()) + " peak(s)" +
                              (found.empty() ? "" : " (" + found + " Hz)") + ", asked for " +
                              std::to_string(options.modes) + " modes (noise floor x" +
                              format_number(options.noise_floor_factor, 6) + ", prominence >= " + format_number(options.prominence_factor, 6) +
                              ", band " + format_number(kmin * res.padded_bin_hz, 6) + " .. " + format_number(fmax, 6) + " Hz" +
                              (discarded.empty() ? "" : "; discarded: " + discarded) + ")",
                          found_hz, fmax, nyquist);
  }
}

/// The final checks: a warning naming the peaks discarded; every mode must hold
/// min_cycles periods in the record and lie beyond 3 record bins (else InputError);
/// the modes into res.peaks.
void accept_modes(const std::string& src, const std::vector<ModalPeak>& peaks, const std::vector<PeakBand>& bands,
                  const Classification& cls, const SpectrumOptions& options, const DecayGrid& g, SpectrumResult& res) {
  const std::string& discarded = cls.discarded;
  const double duration = g.duration, pad = g.pad;
  if (!discarded.empty()) res.warnings.push_back(src + ": peaks that are not modes: " + discarded);
  const double cycles_needed = options.min_cycles / duration;
  for (int i : cls.modes_idx) {
    const ModalPeak& peak = peaks[static_cast<std::size_t>(i)];
    if (peak.frequency_hz < cycles_needed || bands[static_cast<std::size_t>(i)].k0 < 3 * pad)
      throw InputError(src + ": record too short to resolve the mode at " + format_number(peak.frequency_hz, 6) + " Hz: " +
                       format_number(duration, 6) + " s holds " + format_number(peak.frequency_hz * duration, 6) + " periods, expected >= " +
                       format_number(options.min_cycles, 6) + " (and the peak beyond 3 bins of 1/T = " + format_number(res.bin_width_hz, 6) +
                       " Hz)");
    res.peaks.push_back(peak);
  }
}

/// analyse_spectrum on the whole of `record` (no excitation check). `lowest_hz` gets the
/// lowest prominent peak's frequency as soon as it is known (0: none), also when a
/// later step throws.
void analyse_decay(const VibrationRecord& record, const SpectrumOptions& options, SpectrumWorkspace::Impl& ws,
                   SpectrumResult& res, double& lowest_hz) {
  const std::string& src = record.source;
  lowest_hz = 0.0;
  DecayGrid g = start_analysis(record, options, res);
  const Signals signals = record.signals.topRows(g.n);

  // 1-4: detrend, normalise, window, FFT; keep every channel's complex spectrum.
  const int live_channels = record_spectra(signals, g, ws, res);

  // 5: band, noise floor, prominent peaks.
  band_limits(src, options, res, g);
  res.noise_floor = median_power(res.power, g.kmin, g.kmax, ws.band);
  // An unpadded (long) record: its detection power is the power itself (one bin per record
  // bin), and the scratch arrays are released as soon as used (memory, not speed, binds).
  const bool unpadded = g.m == g.n;
  if (unpadded) {
    std::vector<double>().swap(ws.band);
    ws.p.resize(0);
    ws.prefix.resize(0);
  } else {
    detection_power(res.power, g.pad, ws.prefix, ws.p);
  }
  const Eigen::VectorXd& p = unpadded ? res.power : ws.p;
  if (live_channels == 0 || !(p.segment(g.kmin, g.kmax - g.kmin + 1).maxCoeff() > 0.0))
    throw InputError(src + ": no peak above the noise floor: every channel is constant after detrending");
  find_valleys(p, g.kmin, g.kmax, ws.stack, ws.left_valley, ws.right_valley);
  const std::vector<Candidate> accepted =
      prominent_peaks(p, ws.left_valley, ws.right_valley, options, g.kmin, g.kmax, res);
  if (unpadded) {
    std::vector<int>().swap(ws.left_valley);
    std::vector<int>().swap(ws.right_valley);
    std::vector<ValleyEntry>().swap(ws.stack);
  }
  if (!accepted.empty()) lowest_hz = accepted.front().k * res.padded_bin_hz;
  check_detection(src, p, accepted, options, g, res);

  // 6-7: the local rational fit of the first modes + kExtraPeaks accepted peaks (the
  // extra ones may turn out to be lines or harmonics in step 8, and all of them enter
  // the bootstrap's time-domain model).
  constexpr int kExtraPeaks = 10;
  const int refined = std::min(static_cast<int>(accepted.size()), options.modes + kExtraPeaks);
  std::vector<PeakBand> bands;
  std::vector<ModalPeak> peaks;
  refine_peaks(accepted, refined, signals, p, options, g, ws, res, bands, peaks);

  // 9 (before 8, which uses its sigmas): the parametric bootstrap's model and noise level.
  std::vector<std::pair<double, double>> truth;
  if (options.bootstrap_replicas > 0 && refined > 0 && !unpadded) {  // an unpadded record's replicas need neither
    time_domain_model(signals, g.dt, peaks, ws.model, truth);
    residual_level(signals, ws);
  }

  // 8-9: the replicas of the peaks step 8 may need, which peaks are modes; if step 8
  // looked beyond the peaks bootstrapped: all of them, again.
  Classification cls;
  const int first = std::min(refined, options.modes + 2);
  bootstrap_sigmas(first, signals, options, g, bands, truth, ws, peaks, res);
  classify_peaks(peaks, refined, options, g.duration, res, cls);
  if (cls.examined > first) {
    bootstrap_sigmas(refined, signals, options, g, bands, truth, ws, peaks, res);
    classify_peaks(peaks, refined, options, g.duration, res, cls);
  }

  // The final checks.
  require_modes(src, peaks, cls, options, g, res);
  accept_modes(src, peaks, bands, cls, options, g, res);
}

}  // namespace

SpectrumResult analyse_spectrum(const VibrationRecord& record, const SpectrumOptions& options) {
  SpectrumWorkspace workspace;
  SpectrumResult result;
  analyse_spectrum(record, options, workspace, result);
  return result;
}

void analyse_spectrum(const VibrationRecord& record, const SpectrumOptions& options, SpectrumWorkspace& workspace,
                      SpectrumResult& res) {
  require_valid(options.validate());
  SpectrumWorkspace::Impl& ws = *workspace.impl_;
  const std::string& src = record.source;
  const int n = record.samples();
  const int channels = record.channels();
  const double dt = record.sample_interval;
  if (n < 16 || channels < 1 || !(dt > 0.0))
    throw InputError(src + ": record has " + std::to_string(n) + " samples and " + std::to_string(channels) +
                     " channels at dt = " + format_number(dt, 6) + " s, expected >= 16 samples, >= 1 channel, dt > 0");
  if (channels > kMaxSpectrumChannels) {
    const SpectrumCost cost = spectrum_cost(channels, n, options.bootstrap_replicas);
    throw InputError(src + ": " + std::to_string(channels) + " channels, expected at most " +
                     std::to_string(kMaxSpectrumChannels) + " (about " +
                     format_number(cost.seconds, 2) + " s and " + format_number(cost.bytes / 1048576.0, 2) +
                     " MiB here); analyse the channels that carry the vibration");
  }
  if (!record.signals.allFinite()) throw InputError(src + ": the record holds a NaN or infinite sample");
  // Amplitudes whose squares overflow (or underflow) a double (1e305: the channel's energy
  // would be inf and the channel taken for constant): analyse a copy with each such channel
  // divided by its largest magnitude. Every channel is normalised by its RMS (step 2), so
  // the result is the same but for rounding.
  {
    const Eigen::VectorXd peak = record.signals.cwiseAbs().colwise().maxCoeff().transpose();
    if (((peak.array() > 1e100) || (peak.array() > 0.0 && peak.array() < 1e-100)).any()) {
      VibrationRecord scaled = record;
      for (int c = 0; c < channels; ++c)
        if (peak[c] > 1e100 || (peak[c] > 0.0 && peak[c] < 1e-100)) scaled.signals.col(c) /= peak[c];
      analyse_spectrum(scaled, options, workspace, res);
      return;
    }
  }
  res.warnings.clear();
  res.clipped_channels.clear();
  res.excitation_times_s.clear();
  for (int c = 0; c < channels; ++c) {
    int at_max = 0, at_min = 0;
    if (!looks_clipped(record.signals.col(c), at_max, at_min)) continue;
    const std::string name = c < static_cast<int>(record.channel_names.size()) ? record.channel_names[static_cast<std::size_t>(c)]
                                                                                : "channel " + std::to_string(c + 1);
    res.clipped_channels.push_back(name);
    res.warnings.push_back(src + ": channel '" + name + "' looks clipped (saturated): " + std::to_string(at_max) +
                           " samples at its maximum " + format_number(record.signals.col(c).maxCoeff(), 6) + ", " +
                           std::to_string(at_min) + " at its minimum " + format_number(record.signals.col(c).minCoeff(), 6) +
                           " (flat tops); its harmonics are not taken as modes, but check the sensor's range");
  }
  const std::vector<std::string> record_warnings = res.warnings;
  double lowest_hz = 0.0;
  std::exception_ptr failure;
  try {
    analyse_decay(record, options, ws, res, lowest_hz);
  } catch (const InputError&) {
    if (!options.detect_excitations || !(lowest_hz > 0.0)) throw;
    failure = std::current_exception();
  }
  const std::vector<Excitation> ex =
      options.detect_excitations && lowest_hz > 0.0 ? find_excitations(record, lowest_hz) : std::vector<Excitation>{};
  if (ex.empty()) {
    if (failure) std::rethrow_exception(failure);
    res.warnings.insert(res.warnings.begin(), record_warnings.begin(), record_warnings.end());
    return;
  }
  std::string times;
  for (const auto& e : ex)
    times += (times.empty() ? "" : ", ") + format_number(e.time_s, 6) + " s ('" + e.channel + "' energy x" + format_number(e.energy_ratio, 6) + ")";
  const Excitation& last = ex.back();
  VibrationRecord segment;
  segment.source = src;
  segment.channel_names = record.channel_names;
  segment.sample_interval = dt;
  segment.start_time = record.start_time + last.decay_from_index * dt;
  segment.signals = record.signals.bottomRows(n - last.decay_from_index);
  const double needed = options.min_cycles / lowest_hz;
  if (segment.samples() < 16 || segment.duration() < needed)
    throw InputError(src + ": a later excitation at t = " + times + ": the free decay after the last one, from " +
                     format_number(last.decay_from_s, 6) + " s, lasts " + format_number(segment.duration(), 6) + " s, expected >= " +
                     format_number(needed, 6) + " s (" + format_number(options.min_cycles, 6) + " periods of " + format_number(lowest_hz, 6) +
                     " Hz); cut the record to one free decay or tap once");
  try {
    analyse_decay(segment, options, ws, res, lowest_hz);
  } catch (const FewerModesError& e) {
    throw FewerModesError(src + ": analysing the last free decay (from " + format_number(last.decay_from_s, 6) +
                              " s, after an excitation at t = " + times + "): " + e.what(),
                          e.found_hz, e.band_max_hz, e.nyquist_hz);
  } catch (const InputError& e) {
    throw InputError(src + ": analysing the last free decay (from " + format_number(last.decay_from_s, 6) +
                     " s, after an excitation at t = " + times + "): " + e.what());
  }
  for (const auto& e : ex) res.excitation_times_s.push_back(e.time_s);
  std::vector<std::string> w = record_warnings;
  w.push_back(src + ": the record holds a later excitation at t = " + times +
              " (a second tap, or the record starts before the tap): analysed the last free decay, from " +
              format_number(last.decay_from_s, 6) + " s (" + format_number(segment.duration(), 6) + " of " + format_number(record.duration(), 6) + " s)");
  w.insert(w.end(), res.warnings.begin(), res.warnings.end());
  res.warnings = w;
}

}  // namespace magmas::identification
