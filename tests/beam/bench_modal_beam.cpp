// Benchmarks of ModalBeam::build and shape evaluation (run in Release).
#include <benchmark/benchmark.h>

#include "magmas/beam/modal_beam.hpp"

namespace {

const magmas::BeamProperties kPaperLoad{2.5, 51.3, 0.205};

void BM_BuildAnalyticTipMass5(benchmark::State& state) {
  for (auto _ : state) {
    auto mb = magmas::ModalBeam::build(kPaperLoad, {{2.5, 1.0}}, 5);
    benchmark::DoNotOptimize(mb.omega().data());
  }
}
BENCHMARK(BM_BuildAnalyticTipMass5)->Unit(benchmark::kMicrosecond);

void BM_BuildTransferMatrix3Masses5(benchmark::State& state) {
  for (auto _ : state) {
    auto mb = magmas::ModalBeam::build(kPaperLoad, {{0.8, 0.3}, {1.7, 0.5}, {2.5, 1.0}}, 5);
    benchmark::DoNotOptimize(mb.omega().data());
  }
}
BENCHMARK(BM_BuildTransferMatrix3Masses5)->Unit(benchmark::kMicrosecond);

void BM_BuildAnalyticTipMass30(benchmark::State& state) {
  for (auto _ : state) {
    auto mb = magmas::ModalBeam::build(kPaperLoad, {{2.5, 1.0}}, 30);
    benchmark::DoNotOptimize(mb.omega().data());
  }
}
BENCHMARK(BM_BuildAnalyticTipMass30)->Unit(benchmark::kMicrosecond);

// Hot-path evaluation: Phi(x) for 5 modes into a preallocated vector.
void BM_ShapeRow5(benchmark::State& state) {
  const auto mb = magmas::ModalBeam::build(kPaperLoad, {{0.8, 0.3}, {1.7, 0.5}, {2.5, 1.0}}, 5);
  Eigen::VectorXd out(5);
  double x = 0.1;
  for (auto _ : state) {
    mb.shape_row(x, out, 0);
    benchmark::DoNotOptimize(out.data());
    x = x < 2.4 ? x + 0.01 : 0.1;
  }
}
BENCHMARK(BM_ShapeRow5);

}  // namespace
