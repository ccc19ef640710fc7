#pragma once
/// \file linear_system.hpp
/// Exact discretisation and finite-horizon Gramians of a linear time-invariant
/// system x' = A x + B u, both through one matrix exponential of a block matrix
/// (Van Loan, "Computing integrals involving the matrix exponential", IEEE TAC
/// 1978), computed with Eigen's unsupported MatrixFunctions (scaling and
/// squaring Pade). Time in s; these functions allocate (design time only).
#include <Eigen/Core>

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

}  // namespace magmas::control
