#pragma once
/// \file attachment_design.hpp
/// Attachment design: where k aerial robots should hold the load (the paper's
/// future work, Fig. 1; Theorem 1's design condition turned into a design tool).
///
/// Problem. Robots r = 1..k of masses m_r (kg) sit at x_1 < x_2 < ... < x_k on
/// the load, listed from the clamp outwards (masses[0] is the robot nearest the
/// clamp; for unequal masses the order is the user's choice, not searched).
/// Maximise the attachment measure mu(x) of magmas/control/attachment_measure.hpp
/// (the worst mode's input gain min_i sum_r phi_i(x_r)^2, with the modes
/// recomputed for the robots' masses where they are), subject to
///     x_min <= x_1,   x_k <= L,   x_{r+1} - x_r >= d   (minimum spacing),
/// and optionally x_k = L (one robot, the last, fixed at the tip).
///
/// Method. The feasible set is mapped onto the unit cube exactly: with n free
/// robots, span S = U - x_min - (n-1) d (U = L, or L - d with the tip fixed),
///     x_j = x_min + (j-1) d + S s_(j),   s = sort(u),   u in [0,1]^n,
/// a continuous, onto map whose only symmetry is the permutation of u (the
/// measure is the same on the n! copies), so the search has bound constraints
/// only: (1) a global NLopt algorithm (DIRECT-L by default; CRS2 or MLSL) with a
/// fixed evaluation budget, since global algorithms stop on maxeval/maxtime only;
/// (2) local polishing from the global best: COBYLA on the epigraph form
///     max t  s.t.  t <= g_i(x(s)), i = 1..m,
/// which handles the max-min kink exactly (the optimum is typically where two
/// modes' gains are equal), or BOBYQA on mu directly (for the Gramian measure,
/// which has no epigraph form). The result is the better of the two stages,
/// re-evaluated at the returned positions.
///
/// Failures: a problem that cannot be satisfied (e.g. k robots at spacing d
/// that do not fit in [x_min, L]) throws InputError naming the quantity, value
/// and requirement. NLopt's exceptions and failed evaluations become a status.
/// SI units (m, kg); the measure in 1/kg.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "magmas/beam/modal_beam.hpp"
#include "magmas/control/attachment_measure.hpp"
#include "magmas/control/controllability.hpp"
#include "magmas/core/error.hpp"

namespace magmas::design {

struct AttachmentProblem {
  BeamProperties beam;          ///< the load
  int modes = 2;                ///< m retained modes, >= 1
  std::vector<double> masses;   ///< one per robot (k = size), kg, > 0, from the clamp outwards
  double x_min = 0.0;           ///< lowest allowed position, m, in (0, L]
  double min_spacing = 0.0;     ///< d, m, >= 0 (coincident robots, d = 0, act as one merged mass)
  bool fix_tip = false;         ///< the last robot fixed at x = L
  control::AttachmentMeasureOptions measure;

  int robots() const { return static_cast<int>(masses.size()); }
  /// The message if the problem is malformed or infeasible (see the file comment), else empty.
  [[nodiscard]] ValidationError validate() const;
};

struct SearchOptions {
  std::string global_algorithm = "DIRECT_L";  ///< DIRECT_L | CRS2 | MLSL
  std::string local_algorithm = "COBYLA";     ///< COBYLA | BOBYQA | NONE
  int global_evaluations = 0;                 ///< budget of stage 1; <= 0: 200 n^1.5 (n free robots)
  int local_evaluations = 600;                ///< cap of stage 2
  double local_xtol = 1e-9;                   ///< stage 2 relative tolerance on s
  unsigned seed = 20240611;                   ///< CRS2 / MLSL are randomised: fixed seed, reproducible
  [[nodiscard]] ValidationError validate() const;           ///< the message on unknown names or budgets < 0, else empty
};

enum class DesignStatus {
  kSuccess,          ///< stage 2 met its tolerance (or a single feasible placement was evaluated)
  kEvaluationLimit,  ///< stage 2 stopped on its evaluation cap; the result is the best point found
  kFailed,           ///< NLopt failed or evaluations failed; positions are the best point found, if any
};
const char* to_string(DesignStatus s);

struct AttachmentDesign {
  std::vector<double> positions;  ///< x_r, m, increasing, one per robot
  std::vector<double> masses;     ///< m_r, kg (as in the problem)
  double measure = 0.0;           ///< mu at positions, 1/kg
  Eigen::VectorXd mode_gains;     ///< g_i at positions, 1/kg
  int worst_mode = 0;             ///< 0-based
  Eigen::VectorXd frequencies_hz; ///< of the load with the robots at positions
  /// Theorem 1 at the optimum (thrusts perpendicular to the load, theta^L = 0):
  /// design, control, physical conditions, rank of C and the Gramian.
  control::TheoremCondition design, control, physical;
  int rank = 0;
  bool controllable = false;
  double global_measure = 0.0;    ///< best of stage 1, 1/kg
  int evaluations = 0;            ///< measure evaluations in total
  int global_evaluations = 0, local_evaluations = 0;
  int failed_evaluations = 0;     ///< evaluations whose modal solve failed (scored 0)
  std::string algorithm;          ///< e.g. "DIRECT_L + COBYLA (epigraph)"
  DesignStatus status = DesignStatus::kFailed;
  std::string message;            ///< NLopt's return codes, failures
};

/// Runs the search. Throws InputError with the message of problem.validate() / options.validate().
AttachmentDesign design_attachment(const AttachmentProblem& problem, const SearchOptions& options = {});

/// The placement for unit-cube coordinates u (size = free robots), per the map in
/// the file comment (exposed for tests and plotting). Throws InputError on a wrong size.
std::vector<double> placement_from_unit(const AttachmentProblem& problem, const std::vector<double>& u);
/// Number of free robots n (k, or k - 1 with the tip fixed).
int free_robots(const AttachmentProblem& problem);

/// The measure of a placement (positions one per robot, increasing).
double placement_measure(const AttachmentProblem& problem, const std::vector<double>& positions);

/// k = 1: the measure and each mode's gain over x (grid of `samples` points on
/// [x_min, L]) and the nodes of every mode in that range (for the figure).
struct MeasureProfile {
  Eigen::VectorXd x;            ///< m
  Eigen::VectorXd measure;      ///< 1/kg
  Eigen::MatrixXd mode_gains;   ///< samples x m, 1/kg
  std::vector<std::vector<double>> nodes;  ///< per mode, m
};
MeasureProfile measure_profile(const AttachmentProblem& problem, int samples);

/// k = 2 (no fixed tip): the measure over (x1, x2) on a samples x samples grid of
/// [x_min, L]^2, NaN where the placement is infeasible (x2 - x1 < d).
struct MeasureMap {
  Eigen::VectorXd x;        ///< grid, m
  Eigen::MatrixXd measure;  ///< (i, j): x1 = x(i), x2 = x(j); 1/kg or NaN
};
MeasureMap measure_map(const AttachmentProblem& problem, int samples);

}  // namespace magmas::design
