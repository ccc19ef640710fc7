#pragma once
/// \file ocp_qp_riccati.hpp
/// A primal-dual interior-point method for the stage-wise OCP QP (ocp_qp.hpp) whose
/// Newton step is one Riccati recursion: the approach of C. V. Rao, S. J. Wright and
/// J. B. Rawlings, "Application of interior-point methods to model predictive control",
/// J. Optimization Theory and Applications 99 (1998) 723-757, and of HPIPM (G. Frison
/// and M. Diehl, "HPIPM: a high-performance quadratic programming framework for model
/// predictive control", IFAC World Congress 2020).
///
/// Method: Mehrotra's predictor-corrector on the KKT conditions with slacks. Every
/// finite bound side (of u_i, of x_i for i >= 1, of a row C_i x_i + D_i u_i) is one
/// inequality sigma (v - bound) = s >= 0 (sigma = +1 for a lower, -1 for an upper
/// side) with a multiplier lambda >= 0; infinite sides get neither. An equality (lower =
/// upper = b, a row or a box) is the two sides of the band b -+ 1e-11 (1 + |b|): as two
/// inequalities with an empty interior both slacks would go to 0 and both multipliers grow
/// together until the stationarity residual stalls at rounding level (Ipopt relaxes its
/// bounds for the same reason); with the band it converges like any other active bound and
/// the equality holds to 1e-11 (1 + |b|). Eliminating the slacks and multipliers adds
/// G^T diag(lambda / s) G to the stage Hessian, block diagonal by stage, so the Newton
/// system is the KKT system of an equality-constrained LQ problem, solved by the backward
/// Riccati recursion
///     P_N = Qh_N - Sh_N^T Rh_N^-1 Sh_N,   Rbar_i = Rh_i + B_i^T P_{i+1} B_i  (Cholesky)
/// and a forward substitution; the predictor and the corrector share the matrix
/// recursion (only the vector recursion is repeated). Cost O(N (nx + nu)^3) per
/// iteration. Start: x = u = pi = 0, s = max(constraint value, 1), lambda = 1 (an
/// infeasible start: the dynamics and the constraints are met only at convergence).
/// The centring target is kept above a tenth of the complementarity tolerance: a smaller mu
/// buys nothing and its weights lambda / s ~ lambda^2 / mu only add rounding errors. A
/// Cholesky factor that fails from those rounding errors (P_{i+1} slightly indefinite) is
/// retried with a small multiple of the identity added (an inexact Newton step).
///
/// Measured (bench_ocp_qp, Release, N = 20, nx = 15, nu = 5, one row per stage, 20 % of the
/// input bounds active): 1.1-1.7 ms and 10 iterations per solve, Ipopt on the dense form
/// 26-38 ms (14 iterations), on a shared 2-core machine.
///
/// Requirements: the QP's conditions of ocp_qp.hpp (convex; Rbar_i positive definite,
/// which holds when R_i is positive definite and the stage Hessians PSD). A failed
/// Cholesky is reported (status kNotConvex, the message naming the stage), not thrown.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <vector>

#include "magmas/core/error.hpp"
#include "magmas/qp/ocp_qp.hpp"

namespace magmas::ocp {

struct OcpQpIpmOptions {
  int max_iterations = 50;
  /// Convergence: stationarity, dynamics and constraint residuals (infinity norms) and the
  /// largest s_k lambda_k, each <= tolerance (1 + the largest data entry).
  double tolerance = 1e-8;
  /// The complementarity's own tolerance (same scale; 0: `tolerance`). A tighter one puts the
  /// active sides closer to their bounds (s_k ~ it / lambda_k) at little cost: mu falls
  /// superlinearly in the last iterations while the other residuals are at rounding level.
  /// At the default (1e-8 for both) the variables are accurate to about 1e-6 relative (an
  /// active side with multiplier lambda sits ~1e-8 / lambda inside its bound); the tests use
  /// tolerance 1e-9 and complementarity_tolerance 1e-13 to match Ipopt's active sets.
  double complementarity_tolerance = 0.0;
  /// Empty when max_iterations >= 1, tolerance > 0 and complementarity_tolerance >= 0 (both
  /// finite), else the message naming the field.
  [[nodiscard]] ValidationError validate() const;
};

/// Buffers of solve_ocp_qp_riccati, sized from an OcpQp (its stage sizes and which bounds
/// are finite). A workspace built for one QP serves every QP of the same sizes and
/// finite-bound pattern without allocating; solve_ocp_qp_riccati re-sizes it otherwise.
class OcpQpIpmWorkspace {
 public:
  OcpQpIpmWorkspace() = default;
  explicit OcpQpIpmWorkspace(const OcpQp& qp) { resize(qp); }
  /// Sizes every buffer for `qp` (qp must validate).
  void resize(const OcpQp& qp);
  /// True when the buffers fit `qp` (same stage sizes and finite bound sides).
  bool fits(const OcpQp& qp) const;

  // The buffers below are the method's (public to be inspected, e.g. P_i of the last
  // Newton step); their layout is not part of the contract.

  /// One inequality sigma (v - bound) >= 0; v is x_i(index), u_i(index) or row `index`
  /// of C_i x_i + D_i u_i.
  struct Constraint {
    enum class Kind { kState, kInput, kRow } kind = Kind::kInput;
    int index = 0;
    double sigma = 1.0;  ///< +1 lower side, -1 upper side
    bool upper() const { return sigma < 0.0; }
  };
  struct Stage {
    int nx = 0, nu = 0, ng = 0, nx_next = 0;
    std::vector<Constraint> cons;
    int offset = 0;  ///< of this stage's constraints in the flat s, lambda arrays
    Eigen::MatrixXd Qh, Sh, Rh, P, K, AtP, BtP, WC, WD;
    Eigen::LLT<Eigen::MatrixXd> llt;
    Eigen::VectorXd qh, rh, p, k, rx, ru, rdyn, gv, gd, wrow, trow, dx, du, dpi, x, u, pi, Pbp;
  };
  std::vector<Stage> stages;
  Eigen::VectorXd s, lam, ds, dlam, rc, rm, t, weight, ds_aff, dlam_aff;  ///< per inequality (all stages)
};

/// Solves `qp` into `sol` (every field filled, see OcpQpSolution; `iterations` = Newton
/// steps). Throws InputError if qp or options do not validate (bad sizes, NaN data).
/// Status: kSolved only when converged; kInfeasible for an inconsistent bound pair
/// (lower > upper) or diverging iterates (the multipliers or the variables beyond 1e12
/// times the data scale: primal or dual infeasible); kNotConvex when a Cholesky
/// factor of the Riccati recursion fails or an iterate turns non-finite; kMaxIterations
/// otherwise, the message giving the residuals (also when a factor fails by rounding once
/// feasibility and complementarity have converged: the tolerance is out of reach). On a failure the fields hold the last
/// iterate (finite or not) and must not be used.
void solve_ocp_qp_riccati(const OcpQp& qp, const OcpQpIpmOptions& options, OcpQpIpmWorkspace& ws,
                          OcpQpSolution& sol);
/// Convenience form: its own workspace.
OcpQpSolution solve_ocp_qp_riccati(const OcpQp& qp, const OcpQpIpmOptions& options = {});

}  // namespace magmas::ocp
