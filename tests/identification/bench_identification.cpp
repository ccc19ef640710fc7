// Benchmark (issue target: <= 50 ms): a 60 s free-decay record at 1 kHz with two
// channels, two tip-mass configurations, spectrum (FFTW, exponential window, 4x
// zero padding, peak refinement) and the Ceres fit of EI and rhoA. Run in Release:
//   build/tests/identification/bench_identification --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

#include "magmas/identification/beam_fit.hpp"
#include "magmas/identification/free_decay.hpp"
#include "magmas/identification/spectrum.hpp"

using namespace magmas::identification;

namespace {

VibrationRecord make_record(double tip_mass, std::uint64_t seed) {
  FreeDecaySpec spec;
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
  return simulate_free_decay(spec, "bench");
}

FitConfiguration to_config(const SpectrumResult& s, double tip_mass) {
  FitConfiguration c;
  c.masses = {{2.5, tip_mass}};
  c.frequencies_hz.resize(static_cast<Eigen::Index>(s.peaks.size()));
  c.sigma_hz.resizeLike(c.frequencies_hz);
  for (std::size_t i = 0; i < s.peaks.size(); ++i) {
    c.frequencies_hz[static_cast<Eigen::Index>(i)] = s.peaks[i].frequency_hz;
    c.sigma_hz[static_cast<Eigen::Index>(i)] = s.peaks[i].frequency_sigma_hz;
  }
  return c;
}

}  // namespace

// One record: spectrum only.
static void BM_Spectrum60s1kHz2ch(benchmark::State& state) {
  const auto rec = make_record(1.0, 1);
  SpectrumOptions opt;
  opt.modes = 2;
  for (auto _ : state) benchmark::DoNotOptimize(analyse_spectrum(rec, opt));
}
BENCHMARK(BM_Spectrum60s1kHz2ch)->Unit(benchmark::kMillisecond);

// The case: spectrum of a 60 s / 1 kHz / 2-channel record plus the fit
// (the second configuration's spectrum is computed too, so this is the full
// two-record identification).
static void BM_TwoRecordsSpectrumPlusFit(benchmark::State& state) {
  const auto r1 = make_record(0.5, 1), r2 = make_record(1.0, 2);
  SpectrumOptions opt;
  opt.modes = 2;
  for (auto _ : state) {
    BeamFitProblem prob;
    prob.length = 2.5;
    prob.configurations = {to_config(analyse_spectrum(r1, opt), 0.5), to_config(analyse_spectrum(r2, opt), 1.0)};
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
