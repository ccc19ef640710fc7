/// \file modal_beam.cpp
/// Modal model of the flexible load: see magmas/beam/modal_beam.hpp.
///
/// Numerical representation (shared by both methods). On a segment [a, a + h]
/// between consecutive mass positions, with local coordinate xi = x - a, a mode
/// is written in the scaled basis
///
///     phi(x) = c0 cos(beta xi) + c1 sin(beta xi) + c2 e^{-beta xi} + c3 e^{-beta (h - xi)},
///
/// which spans the same space as {cosh, cos, sinh, sin}(beta xi) but whose
/// members are all bounded by 1 on the segment: no overflow and no cosh - sinh
/// cancellation at large beta x. Its d-th derivative is beta^d times the same
/// combination of the "scaled" basis values b_d(xi) (see scaled_basis()).
#include "magmas/core/format.hpp"
#include "magmas/beam/modal_beam.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <boost/math/quadrature/gauss.hpp>
#include <boost/math/tools/toms748_solve.hpp>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "magmas/core/error.hpp"

namespace magmas {

namespace {

constexpr int kMaxModes = 30;
constexpr double kPi = std::numbers::pi;

/// Scaled basis values b_d(xi) = phi_j^{(d)}(xi) / beta^d of the four basis
/// functions on a segment of length h (d = 0..3).
inline Eigen::Vector4d scaled_basis(double beta, double xi, double h, int d) {
  const double t = beta * xi;
  const double c = std::cos(t), s = std::sin(t);
  const double em = std::exp(-t);
  const double ep = std::exp(-beta * (h - xi));
  switch (d) {
    case 0: return {c, s, em, ep};
    case 1: return {-s, c, -em, ep};
    case 2: return {-c, -s, em, ep};
    default: return {s, -c, -em, ep};
  }
}

inline double power(double b, int d) {
  double r = 1.0;
  for (int k = 0; k < d; ++k) r *= b;
  return r;
}

/// Solves f(a..b) = 0 to full double precision with TOMS 748, given f(a) f(b) <= 0.
template <class F>
double solve_bracketed(F f, double a, double b, double fa, double fb) {
  if (fa == 0.0) return a;
  if (fb == 0.0) return b;
  if (!(std::signbit(fa) != std::signbit(fb)))
    throw NumericalError("ModalBeam: root not bracketed in [" + format_number(a, 12) + ", " + format_number(b, 12) + "] (f = " + format_number(fa, 12) +
                         ", " + format_number(fb, 12) + ")");
  std::uintmax_t iters = 200;
  const auto r = boost::math::tools::toms748_solve(f, a, b, fa, fb, boost::math::tools::eps_tolerance<double>(52),
                                                   iters);
  return 0.5 * (r.first + r.second);
}

/// 1 / cosh z without overflow at large |z|.
inline double sech(double z) {
  const double e = std::exp(-std::abs(z));
  return 2.0 * e / (1.0 + e * e);
}

/// Frequency equation of the clamped-free beam with a tip mass ratio mu, divided
/// by cosh(z) (docs/paper-corrections.md C7): 1/cosh z + cos z + mu z (cos z tanh z - sin z), z = beta L.
inline double tip_mass_equation_scaled(double z, double mu) {
  return sech(z) + std::cos(z) + mu * z * (std::cos(z) * std::tanh(z) - std::sin(z));
}

/// i-th (1-based) root of the bare clamped-free equation 1 + cos z cosh z = 0:
/// it lies in [(i-1) pi, i pi] (sign of 1/cosh z + cos z alternates there).
double clamped_free_root(int i) {
  auto f = [](double z) { return tip_mass_equation_scaled(z, 0.0); };
  const double a = (i - 1) * kPi, b = i * kPi;
  return solve_bracketed(f, a, b, f(a), f(b));
}

/// i-th (1-based) root of the clamped-pinned equation tan z = tanh z (the tip
/// mass -> infinity limit): it lies in (i pi, i pi + pi/2).
double clamped_pinned_root(int i) {
  auto f = [](double z) { return std::cos(z) * std::tanh(z) - std::sin(z); };
  const double a = i * kPi, b = i * kPi + 0.5 * kPi;
  return solve_bracketed(f, a, b, f(a), f(b));
}

/// Closed-form shape coefficients of the tip-mass cantilever in the scaled basis
/// on [0, L] (unnormalised): phi = (cosh - cos) - sigma (sinh - sin) with
/// sigma = (cosh bL + cos bL) / (sinh bL + sin bL) from phi''(L) = 0, rewritten
/// with e^{-bL} so that nothing overflows.
Eigen::Vector4d tip_mass_shape_coefficients(double z) {
  const double e = std::exp(-z);
  const double den = 1.0 - e * e + 2.0 * std::sin(z) * e;  // 2 e^{-z} (sinh z + sin z) > 0 for z > 0
  const double sigma = (1.0 + e * e + 2.0 * std::cos(z) * e) / den;
  const double grow = (-e + std::sin(z) - std::cos(z)) / den;  // coefficient of e^{-beta (L - x)}
  return {-1.0, sigma, 0.5 * (1.0 + sigma), grow};
}

/// Gauss-Legendre rule on [0, 1] (20 points, Boost.Math), as nodes and weights.
struct UnitRule {
  std::vector<double> x, w;
  UnitRule() {
    using G = boost::math::quadrature::gauss<double, 20>;
    const auto& ab = G::abscissa();
    const auto& wt = G::weights();
    for (std::size_t k = 0; k < ab.size(); ++k) {
      x.push_back(0.5 * (1.0 + ab[k]));
      w.push_back(0.5 * wt[k]);
      if (ab[k] != 0.0) {
        x.push_back(0.5 * (1.0 - ab[k]));
        w.push_back(0.5 * wt[k]);
      }
    }
  }
};

const UnitRule& unit_rule() {
  static const UnitRule rule;
  return rule;
}

}  // namespace

// ---------------------------------------------------------------------------
// Construction
// ---------------------------------------------------------------------------

namespace {

void validate(const BeamProperties& beam, const std::vector<PointMass>& masses, int modes) {
  auto positive = [](const char* name, double v) {
    if (!(std::isfinite(v) && v > 0.0))
      throw InputError(std::string("ModalBeam: ") + name + " = " + format_number(v, 12) + ": expected a finite number > 0");
  };
  positive("length (L, m)", beam.length);
  positive("EI (N m^2)", beam.EI);
  positive("rhoA (kg/m)", beam.rhoA);
  for (std::size_t k = 0; k < masses.size(); ++k) {
    const auto& pm = masses[k];
    if (!(std::isfinite(pm.position) && pm.position > 0.0 && pm.position <= beam.length))
      throw InputError("ModalBeam: masses[" + std::to_string(k) + "].position = " + format_number(pm.position, 12) +
                       " m: expected a position in (0, L = " + format_number(beam.length, 12) + "] m");
    if (!(std::isfinite(pm.mass) && pm.mass >= 0.0))
      throw InputError("ModalBeam: masses[" + std::to_string(k) + "].mass = " + format_number(pm.mass, 12) +
                       " kg: expected a finite mass >= 0");
  }
  if (modes < 0 || modes > kMaxModes)
    throw InputError("ModalBeam: modes = " + std::to_string(modes) + ": expected an integer in 0.." +
                     std::to_string(kMaxModes));
}

/// Sorted, merged (equal positions summed) list of the non-zero masses.
std::vector<PointMass> normalise_masses(std::vector<PointMass> masses) {
  std::erase_if(masses, [](const PointMass& p) { return p.mass == 0.0; });
  std::sort(masses.begin(), masses.end(),
            [](const PointMass& a, const PointMass& b) { return a.position < b.position; });
  std::vector<PointMass> out;
  for (const auto& p : masses) {
    if (!out.empty() && out.back().position == p.position)
      out.back().mass += p.mass;
    else
      out.push_back(p);
  }
  return out;
}

/// The assembled boundary/junction system A(beta) c = 0 of the transfer-matrix
/// method, rows scaled by beta^{-d} so that all entries are O(1).
class SegmentSystem {
 public:
  SegmentSystem(const BeamProperties& beam, const std::vector<PointMass>& masses) : rhoA_(beam.rhoA) {
    starts_.push_back(0.0);
    for (const auto& p : masses) {
      if (p.position < beam.length) {
        starts_.push_back(p.position);
        interior_mass_.push_back(p.mass);
      } else {
        tip_mass_ = p.mass;
      }
    }
    for (std::size_t s = 0; s < starts_.size(); ++s)
      lengths_.push_back((s + 1 < starts_.size() ? starts_[s + 1] : beam.length) - starts_[s]);
    const int n = 4 * segments();
    a_.resize(n, n);
  }

  int segments() const { return static_cast<int>(starts_.size()); }
  const std::vector<double>& starts() const { return starts_; }
  const std::vector<double>& lengths() const { return lengths_; }

  /// Fills A(beta) (size 4S x 4S).
  const Eigen::MatrixXd& assemble(double beta) {
    a_.setZero();
    const int S = segments();
    // Clamp at x = 0: w = w' = 0 (eq. (3)).
    a_.block<1, 4>(0, 0) = scaled_basis(beta, 0.0, lengths_[0], 0).transpose();
    a_.block<1, 4>(1, 0) = scaled_basis(beta, 0.0, lengths_[0], 1).transpose();
    int row = 2;
    // Junctions: continuity of w, w', w''; shear jump EI (w'''(x+) - w'''(x-)) = m omega^2 w(x),
    // i.e. in scaled form [b3] = (m beta / rhoA) b0, since omega^2 / (EI beta^3) = beta / rhoA.
    for (int k = 1; k < S; ++k) {
      const double hl = lengths_[k - 1], hr = lengths_[k];
      const int cl = 4 * (k - 1), cr = 4 * k;
      for (int d = 0; d < 4; ++d) {
        a_.block<1, 4>(row, cl) = -scaled_basis(beta, hl, hl, d).transpose();
        a_.block<1, 4>(row, cr) = scaled_basis(beta, 0.0, hr, d).transpose();
        if (d == 3) {
          // Divided by (1 + kappa) so that a heavy mass does not dominate the
          // row scaling (keeps the null vector accurate).
          const double kappa = interior_mass_[k - 1] * beta / rhoA_;
          a_.block<1, 4>(row, cl) -= kappa * scaled_basis(beta, hl, hl, 0).transpose();
          a_.row(row) /= 1.0 + kappa;
        }
        ++row;
      }
    }
    // Free end with tip mass: w''(L) = 0 (eq. (4)), EI w'''(L) + m omega^2 w(L) = 0 (eq. (5)).
    const double h = lengths_[S - 1];
    const int c = 4 * (S - 1);
    a_.block<1, 4>(row, c) = scaled_basis(beta, h, h, 2).transpose();
    const double kappa = tip_mass_ * beta / rhoA_;
    a_.block<1, 4>(row + 1, c) =
        (scaled_basis(beta, h, h, 3).transpose() + kappa * scaled_basis(beta, h, h, 0).transpose()) / (1.0 + kappa);
    return a_;
  }

  double determinant(double beta) { return assemble(beta).partialPivLu().determinant(); }

 private:
  double rhoA_;
  double tip_mass_ = 0.0;
  std::vector<double> starts_, lengths_, interior_mass_;
  Eigen::MatrixXd a_;
};

}  // namespace

ModalBeam ModalBeam::build(const BeamProperties& beam, std::vector<PointMass> masses, int modes,
                           ModalMethod method) {
  validate(beam, masses, modes);
  ModalBeam mb;
  mb.beam_ = beam;
  mb.masses_ = normalise_masses(std::move(masses));
  const double L = beam.length;
  const bool all_at_tip =
      std::all_of(mb.masses_.begin(), mb.masses_.end(), [L](const PointMass& p) { return p.position == L; });
  if (method == ModalMethod::kAuto) method = all_at_tip ? ModalMethod::kAnalyticTipMass : ModalMethod::kTransferMatrix;
  if (method == ModalMethod::kAnalyticTipMass && !all_at_tip)
    throw InputError("ModalBeam: method kAnalyticTipMass needs every point mass at the tip x = L = " + format_number(L, 12) +
                     " m, but one is at x = " + format_number(mb.masses_.front().position, 12) + " m; use kTransferMatrix");
  mb.method_ = method;

  SegmentSystem sys(beam, mb.masses_);
  mb.segment_start_ = sys.starts();
  const int S = sys.segments();
  mb.beta_.resize(modes);
  mb.coeff_.assign(S, Eigen::Matrix<double, 4, Eigen::Dynamic>::Zero(4, modes));

  if (method == ModalMethod::kAnalyticTipMass) {
    const double mu = mb.masses_.empty() ? 0.0 : mb.masses_.back().mass / (beam.rhoA * L);
    auto f = [mu](double z) { return tip_mass_equation_scaled(z, mu); };
    for (int i = 1; i <= modes; ++i) {
      // Interlacing (Rayleigh monotonicity in mu): beta_i L lies between the
      // (i-1)-th clamped-pinned root (mu -> infinity; 0 for i = 1) and the i-th
      // clamped-free root (mu = 0).
      const double b = clamped_free_root(i);
      double z = b;
      if (mu > 0.0) {
        const double a = (i == 1) ? 0.0 : clamped_pinned_root(i - 1);
        z = solve_bracketed(f, a, b, f(a), f(b));
      }
      mb.beta_(i - 1) = z / L;
      mb.coeff_[0].col(i - 1) = tip_mass_shape_coefficients(z);
    }
  } else {
    // Scan the scaled determinant (smooth in beta: no poles) for sign changes,
    // refine each with TOMS 748, then check the count of nodes of every mode
    // (below); if a root pair fell within one step, halve the step and redo.
    // Adding mass only lowers eigenvalues, so beta_i L <= i-th bare root < i pi.
    const double z_max = (modes + 0.5) * kPi;
    bool ok = modes == 0;
    for (int n_step = 48; !ok && n_step <= 48 * 64; n_step *= 2) {
      std::vector<double> roots;
      const double dz = kPi / n_step;
      auto f = [&](double z) { return sys.determinant(z / L); };
      double za = 1e-3, fa = f(za);
      while (static_cast<int>(roots.size()) < modes && za < z_max) {
        const double zb = za + dz, fb = f(zb);
        if (fb == 0.0 || std::signbit(fa) != std::signbit(fb)) roots.push_back(solve_bracketed(f, za, zb, fa, fb));
        za = zb;
        fa = fb;
        if (fa == 0.0) fa = f(za + 1e-9 * dz);  // step past an exact root without counting it twice
      }
      if (static_cast<int>(roots.size()) < modes) continue;
      ok = true;
      for (int i = 0; i < modes; ++i) {
        const double beta = roots[i] / L;
        const Eigen::MatrixXd& a = sys.assemble(beta);
        Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
        const auto& sv = svd.singularValues();
        if (!(sv(sv.size() - 1) <= 1e-8 * sv(0)))
          throw NumericalError("ModalBeam: transfer-matrix root beta L = " + format_number(roots[i], 12) +
                               " does not make the junction system singular (sigma_min / sigma_max = " +
                               format_number(sv(sv.size() - 1) / sv(0), 12) + ")");
        const Eigen::VectorXd c = svd.matrixV().col(a.cols() - 1);
        mb.beta_(i) = beta;
        for (int s = 0; s < S; ++s) mb.coeff_[s].col(i) = c.segment<4>(4 * s);
      }
      mb.omega_ = (mb.beta_.array().square() * std::sqrt(beam.EI / beam.rhoA)).matrix();
      for (int i = 0; i < modes && ok; ++i) ok = mb.count_nodes(i) == i;
    }
    if (!ok)
      throw NumericalError("ModalBeam: could not isolate the first " + std::to_string(modes) +
                           " transfer-matrix roots (mode node count mismatch after step refinement)");
  }
  mb.omega_ = (mb.beta_.array().square() * std::sqrt(beam.EI / beam.rhoA)).matrix();
  mb.normalise_and_integrate();
  if (method == ModalMethod::kAnalyticTipMass) {
    for (int i = 0; i < modes; ++i)
      if (mb.count_nodes(i) != i)
        throw NumericalError("ModalBeam: tip-mass mode " + std::to_string(i) + " has " +
                             std::to_string(mb.count_nodes(i)) + " nodes, expected " + std::to_string(i));
  }
  return mb;
}

int ModalBeam::count_nodes(int i) const {
  // Gantmacher-Krein: the i-th (0-based) mode of a cantilever carrying any
  // positive mass distribution has exactly i sign changes in (0, L). Grid of
  // at least 16 points per half wavelength pi / beta.
  const double L = beam_.length;
  const int n = std::max(128, static_cast<int>(std::ceil(16.0 * beta_(i) * L / kPi)) + 1);
  int changes = 0;
  double prev = 0.0;
  for (int j = 1; j <= n; ++j) {
    const double v = shape(i, L * j / n);
    if (v != 0.0) {
      if (prev != 0.0 && std::signbit(v) != std::signbit(prev)) ++changes;
      prev = v;
    }
  }
  return changes;
}

double ModalBeam::segment_length(int s) const {
  return (s + 1 < static_cast<int>(segment_start_.size()) ? segment_start_[s + 1] : beam_.length) -
         segment_start_[s];
}

void ModalBeam::normalise_and_integrate() {
  const int m = modes();
  const int S = static_cast<int>(segment_start_.size());
  const UnitRule& rule = unit_rule();
  const double beta_max = m > 0 ? beta_.maxCoeff() : 0.0;
  // Panels of width <= 2 / beta_max: the boundary layers e^{-2 beta xi} and the
  // oscillations of phi_i phi_j are then resolved to round-off by 20 points.
  std::vector<double> xq, wq;
  for (int s = 0; s < S; ++s) {
    const double h = segment_length(s);
    const int panels = std::max(1, static_cast<int>(std::ceil(beta_max * h / 2.0)));
    for (int p = 0; p < panels; ++p)
      for (std::size_t k = 0; k < rule.x.size(); ++k) {
        xq.push_back(segment_start_[s] + h * (p + rule.x[k]) / panels);
        wq.push_back(h * rule.w[k] / panels);
      }
  }
  const int nq = static_cast<int>(xq.size());
  const Eigen::Map<const Eigen::VectorXd> w(wq.data(), nq), xv(xq.data(), nq);

  auto values = [&](int d) {  // nq x m
    Eigen::MatrixXd vt(m, nq);
    for (int q = 0; q < nq; ++q) shape_row(xq[q], vt.col(q), d);
    return Eigen::MatrixXd(vt.transpose());
  };
  auto point_values = [&](const PointMass& p) { return shape_row(p.position, 0); };

  // Normalisation (eq. (6), docs/paper-corrections.md C5) and sign phi_i(L) > 0.
  Eigen::MatrixXd v0 = values(0), v2 = values(2);
  {
    Eigen::VectorXd norm2 = beam_.rhoA * (v0.array().square().colwise() * w.array()).colwise().sum().transpose();
    for (const auto& p : masses_) norm2 += p.mass * point_values(p).array().square().matrix();
    const Eigen::VectorXd tip = shape_row(beam_.length, 0), tip_slope = shape_row(beam_.length, 1);
    for (int i = 0; i < m; ++i) {
      // phi_i(L) != 0 for a cantilever (Gantmacher-Krein); should it round to
      // zero, the sign of phi_i'(L) is used instead.
      const double ref = std::abs(tip(i)) > 1e-12 * std::abs(tip_slope(i)) / beta_(i) ? tip(i) : tip_slope(i);
      const double scale = (ref < 0.0 ? -1.0 : 1.0) / std::sqrt(norm2(i));
      for (int s = 0; s < S; ++s) coeff_[s].col(i) *= scale;
      v0.col(i) *= scale;
      v2.col(i) *= scale;
    }
  }
  const double rA = beam_.rhoA, L = beam_.length;
  moments_.mass = rA * L;
  moments_.first = rA * L * L / 2.0;
  moments_.second = rA * L * L * L / 3.0;
  moments_.phi = rA * v0.transpose() * w;
  moments_.x_phi = rA * v0.transpose() * (w.array() * xv.array()).matrix();
  moments_.phi_phi = rA * v0.transpose() * w.asDiagonal() * v0;
  for (const auto& p : masses_) {
    const Eigen::VectorXd ph = point_values(p);
    moments_.mass += p.mass;
    moments_.first += p.mass * p.position;
    moments_.second += p.mass * p.position * p.position;
    moments_.phi += p.mass * ph;
    moments_.x_phi += p.mass * p.position * ph;
    moments_.phi_phi += p.mass * ph * ph.transpose();
  }
  d_ = v2.transpose() * w.asDiagonal() * v2;
}

// ---------------------------------------------------------------------------
// Evaluation
// ---------------------------------------------------------------------------

Eigen::VectorXd ModalBeam::frequencies_hz() const { return omega_ / (2.0 * kPi); }

int ModalBeam::segment_of(double x) const {
  // Right-hand segment at a mass position (so phi''' is the right limit there),
  // the last segment at x = L.
  const auto it = std::upper_bound(segment_start_.begin(), segment_start_.end(), x);
  return std::max(0, static_cast<int>(it - segment_start_.begin()) - 1);
}

void ModalBeam::check_point(double x, int derivative) const {
  if (!(std::isfinite(x) && x >= 0.0 && x <= beam_.length))
    throw InputError("ModalBeam::shape: x = " + format_number(x, 12) + " m: expected a position in [0, L = " + format_number(beam_.length, 12) +
                     "] m");
  if (derivative < 0 || derivative > 3)
    throw InputError("ModalBeam::shape: derivative = " + std::to_string(derivative) + ": expected 0..3");
}

double ModalBeam::shape(int i, double x, int derivative) const {
  check_point(x, derivative);
  if (i < 0 || i >= modes())
    throw InputError("ModalBeam::shape: mode index i = " + std::to_string(i) + ": expected 0.." +
                     std::to_string(modes() - 1));
  const int s = segment_of(x);
  const double b = beta_(i);
  return power(b, derivative) *
         coeff_[s].col(i).dot(scaled_basis(b, x - segment_start_[s], segment_length(s), derivative));
}

void ModalBeam::shape_row(double x, Eigen::Ref<Eigen::VectorXd> out, int derivative) const {
  check_point(x, derivative);
  if (out.size() != modes())
    throw NumericalError("ModalBeam::shape_row: out has size " + std::to_string(out.size()) + " (it should be " +
                         std::to_string(modes()) + ")");
  const int s = segment_of(x);
  const double xi = x - segment_start_[s], h = segment_length(s);
  for (int i = 0; i < modes(); ++i) {
    const double b = beta_(i);
    out(i) = power(b, derivative) * coeff_[s].col(i).dot(scaled_basis(b, xi, h, derivative));
  }
}

Eigen::VectorXd ModalBeam::shape_row(double x, int derivative) const {
  Eigen::VectorXd out(modes());
  shape_row(x, out, derivative);
  return out;
}

// ---------------------------------------------------------------------------
// Recovery of modal coordinates from measured deflections (docs/paper-corrections.md C18)
// ---------------------------------------------------------------------------

ModalRecovery::ModalRecovery(const ModalBeam& beam, std::vector<double> points, double max_condition)
    : points_(std::move(points)) {
  const int m = beam.modes();
  auto list = [this] {
    std::string s = "{";
    for (std::size_t j = 0; j < points_.size(); ++j) s += (j ? ", " : "") + format_number(points_[j], 12);
    return s + "}";
  };
  if (static_cast<int>(points_.size()) != m || m == 0)
    throw InputError("ModalRecovery: points = " + list() + ": expected " + std::to_string(m) +
                     " measurement points (one per mode, m >= 1)");
  for (double x : points_)
    if (!(std::isfinite(x) && x > 0.0 && x <= beam.properties().length))
      throw InputError("ModalRecovery: point " + format_number(x, 12) + " m in " + list() + ": expected positions in (0, L = " +
                       format_number(beam.properties().length, 12) + "] m");
  if (!(max_condition >= 1.0))
    throw InputError("ModalRecovery: max_condition = " + format_number(max_condition, 12) + ": expected a number >= 1");
  phi12_.resize(m, m);
  Eigen::VectorXd row(m);
  for (int j = 0; j < m; ++j) {
    beam.shape_row(points_[j], row, 0);
    phi12_.row(j) = row.transpose();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(phi12_);
  const auto& sv = svd.singularValues();
  cond_ = sv(m - 1) > 0.0 ? sv(0) / sv(m - 1) : std::numeric_limits<double>::infinity();
  if (!(cond_ <= max_condition))
    throw InputError("ModalRecovery: Phi_12 at points " + list() + " m is singular or ill-conditioned: condition " +
                     "number " + format_number(cond_, 12) + " > max_condition = " + format_number(max_condition, 12));
  inverse_ = phi12_.inverse();
}

Eigen::VectorXd ModalRecovery::recover(const Eigen::Ref<const Eigen::VectorXd>& w) const {
  if (w.size() != phi12_.rows())
    throw NumericalError("ModalRecovery::recover: w has size " + std::to_string(w.size()) + " (it should be " +
                         std::to_string(phi12_.rows()) + ")");
  return inverse_ * w;
}

}  // namespace magmas
