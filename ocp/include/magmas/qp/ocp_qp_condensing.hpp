#pragma once
/// \file ocp_qp_condensing.hpp
/// The OCP QP (ocp_qp.hpp) solved by condensing: the states are eliminated,
///     x_i = Phi_i x0 + Gamma_i U + c_i,    U = [u_0; ...; u_N],
/// (Phi_{i+1} = A_i Phi_i, Gamma_{i+1} = A_i Gamma_i + B_i in block i, c_{i+1} = A_i c_i + b_i),
/// and the dense QP in U is solved by the Goldfarb-Idnani dual active-set method
/// (dense_qp.hpp):
///     min 1/2 U^T H U + (g0 + Gx x0)^T U
///     s.t. lbu <= U <= ubu,  bl0 - Cx x0 <= Ac U <= bu0 - Cx x0
/// with the rows of Ac the C_i/D_i rows of every stage and, for every state
/// component of x_i (i >= 1) with a finite bound, its row of Gamma_i.
///
/// H is built by the backward recursion P_N = Q_N, P_i = Q_i + A_i^T P_{i+1} A_i:
///     H_ii = R_i + B_i^T P_{i+1} B_i,     H_ij = (B_i^T P_{i+1} A_i + S_i) Gamma_{i,j}   (j < i),
/// O(N^2 nx nu^2 + N^2 nx^2 nu) flops, and the gradient's x0 part Gx by the adjoint
/// recursion of the free response (J. Frison, "Algorithms and methods for high-
/// performance model predictive control", PhD thesis, DTU 2015, ch. 3).
///
/// Split for a real-time iteration (rti_mpc.hpp): prepare() does everything that
/// does not need x0 (condense, factor H, factor the guessed working set);
/// feedback(x0) updates g and the row bounds (O(nU nx)), solves from the prepared
/// working set, and expands the states. The solution of feedback() is the exact
/// solution of the OCP QP (tested against the Riccati interior point and Ipopt).
///
/// Indexing of the dense QP's constraints (QpConstraint, for warm starts): index
/// < nU is the bound of U(index) (stage i's u occupies U(off_i .. off_i + nu_i - 1),
/// off_i = sum_{j<i} nu_j); index >= nU is a row, stage-major: stage i's ng_i rows,
/// then its bounded state components (i >= 1) in order.
#include <Eigen/Core>
#include <vector>

#include "magmas/qp/dense_qp.hpp"
#include "magmas/qp/ocp_qp.hpp"

namespace magmas::ocp {

class CondensedOcpQp {
 public:
  /// Preparation: condense `qp` (x0 is not read), factor H and the working set `guess`
  /// (constraints of the condensed QP; nullptr or empty: only the equalities).
  /// Throws NumericalError if qp.validate() fails, or if H is not positive definite
  /// (the QP is not strictly convex in U), with the message of dense_qp.
  void prepare(const OcpQp& qp, const std::vector<QpConstraint>* guess = nullptr);
  /// Feedback: the solution for the initial state x0 (dim nx_0), all fields of
  /// OcpQpSolution set. Requires a prepare() since the last feedback (the solve
  /// consumes the prepared factors). Throws NumericalError on a bad x0 size or NaN.
  void feedback(const Eigen::VectorXd& x0, OcpQpSolution& s, int max_iterations = 0);
  /// One-shot: prepare (with `guess`) and feedback(qp.x0).
  OcpQpSolution solve(const OcpQp& qp, const std::vector<QpConstraint>* guess = nullptr);

  /// The dense QP of the last feedback (for its active set: the next guess).
  const DenseQpResult& dense_result() const { return result_; }
  const Eigen::MatrixXd& hessian() const { return H_; }  ///< H, nU x nU
  int variables() const { return static_cast<int>(H_.rows()); }
  int rows() const { return static_cast<int>(Ac_.rows()); }

 private:
  const OcpQp* qp_ = nullptr;
  bool prepared_ = false;
  std::vector<int> off_;                   ///< offset of u_i in U
  std::vector<Eigen::MatrixXd> Gam_, Phi_;  ///< Gamma_i (nx_i x nU), Phi_i (nx_i x nx_0)
  std::vector<Eigen::VectorXd> c_;         ///< c_i
  std::vector<Eigen::MatrixXd> P_;          ///< P_i
  Eigen::MatrixXd H_, Gx_, Ac_, Cx_;
  Eigen::VectorXd g0_, lo_, hi_, bl0_, bu0_, cr_, g_, bl_, bu_, U_;
  /// Row r of Ac: its stage, and the index of the general row (kind 0) or state component (kind 1).
  struct RowRef {
    int stage, kind, index;
  };
  std::vector<RowRef> rows_;
  DenseQpHessian Hf_;
  DenseQpWorkspace ws_;
  DenseQpResult result_;
  std::vector<Eigen::MatrixXd> lamPhi_;
  std::vector<Eigen::VectorXd> lamc_;
};

}  // namespace magmas::ocp
