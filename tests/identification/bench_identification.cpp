// Benchmark: a 60 s free-decay record at 1 kHz with two
// channels, two tip-mass configurations, spectrum (FFTW, exponential window, 4x
// zero padding, peak refinement) and the Ceres fit of EI and rhoA, through the one-shot
// API and with a reused SpectrumWorkspace (the bootstrap of the sigmas, 30 replicas,
// dominates). Run in Release:
//   build/tests/identification/bench_identification --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

#include "magmas/identification/beam_fit.hpp"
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
