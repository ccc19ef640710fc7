#pragma once
/// \file box_qp.hpp
/// Box-constrained convex QP  min_z 1/2 z^T H z + g^T z  s.t.  lo <= z <= hi,
/// H n x n symmetric positive definite, any bound may be +-inf: the QP that the
/// condensed linear MPC (linear_mpc.hpp) solves at every step when it has no
/// rate limit and no soft output bound.
///
/// Method: a primal active-set method for box constraints (Cholesky of the free
/// block per iteration, finite termination), warm-started from a guess projected
/// onto the box. Why our own: Debian 12 packages no QP solver (DEPS.md), and for
/// n = 100 one solve costs microseconds where an Ipopt solve of the same QP
/// (qp_ipopt.hpp, the reference) costs milliseconds (bench_mpc).
#include <Eigen/Core>
#include <string>

#include "magmas/qp/dense_qp.hpp"

namespace magmas::ocp {

/// Box-constrained QP  min 1/2 z^T H z + g^T z,  lo <= z <= hi  (H SPD).
struct BoxQpResult {
  using Status = QpStatus;  ///< kSolved, kMaxIterations or kNotConvex (kInfeasible: only the general QP)
  Status status = Status::kMaxIterations;
  std::string message;
  Eigen::VectorXd z;   ///< solution
  int iterations = 0;  ///< active-set changes
  int active = 0;      ///< bounds active at the solution
  bool ok() const { return status == Status::kSolved; }
};

/// Work buffers of solve_box_qp, sized for n variables once; reusing one makes
/// a solve allocation-free (the free block is factored in place).
struct BoxQpWorkspace {
  explicit BoxQpWorkspace(Eigen::Index n = 0) { resize(n); }
  void resize(Eigen::Index n);
  Eigen::VectorXi state;      ///< 0 free, -1 at lo, +1 at hi
  Eigen::VectorXi free_idx;   ///< indices of the free variables (first nf entries)
  Eigen::MatrixXd HFF;        ///< free block of H, factored in place (top-left nf x nf)
  Eigen::VectorXd rhs, zF;
};

/// Primal active-set solver of the box QP, warm-started from `z0` (projected
/// onto the box). Dimensions: H n x n symmetric positive definite, g, lo, hi,
/// z0 dim n, lo <= hi. Throws NumericalError on bad sizes, NaN or lo > hi.
/// `result.z` must have size n (it is overwritten); `ws` is resized if needed.
void solve_box_qp(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                  const Eigen::VectorXd& hi, const Eigen::VectorXd& z0, int max_iterations, BoxQpWorkspace& ws,
                  BoxQpResult& result);
/// Convenience form with its own (allocated) workspace.
BoxQpResult solve_box_qp(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                         const Eigen::VectorXd& hi, const Eigen::VectorXd& z0, int max_iterations = 200);

}  // namespace magmas::ocp
