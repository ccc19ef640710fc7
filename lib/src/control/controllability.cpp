// Controllability of the linearised deflection dynamics (16): see magmas/control/controllability.hpp.
#include "magmas/control/controllability.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "magmas/control/linear_system.hpp"
#include "magmas/control/slicot.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"

namespace magmas::control {

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr int kPeakGrid = 2001;  // grid for max_x |phi_i(x)|, see the header

// [G, F G, ..., F^(2m-1) G].
MatrixXd krylov(const MatrixXd& F, const MatrixXd& G) {
  const auto n = F.rows(), k = G.cols();
  MatrixXd C(n, n * k);
  C.leftCols(k) = G;
  for (Eigen::Index j = 1; j < n; ++j) C.middleCols(j * k, k).noalias() = F * C.middleCols((j - 1) * k, k);
  return C;
}

// F of (16) from Kbar, Dbar.
MatrixXd deflection_F(const MatrixXd& Kbar, const MatrixXd& Dbar) {
  const auto m = Kbar.rows();
  MatrixXd F = MatrixXd::Zero(2 * m, 2 * m);
  F.topLeftCorner(m, m) = -Dbar;
  F.topRightCorner(m, m) = -Kbar;
  F.bottomLeftCorner(m, m).setIdentity();
  return F;
}

// Energy coordinates z = [delta_dot; Omega delta], Omega = diag(sqrt(Kbar_ii)): each mode's
// energy is |z_i|^2 / 2 and its block of F is [-2 zeta w, -w; w, 0]. Returns (S F S^-1, G).
MatrixXd energy_F(const MatrixXd& F, const VectorXd& Omega) {
  const auto m = Omega.size();
  VectorXd s(2 * m);
  s << VectorXd::Ones(m), Omega;
  return s.asDiagonal() * F * s.cwiseInverse().asDiagonal();
}

// rank [G, Fe G, ...] by SLICOT's staircase (AB01ND) in energy coordinates, relative tolerance
// `tolerance`; an input below tolerance * ||Bref|| as a whole counts as absent (AB01ND measures
// the first block against ||G|| itself, which would make a vanishing input look full rank).
int staircase_rank(const MatrixXd& Fe, const MatrixXd& G, double bref_norm, double tolerance, double* threshold) {
  *threshold = tolerance * bref_norm;
  if (!(G.norm() > *threshold)) return 0;
  const slicot::StaircaseForm stair = slicot::ab01nd(Fe, G, tolerance);
  if (!stair.outcome.ok()) throw NumericalError("analyse_controllability: " + stair.outcome.message);
  return stair.ncont;
}

}  // namespace

DeflectionDynamics linearised_deflection_dynamics(const ModalBeam& beam, const std::vector<ThrustAttachment>& robots,
                                                  const Eigen::VectorXd& damping_ratio) {
  const int m = beam.modes();
  const double L = beam.properties().length;
  if (m < 1) throw InputError("linearised_deflection_dynamics: the beam has no modes (load.modes must be >= 1)");
  if (robots.empty()) throw InputError("linearised_deflection_dynamics: expected at least one aerial robot, found none");
  for (std::size_t r = 0; r < robots.size(); ++r) {
    if (!(robots[r].position > 0.0 && robots[r].position <= L))
      throw InputError("linearised_deflection_dynamics: robot " + std::to_string(r) + " position " +
                       format_number(robots[r].position) + " m, expected a position in (0, L = " + format_number(L) + "] m");
    if (!std::isfinite(robots[r].theta_rel))
      throw InputError("linearised_deflection_dynamics: robot " + std::to_string(r) +
                       " relative thrust angle is not finite, expected an angle in rad");
  }
  if (damping_ratio.size() != 0 && damping_ratio.size() != m)
    throw InputError("linearised_deflection_dynamics: damping_ratio has " + std::to_string(damping_ratio.size()) +
                     " entries, expected 0 (undamped) or one per mode (" + std::to_string(m) + ")");
  for (Eigen::Index i = 0; i < damping_ratio.size(); ++i)
    if (!(std::isfinite(damping_ratio(i)) && damping_ratio(i) >= 0.0))
      throw InputError("linearised_deflection_dynamics: damping_ratio[" + std::to_string(i) + "] = " +
                       format_number(damping_ratio(i)) + ", expected a ratio >= 0");

  DeflectionDynamics d;
  const Eigen::LLT<MatrixXd> M(beam.modal_mass());
  d.Kbar = M.solve(beam.modal_stiffness());
  d.Dbar = MatrixXd::Zero(m, m);
  if (damping_ratio.size() == m) d.Dbar.diagonal() = 2.0 * damping_ratio.cwiseProduct(beam.omega());
  const int k = static_cast<int>(robots.size());
  MatrixXd Phi_t(m, k);
  VectorXd row(m);
  for (int r = 0; r < k; ++r) {
    beam.shape_row(robots[r].position, row);
    Phi_t.col(r) = row * std::cos(robots[r].theta_rel);
  }
  d.Bbar = M.solve(Phi_t);
  d.F = deflection_F(d.Kbar, d.Dbar);
  d.G = MatrixXd::Zero(2 * m, k);
  d.G.topRows(m) = d.Bbar;
  return d;
}

ControllabilityReport analyse_controllability(const ModalBeam& beam, const std::vector<ThrustAttachment>& robots,
                                              const ControllabilityOptions& options) {
  if (!(options.rank_tolerance > 0.0 && options.rank_tolerance < 1.0))
    throw InputError("analyse_controllability: rank_tolerance = " + format_number(options.rank_tolerance) +
                     ", expected a number in (0, 1)");
  if (!(options.condition_tolerance >= 0.0))
    throw InputError("analyse_controllability: condition_tolerance = " + format_number(options.condition_tolerance) +
                     ", expected a number >= 0");
  if (!(options.gramian_tolerance >= 0.0))
    throw InputError("analyse_controllability: gramian_tolerance = " + format_number(options.gramian_tolerance) +
                     ", expected a number >= 0");
  if (!std::isfinite(options.horizon))
    throw InputError("analyse_controllability: horizon is not finite, expected T > 0 s (or <= 0 for the default)");
  ControllabilityReport rep;
  rep.dynamics = linearised_deflection_dynamics(beam, robots, options.damping_ratio);
  const auto& dyn = rep.dynamics;
  const int m = beam.modes(), k = static_cast<int>(robots.size()), n = 2 * m;
  rep.modes = m;
  rep.inputs = k;
  const double L = beam.properties().length;
  const VectorXd& omega = beam.omega();

  // Controllability matrix (docs/paper-corrections.md C11) and its conditioning; its rank by SLICOT's
  // staircase form in energy coordinates (see the header: the Krylov matrix itself is useless
  // for a rank from about 8 modes on).
  rep.controllability_matrix = krylov(dyn.F, dyn.G);
  VectorXd peak = VectorXd::Zero(m), row(m);
  for (int s = 0; s < kPeakGrid; ++s) {
    beam.shape_row(L * s / (kPeakGrid - 1), row);
    peak = peak.cwiseMax(row.cwiseAbs());
  }
  const MatrixXd Bref = Eigen::LLT<MatrixXd>(beam.modal_mass()).solve(peak);
  const VectorXd Omega = dyn.Kbar.diagonal().cwiseSqrt();
  const MatrixXd Fe = energy_F(dyn.F, Omega);
  rep.rank = staircase_rank(Fe, dyn.G, Bref.norm(), options.rank_tolerance, &rep.rank_threshold);
  rep.uncontrollable_dimension = n - rep.rank;
  rep.controllable = rep.rank == n;
  const VectorXd sv = Eigen::JacobiSVD<MatrixXd>(rep.controllability_matrix).singularValues();
  rep.singular_values = sv;
  rep.condition_number = rep.controllable && sv(n - 1) > 0.0 ? sv(0) / sv(n - 1)
                                                             : std::numeric_limits<double>::infinity();

  // Lemma 1, per robot (docs/paper-corrections.md C12-C13): a_i = Kbar_ii = omega_i^2.
  const VectorXd a = dyn.Kbar.diagonal();
  rep.det_Cs.resize(k);
  rep.det_Cs_vandermonde.resize(k);
  for (int r = 0; r < k; ++r) {
    const VectorXd b = dyn.Bbar.col(r);
    MatrixXd Cs(m, m);
    Cs.col(0) = b;
    for (int j = 1; j < m; ++j) Cs.col(j) = dyn.Kbar * Cs.col(j - 1);
    rep.det_Cs(r) = Cs.partialPivLu().determinant();
    double v = b.prod();
    for (int i = 0; i < m; ++i)
      for (int j = i + 1; j < m; ++j) v *= a(j) - a(i);
    rep.det_Cs_vandermonde(r) = v;
  }

  // Theorem 1's conditions with their values.
  double design = std::numeric_limits<double>::infinity();
  for (int i = 0; i < m; ++i) {
    double best = 0.0;
    for (int r = 0; r < k; ++r) best = std::max(best, std::abs(beam.shape(i, robots[r].position)) / peak(i));
    design = std::min(design, best);
  }
  double control = 0.0;
  for (const auto& rb : robots) control = std::max(control, std::abs(std::cos(rb.theta_rel)));
  double physical = m > 1 ? std::numeric_limits<double>::infinity() : 1.0;
  for (int i = 0; i < m; ++i)
    for (int j = i + 1; j < m; ++j) physical = std::min(physical, std::abs(a(i) - a(j)) / a.maxCoeff());
  rep.design = {design > options.condition_tolerance, design};
  rep.control = {control > options.condition_tolerance, control};
  rep.physical = {physical > options.condition_tolerance, physical};

  // Finite-horizon Gramian (Van Loan), decided in energy coordinates: W_e = S W S^T is the
  // Gramian of (Fe, G), whose modes all have entries of one size.
  rep.horizon = options.horizon > 0.0 ? options.horizon : 3.0 * 2.0 * std::numbers::pi / omega(0);
  rep.gramian = finite_horizon_gramian(dyn.F, dyn.G, rep.horizon);
  const VectorXd ev = Eigen::SelfAdjointEigenSolver<MatrixXd>(rep.gramian, Eigen::EigenvaluesOnly).eigenvalues();
  rep.gramian_min_eig = ev(0);
  rep.gramian_max_eig = ev(n - 1);
  const MatrixXd We = finite_horizon_gramian(Fe, dyn.G, rep.horizon);
  rep.gramian_energy_min_eig =
      Eigen::SelfAdjointEigenSolver<MatrixXd>(We, Eigen::EigenvaluesOnly).eigenvalues()(0);
  MatrixXd Gref = MatrixXd::Zero(n, 1);
  Gref.topRows(m) = Bref;
  rep.gramian_reference_max_eig = Eigen::SelfAdjointEigenSolver<MatrixXd>(
      finite_horizon_gramian(Fe, Gref, rep.horizon), Eigen::EigenvaluesOnly).eigenvalues()(n - 1);
  rep.gramian_positive_definite =
      rep.gramian_energy_min_eig > options.gramian_tolerance * rep.gramian_reference_max_eig;
  return rep;
}

ModalBeam beam_of(const SystemConfig& config) {
  std::vector<PointMass> masses;
  for (const auto& r : config.aerial_robots) masses.push_back({r.position, r.mass});
  return ModalBeam::build({config.load.length, config.load.EI, config.load.rhoA}, masses, config.load.modes);
}

namespace {

std::vector<ThrustAttachment> attachments(const SystemConfig& config, const std::vector<double>& theta_rel) {
  const int k = config.k();
  if (k == 0) throw InputError((config.source.empty() ? std::string("config") : config.source) +
                               ": key `aerial_robots`: the controllability analysis needs at least one aerial robot");
  if (!(theta_rel.size() == 1 || static_cast<int>(theta_rel.size()) == k))
    throw InputError("theta_rel: " + std::to_string(theta_rel.size()) + " angles given, expected 1 or one per robot (" +
                     std::to_string(k) + ")");
  std::vector<ThrustAttachment> out;
  for (int r = 0; r < k; ++r)
    out.push_back({config.aerial_robots[r].position, theta_rel.size() == 1 ? theta_rel[0] : theta_rel[r]});
  return out;
}

void damping_from_config(const SystemConfig& config, ControllabilityOptions& options) {
  if (options.damping_ratio.size() != 0) return;
  bool any = false;
  for (double z : config.load.damping_ratio) any = any || z > 0.0;
  if (any) options.damping_ratio = Eigen::Map<const VectorXd>(config.load.damping_ratio.data(), config.m());
}

}  // namespace

ControllabilityReport analyse_controllability(const SystemConfig& config, const std::vector<double>& theta_rel,
                                              ControllabilityOptions options) {
  const auto robots = attachments(config, theta_rel);
  damping_from_config(config, options);
  return analyse_controllability(beam_of(config), robots, options);
}

ControllabilitySweep sweep_controllability(const SystemConfig& config, int robot, const Eigen::VectorXd& positions,
                                           const Eigen::VectorXd& thetas, const ControllabilityOptions& options) {
  if (robot < 0 || robot >= config.k())
    throw InputError("sweep_controllability: robot index " + std::to_string(robot) + ", expected 0.." +
                     std::to_string(config.k() - 1) + " (the config has " + std::to_string(config.k()) + " robots)");
  if (positions.size() == 0 || thetas.size() == 0)
    throw InputError("sweep_controllability: expected at least one position and one angle");
  ControllabilityOptions opt = options;
  damping_from_config(config, opt);
  ControllabilitySweep s;
  s.robot = robot;
  s.positions = positions;
  s.thetas = thetas;
  const auto P = positions.size(), T = thetas.size();
  s.rank.resize(P, T);
  s.gramian_min_eig.resize(P, T);
  s.det_Cs.resize(P, T);
  s.design_value.resize(P, T);
  s.condition_number.resize(P, T);
  SystemConfig moved = config;
  std::vector<double> th(config.k(), 0.0);  // the other robots keep theta^L = 0 (the paper's choice)
  for (Eigen::Index p = 0; p < P; ++p) {
    const double x = positions(p);
    if (!(x > 0.0 && x <= config.load.length))
      throw InputError("sweep_controllability: position " + format_number(x) + " m, expected a position in (0, L = " +
                       format_number(config.load.length) + "] m");
    moved.aerial_robots[robot].position = x;
    const ModalBeam beam = beam_of(moved);
    for (Eigen::Index t = 0; t < T; ++t) {
      th[robot] = thetas(t);
      const auto rep = analyse_controllability(beam, attachments(moved, th), opt);
      s.rank(p, t) = rep.rank;
      s.gramian_min_eig(p, t) = rep.gramian_min_eig;
      s.det_Cs(p, t) = rep.det_Cs(robot);
      s.design_value(p, t) = rep.design.value;
      s.condition_number(p, t) = rep.condition_number;
    }
  }
  return s;
}

}  // namespace magmas::control
