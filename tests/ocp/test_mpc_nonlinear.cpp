// Nonlinear MPC (ocp/nonlinear_mpc.hpp) on the full model in closed loop:
// an equilibrium is kept exactly, a pulse is damped far better than by the
// paper's controller without vibration feedback, the plans respect the thrust
// bounds that bind, warm-started multipliers cut the iterations, a tick of
// delay applies the previous plan, and bad settings are named. On a redundant arm
// (n = 4, 5) the reference is on the pose, with the minimum-norm joint rates,
// continuous in time and equal to the studies' initial state at t = 0; n = 2 is
// refused.
#include <gtest/gtest.h>

#include <cmath>

#include "magmas/core/error.hpp"
#include "magmas/io/system_file.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/ocp/nonlinear_mpc.hpp"
#include "studies/paper_study.hpp"
#include "support/model_factory.hpp"
#include "support/test_helpers.hpp"

namespace {

using namespace magmas;

const io::SystemFile& paper_file() {
  static const io::SystemFile file =
      io::load_system_file(std::string(MAGMAS_SOURCE_DIR) + "/experiments/configs/paper.yaml");
  return file;
}
const SystemConfig& paper_config() { return paper_file().system; }
const control::ControlGains& paper_gains() { return paper_file().gains; }

/// Records the tip deflection and the commanded thrust at every controller tick.
class Recorder final : public sim::Observer {
 public:
  explicit Recorder(const MagmasModel& m) : m_(m) {}
  void on_tick(double t, const sim::SimState& s, const sim::Command& commanded, const sim::Command&) override {
    t_.push_back(t);
    w_.push_back(tip_deflection(m_, s.q));
    thrust_.push_back(commanded.thrust(0));
  }
  std::vector<double> t_, w_, thrust_;

 private:
  const MagmasModel& m_;
};

struct LoopRun {
  sim::SimulationResult result;
  std::vector<double> t, w, thrust;
  double rms(double a, double b) const {
    double s = 0.0;
    int n = 0;
    for (size_t i = 0; i < t.size(); ++i)
      if (t[i] >= a && t[i] < b) s += w[i] * w[i], ++n;
    return n ? std::sqrt(s / n) : 0.0;
  }
};

LoopRun run_loop(const MagmasModel& model, sim::Controller& ctrl, const control::EightShapedTrajectory& reference,
                 double duration, double pulse_time) {
  sim::SimulationOptions so;
  so.duration = duration;
  if (pulse_time >= 0.0) so.pulses.push_back({model.load_length(), Eigen::Vector2d(5.0, 15.0), pulse_time, 0.05});
  sim::Simulator sim(model, so);
  Recorder rec(model);
  LoopRun r;
  r.result = sim.run(studies::paper_initial_state(model, reference(0.0), 1), ctrl, &rec);
  r.t = rec.t_;
  r.w = rec.w_;
  r.thrust = rec.thrust_;
  return r;
}

/// The paper's system with thrust bounds lambda_ff(0) -+ 1 N (they bind after a pulse).
SystemConfig bounded_config(double& lo, double& hi) {
  SystemConfig c = paper_config();
  const MagmasModel model = MagmasModel::build(c);
  const control::EightShapedTrajectory reference(paper_gains().nominal_pose);
  const ocp::StaticEquilibrium eq = ocp::static_equilibrium(
      model, control::inverse_kinematics_3link(model, reference(0.0).pose, paper_gains().elbow));
  const double ff = eq.u.tail(2).norm();
  lo = ff - 1.0;
  hi = ff + 1.0;
  for (auto& r : c.aerial_robots) r.thrust_min = lo, r.thrust_max = hi;
  return c;
}

TEST(NonlinearMpc, KeepsAStaticEquilibriumExactly) {
  // Constant reference (amplitude 0), start at its static equilibrium (15): the
  // optimum is to stay, so the plan is the reference and the load stays at rest.
  const MagmasModel model = MagmasModel::build(paper_config());
  const control::EightShapedTrajectory still(paper_gains().nominal_pose, 0.0);
  ocp::NmpcSettings s;
  s.rate = 25.0;
  ocp::NonlinearMpc nmpc(model, paper_gains(), still, s);
  const LoopRun r = run_loop(model, nmpc, still, 0.3, -1.0);
  ASSERT_TRUE(r.result.ok()) << r.result.message;
  EXPECT_EQ(nmpc.failures(), 0);
  Eigen::VectorXd xr(2 * model.nq()), ur(model.n() + 2 * model.k());
  nmpc.reference_at(0.0, xr, ur);
  const ocp::CollocationResult& plan = nmpc.plan();
  for (Eigen::Index p = 0; p < plan.states.cols(); ++p) {
    EXPECT_LT((plan.states.col(p) - xr).cwiseAbs().maxCoeff(), 1e-6) << "point " << p;
    // Relative to the holding torques (~50 N m): Ipopt stops at tol 1e-6 on the scaled NLP.
    EXPECT_LT((plan.controls.col(p) - ur).cwiseAbs().maxCoeff(), 1e-5 * (1.0 + ur.norm())) << "point " << p;
  }
  for (double w : r.w) EXPECT_LT(std::abs(w), 1e-6);
}

TEST(NonlinearMpc, DampsAPulseWithinBindingThrustBounds) {
  double lo = 0.0, hi = 0.0;
  const SystemConfig cfg = bounded_config(lo, hi);
  const MagmasModel model = MagmasModel::build(cfg);
  const control::EightShapedTrajectory reference(paper_gains().nominal_pose);
  ocp::NmpcSettings s;
  s.rate = 25.0;
  ocp::NonlinearMpc nmpc(model, paper_gains(), reference, s);
  const LoopRun r = run_loop(model, nmpc, reference, 2.0, 0.3);
  ASSERT_TRUE(r.result.ok()) << r.result.message;
  // The paper's controller 2, (12) + (15): the same arm loop, no vibration feedback.
  control::PaperMagmasController c2(model, paper_gains(), control::PaperController::kFeedforwardOnly, reference);
  const LoopRun r2 = run_loop(model, c2, reference, 2.0, 0.3);
  ASSERT_TRUE(r2.result.ok()) << r2.result.message;
  std::printf("RMS w(L) after the pulse [1, 2) s: nmpc %.3f mm, controller 2 %.3f mm; RTF %.3g, %d failures\n",
              1e3 * r.rms(1.0, 2.0), 1e3 * r2.rms(1.0, 2.0), nmpc.real_time_factor(), nmpc.failures());
  EXPECT_LT(r.rms(1.0, 2.0), 0.1 * r2.rms(1.0, 2.0));  // measured 1.5 vs 151 mm
  EXPECT_LE(nmpc.failures(), 1);
  // The plans keep |f| within the bounds at their points, and the bounds bind.
  double top = 0.0;
  for (const auto& tick : nmpc.ticks())
    if (tick.success) {
      EXPECT_LT(tick.thrust_bound_violation, 1e-6) << "tick at " << tick.time;
    }
  for (double f : r.thrust) {
    EXPECT_GE(f, lo - 1e-12);
    EXPECT_LE(f, hi + 1e-12);
    top = std::max(top, f);
  }
  EXPECT_GT(top, hi - 1e-3) << "the bounds should bind after the pulse";
}

TEST(NonlinearMpc, WarmStartedMultipliersLowerTheIterationCount) {
  const MagmasModel model = MagmasModel::build(paper_config());
  const control::EightShapedTrajectory reference(paper_gains().nominal_pose);
  double mean[2];
  for (int warm = 0; warm < 2; ++warm) {
    ocp::NmpcSettings s;
    s.rate = 25.0;
    s.warm_duals = warm == 1;
    ocp::NonlinearMpc nmpc(model, paper_gains(), reference, s);
    const LoopRun r = run_loop(model, nmpc, reference, 0.3, 0.1);
    ASSERT_TRUE(r.result.ok()) << r.result.message;
    double it = 0.0;
    for (size_t i = 1; i < nmpc.ticks().size(); ++i) it += nmpc.ticks()[i].iterations;  // after the cold start
    mean[warm] = it / static_cast<double>(nmpc.ticks().size() - 1);
  }
  std::printf("Ipopt iterations per tick: primal shift only %.2f, with multipliers %.2f\n", mean[0], mean[1]);
  EXPECT_LT(mean[1], 0.75 * mean[0]);
}

TEST(NonlinearMpc, OneTickOfDelayAppliesThePreviousPlan) {
  const MagmasModel model = MagmasModel::build(paper_config());
  const control::EightShapedTrajectory reference(paper_gains().nominal_pose);
  for (int delay = 0; delay < 2; ++delay) {
    ocp::NmpcSettings s;
    s.rate = 50.0;
    s.delay_ticks = delay;
    ocp::NonlinearMpc nmpc(model, paper_gains(), reference, s);
    const LoopRun r = run_loop(model, nmpc, reference, 0.1, -1.0);  // ticks at 0, 0.02, ..., 0.08
    ASSERT_TRUE(r.result.ok()) << r.result.message;
    ASSERT_EQ(nmpc.ticks().size(), 5u);
    EXPECT_NEAR(nmpc.plan_origin(), delay ? 0.06 : 0.08, 1e-9);
  }
}

TEST(NonlinearMpc, BadSettingsNameTheField) {
  const MagmasModel model = MagmasModel::build(paper_config());
  const control::EightShapedTrajectory reference(paper_gains().nominal_pose);
  auto message = [&](auto edit) {
    ocp::NmpcSettings s;
    edit(s);
    return magmas::testing::input_error_message([&] { ocp::NonlinearMpc nmpc(model, paper_gains(), reference, s); });
  };
  EXPECT_NE(message([](ocp::NmpcSettings& s) { s.rate = 0.0; }).find("rate"), std::string::npos);
  EXPECT_NE(message([](ocp::NmpcSettings& s) { s.intervals = 1; }).find("intervals"), std::string::npos);
  EXPECT_NE(message([](ocp::NmpcSettings& s) { s.delay_ticks = 2; }).find("delay_ticks"), std::string::npos);
  EXPECT_NE(message([](ocp::NmpcSettings& s) { s.horizon = std::nan(""); }).find("horizon"), std::string::npos);
  EXPECT_NE(message([](ocp::NmpcSettings& s) { s.weights.joint_angle = -1.0; }).find("weights.joint_angle"),
            std::string::npos);
}

TEST(NonlinearMpc, RedundantArmReferenceIsOnThePoseWithMinimumNormRates) {
  for (int n : {4, 5}) {
    const MagmasModel model = MagmasModel::build(magmas::testing::factory_system(n, 2, 2));
    const control::ControlGains gains;
    const control::EightShapedTrajectory reference(gains.nominal_pose);
    ocp::NmpcSettings s;
    s.intervals = 4;
    ocp::NonlinearMpc nmpc(model, gains, reference, s);
    const int nq = model.nq();
    Eigen::VectorXd xr(2 * nq), ur(n + 2 * model.k()), prev;
    MagmasData<double> d(model);
    Eigen::MatrixXd J(3, nq);
    for (int i = 0; i <= 60; ++i) {
      const double t = 0.05 * i;
      nmpc.reference_at(t, xr, ur);
      const control::PoseReference ref = reference(t);
      const Eigen::VectorXd q = xr.head(nq), thd = xr.segment(nq, n);
      EXPECT_LT((end_effector_pose<double>(model, d, q) - ref.pose).norm(), 1e-8) << "n " << n << " t " << t;
      end_effector_jacobian<double>(model, d, q, J);
      const Eigen::MatrixXd Ja = J.leftCols(n);
      EXPECT_LT((Ja * thd - ref.velocity).norm(), 1e-10) << "n " << n << " t " << t;
      // Minimum norm: th'_ref in the row space of J (no self-motion in the reference).
      const Eigen::VectorXd row = Ja.transpose() * (Ja * Ja.transpose()).ldlt().solve(Ja * thd);
      EXPECT_LT((thd - row).norm(), 1e-10) << "n " << n << " t " << t;
      // Continuous along the reference (|xi_d'| <= 0.15 m/s, 0.1 rad/s: no branch jump in 0.05 s).
      if (i > 0) {
        EXPECT_LT((q.head(n) - prev).cwiseAbs().maxCoeff(), 0.05) << "n " << n << " t " << t;
      }
      prev = q.head(n);
      if (i == 0) {
        const sim::SimState x0 = studies::paper_initial_state(model, ref, gains.elbow);
        EXPECT_LT((x0.q.head(n) - q.head(n)).norm(), 1e-6) << "n " << n;
        EXPECT_LT((x0.qdot.head(n) - thd).norm(), 1e-9) << "n " << n;
      }
    }
  }
}

TEST(NonlinearMpc, TwoLinksAreRefusedForTheThreeDegreesOfFreedom) {
  const MagmasModel model = MagmasModel::build(magmas::testing::factory_system(2, 2, 1));
  const control::EightShapedTrajectory reference(paper_gains().nominal_pose);
  try {
    ocp::NonlinearMpc nmpc(model, paper_gains(), reference);
    ADD_FAILURE() << "n = 2 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("three degrees of freedom"), std::string::npos) << e.what();
  }
}

}  // namespace
