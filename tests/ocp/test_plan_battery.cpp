// Plans on a battery of factory systems (tests/support/model_factory.hpp): n links,
// m modes, k robots around the paper's, on coarse grids (N = 8) so the battery
// stays fast. Each plan must converge, end at the target at rest (checked with
// lib's kinematics and forward_dynamics, not the point function), and keep every
// robot inside its own thrust bounds (|f_j| recomputed from the plan's controls).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "../support/model_factory.hpp"
#include "magmas/control/inverse_kinematics.hpp"
#include "magmas/io/task_file.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/ocp/magmas_plan.hpp"

namespace magmas::ocp {
namespace {

struct Sizes {
  int n, m, k;
};

std::string label(const Sizes& s) {
  return "n" + std::to_string(s.n) + "_m" + std::to_string(s.m) + "_k" + std::to_string(s.k);
}
std::string sizes_name(const ::testing::TestParamInfo<Sizes>& pi) { return label(pi.param); }

/// Whether the battery's target fixes the final load angle: n >= 3, and k >= 1 (with no
/// robot the soft load sags 0.2 m at rest, and a horizontal load with its sagging tip
/// at (3.0, 0.7) m puts the wrist out of the 3-link arm's reach: a truly infeasible task).
bool fixes_angle(const Sizes& s) { return s.n >= 3 && s.k >= 1; }

/// The paper's 0.5 m lift in 3 s; the tip angle fixed (fixes_angle); w(L) = 0 at the end
/// when the robots can hold it (k >= 1, m >= 1); for k >= 2 unequal per-robot bounds
/// (tightened in the test to just above each robot's hold thrust).
std::string task_yaml(const Sizes& s) {
  std::string y = "intervals: 8\nhorizon: {final_time: 3.0}\n";
  y += s.n >= 3 ? "initial: {tip: [3.0, 0.2, 0.0]}\n" : "initial: {tip: [3.0, 0.2]}\n";
  y += std::string("target: {tip: ") + (fixes_angle(s) ? "[3.0, 0.7, 0.0]" : "[3.0, 0.7]") +
       (s.k >= 1 && s.m >= 1 ? ", tip_deflection: 0.0}\n" : "}\n");
  y += "bounds: {joint_velocity: 3.0, torque: 200.0";
  if (s.k >= 2) {
    y += ", thrust_max: [";
    for (int j = 0; j < s.k; ++j) y += (j ? ", " : "") + std::to_string(16 + 2 * j);
    y += "]";
  }
  y += "}\n";
  return y;
}

/// Plans `task` and checks it independently of the point function; returns the report.
/// expect_active_bound: some robot's |f_j| must reach its thrust_max (the bound is exercised).
PlanReport check_plan(const Sizes& sz, const MagmasModel& model, const PlanTask& task, bool expect_active_bound) {
  const auto t0 = std::chrono::steady_clock::now();
  const PlanReport r = plan(model, task);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(r.solution.success) << r.solution.status << "\n" << r.diagnosis;
  if (!r.solution.success) return r;
  const CollocationResult& s = r.solution;
  const int n = sz.n, m = sz.m, k = sz.k, nq = n + m, last = static_cast<int>(s.time.size()) - 1;
  ::testing::Test::RecordProperty("plan_wall_s", std::to_string(wall));
  std::printf("[ plan     ] n = %d, m = %d, k = %d: %d iterations, %.3f s (plan + replays)\n", n, m, k,
              s.iterations, wall);

  // The target, from lib's kinematics at the final state.
  MagmasData<double> d(model);
  const Eigen::VectorXd qT = s.states.col(last).head(nq), q0 = s.states.col(0).head(nq);
  const Eigen::Vector3d tipT = load_tip_pose(model, d, qT), tip0 = load_tip_pose(model, d, q0);
  EXPECT_NEAR(tipT(0), 3.0, 1e-6);
  EXPECT_NEAR(tipT(1), 0.7, 1e-6);
  // initial.tip is the RIGID tip of the start pose; under (15) (k, m >= 1) the deflected
  // tip is there too, with no robot (k = 0) it sags by the static deflection.
  const Eigen::Vector3d rigid0 = control::rigid_task_point(model, q0.head(n), model.load_length());
  EXPECT_NEAR(rigid0(0), 3.0, 1e-9);
  EXPECT_NEAR(rigid0(1), 0.2, 1e-9);
  if (k >= 1 && m >= 1) {
    EXPECT_NEAR(tip0(0), 3.0, 1e-9);
    EXPECT_NEAR(tip0(1), 0.2, 1e-9);
  }
  if (fixes_angle(sz)) { EXPECT_NEAR(std::remainder(qT.head(n).sum() + model.clamp_angle(), 2 * M_PI), 0.0, 1e-6); }
  if (task.target_tip_deflection) { EXPECT_NEAR(tip_deflection(model, qT), 0.0, 1e-7); }

  // At rest under the final controls: qdot = 0 and lib's qddot(x_N, u_N) = 0, with each
  // thrust force as lambda_j = |f_j| at attitude atan2(-fx, fy) through the input matrix.
  EXPECT_LT(s.states.col(last).tail(nq).cwiseAbs().maxCoeff(), 1e-9);
  Eigen::VectorXd u(n + k), th_ar(k);
  u.head(n) = s.controls.col(last).head(n);
  for (int j = 0; j < k; ++j) {
    const Eigen::Vector2d f = s.controls.col(last).segment(n + 2 * j, 2);
    u(n + j) = f.norm();
    th_ar(j) = std::atan2(-f(0), f(1));
  }
  forward_dynamics(model, d, qT, Eigen::VectorXd::Zero(nq), u, th_ar);
  EXPECT_LT(d.qddot.cwiseAbs().maxCoeff(), 1e-6) << d.qddot.transpose();

  // Every robot inside its own bounds at every point (|f_j| from the controls).
  int active_bounds = 0;
  for (int j = 0; j < k; ++j) {
    double peak = 0.0;
    for (int p = 0; p <= last; ++p) {
      const double f = s.controls.col(p).segment(n + 2 * j, 2).norm();
      peak = std::max(peak, f);
      EXPECT_LE(f, task.thrust_max(j) * (1.0 + 1e-6)) << "robot " << j + 1 << " point " << p;
      EXPECT_GE(f, task.thrust_min(j) * (1.0 - 1e-6) - 1e-9) << "robot " << j + 1 << " point " << p;
    }
    EXPECT_NEAR(r.peak_thrust_per_robot(j), peak, 1e-6 * (1.0 + peak)) << "robot " << j + 1;
    active_bounds += peak > task.thrust_max(j) * (1.0 - 1e-4);
    if (expect_active_bound) std::printf("[ bound    ] robot %d: peak %.6g N, thrust_max %.6g N\n", j + 1, peak, task.thrust_max(j));
  }
  if (expect_active_bound) { EXPECT_GE(active_bounds, 1) << "no robot reached its thrust bound: nothing checked"; }
  EXPECT_EQ(r.peak_thrust_per_robot.size(), k);
  // Arm bounds too (the box of the transcription).
  EXPECT_LE(s.controls.topRows(n).cwiseAbs().maxCoeff(), 200.0 * (1.0 + 1e-6));
  EXPECT_LE(s.states.middleRows(nq, n).cwiseAbs().maxCoeff(), 3.0 * (1.0 + 1e-6));
  // The start is the static equilibrium of the start pose, its controls held at t = 0.
  const StaticEquilibrium eq = static_equilibrium(model, q0.head(n));
  EXPECT_LT((s.controls.col(0) - eq.u).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((q0 - eq.q).cwiseAbs().maxCoeff(), 1e-9);
  return r;
}

class PlanSystems : public ::testing::TestWithParam<Sizes> {};

TEST_P(PlanSystems, PlanReachesTheTargetAtRestInsideEveryThrustBound) {
  const Sizes sz = GetParam();
  const SystemConfig cfg = testing::factory_system(sz.n, sz.m, sz.k);
  const MagmasModel model = MagmasModel::build(cfg);
  PlanTask task = io::parse_task(task_yaml(sz), cfg, "battery " + label(sz));
  const PlanReport loose = check_plan(sz, model, task, false);
  if (sz.k < 2 || !loose.solution.success) return;
  // k >= 2: each robot's bound tightened halfway from its hold thrust at the start to its
  // peak in the loose plan (unequal bounds, at least one binding): re-planned, every robot
  // must stay inside its own disc, and some robot must ride its bound.
  const StaticEquilibrium eq0 = static_equilibrium(model, loose.solution.states.col(0).head(sz.n));
  for (int j = 0; j < sz.k; ++j) {
    const double hold = eq0.u.segment(sz.n + 2 * j, 2).norm(), peak = loose.peak_thrust_per_robot(j);
    task.thrust_max(j) = std::max(hold + 0.5 * (peak - hold), hold + 1e-3);
  }
  // (A rigid load's robots hold nothing at rest, f^s = 0, and the tightened plan may
  // find a local optimum that barely uses them: binding is only required for m >= 1.)
  check_plan(sz, model, task, sz.m >= 1);
}
// n = 3, k = 1, m = 2 is the paper's; the others need the size-generic point function.
INSTANTIATE_TEST_SUITE_P(Factory, PlanSystems,
                         ::testing::Values(Sizes{3, 2, 1}, Sizes{2, 2, 1}, Sizes{4, 2, 1}, Sizes{3, 2, 0},
                                           Sizes{3, 2, 2}, Sizes{3, 0, 1}, Sizes{3, 3, 1}, Sizes{4, 3, 2},
                                           Sizes{2, 0, 2}, Sizes{3, 1, 3}),
                         sizes_name);

}  // namespace
}  // namespace magmas::ocp
