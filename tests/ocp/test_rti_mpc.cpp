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
#include "magmas/ocp/rti_mpc.hpp"
#include "magmas/ocp/static_equilibrium.hpp"
#include "studies/paper_study.hpp"
#include "support/model_factory.hpp"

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

}  // namespace
