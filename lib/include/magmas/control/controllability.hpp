#pragma once
/// \file controllability.hpp
/// Controllability of the linearised deflection dynamics (paper Sec. IV-B,
/// eq. (16), Lemma 1, Theorem 1; docs/paper-corrections.md C11-C13).
///
/// State x = [delta_dot_tilde; delta_tilde] (dim 2m, the paper's order), input
/// lambda_bar = one thrust deviation per aerial robot (N, dim k):
///
///     x' = F x + G lambda_bar,   F = [-Dbar, -Kbar; I, 0],   G = [Bbar; 0],        (16)
///     Kbar = M_delta^-1 K,  Bbar(:, r) = M_delta^-1 Phi(x_r)^T cos(theta_r^L),     (14)
///
/// with M_delta, K from a magmas::ModalBeam (M_delta = I by its normalisation,
/// K = diag(omega_i^2)), x_r the attachment position of robot r (m from the
/// clamp) and theta_r^L its thrust angle relative to the load frame (rad).
/// Dbar = diag(2 zeta_i omega_i) is optional modal (Rayleigh-free, per-mode)
/// damping in the mass-normalised coordinates; the paper has Dbar = 0.
///
/// The beam must have been built with the robots' masses (ModalBeam point
/// masses): the mode shapes depend on where the masses are. The functions
/// taking a SystemConfig do that; those taking a ModalBeam trust the caller.
///
/// Measures (all for the 2m-dimensional (F, G)):
///  - controllability matrix C = [G, F G, ..., F^(2m-1) G] (docs/paper-corrections.md C11) and its
///    condition number sigma_max / sigma_min (SVD; +inf when not controllable). C is
///    reported but its rank is NOT computed from it: its columns grow as omega^j
///    (omega_max / omega_1 ~ (2m - 1)^2 for a beam), so from about 8 modes on an SVD
///    rank of C is meaningless in floating point.
///  - rank C, by SLICOT's orthogonal controllability staircase form (AB01ND, slicot.hpp) of the
///    system in energy coordinates z = [delta_dot; Omega delta], Omega = diag(omega_i) =
///    Kbar^(1/2), where each mode's block of F is [-2 zeta_i w_i, -w_i; w_i, 0] and its energy
///    |z_i|^2 / 2: rank-revealing QRs with relative tolerance rank_tolerance (the first block
///    against ||G||, the following against ||Fe||), no eigenvalues and no Krylov matrix. An input
///    with ||G|| <= rank_tolerance * ||Bref|| (Bref the best possible actuation: every mode at its
///    peak |phi_i|, cos theta = 1) counts as absent (rank 0), as AB01ND alone would measure a
///    vanishing input against itself. Measured on the battery (m = 1..20, EI x 0.1, 1, 100, a
///    robot on a node; tests/control/test_control_numerics.cpp): the rank equals Theorem 1's
///    prediction for every rank_tolerance in [1e-13, 1e-6] (the default 1e-9 is in the middle),
///    equals the PBH rank (linear_system.hpp, pbh_test; the former method, kept for
///    stabilisability), and is 30-270 times faster than PBH (0.07-0.1 ms against 14-28 ms at m = 20).
///  - Lemma 1 (single input, per robot r): C_s = [b, Kbar b, ..., Kbar^(m-1) b],
///    b = Bbar(:, r); det(C_s) by LU and by the Vandermonde closed form
///    prod_i b_i prod_{i<j} (a_j - a_i), a_i = Kbar_ii = omega_i^2 (docs/paper-corrections.md C12-C13).
///  - Theorem 1, one value per condition, each satisfied when > condition_tolerance:
///      design:   min_i max_r |phi_i(x_r)| / max_{x in [0,L]} |phi_i(x)|  (each mode's
///                shape value at the best-placed robot, relative to the mode's peak
///                amplitude on a 2001-point grid, so scale- and normalisation-free);
///      control:  max_r |cos theta_r^L|;
///      physical: min_{i != j} |omega_i^2 - omega_j^2| / max_i omega_i^2.
///    With one robot the three together are equivalent to rank C = 2m (for
///    Dbar = 0). With several robots they are sufficient, not necessary.
///  - Gramian W(T) = int_0^T e^{F s} G G^T e^{F^T s} ds (Van Loan, see
///    linear_system.hpp) and its eigenvalues, in the paper's coordinates. It is
///    declared positive definite when the Gramian of the same system in energy
///    coordinates (as the rank) has lambda_min(W_e) > gramian_tolerance *
///    lambda_max(W_e,ref), W_e,ref the Gramian of the best actuation: relative to W itself a
///    vanishing input (cos theta = 1e-17) would still look definite, and in the paper's
///    coordinates lambda_min shrinks as 1 / omega_max^2 with the number of modes. With
///    the defaults, the rank, Theorem 1 and the Gramian agree except for actuation
///    between ~1e-8 and ~1e-6 of the best (|Bbar_i| / ||Bref||), where the Gramian's
///    eigenvalues (quadratic in the input) reach the floating-point floor first.
///    Default horizon: 3 periods of the
///    first mode, T = 3 * 2 pi / omega_1 (long enough for every mode to be
///    excited, short enough not to be dominated by the undamped growth of W).
/// SI units; angles in rad.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "magmas/beam/modal_beam.hpp"
#include "magmas/model/system_config.hpp"

namespace magmas::control {

/// Where the aerial robots are and how they point.
struct ThrustAttachment {
  double position = 0.0;   ///< x_r, m from the clamp, in (0, L]
  double theta_rel = 0.0;  ///< theta_r^L, rad, thrust angle relative to the load frame
};

/// (F, G) of eq. (16) and its ingredients.
struct DeflectionDynamics {
  Eigen::MatrixXd F;     ///< 2m x 2m
  Eigen::MatrixXd G;     ///< 2m x k
  Eigen::MatrixXd Kbar;  ///< m x m, M_delta^-1 K, 1/s^2
  Eigen::MatrixXd Dbar;  ///< m x m, 1/s (zero without damping)
  Eigen::MatrixXd Bbar;  ///< m x k, M_delta^-1 Phi(x_r)^T cos theta_r
};

/// Builds (16). `damping_ratio` empty (no damping) or one zeta_i >= 0 per mode.
/// Throws InputError on an empty attachment list, a position outside (0, L],
/// a non-finite angle, a beam with no modes or a damping vector of the wrong size.
DeflectionDynamics linearised_deflection_dynamics(const ModalBeam& beam, const std::vector<ThrustAttachment>& robots,
                                                  const Eigen::VectorXd& damping_ratio = {});

struct TheoremCondition {
  bool satisfied = false;
  double value = 0.0;
};

struct ControllabilityOptions {
  double horizon = 0.0;               ///< Gramian horizon T, s; <= 0 means 3 periods of mode 1
  double rank_tolerance = 1e-9;       ///< staircase (AB01ND) relative rank tolerance, see the file comment
  double condition_tolerance = 1e-8;  ///< threshold of Theorem 1's condition values
  double gramian_tolerance = 1e-12;   ///< relative to lambda_max(W_ref), see the file comment
  Eigen::VectorXd damping_ratio;      ///< empty: undamped (the paper); else one per mode
};

struct ControllabilityReport {
  int modes = 0;   ///< m
  int inputs = 0;  ///< k
  DeflectionDynamics dynamics;
  Eigen::MatrixXd controllability_matrix;  ///< C, 2m x 2mk
  Eigen::VectorXd singular_values;         ///< of C, decreasing (not used for the rank)
  double rank_threshold = 0.0;             ///< ||G|| below which the input counts as absent, rank_tolerance * ||Bref||
  int uncontrollable_dimension = 0;        ///< dimension of the uncontrollable subspace, 2m - rank
  int rank = 0;                            ///< rank C, order of the staircase's controllable part (AB01ND)
  bool controllable = false;               ///< rank == 2m
  double condition_number = 0.0;           ///< of the unscaled C; +inf if singular
  Eigen::VectorXd det_Cs;                  ///< per robot, det(C_s) by LU
  Eigen::VectorXd det_Cs_vandermonde;      ///< per robot, Lemma 1 closed form
  TheoremCondition design, control, physical;
  double horizon = 0.0;                    ///< T used, s
  Eigen::MatrixXd gramian;                 ///< W(T), 2m x 2m
  double gramian_min_eig = 0.0;
  double gramian_max_eig = 0.0;
  double gramian_energy_min_eig = 0.0;     ///< lambda_min(W_e), energy coordinates
  double gramian_reference_max_eig = 0.0;  ///< lambda_max(W_e,ref), energy coordinates
  bool gramian_positive_definite = false;
};

/// The analysis for a given beam and attachments.
ControllabilityReport analyse_controllability(const ModalBeam& beam, const std::vector<ThrustAttachment>& robots,
                                              const ControllabilityOptions& options = {});

/// Builds the ModalBeam of a validated config (beam properties, load.modes modes,
/// every aerial robot's mass at its position) and analyses it with the robots'
/// configured positions and the given relative thrust angles (one per robot, or
/// one for all). options.damping_ratio, if empty, is taken from the config
/// (all-zero ratios count as undamped).
ModalBeam beam_of(const SystemConfig& config);
ControllabilityReport analyse_controllability(const SystemConfig& config, const std::vector<double>& theta_rel,
                                              ControllabilityOptions options = {});

/// Grid of the measures over one robot's attachment position and relative
/// thrust angle; the other robots stay as configured. For every position the
/// ModalBeam is rebuilt with the moving robot's mass there. Matrices are
/// positions.size() x thetas.size().
struct ControllabilitySweep {
  int robot = 0;
  Eigen::VectorXd positions;  ///< m
  Eigen::VectorXd thetas;     ///< rad
  Eigen::MatrixXi rank;
  Eigen::MatrixXd gramian_min_eig;
  Eigen::MatrixXd det_Cs;          ///< of the moving robot
  Eigen::MatrixXd design_value;    ///< Theorem 1 design value
  Eigen::MatrixXd condition_number;
};
ControllabilitySweep sweep_controllability(const SystemConfig& config, int robot, const Eigen::VectorXd& positions,
                                           const Eigen::VectorXd& thetas, const ControllabilityOptions& options = {});

}  // namespace magmas::control
