// magmas.identify (EI and rhoA of the load from free-decay vibration records or measured natural
// frequencies, paper Sec. V; what `magmas identify` runs) and magmas.spectrum (the modal peaks of
// one record), on magmas::identification (spectrum.hpp: FFTW, beam_fit.hpp: Ceres).
//
// identify() converts numpy arrays (or file paths) to records and runs studies::run_identify, the
// pipeline of `magmas identify` (IdentifyOptions::records: records in memory); the tests compare
// its numbers with the CLI's (python/tests/test_identify.py).
#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include "magmas/core/error.hpp"
#include "magmas/identification/beam_fit.hpp"
#include "magmas/identification/spectrum.hpp"
#include "magmas/identification/vibration_record.hpp"
#include "magmas/core/format.hpp"
#include "magmas/io/record_file.hpp"
#include "py_common.hpp"
#include "studies/identify_study.hpp"

namespace magmas::python {

namespace {

using namespace magmas::identification;

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::string num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

/// A record from a numpy array (`name` names the argument in messages):
///  - sample_rate given (Hz): `a` holds signals only, (N,) one channel or (N, C) channels;
///    the first sample is at t = 0;
///  - sample_rate None: `a` is (N, 1 + C), column 0 the time (s, increasing with a constant step,
///    relative jitter <= 1e-2 as the CSV reader allows), then C >= 1 signal columns: the layout of
///    the CSV files (experiments/data/*.csv), start_time = t_0, dt = (t_last - t_0) / (N - 1).
/// N >= 16 samples, every value finite. Throws InputError naming `name`.
VibrationRecord record_from_array(const Array& a, std::optional<double> sample_rate, const std::string& name) {
  if (a.ndim() != 1 && a.ndim() != 2)
    throw InputError(name + ": expected a 1-D signal or a 2-D (samples, columns) array, got " + std::to_string(a.ndim()) +
                     " dimensions");
  const auto rows = static_cast<Eigen::Index>(a.shape(0));
  const auto cols = static_cast<Eigen::Index>(a.ndim() == 2 ? a.shape(1) : 1);
  const double* p = a.data();
  for (Eigen::Index i = 0; i < rows * cols; ++i)
    if (!std::isfinite(p[i]))
      throw InputError(name + ": sample " + std::to_string(i / cols) + ", column " + std::to_string(i % cols) +
                       " is not a finite number (" + num(p[i]) + ")");
  VibrationRecord r;
  r.source = name;
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> m(p, rows, cols);
  if (sample_rate) {
    if (!(*sample_rate > 0.0) || !std::isfinite(*sample_rate))
      throw InputError("sample_rate: " + num(*sample_rate) + ", expected a finite rate > 0 Hz");
    if (cols < 1) throw InputError(name + ": no signal column");
    r.sample_interval = 1.0 / *sample_rate;
    r.start_time = 0.0;
    r.signals = m;
  } else {
    if (a.ndim() != 2 || cols < 2)
      throw InputError(name + ": without sample_rate, expected an (N, 1 + C) array [t, signal...] (time in s first), got shape (" +
                       std::to_string(rows) + (a.ndim() == 2 ? ", " + std::to_string(cols) : std::string(",")) +
                       "); give sample_rate= for signals without a time column");
    if (rows >= 2) {
      const double dt = (m(rows - 1, 0) - m(0, 0)) / static_cast<double>(rows - 1);
      if (!(dt > 0.0)) throw InputError(name + ": time (column 0) must increase, got t_0 = " + num(m(0, 0)) + " s, t_last = " + num(m(rows - 1, 0)) + " s");
      for (Eigen::Index i = 1; i < rows; ++i) {
        const double step = m(i, 0) - m(i - 1, 0);
        if (!(std::abs(step - dt) <= 1e-2 * dt))
          throw InputError(name + ": time (column 0) must increase with a constant step; step " + std::to_string(i) +
                           " is " + num(step) + " s, the mean step " + num(dt) + " s");
      }
      r.sample_interval = dt;
    }
    r.start_time = rows > 0 ? m(0, 0) : 0.0;
    r.signals = m.rightCols(cols - 1);
  }
  if (rows < 16)
    throw InputError(name + ": " + std::to_string(rows) + " samples, expected at least 16 (a free-decay record)");
  for (Eigen::Index c = 0; c < r.signals.cols(); ++c) r.channel_names.push_back("signal_" + std::to_string(c));
  return r;
}

/// A record argument: a numpy array (see record_from_array) or a CSV file path (io::read_vibration_csv,
/// the CLI's reader: then identical numbers to `magmas identify --data PATH`).
using RecordArg = std::variant<std::string, Array>;

VibrationRecord record_from_arg(const RecordArg& a, std::optional<double> sample_rate, const std::string& name) {
  if (std::holds_alternative<std::string>(a)) {
    try {
      return io::read_vibration_csv(std::get<std::string>(a));
    } catch (const InputError& e) {
      throw InputError(name + ": " + e.what());
    }
  }
  return record_from_array(std::get<Array>(a), sample_rate, name);
}

py::array_t<double> to_numpy(const Eigen::VectorXd& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.data(), v.data() + v.size(), a.mutable_data());
  return a;
}

py::array_t<double> to_numpy(const std::vector<double>& v) {
  return to_numpy(Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()))));
}

py::object optional_float(const std::optional<double>& v) { return v ? py::object(py::float_(*v)) : py::object(py::none()); }

/// The peaks of a spectrum as a dict of (K,) arrays (mode i = index i).
py::dict peaks_dict(const SpectrumResult& s) {
  const auto k = static_cast<Eigen::Index>(s.peaks.size());
  Eigen::VectorXd f(k), fs(k), fd(k), z(k), zs(k), fp(k), pf(k), pr(k);
  for (Eigen::Index i = 0; i < k; ++i) {
    const auto& p = s.peaks[static_cast<std::size_t>(i)];
    f(i) = p.frequency_hz;
    fs(i) = p.frequency_sigma_hz;
    fd(i) = p.damped_frequency_hz;
    z(i) = p.damping_ratio;
    zs(i) = p.damping_sigma;
    fp(i) = p.peak_frequency_hz;
    pf(i) = p.peak_to_floor;
    pr(i) = p.prominence;
  }
  py::dict d;
  d["frequency_hz"] = to_numpy(f);
  d["frequency_sigma_hz"] = to_numpy(fs);
  d["damped_frequency_hz"] = to_numpy(fd);
  d["damping_ratio"] = to_numpy(z);
  d["damping_sigma"] = to_numpy(zs);
  d["peak_frequency_hz"] = to_numpy(fp);
  d["peak_to_floor"] = to_numpy(pf);
  d["prominence"] = to_numpy(pr);
  return d;
}

/// The record checks and detection details of a spectrum (shared by identify's records and spectrum()).
void add_spectrum_details(py::dict& d, const SpectrumResult& s, const VibrationRecord& rec) {
  d["peaks"] = peaks_dict(s);
  d["analysed_from_s"] = s.analysed_from_s;
  d["analysed_samples"] = s.analysed_samples;
  d["excitation_times_s"] = to_numpy(s.excitation_times_s);
  d["clipped_channels"] = s.clipped_channels;
  d["lines_hz"] = to_numpy(s.lines_hz);
  d["harmonics_hz"] = to_numpy(s.harmonics_hz);
  d["bootstrap_replicas"] = s.bootstrap_replicas;
  d["warnings"] = s.warnings;
  d["samples"] = rec.samples();
  d["sample_rate_hz"] = 1.0 / rec.sample_interval;
  d["channels"] = rec.channel_names;
  d["bin_width_hz"] = s.bin_width_hz;
}

SpectrumOptions spectrum_options(int modes, int bootstrap, double min_frequency, double max_frequency) {
  if (modes < 1 || modes > 30) throw InputError("modes: " + std::to_string(modes) + ", expected 1..30");
  if (bootstrap < 0 || bootstrap > 1000) throw InputError("bootstrap: " + std::to_string(bootstrap) + ", expected 0..1000");
  if (!(min_frequency >= 0.0) || !std::isfinite(min_frequency))
    throw InputError("min_frequency: " + num(min_frequency) + ", expected finite >= 0 Hz (0: from 3 bins)");
  if (!(max_frequency >= 0.0) || !std::isfinite(max_frequency))
    throw InputError("max_frequency: " + num(max_frequency) + ", expected finite >= 0 Hz (0: 0.8 Nyquist)");
  SpectrumOptions o;
  o.modes = modes;
  o.bootstrap_replicas = bootstrap;
  o.min_frequency = min_frequency;
  o.max_frequency = max_frequency;
  if (auto e = o.validate()) throw InputError("modes/min_frequency/max_frequency: " + *e);
  return o;
}

/// The `records` argument as a list of records: a sequence (list, tuple) of records, each a str
/// path or an array-like; a single array or path is refused with a hint (numpy would otherwise
/// iterate its rows as records).
std::vector<RecordArg> records_from_object(const py::object& obj) {
  if (obj.is_none()) return {};
  if (py::isinstance<py::str>(obj) || py::isinstance<py::array>(obj))
    throw InputError("records: expected a list of records, got a single " +
                     std::string(py::isinstance<py::str>(obj) ? "path" : "array") + "; wrap it in a list: [record]");
  if (!py::isinstance<py::sequence>(obj))
    throw InputError("records: expected a list of records (arrays or CSV paths), got " + py::repr(obj).cast<std::string>());
  std::vector<RecordArg> out;
  std::size_t i = 0;
  for (const auto& e : obj) {
    if (py::isinstance<py::str>(e)) {
      out.emplace_back(e.cast<std::string>());
    } else {
      try {
        out.emplace_back(Array::ensure(e));
      } catch (const py::error_already_set&) {
        throw InputError("records[" + std::to_string(i) + "]: expected a numpy array of numbers or a CSV path, got " +
                         py::repr(e).cast<std::string>());
      }
      if (!std::get<Array>(out.back()))
        throw InputError("records[" + std::to_string(i) + "]: expected a numpy array of numbers or a CSV path, got " +
                         py::repr(e).cast<std::string>());
    }
    ++i;
  }
  return out;
}

py::dict identify(const py::object& records_arg, const std::optional<std::vector<double>>& tip_masses_arg,
                  double length, std::optional<double> sample_rate,
                  const std::optional<std::vector<std::vector<double>>>& frequencies_arg,
                  std::optional<double> tip_position, double frequency_sigma, std::optional<double> beam_mass,
                  double beam_mass_sigma, std::optional<double> rhoA, double static_load, double static_deflection,
                  double static_sigma, int modes, int bootstrap, double min_frequency, double max_frequency) {
  const std::vector<RecordArg> records = records_from_object(records_arg);
  const std::vector<std::vector<double>> frequencies = frequencies_arg.value_or(std::vector<std::vector<double>>{});
  // The checks of IdentifyOptions::validate, naming the Python arguments.
  if (!(length > 0.0) || !std::isfinite(length))
    throw InputError("length: " + num(length) + ", expected the load's length in m (> 0)");
  const std::size_t count = records.size() + frequencies.size();
  if (count == 0) throw InputError("records, frequencies: give at least one record or one frequency set");
  std::vector<double> tip_masses = tip_masses_arg.value_or(std::vector<double>{});
  if (!tip_masses.empty() && tip_masses.size() != count)
    throw InputError("tip_masses: " + std::to_string(tip_masses.size()) + " value(s) for " + std::to_string(count) +
                     " configuration(s) (" + std::to_string(records.size()) + " records, " +
                     std::to_string(frequencies.size()) + " frequency sets); expected one per configuration "
                     "(records first), or None");
  for (std::size_t i = 0; i < tip_masses.size(); ++i)
    if (!(tip_masses[i] >= 0.0) || !std::isfinite(tip_masses[i]))
      throw InputError("tip_masses[" + std::to_string(i) + "]: " + num(tip_masses[i]) + ", expected a finite mass >= 0 kg");
  const double tip_x = tip_position.value_or(length);
  if (!(tip_x > 0.0 && tip_x <= length))
    throw InputError("tip_position: " + num(tip_x) + " m, expected in (0, length = " + num(length) + "]");
  if (!(frequency_sigma > 0.0) || !std::isfinite(frequency_sigma))
    throw InputError("frequency_sigma: " + num(frequency_sigma) + ", expected > 0 Hz");
  if (beam_mass && rhoA) throw InputError("beam_mass, rhoA: they say the same thing (rhoA L); give one");
  if (beam_mass && (!(*beam_mass > 0.0) || !std::isfinite(*beam_mass)))
    throw InputError("beam_mass: " + num(*beam_mass) + ", expected a finite mass > 0 kg");
  if (rhoA && (!(*rhoA > 0.0) || !std::isfinite(*rhoA)))
    throw InputError("rhoA: " + num(*rhoA) + ", expected a finite linear density > 0 kg/m");
  if (!(beam_mass_sigma >= 0.0) || !std::isfinite(beam_mass_sigma))
    throw InputError("beam_mass_sigma: " + num(beam_mass_sigma) + ", expected >= 0 kg (0: 0.1 % of the beam mass)");
  if (!std::isfinite(static_load) || !std::isfinite(static_deflection) || !(static_sigma >= 0.0) ||
      !std::isfinite(static_sigma))
    throw InputError("static_load, static_deflection, static_sigma: expected finite values (N, m, m >= 0)");
  if ((static_load != 0.0 || static_deflection != 0.0) && (static_load == 0.0 || static_deflection == 0.0))
    throw InputError("static_load and static_deflection go together (N and m, same sign), got " + num(static_load) +
                     " N and " + num(static_deflection) + " m");
  for (std::size_t s = 0; s < frequencies.size(); ++s) {
    if (frequencies[s].empty()) throw InputError("frequencies[" + std::to_string(s) + "]: empty, expected f1, f2, ... Hz");
    for (std::size_t i = 0; i < frequencies[s].size(); ++i)
      if (!(frequencies[s][i] > 0.0) || !std::isfinite(frequencies[s][i]))
        throw InputError("frequencies[" + std::to_string(s) + "][" + std::to_string(i) + "]: " + num(frequencies[s][i]) +
                         ", expected a finite frequency > 0 Hz");
  }
  const SpectrumOptions sopt = spectrum_options(modes, bootstrap, min_frequency, max_frequency);

  // The pipeline is the CLI's (studies::run_identify: spectra, the fit, the re-analysis of a
  // record whose peak was discarded as a harmonic, the status): records converted (and checked)
  // under the GIL, the numerics without it.
  studies::IdentifyOptions o;
  o.length = length;
  o.tip_mass = tip_masses;
  o.tip_position = tip_position.value_or(0.0);
  o.frequency_sigma = frequency_sigma;
  o.beam_mass = beam_mass.value_or(0.0);
  o.beam_mass_sigma = beam_mass_sigma;
  o.rhoA = rhoA.value_or(0.0);
  o.static_load = static_load;
  o.static_deflection = static_deflection;
  o.static_sigma = static_sigma;
  o.modes = sopt.modes;
  o.bootstrap = sopt.bootstrap_replicas;
  o.min_frequency = sopt.min_frequency;
  o.max_frequency = sopt.max_frequency;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const std::string name = "records[" + std::to_string(i) + "]";
    o.records.push_back(record_from_arg(records[i], sample_rate, name));
    if (std::holds_alternative<std::string>(records[i])) o.records.back().source = std::get<std::string>(records[i]);
  }
  for (const auto& f : frequencies) {
    std::string list;
    for (double v : f) {
      if (!list.empty()) list += ',';
      list += format_number(v, 17);  // reads back exactly
    }
    o.frequencies.push_back(list);
  }
  studies::IdentifyResult result;
  {
    py::gil_scoped_release release;
    result = studies::run_identify(o);
  }
  const auto& configs = result.configurations;
  const BeamFitResult& r = result.fit;
  const BeamFitProblem& prob = result.problem;
  const std::vector<std::string>& warnings = result.warnings;
  const std::string& status = result.status;

  py::dict d;
  d["status"] = status;
  d["success"] = r.converged && r.identifiable;
  d["message"] = r.converged ? py::object(py::none()) : py::object(py::str("the fit failed: " + r.explanation));
  d["converged"] = r.converged;
  d["identifiable"] = r.identifiable;
  d["explanation"] = r.explanation;
  d["EI"] = optional_float(r.EI);
  d["EI_sigma"] = optional_float(r.EI_sigma);
  d["rhoA"] = optional_float(r.rhoA);
  d["rhoA_sigma"] = optional_float(r.rhoA_sigma);
  d["correlation"] = optional_float(r.correlation);
  d["ratio_EI_over_rhoA"] = r.ratio_EI_over_rhoA;
  d["ratio_sigma"] = r.ratio_sigma;
  d["chi2"] = r.chi2;
  d["dof"] = r.dof;
  d["covariance_scale"] = r.covariance_scale;
  d["beam_mass_residual"] = optional_float(r.beam_mass_residual);
  d["static_tip_residual"] = optional_float(r.static_tip_residual);
  d["solver"] = r.solver_report;
  d["length"] = length;
  d["beam_mass"] = optional_float(prob.beam_mass);
  d["tip_position"] = tip_x;
  d["warnings"] = warnings;
  py::list recs;
  for (std::size_t i = 0; i < configs.size(); ++i) {
    const auto& c = configs[i];
    py::dict jc;
    jc["source"] = c.source;
    jc["kind"] = c.is_record ? "record" : "frequencies";
    jc["tip_mass"] = c.tip_mass;
    jc["tip_position"] = tip_x;
    jc["frequencies_hz"] = to_numpy(c.fit.frequencies_hz);
    jc["frequency_sigma_hz"] = to_numpy(c.fit.sigma_hz);
    if (i < r.model_frequencies_hz.size()) {
      jc["model_frequencies_hz"] = to_numpy(r.model_frequencies_hz[i]);
      jc["residuals_hz"] = to_numpy(r.residuals_hz[i]);
    } else {
      jc["model_frequencies_hz"] = py::none();
      jc["residuals_hz"] = py::none();
    }
    if (c.is_record) {
      add_spectrum_details(jc, c.spectrum, c.record);
      jc["damping_ratio"] = jc["peaks"]["damping_ratio"];
      jc["damping_sigma"] = jc["peaks"]["damping_sigma"];
    } else {
      jc["damping_ratio"] = py::none();
      jc["damping_sigma"] = py::none();
    }
    recs.append(jc);
  }
  d["records"] = recs;
  return d;
}

py::dict spectrum(const RecordArg& record, std::optional<double> sample_rate, int modes, int bootstrap,
                  double min_frequency, double max_frequency) {
  const SpectrumOptions o = spectrum_options(modes, bootstrap, min_frequency, max_frequency);
  const VibrationRecord rec = record_from_arg(record, sample_rate, "signal");
  SpectrumResult s;
  {
    py::gil_scoped_release release;
    try {
      s = analyse_spectrum(rec, o);
    } catch (const InputError& e) {
      if (rec.source == "signal") throw;  // already named
      throw InputError(std::string("signal: ") + e.what());
    }
  }
  py::dict d;
  d["frequency_hz"] = to_numpy(s.frequency_hz);
  d["power"] = to_numpy(s.power);
  d["noise_floor"] = s.noise_floor;
  d["padded_bin_hz"] = s.padded_bin_hz;
  d["window_decay_rate"] = s.window_decay_rate;
  d["rejected_hz"] = to_numpy(s.rejected_hz);
  add_spectrum_details(d, s, rec);
  return d;
}

constexpr const char* kRecordDoc = R"doc(
A record is a free-decay (hammer-tap) vibration record, starting at or after the excitation:
  - a CSV file path (str): the `magmas identify --data` format (time column, then signals);
  - with sample_rate (Hz): a numpy array of signals only, (N,) one channel or (N, C) channels
    (any units each: every channel is normalised by its RMS), the first sample at t = 0;
  - without sample_rate: an (N, 1 + C) array [t, signal...], t in s increasing with a constant
    step (the CSV layout; np.loadtxt(path, delimiter=",", comments="#", skiprows=...) of a file).
N >= 16 samples, all finite.)doc";

}  // namespace

void bind_identification(py::module_& m) {
  const std::string identify_doc = std::string(R"doc(
Identification of the load's EI (N m^2) and rhoA (kg/m) from free-decay records and/or measured
natural frequencies (`magmas identify`; paper Sec. V).

records: list of records (see below); tip_masses: kg, one per configuration, records first, then
the frequency sets (None: all bare); length: load length L, m. Optional (the CLI's defaults):
  sample_rate     Hz, for records given as signals without a time column
  frequencies     measured frequency sets [[f1, f2, ...], ...], Hz, modes 1, 2, ...
  tip_position    m from the clamp of the tip masses (None: L)
  frequency_sigma 1-sigma of the frequency sets' values, Hz (0.01)
  beam_mass       measured rhoA L, kg (separates EI from rhoA) or rhoA, kg/m (not both)
  beam_mass_sigma 1-sigma of the beam mass, kg (0: 0.1 %)
  static_load, static_deflection, static_sigma: a static tip test P (N), its added tip
                  deflection (m), its 1-sigma (m, 0: 1 %)
  modes           modes to find in each record (2); bootstrap: replicas behind the records'
                  frequency sigmas (30; 0: the local fit's, too small)
  min_frequency, max_frequency: Hz, band searched in records (0: 3 bins, 0.8 Nyquist)
)doc") + kRecordDoc + R"doc(

Returns a dict, the keys of `magmas identify --json`: status ('ok', 'warning': an estimate but a
check fired, see `warnings`; 'not_identifiable': only EI/rhoA; 'failed'), success (converged and
identifiable), message (None unless failed), converged, identifiable, explanation, EI, EI_sigma,
rhoA, rhoA_sigma, correlation (None unless identifiable), ratio_EI_over_rhoA (m^4/s^2),
ratio_sigma, chi2, dof, covariance_scale, beam_mass_residual (kg), static_tip_residual (m),
solver, length, beam_mass, tip_position, warnings, and `records`: one dict per configuration with
source, kind ('record' or 'frequencies'), tip_mass, frequencies_hz (K,), frequency_sigma_hz (K,),
model_frequencies_hz (K,), residuals_hz (K,) (model - measured), damping_ratio (K,) and
damping_sigma (K,) (records; None for frequency sets), peaks (dict of (K,) arrays) and the record
checks (lines_hz, harmonics_hz, excitation_times_s, clipped_channels, warnings, ...).
A failed or non-identifiable fit is a status, not an exception; bad input (shapes, NaN, counts,
negative masses, a record with fewer modes than asked) raises ValueError naming the argument.)doc";
  m.def("identify", &identify, py::arg("records"), py::arg("tip_masses") = py::none(), py::arg("length"),
        py::kw_only(), py::arg("sample_rate") = py::none(), py::arg("frequencies") = py::none(),
        py::arg("tip_position") = py::none(), py::arg("frequency_sigma") = 0.01, py::arg("beam_mass") = py::none(),
        py::arg("beam_mass_sigma") = 0.0, py::arg("rhoA") = py::none(), py::arg("static_load") = 0.0,
        py::arg("static_deflection") = 0.0, py::arg("static_sigma") = 0.0, py::arg("modes") = 2,
        py::arg("bootstrap") = 30, py::arg("min_frequency") = 0.0, py::arg("max_frequency") = 0.0,
        identify_doc.c_str());

  const std::string spectrum_doc = std::string(R"doc(
The modal peaks of one free-decay record (identification/spectrum.hpp: exponential window,
zero padding, FFT, prominent peaks, sub-bin rational fit, damping, bootstrap sigmas).

signal: a record (below); sample_rate: Hz (for signals without a time column); modes: modes to
find (2); bootstrap: replicas (30); min_frequency, max_frequency: Hz band (0: defaults).
)doc") + kRecordDoc + R"doc(

Returns a dict: frequency_hz (M,) the padded FFT bins, Hz; power (M,) channel-summed power of the
windowed normalised signals; noise_floor; padded_bin_hz; bin_width_hz (1/T); window_decay_rate
(1/s); peaks (dict of (K,) arrays: frequency_hz, frequency_sigma_hz, damped_frequency_hz,
damping_ratio, damping_sigma, peak_frequency_hz, peak_to_floor, prominence); rejected_hz,
lines_hz, harmonics_hz, excitation_times_s (s), clipped_channels, warnings, samples,
sample_rate_hz, analysed_from_s, analysed_samples. Fewer modes than asked: ValueError.)doc";
  m.def("spectrum", &spectrum, py::arg("signal"), py::arg("sample_rate") = py::none(), py::kw_only(),
        py::arg("modes") = 2, py::arg("bootstrap") = 30, py::arg("min_frequency") = 0.0,
        py::arg("max_frequency") = 0.0, spectrum_doc.c_str());
}

}  // namespace magmas::python
