#include "studies/identify_study.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "magmas/core/atomic_file.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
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

json peaks_json(const SpectrumResult& s) {
  json j = json::array();
  for (const auto& p : s.peaks)
    j.push_back({{"frequency_hz", p.frequency_hz},
                 {"frequency_sigma_hz", p.frequency_sigma_hz},
                 {"damped_frequency_hz", p.damped_frequency_hz},
                 {"damping_ratio", p.damping_ratio},
                 {"damping_sigma", p.damping_sigma},
                 {"peak_to_floor", p.peak_to_floor},
                 {"prominence", p.prominence}});
  return j;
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

void write_spectrum_figure(const std::string& dir, const std::vector<IdentifyConfiguration>& configs) {
  std::vector<const IdentifyConfiguration*> recs;
  for (const auto& c : configs)
    if (c.is_record) recs.push_back(&c);
  std::ostringstream gp;
  gp << "set terminal pngcairo size 1100," << 250 + 300 * recs.size() << " font 'Sans,11'\nset output '@OUT@'\n"
     << "set multiplot layout " << recs.size() << ",1 title 'Spectra of the records (exponential window) and the detected modes'\n"
     << "set grid\nset logscale y\nset xlabel 'f (Hz)'\nset ylabel 'power / noise floor'\nset key top right\n";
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
  SpectrumWorkspace workspace;  // the records' FFT buffers, shared
  for (std::size_t i = 0; i < count; ++i) {
    IdentifyConfiguration c;
    c.tip_mass = o.tip_mass.empty() ? 0.0 : o.tip_mass[i];
    if (c.tip_mass > 0.0) c.fit.masses = {{tip_x, c.tip_mass}};
    if (i < records) {
      c.is_record = true;
      c.source = i < o.records.size() ? o.records[i].source : o.data[i - o.records.size()];
      if (count > 1 || records > 1)
        say("[" + std::to_string(i + 1) + "/" + std::to_string(records) + "] spectrum of " + c.source);
      c.record = i < o.records.size() ? o.records[i] : io::read_vibration_csv(c.source);
      try {
        analyse_spectrum(c.record, sopt, workspace, c.spectrum);
      } catch (const FewerModesError& e) {
        throw InputError(std::string(e.what()) + aliasing_hint(e, o, c.fit.masses));
      }
      set_record_frequencies(c);
    } else {
      const std::string flag = "--frequencies #" + std::to_string(i - records + 1);
      c.source = o.frequencies[i - records];
      const auto f = parse_number_list(flag, c.source);
      c.fit.frequencies_hz = Eigen::Map<const Eigen::VectorXd>(f.data(), static_cast<Eigen::Index>(f.size()));
      c.fit.sigma_hz = Eigen::VectorXd::Constant(c.fit.frequencies_hz.size(), o.frequency_sigma);
      c.source = "frequencies " + c.source;
    }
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
  std::vector<std::string> warnings;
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
      jc["peaks"] = peaks_json(c.spectrum);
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
        write_spectrum_figure(o.out_dir, configs);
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
  for (const auto& w : warnings) std::printf("WARNING: %s\n", w.c_str());
  if (!files.empty()) {
    std::printf("\nwrote:");
    for (const auto& f : files) std::printf(" %s", f.c_str());
    std::printf("\n");
  }
  if (!o.out_dir.empty() && !r.identifiable) std::printf("(load.yaml not written: EI and rhoA are not identified)\n");
  std::fflush(stdout);
}

void write_identify_examples(const std::string& dir, const std::function<void(const std::string&)>& progress) {
  make_directories(dir);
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
