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

namespace magmas::identification {
namespace {


using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;

/// RAII owner of an FFTW r2c plan and its aligned buffers. FFTW's planner is not
/// thread-safe (its execution is): plan creation is serialised by a mutex.
class RealFft {
 public:
  explicit RealFft(int n) : n_(n) {
    in_ = fftw_alloc_real(static_cast<std::size_t>(n));
    out_ = fftw_alloc_complex(static_cast<std::size_t>(n / 2 + 1));
    if (in_ == nullptr || out_ == nullptr) throw NumericalError("FFTW: cannot allocate " + std::to_string(n) + " points");
    static std::mutex planner_mutex;
    std::lock_guard<std::mutex> lock(planner_mutex);
    plan_ = fftw_plan_dft_r2c_1d(n, in_, out_, FFTW_ESTIMATE);
    if (plan_ == nullptr) throw NumericalError("FFTW: cannot plan a real FFT of " + std::to_string(n) + " points");
  }
  ~RealFft() {
    if (plan_ != nullptr) fftw_destroy_plan(plan_);
    fftw_free(in_);
    fftw_free(out_);
  }
  RealFft(const RealFft&) = delete;
  RealFft& operator=(const RealFft&) = delete;
  int size() const { return n_; }
  double* input() { return in_; }
  void execute() { fftw_execute(plan_); }
  cd output(int k) const { return {out_[k][0], out_[k][1]}; }

 private:
  int n_;
  double* in_ = nullptr;
  fftw_complex* out_ = nullptr;
  fftw_plan plan_ = nullptr;
};

/// RAII owner of an FFTW c2r plan (the inverse of RealFft, unnormalised: x_j =
/// sum_k X_k e^{+2 pi i j k / n} over the full Hermitian spectrum).
class InverseRealFft {
 public:
  explicit InverseRealFft(int n) : n_(n) {
    in_ = fftw_alloc_complex(static_cast<std::size_t>(n / 2 + 1));
    out_ = fftw_alloc_real(static_cast<std::size_t>(n));
    if (in_ == nullptr || out_ == nullptr) throw NumericalError("FFTW: cannot allocate " + std::to_string(n) + " points");
    static std::mutex planner_mutex;
    std::lock_guard<std::mutex> lock(planner_mutex);
    plan_ = fftw_plan_dft_c2r_1d(n, in_, out_, FFTW_ESTIMATE);
    if (plan_ == nullptr) throw NumericalError("FFTW: cannot plan an inverse real FFT of " + std::to_string(n) + " points");
  }
  ~InverseRealFft() {
    if (plan_ != nullptr) fftw_destroy_plan(plan_);
    fftw_free(in_);
    fftw_free(out_);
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

/// Natural frequency (rad/s) and damping ratio of the pole pair of z^2 + a1 z + a2,
/// with the window's decay rate removed, and the Jacobian d(omega_n, zeta)/d(a1, a2).
struct PoleMap {
  bool ok = false;
  double omega_n = 0.0, zeta = 0.0, omega_d = 0.0;
  Eigen::Matrix2d jacobian = Eigen::Matrix2d::Zero();
};

PoleMap pole_map(double a1, double a2, double dt, double window_rate) {
  PoleMap m;
  const double disc = 4.0 * a2 - a1 * a1;
  if (!(a2 > 0.0) || !(disc > 0.0)) return m;
  const double theta = std::atan2(0.5 * std::sqrt(disc), -0.5 * a1);  // arg z, in (0, pi)
  const double sin_t = std::sin(theta);
  const double re = std::log(a2) / (2.0 * dt) + window_rate;  // Re s (mode only)
  const double im = theta / dt;                                // Im s = omega_d
  const double wn = std::hypot(re, im);
  if (!(wn > 0.0) || !(sin_t > 0.0)) return m;
  const double dre_da1 = 0.0, dre_da2 = 1.0 / (2.0 * a2 * dt);
  const double dim_da1 = 1.0 / (2.0 * std::sqrt(a2) * sin_t) / dt;
  const double dim_da2 = -(a1 / 4.0) * std::pow(a2, -1.5) / sin_t / dt;
  const double dwn_da1 = (re * dre_da1 + im * dim_da1) / wn, dwn_da2 = (re * dre_da2 + im * dim_da2) / wn;
  m.ok = true;
  m.omega_n = wn;
  m.omega_d = im;
  m.zeta = -re / wn;
  m.jacobian << dwn_da1, dwn_da2, -(dre_da1 * wn - re * dwn_da1) / (wn * wn), -(dre_da2 * wn - re * dwn_da2) / (wn * wn);
  return m;
}

struct ValleyEntry {
  int idx, seg_arg;  // seg_arg: arg-min of P over (previous entry, idx]
};

/// Steps 1-4 for every channel of `signals` (n x C): detrend, normalise by the RMS,
/// window, zero-pad to fft.size(), r2c FFT into `spectra` (bins x C). Returns the number
/// of channels that are not constant after detrending (a constant one gets a zero spectrum).
int channel_spectra(const Eigen::MatrixXd& signals, const Eigen::VectorXd& window, RealFft& fft,
                    Eigen::MatrixXcd& spectra) {
  const int n = static_cast<int>(signals.rows()), channels = static_cast<int>(signals.cols());
  const int m = fft.size(), bins = m / 2 + 1;
  spectra.resize(bins, channels);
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
    if (!(rms > 0.0)) {
      spectra.col(c).setZero();  // a constant channel carries no vibration
      continue;
    }
    ++live_channels;
    for (int i = 0; i < n; ++i) in[i] *= window[i] / rms;
    std::fill(in + n, in + m, 0.0);
    fft.execute();
    for (int k = 0; k < bins; ++k) spectra(k, c) = fft.output(k);
  }
  return live_channels;
}

/// The padded bins of one peak's local fit (step 6), chosen on the record's spectrum
/// and reused unchanged for the bootstrap replicas.
struct PeakBand {
  int k0 = 0;      // the raw power maximum
  int lo = 0, hi = 0;  // fit band, padded bins
  int hl = 0, hr = 0;  // half-power half widths, padded bins
};

/// Step 6-7 on one band of `spectra` (bins x C of an n-sample record, FFT length m):
/// frequency, damping and the local-fit sigmas (see the header), or the fallback.
ModalPeak fit_peak(const Eigen::MatrixXcd& spectra, const PeakBand& b, int n, int m, double dt, double window_rate) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  const int channels = static_cast<int>(spectra.cols());
  const int bins = static_cast<int>(spectra.rows());
  const double padded_bin_hz = 1.0 / (m * dt);
  const double pad = static_cast<double>(m) / n;
  // With W(u) = (1 - z_w u)^2 the windowed residual line of the detrend (a double pole
  // at z_w = exp(-dt/tau), known) and D(u) = 1 + a1 u + a2 u^2 the mode, X = N/D + L/W,
  // hence X W D = P(v) + u^N Q(v), deg P = deg Q = 3 (+ kExtraDegree in P), linear in
  // (a1, a2) and the polynomial coefficients. P and Q are written in the
  // well-conditioned local variable v = (u - u_0)/h over the fit band with complex
  // coefficients (a superset of the exact real-coefficient model); the extra degree
  // absorbs the slowly varying tails of the neighbouring modes.
  constexpr int kExtraDegree = 1;
  constexpr int kDegP = 3 + kExtraDegree, kDegQ = 3;
  const int per_channel = 2 * (kDegP + 1) + 2 * (kDegQ + 1);
  const int unknowns = 2 + per_channel * channels;
  const cd zw = std::exp(-window_rate * dt);
  const int lo = b.lo, hi = b.hi, nb = hi - lo + 1;
  ModalPeak peak;
  peak.peak_frequency_hz = b.k0 * padded_bin_hz;
  PoleMap pm;
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  if (2 * nb * channels > unknowns) {
    const cd u_lo = std::polar(1.0, -kTwoPi * lo / m), u_hi = std::polar(1.0, -kTwoPi * hi / m);
    const cd u0 = std::polar(1.0, -kTwoPi * 0.5 * (lo + hi) / m);
    const double hv = std::max(0.5 * std::abs(u_hi - u_lo), 1e-300);
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(2 * nb * channels, unknowns);
    Eigen::VectorXd y(2 * nb * channels);
    int row = 0;
    for (int c = 0; c < channels; ++c)
      for (int k = lo; k <= hi; ++k, row += 2) {
        const cd u = std::polar(1.0, -kTwoPi * k / m);
        const cd un = std::polar(1.0, -kTwoPi * static_cast<double>((static_cast<long long>(k) * n) % m) / m);  // u^N, exact phase
        const cd v = (u - u0) / hv;
        const cd xw = spectra(k, c) * (1.0 - zw * u) * (1.0 - zw * u);
        auto put = [&](int col, cd value) {
          a(row, col) = value.real();
          a(row + 1, col) = value.imag();
        };
        put(0, xw * u);
        put(1, xw * u * u);
        int col = 2 + per_channel * c;
        cd vj = 1.0;
        for (int j = 0; j <= kDegP; ++j, vj *= v) {
          put(col++, -vj);
          put(col++, -cd(0.0, 1.0) * vj);
        }
        vj = un;
        for (int j = 0; j <= kDegQ; ++j, vj *= v) {
          put(col++, -vj);
          put(col++, -cd(0.0, 1.0) * vj);
        }
        y[row] = -xw.real();
        y[row + 1] = -xw.imag();
      }
    Eigen::VectorXd scale = a.colwise().norm().transpose();
    for (int j = 0; j < unknowns; ++j)
      if (!(scale[j] > 0.0)) scale[j] = 1.0;
    const Eigen::MatrixXd as = a * scale.cwiseInverse().asDiagonal();
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(as);
    if (qr.rank() == unknowns) {
      const Eigen::VectorXd theta = scale.cwiseInverse().asDiagonal() * qr.solve(y);
      const double dof = std::max(1, 2 * nb * channels - unknowns);
      const double s2 = (a * theta - y).squaredNorm() / dof;
      const Eigen::MatrixXd rinv = qr.matrixR().topLeftCorner(unknowns, unknowns).triangularView<Eigen::Upper>().solve(
          Eigen::MatrixXd::Identity(unknowns, unknowns));
      const Eigen::MatrixXd cov_scaled = qr.colsPermutation() * (rinv * rinv.transpose()) * qr.colsPermutation().transpose();
      cov = s2 * pad * (scale.head(2).cwiseInverse().asDiagonal() * cov_scaled.topLeftCorner(2, 2) *
                        scale.head(2).cwiseInverse().asDiagonal());
      pm = pole_map(theta[0], theta[1], dt, window_rate);
    }
  }
  const double f_lo = lo * padded_bin_hz, f_hi = hi * padded_bin_hz;
  if (pm.ok && pm.omega_d / kTwoPi >= f_lo && pm.omega_d / kTwoPi <= f_hi && pm.zeta > -0.05 && pm.zeta < 1.0) {
    const Eigen::Matrix2d c2 = pm.jacobian * cov * pm.jacobian.transpose();
    peak.frequency_hz = pm.omega_n / kTwoPi;
    peak.damped_frequency_hz = pm.omega_d / kTwoPi;
    peak.damping_ratio = pm.zeta;
    peak.frequency_sigma_hz = std::sqrt(std::max(0.0, c2(0, 0))) / kTwoPi;
    peak.damping_sigma = std::sqrt(std::max(0.0, c2(1, 1)));
  } else {
    // Fallback (the local model does not hold, e.g. two modes within the band):
    // parabola on log power for the frequency, half-power bandwidth for the damping,
    // uncertainties of one padded bin and of the bandwidth's resolution.
    const int k0 = std::clamp(b.k0, 1, bins - 2);
    auto power = [&](int k) { return std::max(spectra.row(k).cwiseAbs2().sum(), 1e-300); };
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
  return peak;
}

/// The time-domain model of a record for the bootstrap (step 9): per channel, a line
/// plus one damped sinusoid exp(s_i t) (C cos + S sin) per peak, s_i = -a_i + i w_i
/// shared by the channels. Start: the peaks' poles, linear least squares for the
/// coefficients; then Gauss-Newton on all of them jointly (variable-projection
/// quality: the poles at the time-domain least-squares optimum). Why: with the poles
/// of step 6, off by their own error, a strong mode leaves a residual of Lorentzian
/// tails well above the noise around it, which the bootstrap would count as noise.
/// Normal equations on scaled columns (nearly orthogonal); the basis is generated by
/// a complex recursion, one multiplication per sample and peak. Returns the fitted
/// signals (n x C) in `model` and the model's natural frequency (Hz) and damping ratio
/// per peak in `truth` (the bootstrap's truth).
void time_domain_model(const Eigen::MatrixXd& signals, double dt, const std::vector<ModalPeak>& peaks,
                       Eigen::MatrixXd& model, std::vector<std::pair<double, double>>& truth) {
  const int n = static_cast<int>(signals.rows()), channels = static_cast<int>(signals.cols());
  const int p = static_cast<int>(peaks.size()), cols = 2 + 2 * p;
  std::vector<double> decay(static_cast<std::size_t>(p)), omega(static_cast<std::size_t>(p));
  for (int i = 0; i < p; ++i) {
    const auto& pk = peaks[static_cast<std::size_t>(i)];
    decay[static_cast<std::size_t>(i)] = std::max(0.0, pk.damping_ratio) * 2.0 * kPi * pk.frequency_hz;
    omega[static_cast<std::size_t>(i)] = 2.0 * kPi * pk.damped_frequency_hz;
  }
  // visit(sample, basis row, z_i = exp(s_i t_k)) for every sample.
  auto basis = [&](auto&& visit) {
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
  };
  auto solve_scaled = [](const Eigen::MatrixXd& ata, const Eigen::MatrixXd& atb) {
    const Eigen::VectorXd d = ata.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    return Eigen::MatrixXd(d.asDiagonal() *
                           Eigen::ColPivHouseholderQR<Eigen::MatrixXd>(d.asDiagonal() * ata * d.asDiagonal())
                               .solve(d.asDiagonal() * atb));
  };
  Eigen::MatrixXd coef;  // cols x channels
  {
    Eigen::MatrixXd ata = Eigen::MatrixXd::Zero(cols, cols), atx = Eigen::MatrixXd::Zero(cols, channels);
    basis([&](int k, const Eigen::VectorXd& row) {
      ata.selfadjointView<Eigen::Lower>().rankUpdate(row);
      atx.noalias() += row * signals.row(k);
    });
    ata = ata.selfadjointView<Eigen::Lower>();
    coef = solve_scaled(ata, atx);
  }
  auto residual_ss = [&]() {
    double ss = 0.0;
    basis([&](int k, const Eigen::VectorXd& row) { ss += (signals.row(k) - row.transpose() * coef).squaredNorm(); });
    return ss;
  };
  // Gauss-Newton: unknowns [coef(:, 0); ...; coef(:, C-1); a_1, w_1, ...], the
  // derivatives d/da_i = -t (C Re z + S Im z), d/dw_i = t (S Re z - C Im z).
  const int q = cols * channels + 2 * p;
  constexpr int kGaussNewtonIterations = 2;
  double ss = residual_ss();
  for (int iter = 0; iter < kGaussNewtonIterations && p > 0; ++iter) {
    Eigen::MatrixXd jtj = Eigen::MatrixXd::Zero(q, q);
    Eigen::VectorXd jtr = Eigen::VectorXd::Zero(q);
    Eigen::VectorXd jrow(q);
    basis([&](int k, const Eigen::VectorXd& row) {
      const double t = k * dt;
      for (int c = 0; c < channels; ++c) {
        jrow.setZero();
        jrow.segment(c * cols, cols) = row;
        for (int i = 0; i < p; ++i) {
          const double cc = coef(2 + 2 * i, c), sc = coef(3 + 2 * i, c);
          const double re = row[2 + 2 * i], im = row[3 + 2 * i];
          jrow[cols * channels + 2 * i] = -t * (cc * re + sc * im);
          jrow[cols * channels + 2 * i + 1] = t * (sc * re - cc * im);
        }
        const double r = signals(k, c) - row.dot(coef.col(c));
        jtj.selfadjointView<Eigen::Lower>().rankUpdate(jrow);
        jtr.noalias() += r * jrow;
      }
    });
    jtj = jtj.selfadjointView<Eigen::Lower>();
    const Eigen::VectorXd delta = solve_scaled(jtj, jtr);
    if (!delta.allFinite()) break;
    const Eigen::MatrixXd coef_old = coef;
    const std::vector<double> decay_old = decay, omega_old = omega;
    for (int c = 0; c < channels; ++c) coef.col(c) += delta.segment(c * cols, cols);
    for (int i = 0; i < p; ++i) {
      decay[static_cast<std::size_t>(i)] += delta[cols * channels + 2 * i];
      omega[static_cast<std::size_t>(i)] += delta[cols * channels + 2 * i + 1];
    }
    const double ss_new = residual_ss();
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
  model.resize(n, channels);
  basis([&](int k, const Eigen::VectorXd& row) { model.row(k).noalias() = row.transpose() * coef; });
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
std::uint64_t record_seed(const Eigen::MatrixXd& signals, std::uint64_t seed) {
  std::uint64_t h = 1469598103934665603ull ^ seed;
  const auto* bytes = reinterpret_cast<const unsigned char*>(signals.data());
  const std::size_t size = static_cast<std::size_t>(signals.size()) * sizeof(double);
  for (std::size_t i = 0; i < size; ++i) h = (h ^ bytes[i]) * 1099511628211ull;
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
  Eigen::MatrixXcd spectra;      // bins x channels
  Eigen::MatrixXcd replica_spectra;
  Eigen::MatrixXd model, replica;  // the bootstrap's time-domain model and one replica, n x channels
  Eigen::MatrixXd residual_magnitude;  // |DFT| / n of the model's residual, n/2 + 1 x channels
  std::unique_ptr<RealFft> short_fft;  // unpadded, length n
  std::unique_ptr<InverseRealFft> short_inverse;
  Eigen::VectorXd window, p, prefix;
  std::vector<double> band;
  std::vector<int> left_valley, right_valley;
  std::vector<ValleyEntry> stack;
};

SpectrumWorkspace::SpectrumWorkspace() : impl_(std::make_unique<Impl>()) {}
SpectrumWorkspace::~SpectrumWorkspace() = default;
SpectrumWorkspace::SpectrumWorkspace(SpectrumWorkspace&&) noexcept = default;
SpectrumWorkspace& SpectrumWorkspace::operator=(SpectrumWorkspace&&) noexcept = default;

void SpectrumOptions::validate() const {
  auto bad = [](const std::string& name, double v, const std::string& expected) {
    throw InputError("spectrum option " + name + " = " + format_number(v, 6) + ", expected " + expected);
  };
  if (modes < 1 || modes > 30) bad("modes", modes, "1..30");
  if (!(min_frequency >= 0.0) || !std::isfinite(min_frequency)) bad("min_frequency", min_frequency, ">= 0 Hz");
  if (!(max_frequency >= 0.0) || !std::isfinite(max_frequency)) bad("max_frequency", max_frequency, ">= 0 Hz (0: 0.8 Nyquist)");
  if (max_frequency > 0.0 && max_frequency <= min_frequency) bad("max_frequency", max_frequency, "> min_frequency");
  if (!(window_end > 0.0 && window_end <= 1.0)) bad("window_end", window_end, "in (0, 1]");
  if (pad_factor < 1 || pad_factor > 64) bad("pad_factor", pad_factor, "1..64");
  if (!(noise_floor_factor >= 1.0) || !std::isfinite(noise_floor_factor)) bad("noise_floor_factor", noise_floor_factor, ">= 1");
  if (!(prominence_factor > 1.0) || !std::isfinite(prominence_factor)) bad("prominence_factor", prominence_factor, "> 1");
  if (fit_half_width < 2 || fit_half_width > 1000) bad("fit_half_width", fit_half_width, "2..1000");
  if (!(min_cycles > 0.0) || !std::isfinite(min_cycles)) bad("min_cycles", min_cycles, "> 0");
  if (!(min_decay >= 0.0 && min_decay < 1.0)) bad("min_decay", min_decay, "in [0, 1)");
  if (bootstrap_replicas < 0 || bootstrap_replicas > 1000) bad("bootstrap_replicas", bootstrap_replicas, "0..1000");
  for (double f : predicted_modes_hz)
    if (!(f > 0.0) || !std::isfinite(f)) bad("predicted_modes_hz[]", f, "> 0 Hz");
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
  // channel itself. Prefix sums of the squares: window energies in O(1).
  const int series = 2 * channels;
  Eigen::MatrixXd prefix(n + 1, series);
  for (int c = 0; c < channels; ++c) {
    const double mean = record.signals.col(c).mean();
    prefix(0, 2 * c) = prefix(0, 2 * c + 1) = 0.0;
    for (int k = 0; k < n; ++k) {
      prefix(k + 1, 2 * c) = prefix(k, 2 * c) + std::pow(record.signals(k, c) - mean, 2);
      const double d = k > 0 ? record.signals(k, c) - record.signals(k - 1, c) : 0.0;
      prefix(k + 1, 2 * c + 1) = prefix(k, 2 * c + 1) + d * d;
    }
  }
  std::vector<double> lowest(static_cast<std::size_t>(series), std::numeric_limits<double>::infinity());
  int segment_start = 0;
  for (int start = 0; start + w <= n; start += hop) {
    if (start < segment_start) continue;
    int best_c = -1;
    double best_ratio = 0.0;
    for (int c = 0; c < series; ++c) {
      const double e = (prefix(start + w, c) - prefix(start, c)) / w;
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
          std::min(lowest[static_cast<std::size_t>(c)], (prefix(start + w, c) - prefix(start, c)) / w);
  }
  return found;
}

namespace {

/// analyse_spectrum on the whole of `record` (no excitation check). `lowest_hz` gets the
/// lowest prominent peak's frequency as soon as it is known (0: none), also when a
/// later step throws.
void analyse_decay(const VibrationRecord& record, const SpectrumOptions& options, SpectrumWorkspace::Impl& ws,
                   SpectrumResult& res, double& lowest_hz) {
  const std::string& src = record.source;
  const int n = record.samples();
  const int channels = record.channels();
  const double dt = record.sample_interval;
  lowest_hz = 0.0;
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
  int m = 1;
  while (m < options.pad_factor * n) m *= 2;
  const int bins = m / 2 + 1;
  const double pad = static_cast<double>(m) / n;  // actual oversampling of the spectrum
  res.window_decay_rate = window_rate;
  res.bin_width_hz = 1.0 / duration;
  res.padded_bin_hz = 1.0 / (m * dt);

  // 1-4: detrend, normalise, window, FFT; keep every channel's complex spectrum.
  if (!ws.fft || ws.fft->size() != m) ws.fft = std::make_unique<RealFft>(m);
  RealFft& fft = *ws.fft;
  Eigen::VectorXd& window = ws.window;
  window.resize(n);
  for (int i = 0; i < n; ++i) window[i] = std::exp(-window_rate * i * dt);
  const int live_channels = channel_spectra(record.signals, window, fft, ws.spectra);
  const Eigen::MatrixXcd& spectra = ws.spectra;
  res.frequency_hz.resize(bins);
  for (int k = 0; k < bins; ++k) res.frequency_hz[k] = k * res.padded_bin_hz;
  res.power.resize(bins);
  res.power.noalias() = spectra.cwiseAbs2().rowwise().sum();
  // 5: band, noise floor, prominent peaks.
  const double nyquist = 0.5 / dt;
  const double fmax = options.max_frequency > 0.0 ? std::min(options.max_frequency, nyquist) : 0.8 * nyquist;
  const int kmin = std::max(static_cast<int>(std::ceil(3.0 * pad)),
                            static_cast<int>(std::ceil(options.min_frequency / res.padded_bin_hz)));
  const int kmax = std::min(bins - 3, static_cast<int>(std::floor(fmax / res.padded_bin_hz)));
  if (kmax - kmin < 8)
    throw InputError(src + ": record too short to resolve the modes: " + format_number(duration, 6) + " s gives bins of " +
                     format_number(res.bin_width_hz, 6) + " Hz, leaving " + std::to_string(std::max(0, kmax - kmin)) +
                     " bins in the band " + format_number(kmin * res.padded_bin_hz, 6) + " .. " + format_number(fmax, 6) + " Hz");
  {
    std::vector<double>& band = ws.band;
    band.assign(res.power.data() + kmin, res.power.data() + kmax + 1);
    auto mid = band.begin() + static_cast<std::ptrdiff_t>(band.size() / 2);
    std::nth_element(band.begin(), mid, band.end());
    res.noise_floor = *mid;
  }
  // Detection runs on the power averaged over one record bin (pad padded bins): this
  // fills the nulls between a rectangular window's sinc sidelobes (which would
  // otherwise look like prominent peaks) and the interpolation wiggles of zero padding,
  // while a mode's main lobe (>= 2 record bins wide) keeps its shape.
  Eigen::VectorXd& p = ws.p;
  p.resize(bins);
  {
    const int w = std::max(1, static_cast<int>(std::lround(pad)));
    const int h0 = w / 2;
    Eigen::VectorXd& prefix = ws.prefix;
    prefix.resize(bins + 1);
    prefix[0] = 0.0;
    for (int k = 0; k < bins; ++k) prefix[k + 1] = prefix[k] + res.power[k];
    for (int k = 0; k < bins; ++k) {
      const int a = std::max(0, k - h0), b = std::min(bins, k - h0 + w);
      p[k] = (prefix[b] - prefix[a]) / (b - a);
    }
  }
  if (live_channels == 0 || !(p.segment(kmin, kmax - kmin + 1).maxCoeff() > 0.0))
    throw InputError(src + ": no peak above the noise floor: every channel is constant after detrending");

  struct Candidate {
    int k, left_valley, right_valley;
    double prominence;
  };
  std::vector<Candidate> accepted;
  // Valleys in linear time: for every bin, the arg-minimum of P between it and the
  // nearest strictly higher bin on each side (or the band edge), by a monotonic stack
  // whose entries carry the minimum of the segment they close (a naive walk is
  // quadratic: every noise wiggle on a long tail walks to the band's end).
  std::vector<int>& left_valley = ws.left_valley;
  std::vector<int>& right_valley = ws.right_valley;
  left_valley.assign(static_cast<std::size_t>(bins), -1);
  right_valley.assign(static_cast<std::size_t>(bins), -1);
  {
    std::vector<ValleyEntry>& stack = ws.stack;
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
  if (!accepted.empty()) lowest_hz = accepted.front().k * res.padded_bin_hz;
  // Power below the band (under 3 periods in the record) means the record is too short
  // for the lowest modes: say so rather than "no peak" or "fewer peaks".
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

  // 6-7: the local rational fit of the first modes + kExtraPeaks accepted peaks (the
  // extra ones may turn out to be lines or harmonics in step 8, and all of them enter
  // the bootstrap's time-domain model).
  constexpr int kExtraPeaks = 10;
  const int refined = std::min(static_cast<int>(accepted.size()), options.modes + kExtraPeaks);
  const Eigen::VectorXd& raw = res.power;
  std::vector<PeakBand> bands;
  std::vector<ModalPeak> peaks;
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
    ModalPeak peak = fit_peak(spectra, b, n, m, dt, window_rate);
    peak.peak_to_floor = p[cand.k] / std::max(res.noise_floor, 1e-300);
    peak.prominence = cand.prominence;
    bands.push_back(b);
    peaks.push_back(peak);
  }

  // 9 (before 8, which uses its sigmas): the parametric bootstrap.
  std::vector<std::pair<double, double>> truth;
  if (options.bootstrap_replicas > 0 && refined > 0) {
    time_domain_model(record.signals, dt, peaks, ws.model, truth);
    // The replicas' noise is Gaussian with the residual's spectral level, bin by bin
    // (coloured noise), not white noise of the residual's RMS: a mode that was not
    // refined (too weak or too damped to be a prominent peak) stays in the residual,
    // and as white noise it would flood every peak's band. The level is a running
    // median of |R_k| over +-kLevelHalfWidth unpadded bins (x 1.2011: median to RMS of a
    // Rayleigh magnitude): the residual of a refined mode whose pole is off by its
    // error is narrow (a few bins at the mode) and would otherwise be counted as noise
    // exactly where it matters.
    Eigen::MatrixXd& magnitude = ws.residual_magnitude;
    const int half_bins = n / 2 + 1;
    magnitude.resize(half_bins, channels);
    if (!ws.short_fft || ws.short_fft->size() != n) ws.short_fft = std::make_unique<RealFft>(n);
    if (!ws.short_inverse || ws.short_inverse->size() != n) ws.short_inverse = std::make_unique<InverseRealFft>(n);
    for (int c = 0; c < channels; ++c) {
      double* in = ws.short_fft->input();
      for (int i = 0; i < n; ++i) in[i] = record.signals(i, c) - ws.model(i, c);
      ws.short_fft->execute();
      std::vector<double> abs_r(static_cast<std::size_t>(half_bins));
      for (int k = 0; k < half_bins; ++k) abs_r[static_cast<std::size_t>(k)] = std::abs(ws.short_fft->output(k)) / n;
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
  // The replicas for peaks 0 .. count-1 (their fits dominate the cost: only those that
  // step 8 may need are done first).
  auto bootstrap = [&](int count) {
    if (options.bootstrap_replicas <= 0 || count <= 0) return;
    const int half_bins = n / 2 + 1;
    const Eigen::MatrixXd& magnitude = ws.residual_magnitude;
    std::mt19937_64 rng(record_seed(record.signals, options.bootstrap_seed));
    std::normal_distribution<double> normal(0.0, 1.0);
    const int r = options.bootstrap_replicas;
    Eigen::MatrixXd f(r, count), z(r, count);
    ws.replica.resize(n, channels);
    for (int rep = 0; rep < r; ++rep) {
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
      channel_spectra(ws.replica, window, fft, ws.replica_spectra);
      for (int j = 0; j < count; ++j) {
        const ModalPeak q = fit_peak(ws.replica_spectra, bands[static_cast<std::size_t>(j)], n, m, dt, window_rate);
        f(rep, j) = q.frequency_hz;
        z(rep, j) = q.damping_ratio;
      }
    }
    // 2 sigma as the bootstrap-t interval: the replicas' variance has r - 1 degrees of
    // freedom, so the Gaussian 2 is replaced by Student's t quantile at 97.72 %
    // (Cornish-Fisher: t = z + (z^3 + z) / (4 nu) + (5 z^5 + 16 z^3 + 3 z) / (96 nu^2)).
    const double nu = std::max(1, r - 1);
    const double t_over_z = (2.0 + 10.0 / (4.0 * nu) + 294.0 / (96.0 * nu * nu)) / 2.0;
    for (int j = 0; j < count; ++j) {
      auto& pk = peaks[static_cast<std::size_t>(j)];
      // Replicas whose local fit failed (the fallback) or locked onto something else are
      // outliers that would dominate a plain variance: drop those beyond 5 robust sigmas
      // (1.4826 x the median absolute deviation) of the median, then mean and variance.
      auto sigma = [&](const Eigen::VectorXd& v, double model_value) {
        std::vector<double> x(v.data(), v.data() + v.size());
        auto median = [](std::vector<double> y) {
          const auto mid = y.begin() + static_cast<std::ptrdiff_t>(y.size() / 2);
          std::nth_element(y.begin(), mid, y.end());
          return *mid;
        };
        const double med = median(x);
        std::vector<double> dev(x.size());
        for (std::size_t i = 0; i < x.size(); ++i) dev[i] = std::abs(x[i] - med);
        const double robust = 1.4826 * median(dev);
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
      };
      pk.frequency_sigma_hz = t_over_z * sigma(f.col(j), truth[static_cast<std::size_t>(j)].first);
      pk.damping_sigma = t_over_z * sigma(z.col(j), truth[static_cast<std::size_t>(j)].second);
    }
    res.bootstrap_replicas = r;
  };

  // 8: which peaks are modes.
  std::vector<int> modes_idx, lines_idx;
  std::string discarded;
  int examined = 0;  // peaks 0 .. examined-1 were looked at
  auto near_prediction = [&](const ModalPeak& pk) {
    for (double fp : options.predicted_modes_hz)
      if (std::abs(pk.frequency_hz - fp) <= std::max(3.0 * pk.frequency_sigma_hz, 2.0 * res.bin_width_hz)) return true;
    return false;
  };
  auto classify = [&]() {
  modes_idx.clear();
  lines_idx.clear();
  discarded.clear();
  res.lines_hz.clear();
  res.harmonics_hz.clear();
  examined = 0;
  for (int j = 0; j < refined && static_cast<int>(modes_idx.size()) < options.modes; ++j) {
    examined = j + 1;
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
    bool harmonic = false;
    std::vector<int> lower = modes_idx;
    lower.insert(lower.end(), lines_idx.begin(), lines_idx.end());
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
      if (std::abs(pk.damped_frequency_hz - k * base.damped_frequency_hz) <= tol && !near_prediction(pk)) {
        res.harmonics_hz.push_back(pk.frequency_hz);
        discarded += (discarded.empty() ? "" : "; ") + format_number(pk.frequency_hz, 6) + " Hz = " + std::to_string(k) + " x " +
                     format_number(base.damped_frequency_hz, 6) + " Hz (a harmonic, not a mode)";
        harmonic = true;
        break;
      }
    }
    if (!harmonic) modes_idx.push_back(j);
  }
  };
  const int first = std::min(refined, options.modes + 2);
  bootstrap(first);
  classify();
  if (examined > first) {  // step 8 looked beyond the peaks bootstrapped: all of them, again
    bootstrap(refined);
    classify();
  }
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
  if (!discarded.empty()) res.warnings.push_back(src + ": peaks that are not modes: " + discarded);
  const double cycles_needed = options.min_cycles / duration;
  for (int i : modes_idx) {
    const ModalPeak& peak = peaks[static_cast<std::size_t>(i)];
    if (peak.frequency_hz < cycles_needed || bands[static_cast<std::size_t>(i)].k0 < 3 * pad)
      throw InputError(src + ": record too short to resolve the mode at " + format_number(peak.frequency_hz, 6) + " Hz: " +
                       format_number(duration, 6) + " s holds " + format_number(peak.frequency_hz * duration, 6) + " periods, expected >= " +
                       format_number(options.min_cycles, 6) + " (and the peak beyond 3 bins of 1/T = " + format_number(res.bin_width_hz, 6) +
                       " Hz)");
    res.peaks.push_back(peak);
  }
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
  options.validate();
  SpectrumWorkspace::Impl& ws = *workspace.impl_;
  const std::string& src = record.source;
  const int n = record.samples();
  const int channels = record.channels();
  const double dt = record.sample_interval;
  if (n < 16 || channels < 1 || !(dt > 0.0))
    throw InputError(src + ": record has " + std::to_string(n) + " samples and " + std::to_string(channels) +
                     " channels at dt = " + format_number(dt, 6) + " s, expected >= 16 samples, >= 1 channel, dt > 0");
  if (!record.signals.allFinite()) throw InputError(src + ": the record holds a NaN or infinite sample");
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
