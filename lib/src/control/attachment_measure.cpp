// Attachment design measure: see magmas/control/attachment_measure.hpp.
#include "magmas/control/attachment_measure.hpp"

#include <Eigen/Eigenvalues>
#include <boost/math/tools/toms748_solve.hpp>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <sstream>
#include <string>

#include "magmas/control/linear_system.hpp"
#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"

namespace magmas::control {

namespace {

void check_robots(const BeamProperties& beam, const std::vector<PointMass>& robots, int modes) {
  if (robots.empty()) throw InputError("attachment measure: no aerial robots (expected k >= 1)");
  if (modes < 1) throw InputError("attachment measure: modes = " + std::to_string(modes) + ", expected >= 1");
  for (std::size_t r = 0; r < robots.size(); ++r) {
    const auto& p = robots[r];
    if (!(p.position > 0.0 && p.position <= beam.length))
      throw InputError("attachment measure: robot " + std::to_string(r + 1) + " at x = " + format_number(p.position) +
                       " m, expected in (0, L = " + format_number(beam.length) + " m]");
    if (!(p.mass > 0.0) || !std::isfinite(p.mass))
      throw InputError("attachment measure: robot " + std::to_string(r + 1) + " mass = " + format_number(p.mass) +
                       " kg, expected a finite value > 0");
  }
}

// 2 lambda_min(W_E(T)) / T for z = [delta'; Omega delta]:
// z' = [0, -Omega; Omega, 0] z + [Bbar; 0] lambda.
double gramian_measure(const ModalBeam& b, const std::vector<PointMass>& robots, double T) {
  const int m = b.modes();
  const auto k = static_cast<Eigen::Index>(robots.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * m, 2 * m);
  A.topRightCorner(m, m) = -b.omega().asDiagonal().toDenseMatrix();
  A.bottomLeftCorner(m, m) = b.omega().asDiagonal().toDenseMatrix();
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(2 * m, k);
  for (Eigen::Index r = 0; r < k; ++r) B.col(r).head(m) = b.shape_row(robots[r].position);
  const Eigen::MatrixXd W = finite_horizon_gramian(A, B, T);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (W + W.transpose()), Eigen::EigenvaluesOnly);
  return std::max(0.0, 2.0 * es.eigenvalues()(0) / T);
}

}  // namespace

double default_attachment_horizon(const BeamProperties& beam, const std::vector<PointMass>& robots, int modes) {
  check_robots(beam, robots, modes);
  double total = 0.0;
  for (const auto& p : robots) total += p.mass;
  const ModalBeam tip = ModalBeam::build(beam, {{beam.length, total}}, 1);
  return 3.0 * 2.0 * std::numbers::pi / tip.omega()(0);
}

AttachmentEvaluation evaluate_attachment(const BeamProperties& beam, const std::vector<PointMass>& robots, int modes,
                                         const AttachmentMeasureOptions& options) {
  check_robots(beam, robots, modes);
  AttachmentEvaluation e;
  e.beam = ModalBeam::build(beam, robots, modes);
  e.mode_gains = Eigen::VectorXd::Zero(modes);
  Eigen::VectorXd row(modes);
  for (const auto& p : robots) {
    e.beam.shape_row(p.position, row);
    e.mode_gains += row.cwiseAbs2();
  }
  Eigen::Index worst = 0;
  const double gain = e.mode_gains.minCoeff(&worst);
  e.worst_mode = static_cast<int>(worst);
  if (options.kind == AttachmentMeasureKind::kWorstModeGain) {
    e.measure = gain;
  } else {
    // NaN and +inf are rejected, not silently replaced by the default.
    if (!std::isfinite(options.horizon))
      throw InputError("attachment measure: Gramian horizon = " + format_number(options.horizon) +
                       " s, expected a finite T > 0 (or <= 0 for the default)");
    e.horizon = options.horizon > 0.0 ? options.horizon : default_attachment_horizon(beam, robots, modes);
    e.measure = gramian_measure(e.beam, robots, e.horizon);
  }
  return e;
}

double attachment_measure(const BeamProperties& beam, const std::vector<PointMass>& robots, int modes,
                          const AttachmentMeasureOptions& options) {
  return evaluate_attachment(beam, robots, modes, options).measure;
}

std::vector<double> attachment_nodes(const BeamProperties& beam, double mass, int modes, int i, double x_lo,
                                     double x_hi, int samples) {
  if (i < 0 || i >= modes)
    throw InputError("attachment_nodes: mode index " + std::to_string(i) + ", expected 0.." +
                     std::to_string(modes - 1));
  if (!(x_lo > 0.0 && x_lo < x_hi && x_hi <= beam.length))
    throw InputError("attachment_nodes: range [" + format_number(x_lo) + ", " + format_number(x_hi) + "] m, expected 0 < x_lo < x_hi <= L = " +
                     format_number(beam.length) + " m");
  if (samples < 2) throw InputError("attachment_nodes: samples = " + std::to_string(samples) + ", expected >= 2");
  // phi_i at the robot, the beam carrying the robot there, vanishes exactly where the bare
  // beam's phi_i does (a mass at a node of a mode leaves that mode unchanged): one build of the
  // bare beam's first i + 1 modes instead of one of all modes per sample (a 30-mode load: minutes).
  (void)mass;
  const ModalBeam bare = ModalBeam::build(beam, {}, i + 1);
  auto f = [&](double x) { return bare.shape(i, x); };
  std::vector<double> nodes;
  double xa = x_lo, fa = f(xa);
  for (int s = 1; s < samples; ++s) {
    const double xb = x_lo + (x_hi - x_lo) * s / (samples - 1);
    const double fb = f(xb);
    if (fa == 0.0) {
      nodes.push_back(xa);
    } else if (fa * fb < 0.0) {
      std::uintmax_t iters = 100;
      const auto r = boost::math::tools::toms748_solve(f, xa, xb, fa, fb, boost::math::tools::eps_tolerance<double>(45),
                                                       iters);
      nodes.push_back(0.5 * (r.first + r.second));
    }
    xa = xb;
    fa = fb;
  }
  if (fa == 0.0) nodes.push_back(xa);
  return nodes;
}

}  // namespace magmas::control
