#pragma once
/// \file ocp_qp_condensing.hpp
/// The OCP QP (ocp_qp.hpp) solved by condensing with Riccati feedback: with the gains
/// K_i of the unconstrained problem's backward Riccati recursion
///     P_N = Q_N,   Rt_i = R_i + B_i^T P_{i+1} B_i,   K_i = -Rt_i^-1 (S_i + B_i^T P_{i+1} A_i),
///     P_i = Q_i + A_i^T P_{i+1} A_i + (S_i + B_i^T P_{i+1} A_i)^T K_i,
/// the inputs are written u_i = K_i x_i + v_i, the states eliminated along the closed loop
///     x_i = Phi_i x0 + Gamma_i V + c_i,   V = [v_0; ...; v_N]   (A_i + B_i K_i in place of A_i),
/// and the dense QP in V is solved by the Goldfarb-Idnani dual active-set method
/// (dense_qp.hpp):
///     min 1/2 V^T H V + (g0 + Gx x0)^T V,   bl0 - Cx x0 <= Ac V <= bu0 - Cx x0,
/// where completing the squares makes H = blockdiag(Rt_i) exactly (the v_i decouple in the
/// cost-to-go), so its factor costs O(N nu^3), not O((N nu)^3), and the predictions run
/// along the stabilised closed loop: condensing along the open loop instead gave H a
/// condition number of 1e17 on a 4-link arm whose open loop is unstable (gravity), and the
/// factor failed. This is the pre-stabilised prediction of Rossiter, Kouvaritakis and Rice
/// ("A numerically robust state-space approach to stable predictive control strategies",
/// Automatica 34 (1998) 65-73) with the LQR gain of the QP's own cost.
/// Every bound (of u_i as well, now a function of x_i and v_i) and every C/D row is a row
/// of Ac; the rows of u-bounds and of x-bounds are generated for finite sides only.
///
/// Split for a real-time iteration (rti_mpc.hpp): prepare() does everything that does not
/// need x0 (Riccati, condense, factor H and the guessed working set); feedback(x0) updates
/// g and the row bounds (O(nV nx)), solves from the prepared working set, and expands the
/// states. The solution of feedback() is the exact solution of the OCP QP (tested against
/// the Riccati interior point and Ipopt).
///
/// Indexing of the dense QP's constraints (QpConstraint, for warm starts): index < nV is
/// the (infinite) bound of V(index); index >= nV is a row, stage-major: stage i's ng_i
/// C/D rows, its bounded u components, then its bounded x components (i >= 1).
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
  std::vector<Eigen::MatrixXd> K_, Acl_, Rt_;  ///< K_i, A_i + B_i K_i, Rt_i
  Eigen::MatrixXd H_, Gx_, Ac_, Cx_;
  Eigen::VectorXd g0_, lo_, hi_, bl0_, bu0_, cr_, g_, bl_, bu_, U_;
  /// Row r of Ac: its stage, and the index of the general row (kind 0), state component
  /// (kind 1) or input component (kind 2).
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
