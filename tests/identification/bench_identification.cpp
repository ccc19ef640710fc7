// Benchmark: a 60 s free-decay record at 1 kHz with two
// channels, two tip-mass configurations, spectrum (FFTW, exponential window, 4x
// zero padding, peak refinement) and the Ceres fit of EI and rhoA, through the one-shot
// API and with a reused SpectrumWorkspace (the bootstrap of the sigmas, 30 replicas,
// dominates). Run in Release:
//   build/tests/identification/bench_identification --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>

#include "magmas/identification/beam_fit.hpp"
#include "magmas/identification/free_decay.hpp"
#include "magmas/io/record_file.hpp"
#include "magmas/identification/tap_test.hpp"
#include "magmas/identification/spectrum.hpp"

using namespace magmas::identification;

namespace {

// The record is simulated by the multibody simulator (tap_test.hpp), outside the timing.
VibrationRecord make_record(double tip_mass, std::uint64_t seed) {
  TapTestSpec spec;
  spec.beam = {2.5, 51.3, 0.205};  // the paper's load
  spec.masses = {{2.5, tip_mass}};
  spec.modes = 4;
  spec.damping_ratio = {0.01, 0.02, 0.04, 0.05};
  spec.tap_position = 1.75;
  spec.sensors = {{2.5, SensorKind::kDeflection}, {1.25, SensorKind::kAcceleration}};
  spec.duration = 60.0;
  spec.sample_rate = 1000.0;
  spec.noise_relative = 0.02;
  spec.seed = seed;
  return simulate_tap_test(spec, "bench");
}

FitConfiguration to_config(const SpectrumResult& s, double tip_mass) { return configuration_from_spectrum(s, {{2.5, tip_mass}}); }

}  // namespace

// One record: spectrum only. Arg 0: the one-shot API (allocates ~14 MB per call);
// 1: a reused SpectrumWorkspace and result (no allocation after the first call).
static void BM_Spectrum60s1kHz2ch(benchmark::State& state) {
  const auto rec = make_record(1.0, 1);
  SpectrumOptions opt;
  opt.modes = 2;
  SpectrumWorkspace ws;
  SpectrumResult res;
  for (auto _ : state) {
    if (state.range(0) == 0)
      benchmark::DoNotOptimize(analyse_spectrum(rec, opt));
    else
      analyse_spectrum(rec, opt, ws, res);
    benchmark::DoNotOptimize(res.peaks.data());
  }
}
BENCHMARK(BM_Spectrum60s1kHz2ch)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The target case: one 60 s / 1 kHz / 2-channel record (1 kg at the tip, which makes
// EI and rhoA identifiable on its own), spectrum plus fit. Arg 0: one-shot API; 1: workspace.
static void BM_OneRecordSpectrumPlusFit(benchmark::State& state) {
  const auto rec = make_record(1.0, 1);
  SpectrumOptions opt;
  opt.modes = 2;
  SpectrumWorkspace ws;
  SpectrumResult res;
  for (auto _ : state) {
    if (state.range(0) == 0)
      res = analyse_spectrum(rec, opt);
    else
      analyse_spectrum(rec, opt, ws, res);
    BeamFitProblem prob;
    prob.length = 2.5;
    prob.configurations = {to_config(res, 1.0)};
    const auto r = fit_beam(prob);
    if (!r.identifiable) state.SkipWithError("not identifiable");
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_OneRecordSpectrumPlusFit)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// Two records (0.5 kg and 1 kg), both spectra plus the fit, with a workspace.
static void BM_TwoRecordsSpectrumPlusFit(benchmark::State& state) {
  const auto r1 = make_record(0.5, 1), r2 = make_record(1.0, 2);
  SpectrumOptions opt;
  opt.modes = 2;
  SpectrumWorkspace ws;
  SpectrumResult s1, s2;
  for (auto _ : state) {
    analyse_spectrum(r1, opt, ws, s1);
    analyse_spectrum(r2, opt, ws, s2);
    BeamFitProblem prob;
    prob.length = 2.5;
    prob.configurations = {to_config(s1, 0.5), to_config(s2, 1.0)};
    benchmark::DoNotOptimize(fit_beam(prob));
  }
}
BENCHMARK(BM_TwoRecordsSpectrumPlusFit)->Unit(benchmark::kMillisecond);

// The fit alone (4 frequencies, 2 configurations).
static void BM_FitOnly(benchmark::State& state) {
  SpectrumOptions opt;
  opt.modes = 2;
  BeamFitProblem prob;
  prob.length = 2.5;
  prob.configurations = {to_config(analyse_spectrum(make_record(0.5, 1), opt), 0.5),
                         to_config(analyse_spectrum(make_record(1.0, 2), opt), 1.0)};
  for (auto _ : state) benchmark::DoNotOptimize(fit_beam(prob));
}
BENCHMARK(BM_FitOnly)->Unit(benchmark::kMillisecond);


// The long record of issue 19: 10 min at 10 kHz, 2 channels (6e6 samples), by modal
// superposition (free_decay.hpp, the paper's load with the 1 kg robot at the tip). The
// fixture writes it (7 significant digits, ~200 MB) to $MAGMAS_LONG_RECORD, default
// /tmp/magmas_10min_10kHz.csv, if absent, for `/usr/bin/time -v magmas identify` on it;
// the benchmark is the spectrum of the record read back (Arg: bootstrap replicas).
static VibrationRecord long_record() {
  const char* env = std::getenv("MAGMAS_LONG_RECORD");
  const std::string path = env != nullptr ? env : "/tmp/magmas_10min_10kHz.csv";
  if (!std::filesystem::exists(path)) {
    FreeDecaySpec s;
    s.beam = {2.5, 51.3, 0.205};
    s.masses = {{2.5, 1.0}};
    s.modes = 4;
    s.damping_ratio = {0.01, 0.03, 0.04, 0.05};
    s.tap_position = 1.75;
    s.tap_impulse = 0.04;
    s.sensors = {{2.5, SensorKind::kDeflection}, {0.25, SensorKind::kCurvature}};
    s.duration = 600.0;
    s.sample_rate = 10000.0;
    s.noise_relative = 0.02;
    s.seed = 3;
    magmas::io::write_vibration_csv(simulate_free_decay(s, path), path, 7,
                                    "10 min at 10 kHz, 2 channels (bench_identification, issue 19)");
  }
  return magmas::io::read_vibration_csv(path);
}

static void BM_Spectrum10min10kHz2ch(benchmark::State& state) {
  const auto rec = long_record();
  SpectrumOptions opt;
  opt.modes = 2;
  opt.bootstrap_replicas = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(analyse_spectrum(rec, opt));
}
BENCHMARK(BM_Spectrum10min10kHz2ch)->Arg(0)->Arg(30)->Iterations(1)->Unit(benchmark::kMillisecond);
