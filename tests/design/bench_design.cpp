// Attachment design search speed (target: k = 2 search <= 1 s). Run in Release:
//   bench_design --benchmark_min_time=0.05
// The paper's load (L = 2.5 m, EI = 51.3 N m^2, rhoA = 0.205 kg/m, 2 modes), robots of 1 kg.
// Measured (Release, gcc 12, a shared 2-core machine; CPU time, wall about twice under load):
// one measure evaluation 60-70 us; search k = 1: 15 ms (237 evaluations), k = 2: 86 ms (690),
// k = 3: 260 ms (1237).
#include <benchmark/benchmark.h>

#include "magmas/control/attachment_measure.hpp"
#include "magmas/design/attachment_design.hpp"

namespace {

magmas::design::AttachmentProblem paper_problem(int k) {
  magmas::design::AttachmentProblem p;
  p.beam = {2.5, 51.3, 0.205};
  p.modes = 2;
  p.masses.assign(k, 1.0);
  p.x_min = 0.25;
  p.min_spacing = 0.3;
  return p;
}

void BM_MeasureOneRobot(benchmark::State& state) {
  const magmas::BeamProperties beam{2.5, 51.3, 0.205};
  double x = 1.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(magmas::control::attachment_measure(beam, {{x, 1.0}}, 2));
    x = x > 2.4 ? 1.0 : x + 0.01;
  }
}
BENCHMARK(BM_MeasureOneRobot)->Unit(benchmark::kMicrosecond);

void BM_MeasureTwoRobots(benchmark::State& state) {
  const magmas::BeamProperties beam{2.5, 51.3, 0.205};
  double x = 1.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(magmas::control::attachment_measure(beam, {{x, 1.0}, {2.5, 1.0}}, 2));
    x = x > 2.1 ? 1.0 : x + 0.01;
  }
}
BENCHMARK(BM_MeasureTwoRobots)->Unit(benchmark::kMicrosecond);

void BM_DesignSearch(benchmark::State& state) {
  const auto p = paper_problem(static_cast<int>(state.range(0)));
  int evaluations = 0;
  for (auto _ : state) {
    const auto d = magmas::design::design_attachment(p);
    evaluations = d.evaluations;
    benchmark::DoNotOptimize(d.measure);
  }
  state.counters["evaluations"] = evaluations;
}
BENCHMARK(BM_DesignSearch)->Arg(1)->Arg(2)->Arg(3)->Unit(benchmark::kMillisecond);

}  // namespace
