#include "magmas/identification/spectrum.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <memory>
#include <mutex>
#include <numbers>
#include <sstream>

#include <Eigen/QR>

#include "magmas/core/error.hpp"
#include "format.hpp"

namespace magmas::identification {
namespace {

using detail::num;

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

}  // namespace

/// Every large buffer of analyse_spectrum (see SpectrumWorkspace in the header).
struct SpectrumWorkspace::Impl {
  std::unique_ptr<RealFft> fft;  // re-planned when the FFT length changes
  Eigen::MatrixXcd spectra;      // bins x channels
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
    throw InputError("spectrum option " + name + " = " + num(v) + ", expected " + expected);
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
}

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
                     " channels at dt = " + num(dt) + " s, expected >= 16 samples, >= 1 channel, dt > 0");
  if (!record.signals.allFinite()) throw InputError(src + ": the record holds a NaN or infinite sample");

  res.peaks.clear();
  res.rejected_hz.clear();
  res.noise_floor = 0.0;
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
  Eigen::MatrixXcd& spectra = ws.spectra;
  spectra.resize(bins, channels);
  Eigen::VectorXd& window = ws.window;
  window.resize(n);
  for (int i = 0; i < n; ++i) window[i] = std::exp(-window_rate * i * dt);
  const double nbar = 0.5 * (n - 1), snn = static_cast<double>(n) * (static_cast<double>(n) * n - 1.0) / 12.0;
  int live_channels = 0;
  for (int c = 0; c < channels; ++c) {
    const auto x = record.signals.col(c);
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
    throw InputError(src + ": record too short to resolve the modes: " + num(duration) + " s gives bins of " +
                     num(res.bin_width_hz) + " Hz, leaving " + std::to_string(std::max(0, kmax - kmin)) +
                     " bins in the band " + num(kmin * res.padded_bin_hz) + " .. " + num(fmax) + " Hz");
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
  // Power below the band (under 3 periods in the record) means the record is too short
  // for the lowest modes: say so rather than "no peak" or "fewer peaks".
  const double below = p.segment(1, std::max(1, kmin - 1)).maxCoeff();
  if (static_cast<int>(accepted.size()) < options.modes && below > options.noise_floor_factor * res.noise_floor &&
      (accepted.empty() || below > p[accepted.front().k]))
    throw InputError(src + ": record too short to resolve the modes: the strongest content lies below " +
                     num(kmin * res.padded_bin_hz) + " Hz (3 periods of the " + num(duration) +
                     " s record); record longer (>= " + num(options.min_cycles) + " periods of the lowest mode)");
  if (accepted.empty())
    throw InputError(src + ": no peak above the noise floor (" + num(options.noise_floor_factor) +
                     " x median power " + num(res.noise_floor) + ") with prominence >= " +
                     num(options.prominence_factor) + " in " + num(kmin * res.padded_bin_hz) + " .. " + num(fmax) +
                     " Hz");
  if (static_cast<int>(accepted.size()) < options.modes) {
    std::string found;
    for (const auto& a : accepted) found += (found.empty() ? "" : ", ") + num(a.k * res.padded_bin_hz);
    throw InputError(src + ": found " + std::to_string(accepted.size()) + " peak(s) (" + found + " Hz), asked for " +
                     std::to_string(options.modes) + " modes (noise floor x" + num(options.noise_floor_factor) +
                     ", prominence >= " + num(options.prominence_factor) + ", band " +
                     num(kmin * res.padded_bin_hz) + " .. " + num(fmax) + " Hz)");
  }
  accepted.resize(static_cast<std::size_t>(options.modes));

  // 6-7: local rational fit per peak (see the header). With W(u) = (1 - z_w u)^2 the
  // windowed residual line of the detrend (a double pole at z_w = exp(-dt/tau), known)
  // and D(u) = 1 + a1 u + a2 u^2 the mode, X = N/D + L/W, hence
  //   X W D = P(v) + u^N Q(v),  deg P = deg Q = 3 (+ kExtraDegree in P),
  // linear in (a1, a2) and the polynomial coefficients. P and Q are written in the
  // well-conditioned local variable v = (u - u_0)/h over the fit band with complex
  // coefficients (a superset of the exact real-coefficient model); the extra degree
  // absorbs the slowly varying tails of the neighbouring modes.
  constexpr int kExtraDegree = 1;
  constexpr int kDegP = 3 + kExtraDegree, kDegQ = 3;
  const int per_channel = 2 * (kDegP + 1) + 2 * (kDegQ + 1);
  const int unknowns = 2 + per_channel * channels;
  const cd zw = std::exp(-window_rate * dt);
  const Eigen::VectorXd& raw = res.power;
  for (const auto& cand : accepted) {
    int k0 = cand.k;  // the raw maximum near the smoothed one
    for (int k = std::max(1, cand.k - static_cast<int>(pad)); k <= std::min(bins - 2, cand.k + static_cast<int>(pad)); ++k)
      if (raw[k] > raw[k0]) k0 = k;
    int hl = 0, hr = 0;  // half-power half widths
    while (k0 - hl - 1 > cand.left_valley && raw[k0 - hl - 1] > 0.5 * raw[k0]) ++hl;
    while (k0 + hr + 1 < cand.right_valley && raw[k0 + hr + 1] > 0.5 * raw[k0]) ++hr;
    const int min_bins = (unknowns + 2 * channels) / (2 * channels) + 4;  // >= 4 redundant equations per channel
    const int half = std::max({options.fit_half_width, 2 * std::max(hl, hr) + 1, (min_bins + 1) / 2});
    const int lo = std::max({k0 - half, cand.left_valley, 1});
    const int hi = std::min({k0 + half, cand.right_valley, bins - 1});
    const int nb = hi - lo + 1;
    ModalPeak peak;
    peak.peak_frequency_hz = k0 * res.padded_bin_hz;
    peak.peak_to_floor = p[cand.k] / std::max(res.noise_floor, 1e-300);
    peak.prominence = cand.prominence;
    const double cycles_needed = options.min_cycles / duration;
    PoleMap pm;
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    if (2 * nb * channels > unknowns) {
      const cd u_lo = std::polar(1.0, -2.0 * kPi * lo / m), u_hi = std::polar(1.0, -2.0 * kPi * hi / m);
      const cd u0 = std::polar(1.0, -2.0 * kPi * 0.5 * (lo + hi) / m);
      const double hv = std::max(0.5 * std::abs(u_hi - u_lo), 1e-300);
      Eigen::MatrixXd a = Eigen::MatrixXd::Zero(2 * nb * channels, unknowns);
      Eigen::VectorXd y(2 * nb * channels);
      int row = 0;
      for (int c = 0; c < channels; ++c)
        for (int k = lo; k <= hi; ++k, row += 2) {
          const double phase = -2.0 * kPi * k / m;
          const cd u = std::polar(1.0, phase);
          const cd un = std::polar(1.0, -2.0 * kPi * static_cast<double>((static_cast<long long>(k) * n) % m) / m);  // u^N, exact phase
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
    const double f_lo = lo * res.padded_bin_hz, f_hi = hi * res.padded_bin_hz;
    if (pm.ok && pm.omega_d / (2 * kPi) >= f_lo && pm.omega_d / (2 * kPi) <= f_hi && pm.zeta > -0.05 && pm.zeta < 1.0) {
      const Eigen::Matrix2d c2 = pm.jacobian * cov * pm.jacobian.transpose();
      peak.frequency_hz = pm.omega_n / (2 * kPi);
      peak.damped_frequency_hz = pm.omega_d / (2 * kPi);
      peak.damping_ratio = pm.zeta;
      peak.frequency_sigma_hz = std::sqrt(std::max(0.0, c2(0, 0))) / (2 * kPi);
      peak.damping_sigma = std::sqrt(std::max(0.0, c2(1, 1)));
    } else {
      // Fallback (the local model does not hold, e.g. two modes within the band):
      // parabola on log power for the frequency, half-power bandwidth for the damping,
      // uncertainties of one padded bin and of the bandwidth's resolution.
      const double l0 = std::log(raw[k0 - 1]), l1 = std::log(raw[k0]), l2 = std::log(raw[k0 + 1]);
      const double denom = l0 - 2 * l1 + l2;
      const double shift = denom < 0.0 ? std::clamp(0.5 * (l0 - l2) / denom, -0.5, 0.5) : 0.0;
      const double fd = (k0 + shift) * res.padded_bin_hz;
      const double bandwidth_hz = (hl + hr + 1) * res.padded_bin_hz;  // -3 dB width of the Lorentzian
      const double sigma_total = kPi * bandwidth_hz;                   // decay rate, 1/s
      const double decay = std::max(0.0, sigma_total - window_rate);
      const double wn = std::hypot(2 * kPi * fd, decay);
      peak.frequency_hz = wn / (2 * kPi);
      peak.damped_frequency_hz = fd;
      peak.damping_ratio = decay / wn;
      peak.frequency_sigma_hz = res.padded_bin_hz;
      peak.damping_sigma = kPi * res.padded_bin_hz / wn + peak.damping_ratio * 0.5;
    }
    if (peak.frequency_hz < cycles_needed || k0 < 3 * pad)
      throw InputError(src + ": record too short to resolve the mode at " + num(peak.frequency_hz) + " Hz: " +
                       num(duration) + " s holds " + num(peak.frequency_hz * duration) + " periods, expected >= " +
                       num(options.min_cycles) + " (and the peak beyond 3 bins of 1/T = " + num(res.bin_width_hz) +
                       " Hz)");
    res.peaks.push_back(peak);
  }
}

}  // namespace magmas::identification
