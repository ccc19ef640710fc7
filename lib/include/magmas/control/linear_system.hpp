#pragma once
/// \file linear_system.hpp
/// Exact discretisation and finite-horizon Gramians of a linear time-invariant
/// system x' = A x + B u, both through one matrix exponential of a block matrix
/// (Van Loan, "Computing integrals involving the matrix exponential", IEEE TAC
/// 1978), computed with Eigen's unsupported MatrixFunctions (scaling and
/// squaring Pade). Time in s; these functions allocate (design time only).
#include <Eigen/Core>
#include <complex>
#include <vector>

namespace magmas::control {

/// Zero-order-hold discretisation at sample time dt > 0:
///   Ad = e^{A dt},  Bd = int_0^dt e^{A s} ds B,
/// from expm([A B; 0 0] dt) = [Ad Bd; 0 I]. Exact for piecewise-constant u.
struct DiscreteSystem {
  Eigen::MatrixXd Ad;  ///< n x n
  Eigen::MatrixXd Bd;  ///< n x m
  double dt = 0.0;     ///< s
};
/// Throws NumericalError on a non-square A, mismatched B, non-finite entries or dt <= 0.
DiscreteSystem zoh_discretise(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double dt);

/// Controllability Gramian over [0, T], T > 0:
///   W(T) = int_0^T e^{A s} B B^T e^{A^T s} ds   (n x n, symmetric PSD),
/// from expm([-A, B B^T; 0, A^T] T) = [E11 E12; 0 E22] as W = E22^T E12 (Van Loan 1978, Thm 1).
/// W(T) is positive definite for some (every) T > 0 iff (A, B) is controllable;
/// unlike the infinite-horizon Gramian it exists for undamped or unstable A.
Eigen::MatrixXd finite_horizon_gramian(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double T);

/// Diagonal similarity that balances A (Parlett & Reinsch 1969, LAPACK's xGEBAL without
/// permutations): A_b = D^-1 A D with D = diag(d), d_i powers of two (exact in floating
/// point), chosen so that row i and column i of A_b have comparable off-diagonal 1-norms.
/// Eigenvalues are unchanged; the PBH test of (A, B) is the PBH test of (A_b, D^-1 B).
/// Why: lightly damped modal systems [0, -Omega^2; I, 0] have entries from 1 to
/// omega_max^2; balanced, each mode's block is +-omega_i, and a singular-value threshold
/// relative to the matrix norm no longer swamps the slow modes.
struct Balanced {
  Eigen::MatrixXd A;  ///< D^-1 A D, n x n
  Eigen::VectorXd d;  ///< the diagonal of D, dim n
};
Balanced balance(const Eigen::MatrixXd& A);

/// One distinct eigenvalue (a cluster of numerically equal ones) of the PBH test.
struct PbhEigenvalue {
  std::complex<double> lambda;  ///< cluster centre, 1/s (continuous) or 1 (discrete)
  int multiplicity = 1;         ///< eigenvalues of A in the cluster
  int uncontrollable = 0;       ///< directions of lambda that B does not reach, 0..multiplicity
  double sigma_min = 0.0;       ///< smallest singular value of W^H B (units of B)
};

/// Hautus (PBH) test, in two steps that keep the units of A and B apart: for every distinct
/// eigenvalue lambda of A (n x n), W = the left singular vectors of A - lambda I whose
/// singular values are at round-off (1e-10 ||A||) or the cluster's spread (at most its
/// multiplicity of them); then lambda has as many uncontrollable directions as W^H B
/// (d x m) lacks singular values above input_threshold (a norm of B's size, e.g.
/// 1e-10 ||B||). Eigenvalues closer than cluster_tolerance * max(1, max |lambda|) are one
/// repeated eigenvalue. For diagonalisable A the uncontrollable subspace has dimension
/// sum of `uncontrollable`, and rank [B, A B, ..., A^(n-1) B] = n minus that sum, without
/// forming the Krylov matrix (whose columns grow as |lambda|^j and lose the slow modes in
/// floating point). A threshold means what the coordinates make it mean: scale A and B
/// first (balance(), energy coordinates). Throws NumericalError on wrong dimensions or
/// non-finite entries.
std::vector<PbhEigenvalue> pbh_test(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double input_threshold,
                                    double cluster_tolerance = 1e-9);

}  // namespace magmas::control
