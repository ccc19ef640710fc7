#include "studies/identify_study.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "magmas/core/atomic_file.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "magmas/identification/free_decay.hpp"
#include "magmas/identification/tap_test.hpp"
#include "magmas/io/load_file.hpp"
#include "magmas/io/record_file.hpp"
#include "studies/gnuplot.hpp"
#include "studies/number_list.hpp"

namespace magmas::studies {

namespace {

using namespace magmas::identification;
using json = nlohmann::json;

// The example records (--make-example): the paper's load (Sec. V: L = 2.5 m,
// EI = 51.3 N m^2, rhoA = 0.205 kg/m) tapped at 0.7 L, with a 0.5 kg test mass and
// with the 1 kg aerial robot at the tip; 4 simulated modes with 0.5-5 % damping,
// tip deflection and curvature near the clamp, 2 % noise, 25 s at 200 Hz.
constexpr double kExampleLength = 2.5, kExampleEI = 51.3, kExampleRhoA = 0.205;
struct ExampleRecord {
  const char* file;
  double tip_mass;
  std::vector<double> damping;
  std::uint64_t seed;
};
const std::vector<ExampleRecord>& example_records() {
  static const std::vector<ExampleRecord> r{{"tap_tip0.5kg.csv", 0.5, {0.005, 0.02, 0.03, 0.05}, 1},
                                            {"tap_tip1kg.csv", 1.0, {0.01, 0.03, 0.04, 0.05}, 2}};
  return r;
}

/// A vector of numbers as a JSON list.
json vector_json(const Eigen::VectorXd& v) {
  json j = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) j.push_back(static_cast<double>(v(i)));
  return j;
}

/// The peaks of a record with, per peak, where its frequency came from ("time_fit" or
/// "spectrum") and the spectrum's own value and sigma.
json peaks_json(const IdentifyConfiguration& c) {
  json j = json::array();
  const bool timed = c.time_fit_run && c.time_fit.accepted;
  for (std::size_t i = 0; i < c.spectrum.peaks.size(); ++i) {
    const auto& p = c.spectrum.peaks[i];
    json jp = {{"frequency_hz", p.frequency_hz},
               {"frequency_sigma_hz", p.frequency_sigma_hz},
               {"damped_frequency_hz", p.damped_frequency_hz},
               {"damping_ratio", p.damping_ratio},
               {"damping_sigma", p.damping_sigma},
               {"peak_to_floor", p.peak_to_floor},
               {"prominence", p.prominence},
               {"method", timed ? "time_fit" : "spectrum"}};
    if (i < c.spectrum_peaks.size()) {
      jp["spectrum_frequency_hz"] = c.spectrum_peaks[i].frequency_hz;
      jp["spectrum_frequency_sigma_hz"] = c.spectrum_peaks[i].frequency_sigma_hz;
      jp["spectrum_damping_ratio"] = c.spectrum_peaks[i].damping_ratio;
      jp["spectrum_damping_sigma"] = c.spectrum_peaks[i].damping_sigma;
    }
    j.push_back(jp);
  }
  return j;
}

/// After analyse_spectrum on c.record (options `sopt`): the time-domain fit of the analysed free
/// decay from the spectrum's peaks (decay_fit.hpp); where accepted its frequencies, damping and
/// sigmas replace the spectrum's (kept in c.spectrum_peaks either way). The higher peaks the
/// spectrum finds above the K modes (up to kTimeFitExtraModes, a quick analysis without
/// bootstrap) join the fit as nuisance modes: a mode left out of the model is not white noise
/// and pulls the others (by 2-3 sigma on the shipped records), the spectrum's local fits do not
/// see it.
constexpr int kTimeFitExtraModes = 3;
void refine_by_time_fit(IdentifyConfiguration& c, const SpectrumOptions& sopt, const std::string& mode) {
  c.spectrum_peaks = c.spectrum.peaks;
  const double analysed_s =
      (c.spectrum.analysed_samples > 0 ? c.spectrum.analysed_samples : c.record.samples()) * c.record.sample_interval;
  const bool on = mode == "on" || (mode == "auto" && analysed_s < kTimeFitAutoBelowS);
  c.time_fit_run = on;
  c.time_fit = DecayFitResult{};
  if (!on || c.spectrum.peaks.empty()) return;
  const int n = c.record.samples(), used = c.spectrum.analysed_samples;
  const VibrationRecord decay = used > 0 && used < n ? record_slice(c.record, n - used, n) : VibrationRecord{};
  const VibrationRecord& rec = used > 0 && used < n ? decay : c.record;
  std::vector<ModalPeak> start = c.spectrum.peaks;
  const double above = start.back().frequency_hz + 2.0 * c.spectrum.bin_width_hz;
  {
    SpectrumOptions more = sopt;
    more.modes = static_cast<int>(start.size()) + kTimeFitExtraModes;
    more.bootstrap_replicas = 0;
    more.detect_excitations = false;
    std::vector<double> extra_hz;
    try {
      for (const auto& p : analyse_spectrum(rec, more).peaks) extra_hz.push_back(p.frequency_hz);
    } catch (const FewerModesError& e) {
      extra_hz = e.found_hz;
    } catch (const InputError&) {
    }
    for (double f : extra_hz)
      if (f > above) {
        ModalPeak p;
        p.frequency_hz = f;
        p.damping_ratio = 0.01;  // a start; the fit finds it
        start.push_back(p);
      }
  }
  try {
    DecayFitOptions fo;
    if (c.spectrum.bootstrap_replicas == 0) fo.max_shift_sigmas = 0.0;  // the local fit's sigma: too small to judge by
    c.time_fit = fit_free_decay(rec, start, fo);
  } catch (const InputError& e) {
    c.time_fit.message = std::string("time-domain fit not run: ") + e.what() + "; the spectrum's values kept";
    return;
  }
  c.time_fit.modes.resize(std::min(c.time_fit.modes.size(), c.spectrum.peaks.size()));
  if (!c.time_fit.accepted) return;
  for (std::size_t i = 0; i < c.spectrum.peaks.size(); ++i) {
    auto& p = c.spectrum.peaks[i];
    const auto& m = c.time_fit.modes[i];
    p.frequency_hz = m.frequency_hz;
    p.frequency_sigma_hz = m.frequency_sigma_hz;
    p.damped_frequency_hz = m.damped_frequency_hz;
    p.damping_ratio = m.damping_ratio;
    p.damping_sigma = m.damping_sigma;
  }
}

json optional_json(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

/// Damping ratio per mode over the records, weighted by 1/sigma^2 (the YAML's value).
std::vector<double> mean_damping(const std::vector<IdentifyConfiguration>& configs, int modes) {
  std::vector<double> z;
  for (int i = 0; i < modes; ++i) {
    double sw = 0.0, swz = 0.0;
    for (const auto& c : configs) {
      if (!c.is_record) continue;
      const auto& p = c.spectrum.peaks[static_cast<std::size_t>(i)];
      const double w = 1.0 / std::pow(std::max(p.damping_sigma, 1e-4), 2);
      sw += w;
      swz += w * p.damping_ratio;
    }
    if (sw > 0.0) z.push_back(std::max(0.0, swz / sw));
  }
  return z;
}

/// The damping sigma per mode of the weighted mean (1 / sqrt(sum of the weights)).
std::vector<double> mean_damping_sigma(const std::vector<IdentifyConfiguration>& configs, int modes) {
  std::vector<double> s;
  for (int i = 0; i < modes; ++i) {
    double sw = 0.0;
    for (const auto& c : configs)
      if (c.is_record) sw += 1.0 / std::pow(std::max(c.spectrum.peaks[static_cast<std::size_t>(i)].damping_sigma, 1e-4), 2);
    if (sw > 0.0) s.push_back(1.0 / std::sqrt(sw));
  }
  return s;
}

// DIR/load.yaml (magmas/io/load_file.hpp): the identified load, a `load:` block that --load
// reads back exactly, with the sources and uncertainties in its `identification:` block.
void write_load_yaml(const std::string& path, const IdentifyOptions& o, const BeamFitResult& r,
                     const std::vector<IdentifyConfiguration>& configs, double tip_x, const std::string& status) {
  io::LoadFile f;
  f.length = o.length;
  f.EI = *r.EI;
  f.rhoA = *r.rhoA;
  f.damping_ratio = mean_damping(configs, o.modes);  // empty without records
  if (!f.damping_ratio.empty()) f.modes = static_cast<int>(f.damping_ratio.size());
  io::LoadIdentification id;
  id.tool = "magmas identify";
  id.status = status;
  for (const auto& c : configs) id.sources.push_back({c.source, c.tip_mass, tip_x});
  id.EI_sigma = r.EI_sigma;
  id.rhoA_sigma = r.rhoA_sigma;
  id.correlation = r.correlation;
  id.damping_ratio_sigma = mean_damping_sigma(configs, o.modes);
  id.chi2 = r.chi2;
  id.dof = r.dof;
  f.identification = id;
  io::write_load_file(path, f);
}

void write_spectrum_figure(const std::string& dir, const std::vector<IdentifyInput>& inputs,
                           const std::vector<IdentifyConfiguration>& configs) {
  std::vector<const IdentifyConfiguration*> recs;
  for (const auto& c : configs)
    if (c.is_record) recs.push_back(&c);
  const std::size_t panels = recs.size() + inputs.size();
  std::ostringstream gp;
  gp << "set terminal pngcairo size 1100," << 250 + 300 * panels << " font 'Sans,11'\nset output '@OUT@'\n"
     << "set multiplot layout " << panels << ",1 title 'The records with their free decays (green), the spectra "
     << "(exponential window) and the detected modes'\n"
     << "set grid\nset key top right\n";
  // The records over time: the first signal column (its envelope), the free decays analysed
  // shaded green, the windows not used grey, the taps as red lines.
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const auto& in = inputs[i];
    std::ostringstream trace;
    trace << "# t (s)  min  max of '" << (in.columns.empty() ? "" : in.columns.front()) << "' / its largest magnitude\n";
    for (Eigen::Index r = 0; r < in.trace.rows(); ++r) {
      if (std::isnan(in.trace(r, 0))) {
        trace << "\n";
        continue;
      }
      trace << in.trace(r, 0) << ' ' << in.trace(r, 1) << ' ' << in.trace(r, 2) << '\n';
    }
    const std::string tp = dir + "/trace_" + std::to_string(i + 1) + ".dat";
    write_file_atomic(tp, trace.str());
    std::string title = in.source;
    std::replace(title.begin(), title.end(), '"', '\'');
    gp << "unset logscale y\nset xlabel 't (s)'\nset ylabel '" << (in.columns.empty() ? std::string("signal") : in.columns.front())
       << " (normalised)' noenhanced\nset autoscale x\nset yrange [-1.1:1.1]\n";
    int obj = 1;
    for (const auto& w : in.windows)
      gp << "set object " << obj++ << " rect from " << w.window.from_s << ",graph 0 to " << w.window.to_s << ",graph 1 fc rgb '"
         << (w.configuration >= 0 ? "#2ca02c" : "#999999") << "' fs transparent solid 0.2 noborder behind\n";
    for (double t : in.excitation_times_s)
      gp << "set arrow " << obj++ << " from " << t << ",graph 0 to " << t << ",graph 1 nohead lc rgb '#d62728' dt 2\n";
    gp << "set title \"" << title << ": free decays analysed (green), taps (red)\" noenhanced\n"
       << "plot '" << tp << "' u 1:2:3 w filledcurves lc rgb '#1f77b4' t 'signal (min..max)'\n"
       << "unset object\nunset arrow\nset yrange [*:*]\n";
  }
  gp << "set logscale y\nset xlabel 'f (Hz)'\nset ylabel 'power / noise floor'\n";
  for (std::size_t r = 0; r < recs.size(); ++r) {
    const auto& s = recs[r]->spectrum;
    const double f_hi = std::min(s.frequency_hz[s.frequency_hz.size() - 1], 1.5 * s.peaks.back().frequency_hz + 2.0);
    std::ostringstream spec, peaks;
    spec << "# f (Hz)  power / noise floor\n";
    for (Eigen::Index k = 1; k < s.frequency_hz.size() && s.frequency_hz[k] <= f_hi; ++k)
      spec << s.frequency_hz[k] << ' ' << s.power[k] / s.noise_floor << '\n';
    peaks << "# f_n (Hz)  power / noise floor  zeta\n";
    for (const auto& p : s.peaks) {
      const auto k = static_cast<Eigen::Index>(std::lround(p.damped_frequency_hz / s.padded_bin_hz));
      peaks << p.frequency_hz << ' ' << s.power[std::clamp<Eigen::Index>(k, 0, s.power.size() - 1)] / s.noise_floor
            << ' ' << p.damping_ratio << '\n';
    }
    const std::string sp = dir + "/spectrum_" + std::to_string(r + 1) + ".dat",
                      pk = dir + "/peaks_" + std::to_string(r + 1) + ".dat";
    write_file_atomic(sp, spec.str());
    write_file_atomic(pk, peaks.str());
    std::string title = recs[r]->source;
    std::replace(title.begin(), title.end(), '"', '\'');
    gp << "set title \"" << title << " (tip mass " << format_number(recs[r]->tip_mass, 6) << " kg)\" noenhanced\n"
       << "set xrange [0:" << f_hi << "]\n"
       << "plot '" << sp << "' w l lw 1.2 lc rgb '#1f77b4' t 'power', \\\n"
       << "     '" << pk << "' u 1:2 w p pt 7 ps 1.3 lc rgb '#d62728' t 'modes', \\\n"
       << "     '" << pk << "' u 1:2:(sprintf('%.4g Hz, zeta %.3g', $1, $3)) w labels offset 0,1.2 font ',9' notitle\n";
  }
  gp << "unset multiplot\n";
  studies::render_png(dir + "/spectrum.png", gp.str());
}

/// The record's modes as the fit's measured frequencies and their 1-sigma.
void set_record_frequencies(IdentifyConfiguration& c) { c.fit = configuration_from_spectrum(c.spectrum, c.fit.masses, c.source); }

/// Why fewer modes than --modes were found, when the model can tell: mode K of the
/// beam with these point masses lies at f_1 r_K at least, r_K = min over the unknown
/// mass ratio m / (rhoA L) in [0, 1e3] of f_K / f_1 (independent of EI); if that is
/// above the band searched, mode K is out of reach (above --max-frequency, or aliased
/// above fs/2). Empty when no such statement can be made.
std::string aliasing_hint(const FewerModesError& e, const IdentifyOptions& o, const std::vector<PointMass>& masses) {
  if (e.found_hz.empty()) return "";
  const int k = o.modes;
  double total_mass = 0.0;
  for (const auto& pm : masses) total_mass += pm.mass;
  double ratio = std::numeric_limits<double>::infinity();
  // The bare beam, or rhoA such that total mass / (rhoA L) = 1e-3 ... 1e3 (log grid).
  const int grid = total_mass > 0.0 ? 25 : 1;
  for (int i = 0; i < grid; ++i) {
    const double rho = total_mass > 0.0 ? total_mass / (o.length * std::pow(10.0, -3.0 + 0.25 * i)) : 1.0;
    try {
      const Eigen::VectorXd f = model_frequencies_hz({o.length, 1.0, rho}, masses, k);
      ratio = std::min(ratio, f[k - 1] / f[0]);
    } catch (const std::exception&) {
      continue;
    }
  }
  if (!std::isfinite(ratio)) return "";
  const double predicted = e.found_hz.front() * ratio;
  if (!(predicted > e.band_max_hz)) return "";
  std::string hint = ". The model predicts mode " + std::to_string(k) + " at >= " + format_number(predicted, 4) + " Hz (" +
                     format_number(ratio, 4) + " x the " + format_number(e.found_hz.front(), 4) + " Hz of mode 1), above the band's top " +
                     format_number(e.band_max_hz, 4) + " Hz";
  if (predicted < e.nyquist_hz)
    hint += ": raise --max-frequency above " + format_number(predicted, 4) + " Hz (fs/2 = " + format_number(e.nyquist_hz, 4) + " Hz)";
  else
    hint += ", above fs/2 = " + format_number(e.nyquist_hz, 4) + " Hz: the mode is aliased; sample at >= " +
            format_number(2.5 * predicted, 3) + " Hz (with an anti-aliasing filter), or ask fewer --modes";
  return hint;
}

/// "a, b, 3" (--columns) -> items, blanks around them trimmed; an empty item is refused.
std::vector<std::string> column_list(const std::string& text) {
  std::vector<std::string> out;
  if (text.empty()) return out;
  std::size_t start = 0;
  while (true) {
    const auto comma = text.find(',', start);
    std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const auto b = item.find_first_not_of(" \t");
    item = b == std::string::npos ? std::string() : item.substr(b, item.find_last_not_of(" \t") - b + 1);
    if (item.empty())
      throw InputError("--columns '" + text + "': item " + std::to_string(out.size() + 1) +
                       " is empty, expected a header name or a 1-based column index");
    out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

/// The first channel of `seg`, mean removed, divided by its largest magnitude, as (t, min, max) rows of at
/// most ~2000 buckets, appended to in.trace (a NaN row separates segments).
void append_trace(IdentifyInput& in, const VibrationRecord& seg) {
  const int n = seg.samples();
  if (n == 0 || seg.channels() == 0) return;
  // The first column with its mean (gravity's offset) removed, x_i - mean, without a copy of
  // the column (48 MB of fresh pages for a 10 min record at 10 kHz): rounding is monotonic,
  // so min and max of x_i - mean over a bucket are fl(min x_i - mean) and fl(max x_i - mean).
  const auto col = seg.signals.col(0);
  const double mean = col.mean();
  const double peak = std::max(col.maxCoeff() - mean, mean - col.minCoeff());
  const double scale = peak > 0.0 ? 1.0 / peak : 1.0;
  const int bucket = std::max(1, (n + 1999) / 2000);
  const int rows = (n + bucket - 1) / bucket;
  const Eigen::Index at = in.trace.rows();
  in.trace.conservativeResize(at + rows + (at > 0 ? 1 : 0), 3);
  Eigen::Index r = at;
  if (at > 0) in.trace.row(r++).setConstant(std::numeric_limits<double>::quiet_NaN());
  for (int b = 0; b < rows; ++b, ++r) {
    const int from = b * bucket, len = std::min(bucket, n - from);
    in.trace(r, 0) = seg.start_time + (from + 0.5 * (len - 1)) * seg.sample_interval;
    in.trace(r, 1) = (col.segment(from, len).minCoeff() - mean) * scale;
    in.trace(r, 2) = (col.segment(from, len).maxCoeff() - mean) * scale;
  }
}

std::string window_text(const FreeDecayWindow& w) {
  return format_number(w.from_s, 6) + " .. " + format_number(w.to_s, 6) + " s";
}

/// A record input's segments -> its free decays -> one configuration each (appended to
/// `configs`); what was done goes to in.windows and `notes`, windows that fail while
/// others succeed to `warnings`. Throws the input's first error when no window is analysed.
void analyse_input(IdentifyInput& in, std::vector<VibrationRecord> segments, int input_index, const SpectrumOptions& sopt,
                   SpectrumWorkspace& ws, const IdentifyOptions& o, double tip_x, std::vector<IdentifyConfiguration>& configs,
                   std::vector<std::string>& warnings, std::vector<std::string>& notes) {
  std::exception_ptr first_error;
  std::vector<PointMass> masses;
  if (in.tip_mass > 0.0) masses = {{tip_x, in.tip_mass}};
  const std::size_t before = configs.size();
  auto remember = [&](const std::exception& e) {
    if (!first_error) first_error = std::make_exception_ptr(InputError(e.what()));
  };
  for (std::size_t s = 0; s < segments.size(); ++s) {
    VibrationRecord& seg = segments[s];
    in.segments.emplace_back(seg.start_time, seg.start_time + (seg.samples() - 1) * seg.sample_interval);
    append_trace(in, seg);
    // The lowest mode, for the tap detection: a first analysis of the whole segment.
    double lowest = 0.0;
    std::string why;
    // The first analysis's result lends its arrays (the power and frequency axis, n/2 + 1
    // each) to the first window's analysis, which clears every output first
    // (analyse_spectrum): pages already touched, not fresh ones (a 10 min record at 10 kHz:
    // 2 x 24 MB of page faults saved).
    SpectrumResult r;
    {
      SpectrumOptions quick = sopt;
      quick.bootstrap_replicas = 0;
      quick.detect_excitations = false;
      quick.min_decay = 0.0;  // a mode re-excited by a later tap does not decay over the whole segment
      try {
        analyse_spectrum(seg, quick, ws, r);
        lowest = r.peaks.front().frequency_hz;
      } catch (const FewerModesError& e) {
        if (!e.found_hz.empty()) lowest = e.found_hz.front();
        why = e.what();
        remember(InputError(std::string(e.what()) + aliasing_hint(e, o, masses)));
      } catch (const InputError& e) {
        why = e.what();
        remember(e);
      }
    }
    if (!(lowest > 0.0)) {
      FreeDecayWindow w;
      w.from_index = 0;
      w.to_index = seg.samples();
      w.from_s = seg.start_time;
      w.to_s = seg.start_time + seg.samples() * seg.sample_interval;
      w.excitation_s = std::numeric_limits<double>::quiet_NaN();
      in.windows.push_back({static_cast<int>(s), w, -1, "no mode found: " + why});
      continue;
    }
    const std::vector<FreeDecayWindow> windows = free_decay_windows(seg, lowest, sopt.min_cycles / lowest);
    for (const FreeDecayWindow& w : windows) {
      IdentifyWindow iw{static_cast<int>(s), w, -1, w.note};
      if (!std::isnan(w.excitation_s)) in.excitation_times_s.push_back(w.excitation_s);
      if (!w.used) {
        in.windows.push_back(iw);
        continue;
      }
      IdentifyConfiguration c;
      c.is_record = true;
      c.input = input_index;
      c.tip_mass = in.tip_mass;
      c.fit.masses = masses;
      c.source = in.source;
      const bool whole = w.from_index == 0 && w.to_index == seg.samples();
      if (whole && windows.size() == 1)
        c.record = std::move(seg);  // its only window: no copy
      else
        c.record = record_slice(seg, w.from_index, w.to_index);
      SpectrumOptions so = sopt;
      so.detect_excitations = false;  // the windows are the free decays
      if (r.power.size() > 0) c.spectrum = std::move(r);  // its arrays only: every output is cleared
      r = SpectrumResult{};
      try {
        analyse_spectrum(c.record, so, ws, c.spectrum);
        refine_by_time_fit(c, so, o.time_fit);
      } catch (const FewerModesError& e) {
        iw.note = std::string("not analysed: ") + e.what();
        remember(InputError(std::string(e.what()) + aliasing_hint(e, o, masses)));
        in.windows.push_back(iw);
        continue;
      } catch (const InputError& e) {
        iw.note = std::string("not analysed: ") + e.what();
        remember(e);
        in.windows.push_back(iw);
        continue;
      }
      iw.configuration = static_cast<int>(configs.size());
      configs.push_back(std::move(c));
      in.windows.push_back(iw);
    }
  }
  if (configs.size() == before) {
    if (first_error) std::rethrow_exception(first_error);
    std::string why;
    for (const auto& w : in.windows) why += (why.empty() ? "" : "; ") + window_text(w.window) + ": " + w.note;
    throw InputError(in.source + ": no free decay to analyse (" + why + ")");
  }
  // Several free decays (or a part of the record): each configuration names its window.
  const bool label = in.windows.size() > 1 || in.segments.size() > 1 || configs.size() - before > 1;
  std::string used, unused;
  for (const auto& w : in.windows) {
    if (w.configuration >= 0) {
      auto& c = configs[static_cast<std::size_t>(w.configuration)];
      if (label) c.source = in.source + " [" + window_text(w.window) + "]";
      set_record_frequencies(c);
      c.fit.label = c.source;
      used += (used.empty() ? "" : ", ") + window_text(w.window);
    } else {
      unused += (unused.empty() ? "" : "; ") + window_text(w.window) + ": " + w.note;
      if (w.note.rfind("not analysed", 0) == 0)
        warnings.push_back(in.source + ": the free decay " + window_text(w.window) + " is " + w.note);
    }
  }
  if (!in.excitation_times_s.empty() || in.windows.size() > 1) {
    std::string taps;
    for (double t : in.excitation_times_s) taps += (taps.empty() ? "" : ", ") + format_number(t, 6);
    const std::string n = in.excitation_times_s.empty() ? "no" : std::to_string(in.excitation_times_s.size());
    in.notes.push_back(in.source + ": " + n + " tap(s) found" + (taps.empty() ? "" : " (t = " + taps + " s)") + "; " +
                       std::to_string(configs.size() - before) + " free decay(s) analysed, each a configuration: " + used +
                       (unused.empty() ? "" : "; not used: " + unused));
    notes.push_back(in.notes.back());
  }
}

}  // namespace

ValidationError IdentifyOptions::validate() const {
  const IdentifyOptions& o = *this;
  if (!(o.length > 0.0) || !std::isfinite(o.length))
    return "--length: " + format_number(o.length, 6) + ", expected the load's length in m (> 0; required)";
  const std::size_t count = o.records.size() + o.data.size() + o.frequencies.size();
  if (count == 0) return std::string("give at least one --data FILE.csv or --frequencies F1,F2,...");
  if (!o.tip_mass.empty() && o.tip_mass.size() != count)
    return "--tip-mass: " + std::to_string(o.tip_mass.size()) + " value(s) for " + std::to_string(count) +
           " configuration(s) (" + (o.records.empty() ? "" : std::to_string(o.records.size()) + " records, ") +
           std::to_string(o.data.size()) + " --data, " + std::to_string(o.frequencies.size()) +
           " --frequencies); expected one per configuration, or none";
  for (std::size_t i = 0; i < o.tip_mass.size(); ++i)
    if (!(o.tip_mass[i] >= 0.0) || !std::isfinite(o.tip_mass[i]))
      return "--tip-mass #" + std::to_string(i + 1) + ": " + format_number(o.tip_mass[i], 6) + ", expected >= 0 kg";
  const double tip_x = o.tip_position > 0.0 ? o.tip_position : o.length;
  if (!(tip_x <= o.length))
    return "--tip-position: " + format_number(o.tip_position, 6) + " m, expected in (0, --length = " +
           format_number(o.length, 6) + "]";
  if (!(o.frequency_sigma > 0.0) || !std::isfinite(o.frequency_sigma))
    return "--frequency-sigma: " + format_number(o.frequency_sigma, 6) + ", expected > 0 Hz";
  if (o.beam_mass > 0.0 && o.rhoA > 0.0) return std::string("--beam-mass and --rhoA say the same thing: give one");
  if (o.beam_mass < 0.0 || o.rhoA < 0.0 || o.beam_mass_sigma < 0.0)
    return std::string("--beam-mass, --rhoA, --beam-mass-sigma: expected > 0 (kg, kg/m, kg)");
  if (o.modes < 1 || o.modes > 30) return "--modes: " + std::to_string(o.modes) + ", expected 1..30";
  if (!(o.max_gap >= 0.0) || !std::isfinite(o.max_gap))
    return "--max-gap: " + format_number(o.max_gap, 6) + ", expected >= 0 s (0: 25 sample steps)";
  if (o.time_fit != "auto" && o.time_fit != "on" && o.time_fit != "off")
    return std::string("--time-fit '") + o.time_fit + "': expected auto, on or off";
  if (o.bootstrap < 0 || o.bootstrap > 1000) return "--bootstrap: " + std::to_string(o.bootstrap) + ", expected 0..1000";
  if ((o.static_load != 0.0 || o.static_deflection != 0.0) && (o.static_load == 0.0 || o.static_deflection == 0.0))
    return "--static-load and --static-deflection go together (N and m, same sign), found " +
           format_number(o.static_load, 6) + " N and " + format_number(o.static_deflection, 6) + " m";
  return std::nullopt;
}

IdentifyResult run_identify(const IdentifyOptions& o) {
  require_valid(o.validate());
  const auto say = [&o](const std::string& m) {
    if (o.progress) o.progress(m);
  };
  // 1. Configurations.
  const std::size_t records = o.records.size() + o.data.size();
  const std::size_t count = records + o.frequencies.size();
  const double tip_x = o.tip_position > 0.0 ? o.tip_position : o.length;
  SpectrumOptions sopt;
  sopt.modes = o.modes;
  sopt.bootstrap_replicas = o.bootstrap;
  sopt.min_frequency = o.min_frequency;
  sopt.max_frequency = o.max_frequency;
  try {
    require_valid(sopt.validate());
  } catch (const InputError& e) {
    throw InputError(std::string("--modes/--min-frequency/--max-frequency: ") + e.what());
  }
  std::vector<IdentifyConfiguration> configs;
  std::vector<IdentifyInput> inputs;
  std::vector<std::string> input_warnings, notes;
  SpectrumWorkspace workspace;  // the records' FFT buffers, shared
  io::RecordReadOptions ropt;
  ropt.time_column = o.time_column;
  ropt.time_scale = io::parse_time_unit("--time-unit", o.time_unit);
  ropt.columns = column_list(o.columns);
  ropt.max_gap = o.max_gap;
  for (std::size_t i = 0; i < records; ++i) {
    IdentifyInput in;
    in.tip_mass = o.tip_mass.empty() ? 0.0 : o.tip_mass[i];
    in.source = i < o.records.size() ? o.records[i].source : o.data[i - o.records.size()];
    if (records > 1 || count > 1) say("[" + std::to_string(i + 1) + "/" + std::to_string(records) + "] spectrum of " + in.source);
    std::vector<VibrationRecord> segments;
    if (i < o.records.size()) {
      segments.push_back(o.records[i]);
      in.columns = o.records[i].channel_names;
      in.rows = o.records[i].samples();
      in.sample_interval = o.records[i].sample_interval;
    } else {
      io::VibrationLog log;
      try {
        log = io::read_vibration_log(in.source, ropt);
      } catch (const InputError& e) {
        throw InputError(std::string(e.what()) + (o.columns.empty() ? "" : " (--columns " + o.columns + ")"));
      }
      in.time_column = log.time_column;
      in.time_scale = ropt.time_scale;
      in.columns = log.columns;
      in.skipped_columns = log.skipped_columns;
      in.rows = log.rows;
      in.sample_interval = log.sample_interval;
      in.irregular_steps = log.irregular_steps;
      in.missing_samples = log.missing_samples;
      in.largest_bridged_step = log.largest_bridged_step;
      for (const auto& note : log.notes) {
        // Resampling and splitting change the data: warnings; skipped columns: a note.
        const bool skipped = note.find(": skipped ") != std::string::npos;
        (skipped ? notes : input_warnings).push_back(note);
        in.notes.push_back(note);
      }
      segments = std::move(log.segments);
    }
    const int channels = segments.front().channels();
    if (channels > kMaxRecordChannels) {
      int samples = 0;
      for (const auto& seg : segments) samples += seg.samples();
      const SpectrumCost cost = spectrum_cost(channels, samples, o.bootstrap);
      throw InputError(in.source + ": " + std::to_string(channels) + " signal columns" +
                       (in.skipped_columns.empty() ? "" : " (after skipping " + std::to_string(in.skipped_columns.size()) +
                                                              " without vibration)") +
                       ", at most " + std::to_string(kMaxRecordChannels) + " are analysed (these would take about " +
                       format_number(cost.seconds, 2) + " s and " + format_number(cost.bytes / 1048576.0, 2) +
                       " MiB); choose the columns that carry the vibration with --columns NAME,... (header names or "
                       "1-based indices)");
    }
    analyse_input(in, std::move(segments), static_cast<int>(inputs.size()), sopt, workspace, o, tip_x, configs,
                  input_warnings, notes);
    inputs.push_back(std::move(in));
  }
  // A bridged gap distorts a mode whose quarter period it exceeds.
  for (const auto& in : inputs) {
    double f_top = 0.0;
    for (const auto& c : configs)
      if (c.is_record && &inputs[static_cast<std::size_t>(c.input)] == &in && !c.spectrum.peaks.empty())
        f_top = std::max(f_top, c.spectrum.peaks.back().frequency_hz);
    if (in.largest_bridged_step > 0.0 && f_top > 0.0 && in.largest_bridged_step > 0.25 / f_top)
      input_warnings.push_back(in.source + ": the largest time step bridged, " + format_number(in.largest_bridged_step, 4) +
                               " s, exceeds a quarter period of the highest mode found (" + format_number(f_top, 5) +
                               " Hz): its interpolation distorts that mode; split the record there with --max-gap " +
                               format_number(0.25 / f_top, 3) + " (s) or below");
  }
  for (std::size_t i = 0; i < o.frequencies.size(); ++i) {
    IdentifyConfiguration c;
    c.tip_mass = o.tip_mass.empty() ? 0.0 : o.tip_mass[records + i];
    if (c.tip_mass > 0.0) c.fit.masses = {{tip_x, c.tip_mass}};
    const std::string flag = "--frequencies #" + std::to_string(i + 1);
    c.source = o.frequencies[i];
    const auto f = parse_number_list(flag, c.source);
    c.fit.frequencies_hz = Eigen::Map<const Eigen::VectorXd>(f.data(), static_cast<Eigen::Index>(f.size()));
    c.fit.sigma_hz = Eigen::VectorXd::Constant(c.fit.frequencies_hz.size(), o.frequency_sigma);
    c.source = "frequencies " + c.source;
    c.fit.label = c.source;
    configs.push_back(std::move(c));
  }

  // 2. The fit.
  BeamFitProblem prob;
  prob.length = o.length;
  for (const auto& c : configs) prob.configurations.push_back(c.fit);
  if (o.beam_mass > 0.0) prob.beam_mass = o.beam_mass;
  if (o.rhoA > 0.0) prob.beam_mass = o.rhoA * o.length;
  prob.beam_mass_sigma = o.beam_mass_sigma;
  if (o.static_load != 0.0 || o.static_deflection != 0.0) {
    // Default 1-sigma: 1 % of the deflection (a dial gauge on a few-cm deflection).
    prob.static_tip = StaticTipDeflection{o.static_load, o.static_deflection,
                                          o.static_sigma > 0.0 ? o.static_sigma : 0.01 * std::abs(o.static_deflection)};
  }
  try {
    require_valid(prob.validate());
  } catch (const InputError& e) {
    throw InputError(std::string("--static-load/--static-deflection/--static-sigma, --beam-mass: ") + e.what());
  }
  BeamFitResult r = fit_beam(prob);
  // A peak discarded as a harmonic of a lower mode (spectrum.hpp, step 8) where the
  // fitted model predicts a mode is that mode after all: re-analyse such records with
  // the model's frequencies as predictions, and fit again (once).
  bool reanalysed = false;
  for (auto& c : configs) {
    if (!c.is_record || c.spectrum.harmonics_hz.empty() || !r.converged) continue;
    if (!r.identifiable && !c.fit.masses.empty()) continue;  // the ratio alone does not give this model
    Eigen::VectorXd f;
    try {
      const BeamProperties b = r.identifiable ? BeamProperties{o.length, *r.EI, *r.rhoA}
                                              : BeamProperties{o.length, r.ratio_EI_over_rhoA, 1.0};
      f = model_frequencies_hz(b, c.fit.masses, std::min(30, o.modes + 4));
    } catch (const std::exception&) {
      continue;
    }
    bool predicted = false;
    for (double h : c.spectrum.harmonics_hz)
      for (Eigen::Index i = 0; i < f.size(); ++i)
        predicted = predicted || std::abs(h - f[i]) <= std::max(2.0 * c.spectrum.bin_width_hz, 5e-3 * f[i]);
    if (!predicted) continue;
    SpectrumOptions again = sopt;
    again.predicted_modes_hz.assign(f.data(), f.data() + f.size());
    analyse_spectrum(c.record, again, workspace, c.spectrum);
    refine_by_time_fit(c, again, o.time_fit);
    set_record_frequencies(c);
    reanalysed = true;
  }
  if (reanalysed) {
    prob.configurations.clear();
    for (const auto& c : configs) prob.configurations.push_back(c.fit);
    r = fit_beam(prob);
  }

  // 3. Report.
  json j;
  j["length"] = o.length;
  j["beam_mass"] = prob.beam_mass ? json(*prob.beam_mass) : json(nullptr);
  j["converged"] = r.converged;
  j["identifiable"] = r.identifiable;
  j["explanation"] = r.explanation;
  j["EI"] = optional_json(r.EI);
  j["EI_sigma"] = optional_json(r.EI_sigma);
  j["rhoA"] = optional_json(r.rhoA);
  j["rhoA_sigma"] = optional_json(r.rhoA_sigma);
  j["correlation"] = optional_json(r.correlation);
  j["ratio_EI_over_rhoA"] = r.ratio_EI_over_rhoA;
  j["ratio_sigma"] = r.ratio_sigma;
  j["chi2"] = r.chi2;
  j["dof"] = r.dof;
  j["covariance_scale"] = r.covariance_scale;
  j["beam_mass_residual"] = optional_json(r.beam_mass_residual);
  j["static_tip_residual"] = optional_json(r.static_tip_residual);
  j["solver"] = r.solver_report;
  // chi^2 of a model that holds is about the number of residuals; far above it, the
  // stated sigmas are too small or the model is wrong (a wrong tip mass, a peak that is
  // not mode i): the covariance is then rescaled only when dof > 0, so say so.
  const int residual_count = r.dof + 2;
  std::vector<std::string> warnings = input_warnings;
  for (const auto& c : configs)
    if (c.is_record) warnings.insert(warnings.end(), c.spectrum.warnings.begin(), c.spectrum.warnings.end());
  if (r.converged && r.chi2 > 25.0 * residual_count)
    warnings.push_back("the model does not fit the measured frequencies (chi^2 = " + format_number(r.chi2, 3) + " for " +
                       std::to_string(residual_count) + " residuals, expected about " + std::to_string(residual_count) +
                       "): check --tip-mass, --tip-position and --length, and that the frequencies are those of modes "
                       "1, 2, ... of the beam");
  std::string warning;
  for (const auto& w : warnings) warning += (warning.empty() ? "" : "; ") + w;
  // status: "failed" (no estimate: exit 1), "not_identifiable" (the ratio only),
  // "warning" (an estimate, but a check found something: read `warnings`), "ok".
  const std::string status = !r.converged        ? "failed"
                             : !r.identifiable   ? "not_identifiable"
                             : !warnings.empty() ? "warning"
                                                 : "ok";
  j["status"] = status;
  j["message"] = r.converged ? json(nullptr) : json("the fit failed: " + r.explanation);
  j["warning"] = warning.empty() ? json(nullptr) : json(warning);
  j["warnings"] = warnings;
  j["notes"] = notes;
  j["inputs"] = json::array();
  for (const auto& in : inputs) {
    json ji;
    ji["source"] = in.source;
    ji["tip_mass"] = in.tip_mass;
    ji["time_column"] = in.time_column.empty() ? json(nullptr) : json(in.time_column);
    ji["time_unit_s"] = in.time_scale;
    ji["columns"] = in.columns;
    ji["skipped_columns"] = in.skipped_columns;
    ji["rows"] = in.rows;
    ji["sample_interval_s"] = in.sample_interval;
    ji["irregular_steps"] = in.irregular_steps;
    ji["missing_samples"] = in.missing_samples;
    ji["largest_bridged_step_s"] = in.largest_bridged_step;
    ji["segments_s"] = json::array();
    for (const auto& [a, b] : in.segments) ji["segments_s"].push_back({a, b});
    ji["excitation_times_s"] = in.excitation_times_s;
    ji["windows"] = json::array();
    for (const auto& w : in.windows)
      ji["windows"].push_back({{"segment", w.segment},
                               {"from_s", w.window.from_s},
                               {"to_s", w.window.to_s},
                               {"after_excitation_s", std::isnan(w.window.excitation_s) ? json(nullptr) : json(w.window.excitation_s)},
                               {"used", w.configuration >= 0},
                               {"configuration", w.configuration >= 0 ? json(w.configuration) : json(nullptr)},
                               {"note", w.note}});
    ji["notes"] = in.notes;
    j["inputs"].push_back(ji);
  }
  j["records"] = json::array();
  for (std::size_t i = 0; i < configs.size(); ++i) {
    const auto& c = configs[i];
    json jc;
    jc["source"] = c.source;
    jc["kind"] = c.is_record ? "record" : "frequencies";
    jc["tip_mass"] = c.tip_mass;
    jc["tip_position"] = tip_x;
    jc["frequencies_hz"] = vector_json(c.fit.frequencies_hz);
    jc["frequency_sigma_hz"] = vector_json(c.fit.sigma_hz);
    if (i < r.model_frequencies_hz.size()) {
      jc["model_frequencies_hz"] = vector_json(r.model_frequencies_hz[i]);
      jc["residuals_hz"] = vector_json(r.residuals_hz[i]);
    }
    if (c.is_record) {
      jc["input"] = c.input;
      jc["analysed_to_s"] = c.spectrum.analysed_from_s + c.spectrum.analysed_samples * c.record.sample_interval;
      jc["analysed_from_s"] = c.spectrum.analysed_from_s;
      jc["analysed_samples"] = c.spectrum.analysed_samples;
      jc["excitation_times_s"] = c.spectrum.excitation_times_s;
      jc["clipped_channels"] = c.spectrum.clipped_channels;
      jc["lines_hz"] = c.spectrum.lines_hz;
      jc["harmonics_hz"] = c.spectrum.harmonics_hz;
      jc["bootstrap_replicas"] = c.spectrum.bootstrap_replicas;
      jc["warnings"] = c.spectrum.warnings;
      jc["samples"] = c.record.samples();
      jc["sample_rate_hz"] = 1.0 / c.record.sample_interval;
      jc["channels"] = c.record.channel_names;
      jc["bin_width_hz"] = c.spectrum.bin_width_hz;
      jc["peaks"] = peaks_json(c);
      jc["time_fit"] = c.time_fit_run ? json{{"accepted", c.time_fit.accepted},
                                             {"message", c.time_fit.message},
                                             {"initial_relative_rms", c.time_fit.initial_rms},
                                             {"final_relative_rms", c.time_fit.final_rms},
                                             {"iterations", c.time_fit.iterations}}
                                      : json(nullptr);
    }
    j["records"].push_back(jc);
  }

  std::vector<std::string> files;
  if (!o.out_dir.empty()) {
    make_directories(o.out_dir);
    if (r.converged && r.identifiable) {
      write_load_yaml(o.out_dir + "/load.yaml", o, r, configs, tip_x, status);
      files.push_back(o.out_dir + "/load.yaml");
    } else if (std::remove((o.out_dir + "/load.yaml").c_str()) == 0) {
      // A load.yaml of an earlier run beside this run's identify.json would look like its result.
      say("removed " + o.out_dir + "/load.yaml of an earlier run: this fit gives no load");
    }
    const bool any_record = records > 0;
    if (any_record && o.figures) {
      if (studies::gnuplot_available()) {
        write_spectrum_figure(o.out_dir, inputs, configs);
        files.push_back(o.out_dir + "/spectrum.png");
      } else {
        say("spectrum.png not drawn: gnuplot is not installed (apt-get install gnuplot-nox; --no-figures to skip)");
      }
    }
    j["files"] = files;
    files.push_back(o.out_dir + "/identify.json");
    write_file_atomic(o.out_dir + "/identify.json", j.dump(2) + "\n");
  }

  IdentifyResult result;
  result.inputs = std::move(inputs);
  result.notes = std::move(notes);
  result.configurations = std::move(configs);
  result.problem = std::move(prob);
  result.fit = std::move(r);
  result.tip_position = tip_x;
  result.warnings = std::move(warnings);
  result.status = status;
  result.report = std::move(j);
  result.files = std::move(files);
  return result;
}

void print_identify_report(const IdentifyResult& result, const IdentifyOptions& o) {
  const auto& configs = result.configurations;
  const auto& prob = result.problem;
  const auto& r = result.fit;
  const auto& warnings = result.warnings;
  const auto& files = result.files;
  const double tip_x = result.tip_position;
  std::printf("Identification of the load (L = %s m) from %zu configuration(s)\n", format_number(o.length, 6).c_str(), configs.size());
  for (const auto& c : configs) {
    std::printf("\n%s: tip mass %s kg", c.source.c_str(), format_number(c.tip_mass, 6).c_str());
    if (c.tip_mass > 0.0) std::printf(" at x = %s m", format_number(tip_x, 6).c_str());
    std::printf("\n");
    if (c.is_record) {
      std::printf("  %d samples at %s Hz (%s s), %d channel(s); resolution 1/T = %s Hz\n", c.record.samples(),
                  format_number(1.0 / c.record.sample_interval, 6).c_str(), format_number(c.record.duration(), 6).c_str(), c.record.channels(),
                  format_number(c.spectrum.bin_width_hz, 4).c_str());
      std::printf("  %4s %14s %12s %10s %10s %12s\n", "mode", "f_n (Hz)", "+- (Hz)", "zeta", "+-", "peak/floor");
      for (std::size_t m = 0; m < c.spectrum.peaks.size(); ++m) {
        const auto& p = c.spectrum.peaks[m];
        std::printf("  %4zu %14.6f %12.2e %10.5f %10.1e %12.3g\n", m + 1, p.frequency_hz, p.frequency_sigma_hz,
                    p.damping_ratio, p.damping_sigma, p.peak_to_floor);
      }
    } else {
      std::printf("  measured frequencies (Hz, 1-sigma %s):", format_number(o.frequency_sigma, 6).c_str());
      for (Eigen::Index m = 0; m < c.fit.frequencies_hz.size(); ++m) std::printf(" %s", format_number(c.fit.frequencies_hz[m], 6).c_str());
      std::printf("\n");
    }
  }
  if (prob.beam_mass) std::printf("\nknown beam mass rhoA L = %s kg\n", format_number(*prob.beam_mass, 6).c_str());
  if (prob.static_tip)
    std::printf("\nstatic tip deflection %s m (1-sigma %s) under %s N\n", format_number(prob.static_tip->deflection, 6).c_str(),
                format_number(prob.static_tip->sigma, 6).c_str(), format_number(prob.static_tip->load, 6).c_str());
  std::printf("\n");
  if (!r.converged) {
    std::printf("The fit FAILED: %s\n", r.explanation.c_str());
  } else if (r.identifiable) {
    std::printf("EI   = %-12s +- %s N m^2 (1-sigma)\n", format_number(*r.EI, 6).c_str(), format_number(*r.EI_sigma, 3).c_str());
    std::printf("rhoA = %-12s +- %s kg/m\n", format_number(*r.rhoA, 6).c_str(), format_number(*r.rhoA_sigma, 3).c_str());
    std::printf("correlation(EI, rhoA) = %s; EI/rhoA = %s +- %s m^4/s^2\n", format_number(*r.correlation, 3).c_str(),
                format_number(r.ratio_EI_over_rhoA, 6).c_str(), format_number(r.ratio_sigma, 3).c_str());
  } else {
    std::printf("EI and rhoA are NOT identifiable from these data; only their ratio is:\n");
    std::printf("EI/rhoA = %s +- %s m^4/s^2 (1-sigma)\n", format_number(r.ratio_EI_over_rhoA, 6).c_str(), format_number(r.ratio_sigma, 3).c_str());
    std::printf("Every pair (EI, rhoA) with this ratio fits equally well, so no split is reported.\n");
    std::printf("%s\n", r.explanation.c_str());
  }
  if (r.converged) {
    std::printf("\nresiduals (model - measured, Hz):\n");
    for (std::size_t i = 0; i < configs.size() && i < r.residuals_hz.size(); ++i) {
      std::printf("  %s:", configs[i].source.c_str());
      for (Eigen::Index m = 0; m < r.residuals_hz[i].size(); ++m) std::printf(" %+.3e", r.residuals_hz[i][m]);
      std::printf("\n");
    }
    std::printf("chi^2 = %s with %d degree(s) of freedom\n", format_number(r.chi2, 4).c_str(), r.dof);
  }
  for (const auto& n : result.notes) std::printf("note: %s\n", n.c_str());
  for (const auto& w : warnings) std::printf("WARNING: %s\n", w.c_str());
  if (!files.empty()) {
    std::printf("\nwrote:");
    for (const auto& f : files) std::printf(" %s", f.c_str());
    std::printf("\n");
  }
  if (!o.out_dir.empty() && !r.identifiable) std::printf("(load.yaml not written: EI and rhoA are not identified)\n");
  std::fflush(stdout);
}

RobotLogExample robot_log_example() {
  RobotLogExample e;
  e.beam = {0.52, 200e9 * 0.02 * std::pow(1e-3, 3) / 12.0, 7850.0 * 0.02 * 1e-3};
  return e;
}

namespace {

/// The clamp moment (N m) of the example's strip after a unit-scaled tap at t = 0,
/// sampled at 1 kHz for `duration` s (noise-free modal superposition, free_decay.hpp).
Eigen::VectorXd clamp_moment(const RobotLogExample& e, double duration) {
  FreeDecaySpec s;
  s.beam = e.beam;
  s.modes = 3;
  s.damping_ratio = e.damping;
  s.tap_position = 0.6 * e.beam.length;
  s.tap_impulse = 1.0;
  s.sensors = {{0.005, SensorKind::kCurvature}};
  s.duration = duration;
  s.sample_rate = 1000.0;
  s.noise_relative = 0.0;
  const VibrationRecord r = simulate_free_decay(s);
  Eigen::VectorXd m = r.signals.col(0) * e.beam.EI;
  return m / m.cwiseAbs().maxCoeff();
}

}  // namespace

void write_robot_log_example(const std::string& path, const std::string& clean_path) {
  const RobotLogExample e = robot_log_example();
  // Time line (ms from the counter's start): segment 1 [0, 9500), gap, segment 2 [21100, 25000).
  std::vector<int> ms;
  for (int t = 0; t < 9500; ++t) ms.push_back(t);
  for (int t = 21100; t < 25000; ++t) ms.push_back(t);
  const int total = 25000;
  // The vibration (clamp moment, N m) on the full 1 kHz grid: one free decay per tap.
  Eigen::VectorXd moment = Eigen::VectorXd::Zero(total);
  for (std::size_t k = 0; k < e.taps_s.size(); ++k) {
    const int at = static_cast<int>(std::lround(e.taps_s[k] * 1000.0));
    const Eigen::VectorXd m = clamp_moment(e, (total - at) / 1000.0);
    moment.segment(at, total - at) += e.tap_moment[k] * m.head(total - at);
  }
  std::mt19937_64 rng(e.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  // Dropped samples: 29 runs of 1-4 samples (steps of 2-5 ms) in the first segment.
  std::vector<bool> keep(ms.size(), true);
  std::uniform_int_distribution<int> where(50, 9400), run(1, 4);
  for (int g = 0; g < 29; ++g) {
    const int at = where(rng), len = run(rng);
    for (int i = 0; i < len; ++i) keep[static_cast<std::size_t>(at + i)] = false;
  }
  const double q0[7] = {0.0, -0.7854, 0.0, -2.3562, 0.0, 1.5708, 0.7854};
  const double gravity[7] = {0.0, -11.2, 0.35, 7.9, 0.05, 0.61, 0.0};
  const double coupling[7] = {0.0, 0.9, 0.05, 0.7, 0.0, 1.0, 0.15};  // of the clamp moment into each joint torque
  std::ostringstream out;
  out << "# Simulated robot log (magmas identify --make-example DIR; experiments/studies/identify_study.cpp,\n"
      << "# write_robot_log_example): a 0.52 m steel strip (20 x 1 mm: EI = " << format_number(e.beam.EI, 6)
      << " N m^2, rhoA = " << format_number(e.beam.rhoA, 6) << " kg/m,\n"
      << "# beam mass " << format_number(e.beam.rhoA * e.beam.length, 6) << " kg) clamped to a 7-joint arm's flange, tapped at t = ";
  for (std::size_t k = 0; k < e.taps_s.size(); ++k) out << (k ? ", " : "") << e.taps_s[k];
  out << " s;\n# 3 modes, damping ratios " << e.damping[0] << ", " << e.damping[1] << ", " << e.damping[2]
      << "; logged at 1 kHz with a millisecond counter that skips (29 runs of 1-4 dropped samples)\n"
      << "# and an 11.6 s dropout; the joint torques tau_J carry the clamp moment (noise 0.005 N m), seed " << e.seed << ".\n";
  out << "time_ms";
  for (int j = 1; j <= 7; ++j) out << ", q[" << j << "]";
  for (int j = 1; j <= 7; ++j) out << ", dq[" << j << "]";
  for (int j = 1; j <= 7; ++j) out << ", tau_J[" << j << "]";
  for (int j = 1; j <= 7; ++j) out << ", tau_ext[" << j << "]";
  for (int j = 1; j <= 6; ++j) out << ", F_ext[" << j << "]";
  out << ", robot_mode, status, seq, temperature, tau_J[3]\n";
  std::vector<std::array<double, 3>> clean;  // the hand-cleaned columns tau_J[2], [4], [6]
  char buf[64];
  auto put = [&](double v, int decimals) {
    std::snprintf(buf, sizeof buf, ", %.*f", decimals, v);
    out << buf;
  };
  int seq = 0;
  for (std::size_t i = 0; i < ms.size(); ++i) {
    const int t = ms[i];
    const double m = moment[t];
    double tau[7];
    for (int j = 0; j < 7; ++j) tau[j] = gravity[j] + coupling[j] * m + 0.005 * normal(rng);
    if (t >= 1500 && t < 5500) clean.push_back({tau[1], tau[3], tau[5]});
    if (!keep[i]) continue;
    out << 1234567 + t;
    for (int j = 0; j < 7; ++j) put(q0[j] + 2e-5 * normal(rng) + (j == 5 ? 1e-4 * m : 0.0), 6);
    for (int j = 0; j < 7; ++j) put(2e-4 * normal(rng) + (j == 5 ? 2e-3 * m : 0.0), 5);
    for (int j = 0; j < 7; ++j) put(tau[j], 4);
    for (int j = 0; j < 7; ++j) put(tau[j] - gravity[j] + 0.02 * normal(rng), 4);
    for (int j = 0; j < 6; ++j) put((j == 1 ? 3.0 * m : j == 3 ? m : 0.0) + 0.05 * normal(rng), 3);
    const bool settling = std::any_of(e.taps_s.begin(), e.taps_s.end(), [&](double tap) {
      return t >= tap * 1000.0 && t < tap * 1000.0 + 30.0;
    });
    out << ", 2, " << (settling ? 0 : 1) << ", " << seq++;
    put(35.2 + 1e-4 * t / 1000.0 + 0.01 * normal(rng), 3);
    put(tau[2] + 0.002 * normal(rng), 4);
    out << '\n';
  }
  write_file_atomic(path, out.str());
  if (!clean_path.empty()) {
    std::ostringstream c;
    c << "# The free decay after the first tap of robot_log.csv, cleaned by hand: uniform 1 kHz, no dropped\n"
      << "# samples (their values as simulated), time in s, the three torques that carry the vibration\n"
      << "time,tau_J[2],tau_J[4],tau_J[6]\n";
    c.precision(10);
    for (std::size_t i = 0; i < clean.size(); ++i)
      c << (1.5 + 0.001 * static_cast<double>(i)) << ',' << clean[i][0] << ',' << clean[i][1] << ',' << clean[i][2] << '\n';
    write_file_atomic(clean_path, c.str());
  }
}

void write_identify_examples(const std::string& dir, const std::function<void(const std::string&)>& progress) {
  make_directories(dir);
  write_robot_log_example(dir + "/robot_log.csv");
  if (progress) progress("wrote " + dir + "/robot_log.csv");
  for (const auto& e : example_records()) {
    TapTestSpec s;
    s.beam = {kExampleLength, kExampleEI, kExampleRhoA};
    s.masses = {{kExampleLength, e.tip_mass}};
    s.modes = 4;
    s.damping_ratio = e.damping;
    s.tap_position = 0.7 * kExampleLength;
    s.sensors = {{kExampleLength, SensorKind::kDeflection}, {0.25, SensorKind::kCurvature}};
    s.duration = 25.0;
    s.sample_rate = 200.0;
    s.noise_relative = 0.02;
    s.seed = e.seed;
    const std::string path = dir + "/" + e.file;
    const VibrationRecord rec = simulate_tap_test(s, path);
    std::ostringstream comment;
    comment << "Simulated tap test (magmas identify --make-example DIR; identification/tap_test.hpp)\n"
            << "beam: L = " << kExampleLength << " m, EI = " << kExampleEI << " N m^2, rhoA = " << kExampleRhoA
            << " kg/m; tip mass " << e.tip_mass << " kg at x = L\n"
            << "tap: " << s.tap_force << " N for " << s.tap_duration << " s at x = " << s.tap_position
            << " m; 4 modes, damping ratios";
    for (double z : e.damping) comment << ' ' << z;
    comment << "\nchannels: deflection at x = L (m), curvature at x = 0.25 m (1/m); noise " << 100 * s.noise_relative
            << " % of each channel's RMS (seed " << e.seed << ")";
    io::write_vibration_csv(rec, path, 7, comment.str());
    if (progress) progress("wrote " + path);
  }
}


}  // namespace magmas::studies
