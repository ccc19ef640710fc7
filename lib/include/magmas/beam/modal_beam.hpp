#pragma once
/// \file modal_beam.hpp
/// Modal model of the flexible load (paper Sec. III-A, eqs. (2)-(8); docs/paper-corrections.md C1-C10).
///
/// A uniform Euler-Bernoulli beam of length L, bending stiffness EI and linear
/// density rhoA, clamped at x = 0 (the end-effector, eq. (3)) and free at
/// x = L, carrying point masses m_k at positions x_k in (0, L] (the aerial
/// robots, or a test rig's tip mass). Its deflection is w(x,t) = Phi(x) delta(t)
/// (eq. (2)) with the first m mode shapes phi_i, normalised so that
///
///     rhoA int_0^L phi_i^2 dx + sum_k m_k phi_i(x_k)^2 = 1          (eq. (6), docs/paper-corrections.md C5)
///
/// with sign fixed by phi_i(L) > 0, so that the modal mass matrix is the identity
/// and the modal stiffness is EI d_ij = omega_i^2 delta_ij, d_ij = int phi_i'' phi_j'' dx.
///
/// Two methods, one result:
///  - kAnalyticTipMass: all mass at the tip (or none): roots of the classical
///    frequency equation (docs/paper-corrections.md C7)
///      1 + cos(bL) cosh(bL) + mu bL (cos(bL) sinh(bL) - sin(bL) cosh(bL)) = 0,
///    mu = m_tip / (rhoA L), omega = b^2 sqrt(EI / rhoA), evaluated in a scaled
///    form that does not overflow at large bL.
///  - kTransferMatrix: point masses anywhere. The beam is split at the masses;
///    in each segment phi is an exact combination of cosh, cos, sinh, sin; the
///    segments are joined by continuity of w, w', w'' and the shear jump
///    EI (phi'''(x_k+) - phi'''(x_k-)) = m_k omega^2 phi(x_k) (from
///    EI phi'''' = omega^2 (rhoA + m_k delta(x - x_k)) phi; at the tip this is
///    EI phi'''(L) = -m omega^2 phi(L)); the frequencies are the roots of the
///    exact frequency determinant in a bounded basis (no overflow, no poles),
///    bracketed by a scan and refined by TOMS 748; each root is checked by the
///    singularity of the junction system and each mode by its node count
///    (Gantmacher-Krein: mode i, 0-based, has exactly i sign changes), the scan
///    being refined if a root was missed. Exact, and agrees with the analytic case.
///
/// Mode index i is 0-based. phi_i(L) is never 0 for a cantilever; if it rounds
/// to 0 the sign is fixed by phi_i'(L) > 0 instead.
///  - kAuto picks kAnalyticTipMass when every mass is at the tip.
///
/// Units: SI throughout (m, kg, N m^2, kg/m, rad/s); frequencies_hz in Hz.
/// A ModalBeam is immutable once built and cheap to copy; evaluating shapes
/// does not allocate.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace magmas {

/// Geometric and material properties of a uniform beam.
struct BeamProperties {
  double length = 0.0;  ///< L, m, > 0
  double EI = 0.0;      ///< N m^2, > 0
  double rhoA = 0.0;    ///< kg/m, > 0
};

/// A point mass on the beam at `position` (m from the clamp, in (0, L]).
struct PointMass {
  double position = 0.0;  ///< m
  double mass = 0.0;      ///< kg, >= 0
};

enum class ModalMethod { kAuto, kAnalyticTipMass, kTransferMatrix };

/// Mass-weighted moments of the load over the measure
/// mu(dx) = rhoA dx + sum_k m_k delta(x - x_k) on [0, L]. They are what the
/// MAGMaS kinetic and potential energies need (see magmas/model).
struct MassMoments {
  double mass = 0.0;            ///< int dmu: total mass of beam plus point masses, kg
  double first = 0.0;           ///< int x dmu, kg m
  double second = 0.0;          ///< int x^2 dmu, kg m^2
  Eigen::VectorXd phi;          ///< a_i = int phi_i dmu, dim m
  Eigen::VectorXd x_phi;        ///< b_i = int x phi_i dmu, dim m
  Eigen::MatrixXd phi_phi;      ///< int phi_i phi_j dmu, m x m (identity by the normalisation)
};

class ModalBeam {
 public:
  ModalBeam() = default;

  /// Builds the first `modes` (0..30) modes. Throws InputError on non-positive
  /// properties, a mass position outside (0, L], a negative mass, or modes
  /// outside 0..30; throws NumericalError if a root cannot be bracketed.
  static ModalBeam build(const BeamProperties& beam, std::vector<PointMass> masses, int modes,
                         ModalMethod method = ModalMethod::kAuto);

  int modes() const { return static_cast<int>(beta_.size()); }
  const BeamProperties& properties() const { return beam_; }
  const std::vector<PointMass>& masses() const { return masses_; }
  ModalMethod method() const { return method_; }  ///< the method actually used (never kAuto)

  /// beta_i, 1/m (beta_i^4 = omega_i^2 rhoA / EI), dim m.
  const Eigen::VectorXd& beta() const { return beta_; }
  /// omega_i, rad/s, dim m, increasing.
  const Eigen::VectorXd& omega() const { return omega_; }
  /// omega_i / (2 pi), Hz.
  Eigen::VectorXd frequencies_hz() const;

  /// d-th derivative (d = 0..3) of phi_i at x in [0, L] (units 1/(sqrt(kg) m^d)).
  /// phi''' jumps at an interior mass (shear jump); there it is the right-hand
  /// limit (the left-hand one at x = L). Throws InputError for i, x or d out of range.
  double shape(int i, double x, int derivative = 0) const;
  /// Row Phi(x) (d-th derivative) into `out` (size m); no allocation.
  void shape_row(double x, Eigen::Ref<Eigen::VectorXd> out, int derivative = 0) const;
  /// Phi(x) as a new vector (convenience; allocates).
  Eigen::VectorXd shape_row(double x, int derivative = 0) const;

  /// d_ij = int_0^L phi_i'' phi_j'' dx, m x m (diagonal, = omega_i^2 / EI on it).
  const Eigen::MatrixXd& curvature_integrals() const { return d_; }
  /// Modal mass matrix M_delta (= identity by the normalisation, computed, not assumed).
  const Eigen::MatrixXd& modal_mass() const { return moments_.phi_phi; }
  /// Modal stiffness matrix K = EI d, N m^2 per modal unit.
  Eigen::MatrixXd modal_stiffness() const { return beam_.EI * d_; }
  /// Mass moments over the beam plus its point masses.
  const MassMoments& moments() const { return moments_; }

 private:
  BeamProperties beam_;
  std::vector<PointMass> masses_;  // sorted by position, zero masses dropped, equal positions merged
  ModalMethod method_ = ModalMethod::kAnalyticTipMass;
  Eigen::VectorXd beta_, omega_;
  // Per mode and per segment s (between consecutive mass positions), the
  // coefficients of phi on that segment in a numerically scaled basis.
  std::vector<double> segment_start_;          // segment start positions, size S
  // The basis on segment s (local xi = x - start, length h) is
  // {cos(beta xi), sin(beta xi), e^{-beta xi}, e^{-beta (h - xi)}}: bounded, no overflow.
  std::vector<Eigen::Matrix<double, 4, Eigen::Dynamic>> coeff_;  // coeff_[s](:, i)

  int count_nodes(int i) const;  // sign changes of phi_i on (0, L]
  double segment_length(int s) const;
  int segment_of(double x) const;
  void check_point(double x, int derivative) const;
  void normalise_and_integrate();  // eq. (6) normalisation, sign, moments, d_ij
  Eigen::MatrixXd d_;
  MassMoments moments_;
};

/// Recovery of the modal coordinates from deflections measured at m points
/// (paper Sec. V, docs/paper-corrections.md C18): w(x_j) = Phi(x_j) delta, i.e. w = Phi_12 delta.
/// Built once for the points; throws InputError if Phi_12 is singular or its
/// condition number exceeds `max_condition` (naming the points and the value).
class ModalRecovery {
 public:
  ModalRecovery(const ModalBeam& beam, std::vector<double> points, double max_condition = 1e8);
  /// delta from the measured deflections w (dim m), m.
  Eigen::VectorXd recover(const Eigen::Ref<const Eigen::VectorXd>& w) const;
  const Eigen::MatrixXd& matrix() const { return phi12_; }  ///< Phi_12, m x m
  double condition_number() const { return cond_; }

 private:
  std::vector<double> points_;
  Eigen::MatrixXd phi12_;
  Eigen::MatrixXd inverse_;
  double cond_ = 0.0;
};

}  // namespace magmas
