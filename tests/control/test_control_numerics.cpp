// Control numerics on SLICOT (issue 22), measured on the battery of systems: m = 1..20 modes of
// the paper's system, EI x 1 and x 100, and the robot on a node of mode 2. Per system: relative
// residuals of the CARE of the LQR (19), of the DARE of the MPC terminal cost (ZOH at 100 Hz,
// weights Q dt, R dt), of the Newton-Kleinman Lyapunov equation and of the finite-horizon
// Gramian's Lyapunov identity; the rank (PBH, SLICOT staircase) against Theorem 1; times.
// Prints the table of README "Control numerics" (MAGMAS_PRINT_TABLE=1 for the full table).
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
  double care_raw = NAN, care_sign = NAN, care_schur = NAN, t_care_sign = NAN, t_care_schur = NAN, dK_care = NAN;
  double dare_sda = NAN, dare_schur = NAN, t_dare_sda = NAN, t_dare_schur = NAN, dK_dare = NAN;
  double lyap_bs = NAN, lyap_sb03 = NAN, t_lyap_bs = NAN, t_lyap_sb03 = NAN;
  double gram_vanloan = NAN;
  std::string gram_sb03;
  int theorem_rank = 0, pbh_rank = 0, staircase_rank = 0;
  double t_pbh = NAN, t_staircase = NAN;
};

// Theorem 1 for one robot, per mode: mode i is controllable iff phi_i(x_r) cos theta != 0 (the
// frequencies of a beam are distinct); each controllable mode brings two states.
int theorem_rank(const magmas::SystemConfig& cfg, const mc::ControllabilityReport& rep, double tol) {
  const magmas::ModalBeam beam = mc::beam_of(cfg);
  const int m = beam.modes();
  VectorXd peak = VectorXd::Zero(m), row(m);
  for (int s = 0; s < 2001; ++s) {
    beam.shape_row(cfg.load.length * s / 2000.0, row);
    peak = peak.cwiseMax(row.cwiseAbs());
  }
  if (!rep.control.satisfied || !rep.physical.satisfied) return -1;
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
  const int n = static_cast<int>(p.F.rows());

  // CARE (19).
  mc::RiccatiOptions sign, schur;
  sign.care_method = mc::CareMethod::kSignFunction;
  schur.care_method = mc::CareMethod::kSchur;
  const auto rs = mc::lqr(p.F, p.G, p.Q, p.R, sign);
  const auto rc = mc::lqr(p.F, p.G, p.Q, p.R, schur);
  mc::RiccatiOptions raw = schur;
  raw.refinement_steps = 0;
  const auto rr = mc::lqr(p.F, p.G, p.Q, p.R, raw);
  if (rr.ok()) row.care_raw = rr.residual;
  row.care_status = mc::to_string(rc.status);
  if (rs.ok()) row.care_sign = rs.residual;
  if (rc.ok()) row.care_schur = rc.residual;
  if (rs.ok() && rc.ok()) row.dK_care = (rs.K - rc.K).norm() / rc.K.norm();
  row.t_care_sign = time_us([&] { (void)mc::lqr(p.F, p.G, p.Q, p.R, sign); });
  row.t_care_schur = time_us([&] { (void)mc::lqr(p.F, p.G, p.Q, p.R, schur); });

  // DARE of the MPC terminal cost: ZOH at 100 Hz, Q dt, R dt (SampledVibrationLaw, kMpc).
  const double dt = 0.01;
  const mc::DiscreteSystem d = mc::zoh_discretise(p.F, p.G, dt);
  mc::RiccatiOptions sda, dschur;
  sda.dare_method = mc::DareMethod::kDoubling;
  dschur.dare_method = mc::DareMethod::kSchur;
  const auto ds = mc::dlqr(d.Ad, d.Bd, p.Q * dt, p.R * dt, sda);
  const auto dc = mc::dlqr(d.Ad, d.Bd, p.Q * dt, p.R * dt, dschur);
  if (ds.ok()) row.dare_sda = ds.residual;
  if (dc.ok()) row.dare_schur = dc.residual;
  if (ds.ok() && dc.ok()) row.dK_dare = (ds.K - dc.K).norm() / dc.K.norm();
  row.t_dare_sda = time_us([&] { (void)mc::dlqr(d.Ad, d.Bd, p.Q * dt, p.R * dt, sda); });
  row.t_dare_schur = time_us([&] { (void)mc::dlqr(d.Ad, d.Bd, p.Q * dt, p.R * dt, dschur); });

  // Lyapunov equation of a Newton-Kleinman step at the LQR gain: (A - BK)^T X + X (A - BK) + Q + K^T R K = 0.
  if (rc.ok()) {
    const MatrixXd Acl = p.F - p.G * rc.K, C = p.Q + rc.K.transpose() * p.R * rc.K;
    row.lyap_bs = lyapunov_residual(Acl, C, mc::solve_continuous_lyapunov(Acl, C));
    const auto s = mc::slicot::sb03md(false, Acl, -C);
    if (s.outcome.ok()) row.lyap_sb03 = lyapunov_residual(Acl, C, s.X / s.scale);
    row.t_lyap_bs = time_us([&] { (void)mc::solve_continuous_lyapunov(Acl, C); });
    row.t_lyap_sb03 = time_us([&] { (void)mc::slicot::sb03md(false, Acl, -C); });
  }

  // Controllability: PBH and staircase ranks against Theorem 1; the Gramian's Lyapunov identity
  // F W + W F^T + G G^T - E G G^T E^T = 0, E = e^{F T}, for Van Loan's W and by SB03MD.
  const auto rep = mc::analyse_controllability(cfg, {0.0});
  row.theorem_rank = theorem_rank(cfg, rep, mc::ControllabilityOptions{}.condition_tolerance);
  row.pbh_rank = rep.rank;
  row.staircase_rank = rep.staircase_rank;
  {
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
    row.gram_sb03 = s.outcome.ok() ? num(residual(s.X / s.scale)) + ", dW " +
                                         num((s.X / s.scale - rep.gramian).norm() / rep.gramian.norm())
                                   : mc::slicot::to_string(s.outcome.status);
    const VectorXd Omega = rep.dynamics.Kbar.diagonal().cwiseSqrt();
    VectorXd sc(F.rows());
    sc << VectorXd::Ones(Omega.size()), Omega;
    const MatrixXd Fe = sc.asDiagonal() * F * sc.cwiseInverse().asDiagonal();
    const double bref = G.norm();
    row.t_pbh = time_us([&] { (void)mc::pbh_test(Fe, G, 1e-9 * bref, 1e-9); });
    row.t_staircase = time_us([&] { (void)mc::slicot::ab01nd(Fe, G, 1e-10); });
  }
  (void)n;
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

TEST(ControlNumerics, SlicotAgainstHandWrittenOnTheBattery) {
  const std::vector<Row> rows = battery();
  std::printf("| system | m | CARE sign+NK | CARE SB02OD raw | CARE SB02OD+NK | t sign / SB02OD (us) | dK | DARE SDA | DARE SB02OD | "
              "t SDA / SB02OD (us) | dK | Lyap BS | Lyap SB03MD | t BS / SB03MD (us) | Gramian Van Loan | "
              "Gramian SB03MD | rank Thm 1 / PBH / staircase | t PBH / staircase (us) |\n");
  for (const Row& r : rows) {
    std::printf("| %s | %d | %s | %s | %s | %.0f / %.0f | %s | %s | %s | %.0f / %.0f | %s | %s | %s | %.0f / %.0f | %s | %s | "
                "%d / %d / %d | %.0f / %.0f |\n",
                r.name.c_str(), r.m, num(r.care_sign).c_str(), num(r.care_raw).c_str(), num(r.care_schur).c_str(), r.t_care_sign,
                r.t_care_schur, num(r.dK_care).c_str(), num(r.dare_sda).c_str(), num(r.dare_schur).c_str(),
                r.t_dare_sda, r.t_dare_schur, num(r.dK_dare).c_str(), num(r.lyap_bs).c_str(),
                num(r.lyap_sb03).c_str(), r.t_lyap_bs, r.t_lyap_sb03, num(r.gram_vanloan).c_str(), r.gram_sb03.c_str(),
                r.theorem_rank, r.pbh_rank, r.staircase_rank, r.t_pbh, r.t_staircase);
  }
}

TEST(ControlNumerics, StaircaseToleranceScan) {
  for (double tol : {0.0, 1e-14, 1e-13, 1e-12, 1e-11, 1e-10, 1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4}) {
    int agree = 0, total = 0;
    std::string bad;
    auto check = [&](const std::string& name, const magmas::SystemConfig& cfg) {
      mc::ControllabilityOptions o;
      o.staircase_tolerance = tol;
      const auto rep = mc::analyse_controllability(cfg, {0.0}, o);
      const int t = theorem_rank(cfg, rep, o.condition_tolerance);
      ++total;
      if (t == rep.staircase_rank) ++agree;
      else bad += " " + name + " m=" + std::to_string(cfg.load.modes) + "(" + std::to_string(rep.staircase_rank) + " vs " + std::to_string(t) + ")";
    };
    for (int m = 1; m <= 20; ++m) {
      check("x1", magmas::test::paper_with(m));
      check("x100", magmas::test::paper_with(m, 100.0));
      check("x0.1", magmas::test::paper_with(m, 0.1));
      if (m >= 2) check("node", magmas::test::robot_on_node(m));
    }
    std::printf("tol %g: %d / %d agree;%s\n", tol, agree, total, bad.substr(0, 300).c_str());
  }
}
