// The MAGMaS planning layer (magmas_plan.hpp): the point function against lib's
// forward dynamics (a second path: the B u thrust columns), the static
// equilibrium as a rest point, the NLP derivatives against finite differences,
// the replay error shrinking with N, task-file errors, infeasible tasks, the
// shipped task, and the linear-solver settings against Ipopt's defaults.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "magmas/core/error.hpp"
#include "magmas/io/system_file.hpp"
#include "magmas/io/task_file.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/ocp/collocation_nlp_structure.hpp"
#include "magmas/ocp/magmas_plan.hpp"
#include "magmas/ocp/plan_transcription.hpp"
#include "../support/model_factory.hpp"
#include "test_collocation_support.hpp"

namespace magmas::ocp {
namespace {

const std::string kTask = std::string(MAGMAS_SOURCE_DIR) + "/experiments/tasks/rest_to_rest.yaml";

SystemConfig paper() { return io::load_system(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml"); }

using io::load_task;
using io::parse_task;
using test::kSmallTask;

using test::expect_input_error;

TEST(MagmasPlan, PointFunctionMatchesLibForwardDynamicsWithThrustColumn) {
  // The point function puts the thrust force through J_f(x)^T f; lib's
  // forward_dynamics puts lambda through the B column of eq. (11) at attitude
  // theta_ar. With f = lambda [-sin; cos](theta_ar) both must agree.
  const MagmasModel model = MagmasModel::build(paper());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  auto pf = make_magmas_point_function(model, PlanWeights{}, Eigen::VectorXd::Constant(3, 100.0),
                                       Eigen::VectorXd::Constant(1, 30.0), Eigen::Vector2d(0.0, 10.0));
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd q(5), qd(5), tau(3);
    for (int i = 0; i < 5; ++i) {
      q(i) = uni(rng);
      qd(i) = uni(rng);
    }
    q.tail(2) *= 0.01;
    for (int i = 0; i < 3; ++i) tau(i) = 20.0 * uni(rng);
    const double lambda = 10.0 + 5.0 * uni(rng), th_ar = 0.5 * uni(rng);
    Eigen::VectorXd z(15), F(pf->nf());
    z << q, qd, tau, -lambda * std::sin(th_ar), lambda * std::cos(th_ar);
    pf->eval(z.data(), F.data());
    MagmasData<double> d(model);
    Eigen::VectorXd u(4);
    u << tau, lambda;
    forward_dynamics(model, d, q, qd, u, Eigen::VectorXd::Constant(1, th_ar));
    for (int i = 0; i < 5; ++i) {
      EXPECT_NEAR(F(i), qd(i), 1e-15);
      EXPECT_NEAR(F(5 + i), d.qddot(i), 1e-10 * (1.0 + std::abs(d.qddot(i)))) << "qddot " << i;
    }
    const Eigen::Vector3d tip = load_tip_pose(model, d, q);
    const MagmasOutputs out(model);
    EXPECT_NEAR(F(out.tip_x), tip(0), 1e-12);
    EXPECT_NEAR(F(out.tip_y), tip(1), 1e-12);
    EXPECT_NEAR(F(out.tip_angle), tip(2), 1e-12);
    EXPECT_NEAR(F(out.tip_deflection), tip_deflection(model, q), 1e-15);
    EXPECT_NEAR(F(out.thrust_sq0), lambda * lambda, 1e-10);
  }
}

TEST(MagmasPlan, StaticEquilibriumIsARestPointWithZeroTipDeflection) {
  const MagmasModel model = MagmasModel::build(paper());
  const Eigen::Vector3d theta = rigid_tip_inverse_kinematics(model, Eigen::Vector3d(3.0, 0.2, 0.0));
  const StaticEquilibrium eq = static_equilibrium(model, theta);
  // Independent check: lib's forward dynamics with the thrust magnitude along the load normal.
  MagmasData<double> d(model);
  forward_kinematics(model, d, eq.q);
  const double th_l = d.theta_bar_l;
  Eigen::VectorXd u(4);
  u << eq.u.head(3), eq.u.tail(2).norm();
  forward_dynamics(model, d, eq.q, Eigen::VectorXd::Zero(5), u, Eigen::VectorXd::Constant(1, th_l));
  EXPECT_LT(d.qddot.cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_NEAR(tip_deflection(model, eq.q), 0.0, 1e-12);  // eq. (15)
  const Eigen::Vector3d tip = load_tip_pose(model, d, eq.q);
  EXPECT_NEAR(tip(0), 3.0, 1e-12);
  EXPECT_NEAR(tip(1), 0.2, 1e-12);
}

/// Gradient of the Lagrangian sigma f + lambda^T g from the sparse Jacobian.
Eigen::VectorXd lagrangian_gradient(CollocationNlpStructure& s, const Eigen::VectorXd& w, double sigma,
                                    const Eigen::VectorXd& lambda) {
  Eigen::VectorXd g = sigma * s.objective_gradient(w);
  const Eigen::VectorXd jv = s.jacobian_values(w);
  for (int e = 0; e < s.jacobian_nonzeros(); ++e) g(s.jacobian_cols()[e]) += lambda(s.jacobian_rows()[e]) * jv(e);
  return g;
}

class MagmasDerivatives : public ::testing::TestWithParam<Transcription> {};

TEST_P(MagmasDerivatives, JacobianAndHessianMatchFiniteDifferences) {
  const SystemConfig cfg = paper();
  const MagmasModel model = MagmasModel::build(cfg);
  PlanTask task = parse_task(kSmallTask, cfg, "small");
  task.grid.intervals = 2;
  task.grid.transcription = GetParam();
  task.waypoints.push_back({1.5, Eigen::Vector2d(2.9, 0.45)});
  // Every kind of point-output row: the target load angle and the height bounds too.
  task.target_tip_angle = 0.02;
  task.min_height = -1.0;
  const TranscribedTask tt = transcribe(model, task);
  const MagmasOutputs outs(model);
  int height_rows = 0;
  for (const PointConstraint& pc : tt.problem.point_constraints)
    height_rows += pc.output >= outs.height0 && pc.output < outs.height0 + outs.heights;
  EXPECT_EQ(height_rows, (tt.problem.points() - 1) * outs.heights);
  CollocationNlpStructure s(tt.problem, *tt.point_function);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  Eigen::VectorXd w = s.pack(tt.guess);
  for (Eigen::Index i = 0; i < w.size(); ++i) w(i) += 0.05 * uni(rng) * (1.0 + std::abs(w(i)));
  Eigen::VectorXd lambda(s.constraints());
  for (Eigen::Index i = 0; i < lambda.size(); ++i) lambda(i) = uni(rng);
  const int nv = s.variables(), nc = s.constraints();

  // Objective gradient and constraint Jacobian (dense FD, central, h = 1e-6 (1 + |w|)).
  const Eigen::VectorXd grad = s.objective_gradient(w);
  Eigen::MatrixXd Jfd(nc, nv), Hfd(nv, nv);
  for (int j = 0; j < nv; ++j) {
    const double h = 1e-6 * (1.0 + std::abs(w(j)));
    Eigen::VectorXd wp = w, wm = w;
    wp(j) += h;
    wm(j) -= h;
    const double gfd = (s.objective(wp) - s.objective(wm)) / (2 * h);
    EXPECT_NEAR(grad(j), gfd, 1e-6 * (1.0 + std::abs(gfd))) << "objective gradient " << j;
    Jfd.col(j) = (s.constraint_values(wp) - s.constraint_values(wm)) / (2 * h);
    Hfd.col(j) = (lagrangian_gradient(s, wp, 0.7, lambda) - lagrangian_gradient(s, wm, 0.7, lambda)) / (2 * h);
  }
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(nc, nv);
  const Eigen::VectorXd jv = s.jacobian_values(w);
  for (int e = 0; e < s.jacobian_nonzeros(); ++e) J(s.jacobian_rows()[e], s.jacobian_cols()[e]) += jv(e);
  // Every FD nonzero is inside the pattern (entries outside it are exactly 0 in J).
  const double jscale = 1.0 + Jfd.cwiseAbs().maxCoeff();
  EXPECT_LT((J - Jfd).cwiseAbs().maxCoeff(), 1e-6 * jscale);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(nv, nv);
  const Eigen::VectorXd hv = s.hessian_values(w, 0.7, lambda);
  for (int e = 0; e < s.hessian_nonzeros(); ++e) {
    const int r = s.hessian_rows()[e], c = s.hessian_cols()[e];
    EXPECT_GE(r, c) << "lower triangle";
    H(r, c) += hv(e);
    if (r != c) H(c, r) += hv(e);
  }
  const double hscale = 1.0 + Hfd.cwiseAbs().maxCoeff();
  EXPECT_LT((H - Hfd).cwiseAbs().maxCoeff(), 1e-5 * hscale) << "|H| max " << Hfd.cwiseAbs().maxCoeff();
  EXPECT_GT(H.cwiseAbs().maxCoeff(), 0.0);
}

INSTANTIATE_TEST_SUITE_P(Transcriptions, MagmasDerivatives,
                         ::testing::Values(Transcription::kTrapezoidal, Transcription::kHermiteSimpson),
                         [](const ::testing::TestParamInfo<Transcription>& pi) {
                           return pi.param == Transcription::kTrapezoidal ? "Trapezoidal" : "HermiteSimpson";
                         });

TEST(MagmasPlan, ReplayErrorShrinksWithN) {
  // The simulator replay (planned inputs + stabilising joint PD on the
  // deviation) converges to the plan as the transcription's error vanishes.
  const SystemConfig cfg = paper();
  const MagmasModel model = MagmasModel::build(cfg);
  std::vector<double> err;
  for (int N : {10, 20, 40}) {
    PlanTask task = parse_task(kSmallTask, cfg, "small");
    task.grid.intervals = N;
    const PlanReport r = plan(model, task);
    ASSERT_TRUE(r.solution.success) << r.solution.status;
    ASSERT_TRUE(r.replayed);
    err.push_back(r.replay.final_state_error);
  }
  for (size_t i = 1; i < err.size(); ++i) EXPECT_LT(err[i], 0.5 * err[i - 1]) << err[i - 1] << " -> " << err[i];
  EXPECT_LT(err.back(), 0.02);
}

TEST(MagmasPlan, ShippedTaskSolvesRestToRest) {
  const SystemConfig cfg = paper();
  const MagmasModel model = MagmasModel::build(cfg);
  PlanTask task = load_task(kTask, cfg);
  EXPECT_EQ(task.grid.transcription, Transcription::kHermiteSimpson);
  EXPECT_DOUBLE_EQ(task.grid.final_time, 3.0);
  task.grid.intervals = 20;  // the shipped N = 50 is checked by `magmas plan` and the benchmark
  const PlanReport r = plan(model, task);
  ASSERT_TRUE(r.solution.success) << r.solution.status;
  const CollocationResult& s = r.solution;
  const MagmasOutputs out(model);
  const int last = static_cast<int>(s.time.size()) - 1;
  // The tip moved 0.5 m, rest to rest, and stays at rest under the final inputs.
  EXPECT_NEAR(s.outputs(out.tip_x, last), 3.0, 1e-7);
  EXPECT_NEAR(s.outputs(out.tip_y, last), 0.7, 1e-7);
  EXPECT_NEAR(s.outputs(out.tip_y, 0), 0.2, 1e-9);
  EXPECT_LT(s.states.col(last).tail(5).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(s.outputs.col(last).segment(5, 5).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LT(s.max_defect, 1e-7);
  // target.tip_deflection: 0 (the equilibrium of (15)), and bounds.joint_angle keeps
  // the elbow off the straight singularity.
  ASSERT_TRUE(task.target_tip_deflection.has_value());
  EXPECT_NEAR(s.outputs(out.tip_deflection, last), 0.0, 1e-8);
  EXPECT_LE(s.states.row(1).maxCoeff(), task.joint_angle_upper(1) + 1e-7);
  EXPECT_LT(task.joint_angle_upper(1), 0.0);
  EXPECT_GT(s.iterations, 0);
  EXPECT_GT(s.solve_time_s, 0.0);
  EXPECT_LE(r.peak_thrust, task.thrust_max(0) * (1 + 1e-6));
  EXPECT_LT(r.replay.final_state_error, 0.1);
  // Warm start from the solution: converges at once.
  const PlanReport again = plan(model, task, &r.solution);
  ASSERT_TRUE(again.solution.success) << again.solution.status;
  EXPECT_LT(again.solution.iterations, r.solution.iterations);
  EXPECT_NEAR(again.solution.objective, s.objective, 1e-6 * (1 + std::abs(s.objective)));
}

/// Solves `task` on `model` with the default linear-solver settings (AMD, no MUMPS scaling)
/// and with those before issue 19 (MUMPS's automatic ordering and scaling): the same local
/// optimum to the solver's tolerance (objective, states and controls at every point).
void expect_same_plan_as_mumps_auto(const MagmasModel& model, const PlanTask& task) {
  const TranscribedTask tt = transcribe(model, task);
  SolverOptions old_opt = task.solver;
  old_opt.mumps_ordering = "auto";
  old_opt.mumps_scaling = 77;
  const CollocationResult a = solve_collocation(tt.problem, *tt.point_function, tt.guess, task.solver);
  const CollocationResult b = solve_collocation(tt.problem, *tt.point_function, tt.guess, old_opt);
  ASSERT_TRUE(a.success) << a.status;
  ASSERT_TRUE(b.success) << b.status;
  EXPECT_NEAR(a.objective, b.objective, 1e-7 * (1.0 + std::abs(b.objective)));
  EXPECT_LT((a.states - b.states).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT((a.controls - b.controls).cwiseAbs().maxCoeff(), 1e-4 * (1.0 + b.controls.cwiseAbs().maxCoeff()));
  std::printf("[ mumps    ] AMD, no scaling: %d iterations, %.3f s; auto: %d iterations, %.3f s\n", a.iterations,
              a.solve_time_s, b.iterations, b.solve_time_s);
}

TEST(MagmasPlan, LinearSolverSettingsLeaveThePlanUnchanged) {
  const SystemConfig cfg = paper();
  PlanTask task = load_task(kTask, cfg);
  task.grid.intervals = 20;
  expect_same_plan_as_mumps_auto(MagmasModel::build(cfg), task);
  // A second system: 4 links, 3 modes, 2 robots (the battery's, tests/ocp/test_plan_battery.cpp).
  const SystemConfig big = testing::factory_system(4, 3, 2);
  const PlanTask t2 = parse_task(
      "intervals: 8\nhorizon: {final_time: 3.0}\ninitial: {tip: [3.0, 0.2, 0.0]}\n"
      "target: {tip: [3.0, 0.7, 0.0], tip_deflection: 0.0}\nbounds: {joint_velocity: 3.0, torque: 200.0}\n",
      big, "n4_m3_k2");
  expect_same_plan_as_mumps_auto(MagmasModel::build(big), t2);
}

TEST(MagmasPlan, LinearSolverOptionsAreValidated) {
  SolverOptions o;
  EXPECT_FALSE(o.validate().has_value());
  o.mumps_ordering = "metis";  // not in Debian's MUMPS
  ASSERT_TRUE(o.validate().has_value());
  EXPECT_NE(o.validate()->find("mumps_ordering = 'metis'"), std::string::npos) << *o.validate();
  o.mumps_ordering = "auto";
  o.mumps_scaling = 5;
  ASSERT_TRUE(o.validate().has_value());
  EXPECT_NE(o.validate()->find("mumps_scaling = 5"), std::string::npos) << *o.validate();
}

TEST(MagmasPlan, InfeasibleTasksGiveAClearDiagnosis) {
  const SystemConfig cfg = paper();
  const MagmasModel model = MagmasModel::build(cfg);
  // Target out of reach.
  PlanTask far = parse_task(kSmallTask, cfg, "far.yaml");
  far.target_tip = Eigen::Vector2d(5.0, 0.4);
  std::string msg = expect_input_error([&] { plan(model, far); });
  EXPECT_NE(msg.find("target.tip"), std::string::npos) << msg;
  EXPECT_NE(msg.find("out of reach"), std::string::npos) << msg;
  // Thrust bound below what holds the load.
  const PlanTask weak = parse_task(std::string(kSmallTask) + "\n", cfg, "weak.yaml");
  PlanTask w2 = weak;
  w2.thrust_max(0) = 5.0;
  msg = expect_input_error([&] { plan(model, w2); });
  EXPECT_NE(msg.find("bounds.thrust_max"), std::string::npos) << msg;
  EXPECT_NE(msg.find("cannot hold"), std::string::npos) << msg;
  // A solver failure is reported, not thrown.
  PlanTask short_run = weak;
  short_run.solver.max_iterations = 2;
  const PlanReport r = plan(model, short_run);
  EXPECT_FALSE(r.solution.success);
  EXPECT_FALSE(r.replayed);
  EXPECT_NE(r.solution.status.find("Maximum_Iterations_Exceeded"), std::string::npos) << r.solution.status;
  EXPECT_NE(r.diagnosis.find("no plan"), std::string::npos) << r.diagnosis;
}

TEST(MagmasPlan, TaskFileErrorsNameTheKey) {
  const SystemConfig cfg = paper();
  auto err = [&](const std::string& yaml) { return expect_input_error([&] { parse_task(yaml, cfg, "t.yaml"); }); };
  std::string m = err("horizon: {final_time: 3}\ninitial: {tip: [3, 0.2, 0]}\ntarget: {tip: [3, 0.7]}\nintervalz: 4\n");
  EXPECT_NE(m.find("intervals"), std::string::npos) << m;  // did you mean
  m = err("initial: {tip: [3, 0.2, 0]}\ntarget: {tip: [3, 0.7]}\n");
  EXPECT_NE(m.find("horizon"), std::string::npos) << m;
  m = err("horizon: {final_time: 3}\ninitial: {tip: [3, 0.2, 0]}\ntarget: {tip: [3, 0.7]}\ntranscription: euler\n");
  EXPECT_NE(m.find("transcription"), std::string::npos) << m;
  EXPECT_NE(m.find("euler"), std::string::npos) << m;
  m = err("horizon: {final_time: -1}\ninitial: {tip: [3, 0.2, 0]}\ntarget: {tip: [3, 0.7]}\n");
  EXPECT_NE(m.find("horizon.final_time"), std::string::npos) << m;
  m = err("horizon: {final_time: 3}\ninitial: {tip: [3]}\ntarget: {tip: [3, 0.7]}\n");
  EXPECT_NE(m.find("initial.tip"), std::string::npos) << m;
  m = err("horizon: {final_time: 3}\ninitial: {tip: [3, 0.2, 0]}\ntarget: {tip: [3, 0.7]}\nbounds: {torque: [1, 2]}\n");
  EXPECT_NE(m.find("bounds.torque"), std::string::npos) << m;
  m = err("horizon: {final_time: 3}\ninitial: {tip: [3, 0.2, 0]}\ntarget: {tip: [3, 0.7]}\nbounds: {thrust_max: 100}\n");
  EXPECT_NE(m.find("thrust_max"), std::string::npos) << m;
  m = err("horizon: {final_time: 3}\ninitial: {tip: [3, 0.2, 0]}\ntarget: {tip: [3, 0.7]}\nsolver: {hessian: bfgs}\n");
  EXPECT_NE(m.find("solver.hessian"), std::string::npos) << m;
  EXPECT_THROW(load_task("/nonexistent/task.yaml", cfg), InputError);
  // The initial pose out of reach is named too.
  const MagmasModel model = MagmasModel::build(cfg);
  PlanTask t = parse_task(kSmallTask, cfg, "t.yaml");
  t.initial_tip = Eigen::Vector3d(0.0, 3.6, 0.0);
  m = expect_input_error([&] { transcribe(model, t); });
  EXPECT_NE(m.find("initial.tip"), std::string::npos) << m;
}

}  // namespace
}  // namespace magmas::ocp
