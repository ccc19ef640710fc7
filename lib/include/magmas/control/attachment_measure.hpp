#pragma once
/// \file attachment_measure.hpp
/// How well k aerial robots attached at x_1..x_k can damp the load's vibration:
/// the design measure behind Theorem 1's design condition (paper Sec. IV-B,
/// eqs. (14), (16); docs/paper-corrections.md C5, C11-C13), used by the attachment search (magmas::design).
///
/// Model. The robots are point masses m_r at x_r on the clamped-free load
/// (docs/paper-corrections.md C5, C7), so the modes phi_i are recomputed for every placement
/// (magmas::ModalBeam with those masses, mass-normalised: M_delta = I,
/// K = diag(omega_i^2)). Each robot pushes perpendicular to the load
/// (theta_r^L = 0, the paper's attitude control), so in (16) the input matrix is
/// Bbar = [Phi(x_1)^T ... Phi(x_k)^T], one thrust deviation (N) per robot.
///
/// The measure (kWorstModeGain, the default):
///
///     g_i(x) = sum_r phi_i(x_r)^2          (1/kg: the squared modal acceleration per N of thrust)
///     mu(x)  = min_i g_i(x)                (the worst mode's input gain)
///
/// Why this one:
///  - It is the long-horizon limit of the smallest eigenvalue of the
///    finite-horizon controllability Gramian of (16) written in energy
///    coordinates z = [delta'; Omega delta] (|z|^2 / 2 = vibration energy):
///    each undamped mode contributes W_i(T) = g_i (T/2) I_2 + O(1/omega_i), and
///    cross-mode terms stay bounded, so 2 lambda_min(W_E(T)) / T -> mu as
///    T -> inf. Hence 1/mu is, for a long manoeuvre of duration T, the thrust
///    effort int |lambda|^2 dt ~ 2 E / (T mu) needed to remove vibration energy E
///    from the worst-actuated mode: a physical, placement-comparable number
///    (no horizon to choose, no dependence on how the shapes are scaled beyond
///    the physical mass normalisation (6)).
///  - It is exactly zero iff some mode has phi_i(x_r) = 0 at every robot, which
///    (the frequencies of a beam being distinct) is exactly the PBH condition for
///    (16) to be uncontrollable. For k = 1 it vanishes at every node of every
///    retained mode: Theorem 1's design condition.
///  - It is cheap (one ModalBeam build) and a max-min of smooth functions, so the
///    search can polish it exactly in epigraph form (max t s.t. t <= g_i).
/// The finite-horizon variant (kGramianMinEigenvalue) is 2 lambda_min(W_E(T)) / T
/// with W_E from magmas::control::finite_horizon_gramian (Van Loan); it tends to
/// mu for large T and is offered for short-horizon design and as a cross-check.
///
/// Units: SI (m, kg, s); the measure in 1/kg. Theorem 1's conditions for the
/// placement are in magmas::control::analyse_controllability.
#include <Eigen/Core>
#include <vector>

#include "magmas/beam/modal_beam.hpp"

namespace magmas::control {

enum class AttachmentMeasureKind {
  kWorstModeGain,         ///< mu = min_i sum_r phi_i(x_r)^2
  kGramianMinEigenvalue,  ///< 2 lambda_min(W_E(T)) / T, energy coordinates
};

struct AttachmentMeasureOptions {
  AttachmentMeasureKind kind = AttachmentMeasureKind::kWorstModeGain;
  /// Gramian horizon T, s (kGramianMinEigenvalue only). <= 0: three periods of
  /// the first mode of the beam with every robot's mass at the tip, which is the
  /// lowest first frequency any placement can have, so T is the same for every
  /// placement (a requirement for comparing placements) and covers at least
  /// three periods of every mode.
  double horizon = 0.0;
};

/// The measure at one placement and what it is made of.
struct AttachmentEvaluation {
  double measure = 0.0;        ///< per options.kind, 1/kg
  Eigen::VectorXd mode_gains;  ///< g_i = sum_r phi_i(x_r)^2, 1/kg, dim m
  int worst_mode = 0;          ///< argmin_i g_i (0-based)
  double horizon = 0.0;        ///< T used (kGramianMinEigenvalue), s; 0 otherwise
  ModalBeam beam;              ///< the modes with the robots' masses at x_r
};

/// Evaluates the measure for robots (position x_r in (0, L], mass m_r > 0) on the
/// beam with `modes` >= 1 modes. Throws InputError on an empty robot list, a
/// position outside (0, L], a non-positive or non-finite mass, modes < 1 (and
/// whatever ModalBeam::build rejects). Allocates (design time, not a hot path).
AttachmentEvaluation evaluate_attachment(const BeamProperties& beam, const std::vector<PointMass>& robots, int modes,
                                         const AttachmentMeasureOptions& options = {});

/// The measure only.
double attachment_measure(const BeamProperties& beam, const std::vector<PointMass>& robots, int modes,
                          const AttachmentMeasureOptions& options = {});

/// Default Gramian horizon (see AttachmentMeasureOptions::horizon), s.
double default_attachment_horizon(const BeamProperties& beam, const std::vector<PointMass>& robots, int modes);

/// Nodes of mode i (0-based) for one robot of mass `mass` moving along
/// [x_lo, x_hi]: the positions x where phi_i(x) = 0 for the beam carrying the
/// robot at x itself (a mass at a node of a mode leaves that mode unchanged, so
/// these are also the nodes of the bare-beam mode i). Sign changes on a
/// `samples`-point grid, refined by TOMS 748 to ~1e-12 L. Increasing order.
std::vector<double> attachment_nodes(const BeamProperties& beam, double mass, int modes, int i, double x_lo,
                                     double x_hi, int samples = 400);

}  // namespace magmas::control
