// Control numerics on SLICOT (issue 22), measured on the battery of systems: m = 1..20 modes of
// the paper's system, EI x 1 and x 100, and the robot on a node of mode 2. Per system: relative
// residuals of the CARE of the LQR (19) (SB02OD alone and with Newton-Kleinman refinement), of
// the DARE of the MPC terminal cost (ZOH at 100 Hz, weights Q dt, R dt; hand-written doubling
// and SB02OD), of the Newton-Kleinman Lyapunov equation (SB03MD) and of the finite-horizon
// Gramian's Lyapunov identity (Van Loan, and what SB03MD makes of it); the rank (SLICOT
// staircase, PBH) against Theorem 1; times. Prints the table of README "Control numerics".
// The hand-written CARE and Lyapunov solvers this replaced are measured in commit bd1841e.
// Independent values: each equation's own residual, computed here from its definition;
// Theorem 1's conditions per mode (closed form for one robot with distinct frequencies).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "magmas/control/controllability.hpp"
#include "magmas/control/linear_system.hpp"
#include "magmas/control/magmas_controllers.hpp"
#include "magmas/control/riccati.hpp"
#include "magmas/control/slicot.hpp"
#include "magmas/model/magmas_model.hpp"
#include "support/control_battery.hpp"

namespace mc = magmas::control;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

std::string num(double v) {
  if (std::isnan(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.1e", v);
  return b;
}

// Median wall time of `f` over a few runs, microseconds.
template <typename F>
double time_us(F&& f) {
  std::vector<double> t;
  for (int i = 0; i < 5; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    t.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

double lyapunov_residual(const MatrixXd& A, const MatrixXd& C, const MatrixXd& X) {
  const MatrixXd AtX = A.transpose() * X;
  return (AtX + AtX.transpose() + C).norm() / (2.0 * AtX.norm() + C.norm());
}

struct Row {
  std::string name;
  int m = 0;
  std::string care_status;
  double care_raw = NAN, care = NAN, t_care = NAN, dK_refine = NAN;
  double dare_sda = NAN, dare_schur = NAN, t_dare_sda = NAN, t_dare_schur = NAN, dK_dare = NAN;
  double lyap = NAN, t_lyap = NAN;
  double gram_vanloan = NAN, gram_sb03_residual = NAN, gram_sb03_distance = NAN;
  int theorem_rank = 0, staircase_rank = 0, pbh_rank = 0;
  double t_staircase = NAN, t_pbh = NAN;
};

// Theorem 1 for one robot, per mode: mode i is controllable iff phi_i(x_r) cos theta != 0 (the
// frequencies of a beam are distinct); each controllable mode brings two states. Relative to
// the mode's peak on a 2001-point grid and `tol`, as the design condition (controllability.hpp).
int theorem_rank(const magmas::SystemConfig& cfg, const mc::ControllabilityReport& rep, double tol) {
  const magmas::ModalBeam beam = mc::beam_of(cfg);
  const int m = beam.modes();
  VectorXd peak = VectorXd::Zero(m), row(m);
  for (int s = 0; s < 2001; ++s) {
    beam.shape_row(cfg.load.length * s / 2000.0, row);
    peak = peak.cwiseMax(row.cwiseAbs());
  }
  if (!rep.control.satisfied) return 0;
  if (!rep.physical.satisfied) return -1;  // not decided by the per-mode rule
  int r = 0;
  for (int i = 0; i < m; ++i) r += std::abs(beam.shape(i, cfg.aerial_robots[0].position)) / peak(i) > tol ? 2 : 0;
  return r;
}

Row measure(const std::string& name, const magmas::SystemConfig& cfg) {
  Row row;
  row.name = name;
  row.m = cfg.load.modes;
  const auto model = magmas::MagmasModel::build(cfg);
  const mc::VibrationLqrProblem p = mc::vibration_lqr_problem(model, mc::ControlGains{});

  // CARE (19): SB02OD, and SB02OD + Newton-Kleinman refinement (the default).
  mc::RiccatiOptions raw;
  raw.refinement_steps = 0;
  const auto rr = mc::lqr(p.F, p.G, p.Q, p.R, raw);
  const auto rc = mc::lqr(p.F, p.G, p.Q, p.R);
  row.care_status = mc::to_string(rc.status);
  if (rr.ok()) row.care_raw = rr.residual;
  if (rc.ok()) row.care = rc.residual;
  if (rr.ok() && rc.ok()) row.dK_refine = (rr.K - rc.K).norm() / rc.K.norm();
  row.t_care = time_us([&] { (void)mc::lqr(p.F, p.G, p.Q, p.R); });

  // DARE of the MPC terminal cost: ZOH at 100 Hz, Q dt, R dt (SampledVibrationLaw, kMpc).
  const double dt = 0.01;
  const mc::DiscreteSystem d = mc::zoh_discretise(p.F, p.G, dt);
  mc::RiccatiOptions sda, schur;
  sda.dare_method = mc::DareMethod::kDoubling;
  schur.dare_method = mc::DareMethod::kSchur;
  const auto ds = mc::dlqr(d.Ad, d.Bd, p.Q * dt, p.R * dt, sda);
  const auto dc = mc::dlqr(d.Ad, d.Bd, p.Q * dt, p.R * dt, schur);
  if (ds.ok()) row.dare_sda = ds.residual;
  if (dc.ok()) row.dare_schur = dc.residual;
  if (ds.ok() && dc.ok()) row.dK_dare = (ds.K - dc.K).norm() / dc.K.norm();
  row.t_dare_sda = time_us([&] { (void)mc::dlqr(d.Ad, d.Bd, p.Q * dt, p.R * dt, sda); });
  row.t_dare_schur = time_us([&] { (void)mc::dlqr(d.Ad, d.Bd, p.Q * dt, p.R * dt, schur); });

  // Lyapunov equation of a Newton-Kleinman step at the LQR gain: (A - BK)^T X + X (A - BK) + Q + K^T R K = 0.
  if (rc.ok()) {
    const MatrixXd Acl = p.F - p.G * rc.K, C = p.Q + rc.K.transpose() * p.R * rc.K;
    row.lyap = lyapunov_residual(Acl, C, mc::solve_continuous_lyapunov(Acl, C));
    row.t_lyap = time_us([&] { (void)mc::solve_continuous_lyapunov(Acl, C); });
  }

  // Controllability: staircase rank (the report's) and PBH rank against Theorem 1; the Gramian's
  // Lyapunov identity F W + W F^T + G G^T - E G G^T E^T = 0, E = e^{F T}, for Van Loan's W, and
  // SB03MD's solution of that identity (not unique: F is undamped) against Van Loan's W.
  const auto rep = mc::analyse_controllability(cfg, {0.0});
  row.theorem_rank = theorem_rank(cfg, rep, mc::ControllabilityOptions{}.condition_tolerance);
  row.staircase_rank = rep.rank;
  const MatrixXd& F = rep.dynamics.F;
  const MatrixXd& G = rep.dynamics.G;
  const MatrixXd E = (F * rep.horizon).exp();
  const MatrixXd GG = G * G.transpose(), EGGE = E * GG * E.transpose();
  auto residual = [&](const MatrixXd& W) {
    const MatrixXd FW = F * W;
    return (FW + FW.transpose() + GG - EGGE).norm() / (2.0 * FW.norm() + GG.norm() + EGGE.norm());
  };
  row.gram_vanloan = residual(rep.gramian);
  const auto s = mc::slicot::sb03md(false, F.transpose(), EGGE - GG);
  if (s.outcome.ok()) {
    row.gram_sb03_residual = residual(s.X / s.scale);
    row.gram_sb03_distance = (s.X / s.scale - rep.gramian).norm() / rep.gramian.norm();
  }
  const VectorXd Omega = rep.dynamics.Kbar.diagonal().cwiseSqrt();
  VectorXd sc(F.rows());
  sc << VectorXd::Ones(Omega.size()), Omega;
  const MatrixXd Fe = sc.asDiagonal() * F * sc.cwiseInverse().asDiagonal();
  const double threshold = 1e-9 * G.norm();
  int lost = 0;
  for (const auto& e : mc::pbh_test(Fe, G, threshold, 1e-9)) lost += e.uncontrollable;
  row.pbh_rank = static_cast<int>(F.rows()) - lost;
  row.t_pbh = time_us([&] { (void)mc::pbh_test(Fe, G, threshold, 1e-9); });
  row.t_staircase = time_us([&] { (void)mc::slicot::ab01nd(Fe, G, 1e-9); });
  return row;
}

std::vector<Row> battery() {
  std::vector<Row> rows;
  for (int m = 1; m <= 20; ++m) {
    rows.push_back(measure("EI x 1", magmas::test::paper_with(m)));
    rows.push_back(measure("EI x 100", magmas::test::paper_with(m, 100.0)));
    if (m >= 2) rows.push_back(measure("node of mode 2", magmas::test::robot_on_node(m)));
  }
  return rows;
}

}  // namespace

TEST(ControlNumerics, SlicotOnTheBatteryResidualsRankAndTime) {
  const std::vector<Row> rows = battery();
  std::printf("| system | m | CARE SB02OD | CARE SB02OD+NK | t CARE (us) | DARE SDA | DARE SB02OD | t SDA / SB02OD (us) | "
              "dK DARE | Lyap. SB03MD | t Lyap. (us) | Gramian Van Loan | Gramian SB03MD: residual, dW | "
              "rank Thm 1 / staircase / PBH | t staircase / PBH (us) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  double worst_care = 0, worst_sda = 0, worst_schur = 0, worst_lyap = 0, worst_dK = 0;
  for (const Row& r : rows) {
    std::printf("| %s | %d | %s | %s | %.0f | %s | %s | %.0f / %.0f | %s | %s | %.0f | %s | %s, %s | %d / %d / %d | %.0f / %.0f |\n",
                r.name.c_str(), r.m, num(r.care_raw).c_str(), num(r.care).c_str(), r.t_care, num(r.dare_sda).c_str(),
                num(r.dare_schur).c_str(), r.t_dare_sda, r.t_dare_schur, num(r.dK_dare).c_str(), num(r.lyap).c_str(),
                r.t_lyap, num(r.gram_vanloan).c_str(), num(r.gram_sb03_residual).c_str(),
                num(r.gram_sb03_distance).c_str(), r.theorem_rank, r.staircase_rank, r.pbh_rank, r.t_staircase, r.t_pbh);
    const std::string at = r.name + ", m = " + std::to_string(r.m);
    // The rank: the staircase and PBH agree with Theorem 1 on every system.
    EXPECT_EQ(r.staircase_rank, r.theorem_rank) << at;
    EXPECT_EQ(r.pbh_rank, r.theorem_rank) << at;
    const bool node = r.name.rfind("node", 0) == 0;
    if (node) {
      // An undamped uncontrollable mode: no stabilising CARE solution, reported as a status.
      EXPECT_EQ(r.care_status, "not_stabilisable") << at;
      continue;
    }
    // The equations' own residuals, recomputed by the library from their definitions.
    EXPECT_LT(r.care_raw, 1e-10) << at;
    EXPECT_LT(r.care, 1e-10) << at;
    EXPECT_LE(r.care, 2.0 * r.care_raw) << at;  // refinement is guarded (in balanced coordinates)
    EXPECT_LT(r.dare_sda, 1e-13) << at;
    EXPECT_LT(r.dare_schur, 1e-12) << at;
    EXPECT_LT(r.dK_dare, 1e-7) << at;  // two independent DARE methods, one gain
    EXPECT_LT(r.lyap, 1e-6) << at;
    EXPECT_LT(r.gram_vanloan, 1e-3) << at;
    // SB03MD on the Gramian identity: a small residual but a different matrix (the identity is
    // singular for undamped F), the measured reason the Gramian stays Van Loan's.
    if (r.m >= 2) {
      EXPECT_GT(r.gram_sb03_distance, 1e-3) << at;
    }
    worst_care = std::max(worst_care, r.care);
    worst_sda = std::max(worst_sda, r.dare_sda);
    worst_schur = std::max(worst_schur, r.dare_schur);
    worst_lyap = std::max(worst_lyap, r.lyap);
    worst_dK = std::max(worst_dK, r.dK_dare);
  }
  std::printf("worst: CARE %s, DARE SDA %s, DARE SB02OD %s, dK DARE %s, Lyapunov %s\n", num(worst_care).c_str(),
              num(worst_sda).c_str(), num(worst_schur).c_str(), num(worst_dK).c_str(), num(worst_lyap).c_str());
}

TEST(ControlNumerics, StaircaseRankAgreesWithTheorem1OverAWideToleranceWindow) {
  for (double tol : {1e-14, 1e-13, 1e-12, 1e-11, 1e-10, 1e-9, 1e-8, 1e-7, 1e-6, 1e-5}) {
    int agree = 0, total = 0;
    std::string bad;
    for (int m = 1; m <= 20; ++m)
      for (int variant = 0; variant < 4; ++variant) {
        if (variant == 3 && m < 2) continue;
        const double ei[] = {1.0, 100.0, 0.1, 1.0};
        const auto cfg = variant == 3 ? magmas::test::robot_on_node(m) : magmas::test::paper_with(m, ei[variant]);
        mc::ControllabilityOptions o;
        o.rank_tolerance = tol;
        const auto rep = mc::analyse_controllability(cfg, {0.0}, o);
        const int t = theorem_rank(cfg, rep, o.condition_tolerance);
        ++total;
        if (t == rep.rank) ++agree;
        else if (bad.size() < 200) bad += " (m " + std::to_string(m) + ", variant " + std::to_string(variant) + ")";
      }
    std::printf("rank_tolerance %g: %d of %d systems agree with Theorem 1%s\n", tol, agree, total, bad.c_str());
    if (tol >= 1e-13 && tol <= 1e-6) {
      EXPECT_EQ(agree, total) << "rank_tolerance " << tol << ":" << bad;
    }
  }
}
