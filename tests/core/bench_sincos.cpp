// magmas::sin_cos against libm's sin and cos (which GCC fuses into one sincos call), on the
// angles of a moving arm: the reason sincos.hpp exists (its file comment). *Latency: each angle
// depends on the previous result; *Throughput: four independent angles a time, as in the
// kinematics of a 3-link arm and one robot.
#include "magmas/core/sincos.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

namespace {

std::vector<double> angles() {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> dist(-6.0, 6.0);
  std::vector<double> a(1024);
  for (double& x : a) x = dist(rng);
  return a;
}

void BM_SinCosMagmas(benchmark::State& state) {
  const auto a = angles();
  std::size_t i = 0;
  double acc = 0.0;
  for (auto _ : state) {
    double s, c;
    magmas::sin_cos(a[i++ & 1023] + acc * 1e-300, s, c);
    acc += s + c;
    benchmark::DoNotOptimize(acc);
  }
}
BENCHMARK(BM_SinCosMagmas)->Name("BM_SinCosMagmasLatency");

void BM_SinCosLibm(benchmark::State& state) {
  const auto a = angles();
  std::size_t i = 0;
  double acc = 0.0;
  for (auto _ : state) {
    const double x = a[i++ & 1023] + acc * 1e-300;
    const double s = std::sin(x), c = std::cos(x);
    acc += s + c;
    benchmark::DoNotOptimize(acc);
  }
}
BENCHMARK(BM_SinCosLibm)->Name("BM_SinCosLibmLatency");

template <bool kMagmas>
void BM_SinCosThroughput(benchmark::State& state) {
  const auto a = angles();
  std::size_t i = 0;
  for (auto _ : state) {
    double s[4], c[4];
    for (int j = 0; j < 4; ++j) {
      const double x = a[(i + j) & 1023];
      if constexpr (kMagmas) {
        magmas::sin_cos(x, s[j], c[j]);
      } else {
        s[j] = std::sin(x);
        c[j] = std::cos(x);
      }
    }
    i += 4;
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(state.iterations() * 4);
}
BENCHMARK(BM_SinCosThroughput<true>)->Name("BM_SinCosMagmasThroughput4");
BENCHMARK(BM_SinCosThroughput<false>)->Name("BM_SinCosLibmThroughput4");

}  // namespace
