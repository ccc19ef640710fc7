// The real-time iteration MPC (ocp/rti_mpc.hpp): iterated at a fixed state it
// reaches the Ipopt NMPC's solution of the same NLP (trapezoidal collocation) to
// 1e-6, with binding thrust bounds and the same active set; its QP is the exact
// linearisation (a step from a perturbed plan equals the finite-difference Newton
// step); in closed loop it keeps an equilibrium, damps a pulse within binding thrust
// bounds as the converged NMPC does, on the paper's system and on a 4-link,
// 3-mode, 2-robot one; its soft tip bound holds; bad settings are named.
#include <gtest/gtest.h>

#include <cmath>

#include "magmas/core/error.hpp"
#include "magmas/io/system_file.hpp"
#include "magmas/model/dynamics.hpp"
#include "magmas/ocp/magmas_point_function.hpp"
#include "magmas/ocp/nonlinear_mpc.hpp"
#include "magmas/ocp/qp_ipopt.hpp"
#include "magmas/ocp/rti_mpc.hpp"
#include "magmas/qp/ocp_qp_riccati.hpp"
#include "magmas/ocp/static_equilibrium.hpp"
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
const control::ControlGains& paper_gains() { return paper_file().gains; }

/// `c` with every robot's thrust bounds at its feedforward (15) at t = 0 -+ margin.
SystemConfig bounded(SystemConfig c, const control::ControlGains& gains, double margin) {
  const MagmasModel model = MagmasModel::build(c);
  const control::EightShapedTrajectory reference(gains.nominal_pose);
  const Eigen::VectorXd theta = control::arm_inverse_kinematics(model, reference(0.0).pose, gains.elbow);
  const ocp::StaticEquilibrium eq = ocp::static_equilibrium(model, theta);
  for (std::size_t j = 0; j < c.aerial_robots.size(); ++j) {
    const double ff = eq.u.segment<2>(model.n() + 2 * static_cast<Eigen::Index>(j)).norm();
    c.aerial_robots[j].thrust_min = ff - margin;
    c.aerial_robots[j].thrust_max = ff + margin;
  }
  return c;
}

/// The studies' initial state with a kick on the load's modal velocities.
sim::SimState kicked_state(const MagmasModel& model, const control::EightShapedTrajectory& reference, double kick) {
  sim::SimState s = studies::paper_initial_state(model, reference(0.0), 1);
  s.qdot.segment(model.n(), model.m()).setConstant(kick);
  return s;
}

TEST(RtiMpc, IteratedToConvergenceReachesTheIpoptSolutionAndItsActiveSet) {
  // Binding bounds (feedforward -+ margin) and a kick on the modal velocities: the thrust
  // bounds are active at 7 and 8 of the 21 points of the optimum. (Larger kicks make the
  // optimum chatter between the bounds; there Ipopt and the SQP find different local
  // minima, the SQP's with the lower cost: a property of the NLP, not of either solver.)
  for (auto [margin, kick] : {std::pair{1.0, 0.1}, std::pair{2.0, 0.2}}) {
    SCOPED_TRACE("margin " + std::to_string(margin) + " N, kick " + std::to_string(kick));
    const SystemConfig cfg = bounded(paper_file().system, paper_gains(), margin);
    const MagmasModel model = MagmasModel::build(cfg);
    const control::EightShapedTrajectory reference(paper_gains().nominal_pose);
    const sim::SimState x0 = kicked_state(model, reference, kick);

    ocp::RtiSettings rs;
    rs.intervals = 20;
    // Gauss-Newton converges linearly where the concave lower thrust bounds are active
    // (their curvature is left out of the QP to keep it convex).
    rs.initial_iterations = 100;
    rs.initial_tolerance = 1e-10;
    ocp::RtiMpc rti(model, paper_gains(), reference, rs);
    const ocp::RtiIterateResult it = rti.initialise(0.0, x0);
    ASSERT_TRUE(it.converged) << it.message;
    EXPECT_LT(it.max_defect, 1e-9);

    ocp::NmpcSettings ns;
    ns.intervals = 20;
    ns.transcription = ocp::Transcription::kTrapezoidal;
    ns.tolerance = 1e-11;
    ns.max_iterations = 300;
    ocp::NonlinearMpc nmpc(model, paper_gains(), reference, ns);
    sim::Command u = sim::Command::zero(model);
    nmpc.compute(0.0, x0, u);
    ASSERT_TRUE(nmpc.ticks().back().success) << nmpc.ticks().back().status;
    const ocp::CollocationResult& a = rti.plan();
    const ocp::CollocationResult& b = nmpc.plan();
    ASSERT_EQ(a.states.cols(), b.states.cols());
    const double dx = (a.states - b.states).cwiseAbs().maxCoeff();
    const double du = (a.controls - b.controls).cwiseAbs().maxCoeff();
    std::printf("RTI (%d SQP iterations) vs Ipopt (%d iterations): |dx| %.2e, |du| %.2e\n", it.iterations,
                nmpc.ticks().back().iterations, dx, du);
    EXPECT_LT(dx, 1e-6);
    EXPECT_LT(du, 1e-6);
    // The active set: the RTI's thrust rows with a nonzero multiplier against Ipopt's |f| on a bound.
    const double lo = cfg.aerial_robots[0].thrust_min, hi = cfg.aerial_robots[0].thrust_max;
    const ocp::OcpQpSolution& sol = rti.qp_solution();
    int active = 0;
    for (int p = 0; p < a.states.cols(); ++p) {
      const double f = b.controls.col(p).tail(2).norm();
      const bool ipopt_active = std::abs(f - lo) < 1e-6 || std::abs(f - hi) < 1e-6;
      const bool rti_active = std::abs(sol.y_g[static_cast<std::size_t>(p)](0)) > 1e-9;
      EXPECT_EQ(ipopt_active, rti_active) << "point " << p << ": |f| = " << f;
      active += rti_active;
    }
    EXPECT_GE(active, 5) << "the bounds should bind at this state";
  }
}

/// Records the tip deflection and the commanded thrust of robot 1 at every controller tick.
class Recorder final : public sim::Observer {
 public:
  explicit Recorder(const MagmasModel& m) : m_(m) {}
  void on_tick(double t, const sim::SimState& s, const sim::Command& commanded, const sim::Command&) override {
    t_.push_back(t);
    w_.push_back(tip_deflection(m_, s.q));
    thrust_.push_back(commanded.thrust(0));
  }
  double rms(double a, double b) const {
    double acc = 0.0;
    int n = 0;
    for (std::size_t i = 0; i < t_.size(); ++i)
      if (t_[i] >= a && t_[i] < b) acc += w_[i] * w_[i], ++n;
    return n ? std::sqrt(acc / n) : 0.0;
  }
  std::vector<double> t_, w_, thrust_;

 private:
  const MagmasModel& m_;
};

/// The closed loop from the studies' initial state, with the benchmark's pulse at `pulse_time` (< 0: none).
sim::SimulationResult run_loop(const MagmasModel& model, sim::Controller& ctrl,
                               const control::EightShapedTrajectory& reference, double duration, double pulse_time,
                               Recorder& rec) {
  sim::SimulationOptions so;
  so.duration = duration;
  if (pulse_time >= 0.0) so.pulses.push_back({model.load_length(), Eigen::Vector2d(5.0, 15.0), pulse_time, 0.05});
  sim::Simulator sim(model, so);
  return sim.run(studies::paper_initial_state(model, reference(0.0), 1), ctrl, &rec);
}

TEST(RtiMpc, ItsJacobiansAreExactTheSqpConvergesQuadraticallyWithoutActiveBounds) {
  // Wide bounds: the QP is the Newton step of the KKT system up to the Gauss-Newton
  // Hessian, which is exact for the least-squares cost at a feasible point with zero
  // defect multipliers... and in practice close: quadratic decay of the steps shows
  // that the linearisation (AD Jacobians, the stage-wise transformation, the
  // condensing) is exact; an error in any of them gives linear convergence at best.
  const MagmasModel model = MagmasModel::build(bounded(paper_file().system, paper_gains(), 100.0));
  const control::EightShapedTrajectory reference(paper_gains().nominal_pose);
  const sim::SimState x0 = kicked_state(model, reference, 0.4);
  ocp::RtiSettings rs;
  rs.initial_iterations = 1;
  ocp::RtiMpc rti(model, paper_gains(), reference, rs);
  rti.initialise(0.0, x0);  // the first, large step from the reference
  std::vector<double> steps;
  for (int i = 0; i < 4; ++i) steps.push_back(rti.iterate(0.0, x0, 1, 0.0).step_norm);
  std::printf("SQP steps after the first: %.2e %.2e %.2e %.2e\n", steps[0], steps[1], steps[2], steps[3]);
  // measured 7.5e-02 5.5e-05 6.7e-07 7.3e-10: superlinear
  EXPECT_LT(steps[1], 0.01 * steps[0]);
  EXPECT_LT(steps[2], 0.1 * steps[1]);
  EXPECT_LT(steps[3], 1e-8);
}

TEST(RtiMpc, KeepsAStaticEquilibriumExactly) {
  const MagmasModel model = MagmasModel::build(paper_file().system);
  const control::EightShapedTrajectory still(paper_gains().nominal_pose, 0.0);
  ocp::RtiMpc rti(model, paper_gains(), still, {});
  Recorder rec(model);
  const sim::SimulationResult r = run_loop(model, rti, still, 0.3, -1.0, rec);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(rti.failures(), 0);
  Eigen::VectorXd xr(2 * model.nq()), ur(model.n() + 2 * model.k());
  rti.reference_at(0.0, xr, ur);
  for (Eigen::Index p = 0; p < rti.plan().states.cols(); ++p) {
    EXPECT_LT((rti.plan().states.col(p) - xr).cwiseAbs().maxCoeff(), 1e-8) << "point " << p;
    EXPECT_LT((rti.plan().controls.col(p) - ur).cwiseAbs().maxCoeff(), 1e-8) << "point " << p;
  }
  for (double w : rec.w_) EXPECT_LT(std::abs(w), 1e-8);
}

TEST(RtiMpc, DampsAPulseWithinBindingBoundsAsTheConvergedNmpcDoes) {
  // Bounds lambda_ff(0) -+ 1 N bind after the pulse. The converged NMPC at 20 Hz (the
  // benchmark's default) against the RTI at 100 Hz, both on the full model.
  const SystemConfig cfg = bounded(paper_file().system, paper_gains(), 1.0);
  const MagmasModel model = MagmasModel::build(cfg);
  const control::EightShapedTrajectory reference(paper_gains().nominal_pose);
  ocp::RtiMpc rti(model, paper_gains(), reference, {});
  Recorder rr(model);
  const sim::SimulationResult r1 = run_loop(model, rti, reference, 2.0, 0.3, rr);
  ASSERT_TRUE(r1.ok()) << r1.message;
  ocp::NonlinearMpc nmpc(model, paper_gains(), reference, {});
  Recorder rn(model);
  const sim::SimulationResult r2 = run_loop(model, nmpc, reference, 2.0, 0.3, rn);
  ASSERT_TRUE(r2.ok()) << r2.message;
  control::PaperMagmasController c2(model, paper_gains(), control::PaperController::kFeedforwardOnly, reference);
  Recorder rc(model);
  ASSERT_TRUE(run_loop(model, c2, reference, 2.0, 0.3, rc).ok());
  std::printf("RMS w(L) over [0.3, 2) s: rti %.3f mm, nmpc %.3f mm, controller 2 %.3f mm; rti RTF %.3g\n",
              1e3 * rr.rms(0.3, 2.0), 1e3 * rn.rms(0.3, 2.0), 1e3 * rc.rms(0.3, 2.0), rti.real_time_factor());
  EXPECT_EQ(rti.failures(), 0);
  EXPECT_LT(rr.rms(0.3, 2.0), 1.1 * rn.rms(0.3, 2.0));
  EXPECT_LT(rr.rms(0.3, 2.0), 0.1 * rc.rms(0.3, 2.0));
  double top = 0.0;
  for (double f : rr.thrust_) {
    EXPECT_GE(f, cfg.aerial_robots[0].thrust_min - 1e-12);
    EXPECT_LE(f, cfg.aerial_robots[0].thrust_max + 1e-12);
    top = std::max(top, f);
  }
  EXPECT_GT(top, cfg.aerial_robots[0].thrust_max - 1e-3) << "the bounds should bind after the pulse";
}

TEST(RtiMpc, RunsOnAFourLinkThreeModeTwoRobotSystem) {
  const SystemConfig cfg = magmas::testing::factory_system(4, 3, 2);
  const MagmasModel model = MagmasModel::build(cfg);
  const control::EightShapedTrajectory reference(paper_gains().nominal_pose);
  ocp::RtiSettings rs;
  ocp::RtiMpc rti(model, paper_gains(), reference, rs);
  Recorder rec(model);
  const sim::SimulationResult r = run_loop(model, rti, reference, 2.0, 0.3, rec);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(rti.failures(), 0);
  const double before = rec.rms(0.3, 0.8), after = rec.rms(1.5, 2.0);
  std::printf("n4 m3 k2: RMS w(L) [0.3, 0.8) %.3f mm, [1.5, 2) %.3f mm\n", 1e3 * before, 1e3 * after);
  EXPECT_LT(after, 0.2 * before);  // the pulse is damped
}

TEST(RtiMpc, SoftTipBoundIsPlannedFor) {
  // A bound below the pulse's peak under the default law: the RTI plans with it and
  // the time above it falls; its slacks are reported.
  const MagmasModel model = MagmasModel::build(paper_file().system);
  const control::EightShapedTrajectory reference(paper_gains().nominal_pose);
  double above[2];
  for (int soft = 0; soft < 2; ++soft) {
    ocp::RtiSettings rs;
    if (soft) rs.tip_deflection_max = 0.01;
    ocp::RtiMpc rti(model, paper_gains(), reference, rs);
    Recorder rec(model);
    ASSERT_TRUE(run_loop(model, rti, reference, 1.5, 0.3, rec).ok());
    above[soft] = 0.0;
    for (double w : rec.w_) above[soft] += std::abs(w) > 0.01 ? 1e-3 : 0.0;
    double slack = 0.0;
    for (const auto& tick : rti.ticks()) slack = std::max(slack, tick.max_slack);
    if (!soft) {
      EXPECT_EQ(slack, 0.0);
    }
    std::printf("time above 10 mm: %s %.3f s (largest slack %.2f mm)\n", soft ? "with the bound" : "without", above[soft],
                1e3 * slack);
  }
  EXPECT_LT(above[1], 0.5 * above[0]);
}

TEST(RtiMpc, OneTickOfDelayAppliesThePreviousPlan) {
  const MagmasModel model = MagmasModel::build(paper_file().system);
  const control::EightShapedTrajectory reference(paper_gains().nominal_pose);
  for (int delay = 0; delay < 2; ++delay) {
    ocp::RtiSettings rs;
    rs.delay_ticks = delay;
    ocp::RtiMpc rti(model, paper_gains(), reference, rs);
    Recorder rec(model);
    ASSERT_TRUE(run_loop(model, rti, reference, 0.05, -1.0, rec).ok());  // ticks at 0, 0.01, ..., 0.04
    ASSERT_EQ(rti.ticks().size(), 5u);
    EXPECT_NEAR(rti.plan_origin(), 0.05, 1e-9);  // prepared for the next tick
  }
}

TEST(RtiMpc, BadSettingsNameTheField) {
  const MagmasModel model = MagmasModel::build(paper_file().system);
  const control::EightShapedTrajectory reference(paper_gains().nominal_pose);
  auto message = [&](auto edit) {
    ocp::RtiSettings s;
    edit(s);
    return magmas::testing::input_error_message([&] { ocp::RtiMpc rti(model, paper_gains(), reference, s); });
  };
  EXPECT_NE(message([](ocp::RtiSettings& s) { s.rate = 0.0; }).find("rti: rate = 0"), std::string::npos);
  EXPECT_NE(message([](ocp::RtiSettings& s) { s.rate = 2000.0; }).find("control_rate"), std::string::npos);
  EXPECT_NE(message([](ocp::RtiSettings& s) { s.intervals = 1; }).find("intervals"), std::string::npos);
  EXPECT_NE(message([](ocp::RtiSettings& s) { s.horizon = std::nan(""); }).find("horizon"), std::string::npos);
  EXPECT_NE(message([](ocp::RtiSettings& s) { s.delay_ticks = 2; }).find("delay_ticks"), std::string::npos);
  EXPECT_NE(message([](ocp::RtiSettings& s) { s.tip_deflection_max = -1.0; }).find("tip_deflection_max"),
            std::string::npos);
  EXPECT_NE(message([](ocp::RtiSettings& s) { s.weights.torque = -1.0; }).find("rti: weights.torque"),
            std::string::npos);
  // Two links: the reference pose has three degrees of freedom.
  const MagmasModel two = MagmasModel::build(magmas::testing::factory_system(2, 2, 1));
  EXPECT_THROW(ocp::RtiMpc(two, paper_gains(), reference, {}), InputError);
}

TEST(RtiMpc, ItsQpSolvedByCondensingEqualsTheRiccatiInteriorPointAndIpopt) {
  // The last QP of an SQP at a state where the thrust bounds bind: the condensed solution
  // the RTI uses against the Riccati interior point and Ipopt on the same stage-wise QP.
  const SystemConfig cfg = bounded(paper_file().system, paper_gains(), 1.0);
  const MagmasModel model = MagmasModel::build(cfg);
  const control::EightShapedTrajectory reference(paper_gains().nominal_pose);
  const sim::SimState x0 = kicked_state(model, reference, 0.3);
  ocp::RtiSettings rs;
  rs.initial_iterations = 3;  // a QP with a nonzero step and active thrust rows
  ocp::RtiMpc rti(model, paper_gains(), reference, rs);
  rti.initialise(0.0, x0);
  rti.prepare(0.0);
  ASSERT_TRUE(rti.feedback(x0));
  const ocp::OcpQp& qp = rti.qp();
  const ocp::OcpQpSolution& cond = rti.qp_solution();
  ocp::OcpQpIpmOptions io;
  io.tolerance = 1e-10;
  io.complementarity_tolerance = 1e-13;
  io.max_iterations = 100;
  const ocp::OcpQpSolution ipm = ocp::solve_ocp_qp_riccati(qp, io);
  ASSERT_TRUE(ipm.ok()) << ipm.message;
  const ocp::OcpQpDense d = ocp::to_dense(qp);
  const ocp::DenseQpResult ip =
      ocp::solve_dense_qp_ipopt(d.H, d.g, d.lo, d.hi, d.A, d.bl, d.bu, Eigen::VectorXd::Zero(d.g.size()), 1e-10);
  ASSERT_TRUE(ip.ok()) << ip.message;
  std::vector<Eigen::VectorXd> xi, ui;
  ocp::from_dense(qp, ip.z, xi, ui);
  double dc = 0.0, di = 0.0, scale = 0.0;
  int active = 0;
  for (std::size_t p = 0; p < qp.stages.size(); ++p) {
    scale = std::max(scale, ui[p].cwiseAbs().maxCoeff());
    dc = std::max({dc, (cond.u[p] - ui[p]).cwiseAbs().maxCoeff(), (cond.x[p] - xi[p]).cwiseAbs().maxCoeff()});
    di = std::max({di, (ipm.u[p] - ui[p]).cwiseAbs().maxCoeff(), (ipm.x[p] - xi[p]).cwiseAbs().maxCoeff()});
    for (int j = 0; j < qp.stages[p].ng(); ++j) {
      const bool a_cond = std::abs(cond.y_g[p](j)) > 1e-9, a_ipm = std::abs(ipm.y_g[p](j)) > 1e-6;
      EXPECT_EQ(a_cond, a_ipm) << "stage " << p << " row " << j;
      active += a_cond;
    }
  }
  std::printf("RTI QP (%d stages, %d active thrust rows): condensed vs Ipopt %.2e, Riccati IPM (%d it.) vs Ipopt %.2e\n",
              static_cast<int>(qp.stages.size()), active, dc, ipm.iterations, di);
  EXPECT_GT(active, 0);
  EXPECT_LT(dc, 1e-6 * (1.0 + scale));
  EXPECT_LT(di, 1e-6 * (1.0 + scale));
  EXPECT_LT(ocp::ocp_qp_kkt_residual(qp, cond), 1e-7);
}

/// `inner`'s thrust command rate-limited to `rate` N/s per control tick (as an actuator,
/// and as the benchmark's harness, would), counting the time the limit clipped it by more
/// than a tenth of a step (a linearised plan overshoots the limit by a little).
class RateLimited final : public sim::Controller {
 public:
  RateLimited(sim::Controller& inner, double rate, double control_rate)
      : inner_(inner), step_(rate / control_rate), dt_(1.0 / control_rate) {}
  void compute(double t, const sim::SimState& s, sim::Command& u) override {
    inner_.compute(t, s, u);
    if (prev_.size() == 0) prev_ = u.thrust;
    for (Eigen::Index j = 0; j < u.thrust.size(); ++j) {
      const double c = std::clamp(u.thrust(j), prev_(j) - step_, prev_(j) + step_);
      if (std::abs(c - u.thrust(j)) > 0.1 * step_) clipped += dt_;
      u.thrust(j) = c;
    }
    prev_ = u.thrust;
  }
  double clipped = 0.0;

 private:
  sim::Controller& inner_;
  double step_, dt_;
  Eigen::VectorXd prev_;
};

TEST(RtiMpc, RateLimitIsPlannedFor) {
  // 20 N/s on the thrust magnitude (the benchmark's rate-limited scenario), the pulse: the RTI
  // that plans with the limit commands (up to its linearisation) what the actuator can follow
  // and damps the pulse; the one that does not is clipped most of the time and does not.
  const MagmasModel model = MagmasModel::build(paper_file().system);
  const control::EightShapedTrajectory reference(paper_gains().nominal_pose);
  double clipped[2], rms[2];
  for (int planned = 0; planned < 2; ++planned) {
    ocp::RtiSettings rs;
    if (planned) rs.rate_limit = 20.0;
    ocp::RtiMpc rti(model, paper_gains(), reference, rs);
    RateLimited limited(rti, 20.0, rs.control_rate);
    Recorder rec(model);
    const sim::SimulationResult r = run_loop(model, limited, reference, 2.0, 0.3, rec);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_EQ(rti.failures(), 0);
    for (const auto& tick : rti.ticks())
      if (!tick.success) std::printf("  tick %.3f: %s\n", tick.time, tick.status.c_str());
    clipped[planned] = limited.clipped;
    rms[planned] = rec.rms(0.3, 2.0);
    std::printf("rate limit %s: clipped %.3f s of 2 s, RMS w(L) over [0.3, 2) s %.3f mm\n",
                planned ? "planned" : "not planned", clipped[planned], 1e3 * rms[planned]);
  }
  EXPECT_LT(clipped[1], 0.5 * clipped[0]);  // measured 0.51 vs 1.69 s
  EXPECT_LT(rms[1], 0.3 * rms[0]);          // measured 4.9 vs 26.9 mm
}

}  // namespace
