// Wall time of the whole paper study (6 runs x 30 s at 1 kHz, no files) and
// the cost of one controller step of the proposed controller. Release:
//   ./bench_paper_study --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

#include "magmas/control/magmas_controllers.hpp"
#include "magmas/io/system_file.hpp"
#include "studies/paper_study.hpp"

namespace {

const magmas::SystemConfig& cfg() {
  static const magmas::SystemConfig c =
      magmas::io::load_system(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  return c;
}

// Arg 0: RK4 (the default), 1: the semi-implicit integrator (`magmas paper --integrator semi-implicit`).
void BM_PaperStudyNoFiles(benchmark::State& state) {
  magmas::studies::PaperStudyOptions o;
  o.out_dir = "";
  o.figures = false;
  o.integrator = state.range(0) == 0 ? magmas::sim::IntegratorKind::kRk4 : magmas::sim::IntegratorKind::kSemiImplicit;
  for (auto _ : state) benchmark::DoNotOptimize(magmas::studies::run_paper_study(cfg(), o).runs.size());
}
BENCHMARK(BM_PaperStudyNoFiles)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_ControllerStep(benchmark::State& state) {
  const magmas::MagmasModel model = magmas::MagmasModel::build(cfg());
  const magmas::control::ControlGains gains;
  const magmas::control::EightShapedTrajectory eight(gains.nominal_pose);
  const auto which = static_cast<magmas::control::PaperController>(state.range(0));
  magmas::control::PaperMagmasController ctrl(model, gains, which, [&](double t) { return eight(t); });
  magmas::sim::SimState s = magmas::sim::SimState::zero(model);
  s.q.head(3) = magmas::control::inverse_kinematics_3link(model, eight(0.0).pose, 1);
  s.qdot.setConstant(0.05);
  magmas::sim::Command u = magmas::sim::Command::zero(model);
  double t = 0.0;
  for (auto _ : state) {
    ctrl.compute(t, s, u);
    benchmark::DoNotOptimize(u.tau.data());
    t += 1e-3;
  }
}
BENCHMARK(BM_ControllerStep)->Arg(0)->Arg(1)->Arg(2);

}  // namespace
