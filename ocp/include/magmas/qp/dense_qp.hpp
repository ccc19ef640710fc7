#pragma once
/// \file dense_qp.hpp
/// Dense strictly convex quadratic program with general linear inequalities:
///     min_z  1/2 z^T H z + g^T z
///     s.t.   lo <= z <= hi          (bounds, dim n)
///            bl <= A z <= bu        (rows, A is m x n)
/// H n x n symmetric positive definite; any bound may be +-inf; lo_i = hi_i
/// (bl_j = bu_j) is an equality. Used by the linear MPC (linear_mpc.hpp) for
/// thrust rate limits and soft tip-deflection bounds, which are not boxes.
///
/// Method: the dual active-set method of D. Goldfarb and A. Idnani, "A
/// numerically stable dual method for solving strictly convex quadratic
/// programs", Math. Programming 27 (1983) 1-33. It starts from the
/// unconstrained minimiser -H^-1 g, adds the most violated constraint (scaled
/// by its row norm) with a primal-dual step, dropping active constraints whose
/// multiplier would turn negative, and keeps J = L^-T Q and the triangular R
/// of the QR factors of the active normals by Givens rotations (numerically
/// stable; O(n^2) per change). Finite termination; an infeasible constraint set
/// is detected (a violated constraint that no step can satisfy), not looped on.
/// The Cholesky-type factor of H is computed once (DenseQpHessian): an MPC whose
/// H is constant pays it at construction, not per step. Why this method: it
/// needs no feasible starting point (the MPC's rate rows and soft rows have no
/// obvious one, a primal method would need a phase 1), its factor updates are
/// stable, and a correct warm start costs only the factor updates of the guess
/// (0 iterations in closed loop, test_mpc_options.cpp). Measured against Ipopt
/// on the MPC's QP (n = 100, 149 rows, bench_mpc): 2 ms cold, 40-50 ms Ipopt.
///
/// Factor: H = U U^T with U upper triangular (the reversed Cholesky), so that
/// J0 = U^-T is LOWER triangular. Then the bound of variable i, added when the
/// bounds of variables 0..i-1 are the active set, needs no rotation at all:
/// bounds on the leading variables (e.g. the slacks of an MPC, put first) are
/// almost free to start from.
///
/// Warm start (optional): a guessed active set (e.g. the previous solution's,
/// shifted). Its constraints are imposed as equalities (skipping linearly
/// dependent ones), the minimiser on that manifold and its multipliers are
/// computed, and constraints with negative multipliers are dropped one at a
/// time until all are >= 0: a valid starting pair of the dual method (Goldfarb
/// and Idnani's "S-pair"), whatever the guess; a bad guess costs iterations,
/// never correctness (tested against cold solves and Ipopt).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "magmas/core/error.hpp"

namespace magmas::ocp {

/// Outcome of a QP solve (shared with BoxQpResult of linear_mpc.hpp).
enum class QpStatus { kSolved, kMaxIterations, kNotConvex, kInfeasible };

/// One constraint of the QP: index < n is the bound of z(index), index >= n is
/// row index - n of A; `upper` selects the hi / bu side (ignored for equalities).
struct QpConstraint {
  int index = 0;
  bool upper = false;
};

/// H and its inverse factor, computed once. Throws NumericalError if H is not
/// square, not finite, not symmetric (to 1e-10 relative) or not positive definite.
class DenseQpHessian {
 public:
  DenseQpHessian() = default;
  explicit DenseQpHessian(const Eigen::MatrixXd& H);
  /// H = blockdiag(blocks) (each square, symmetric positive definite): the factor block by
  /// block, O(sum b^3) instead of O(n^3) (the condensed OCP QP with Riccati feedback,
  /// ocp_qp_condensing.hpp). Same checks and messages as the dense constructor.
  explicit DenseQpHessian(const std::vector<Eigen::MatrixXd>& blocks);
  const Eigen::MatrixXd& matrix() const { return H_; }       ///< H, n x n
  const Eigen::MatrixXd& inverse_factor() const { return J0_; }  ///< J0 lower triangular, H^-1 = J0 J0^T
  Eigen::Index size() const { return H_.rows(); }

 private:
  Eigen::MatrixXd H_, J0_;
};

struct DenseQpResult {
  using Status = QpStatus;
  Status status = Status::kMaxIterations;
  std::string message;
  Eigen::VectorXd z;         ///< solution, dim n (the last iterate if not solved)
  /// Signed multipliers, KKT: H z + g = y_bounds + A^T y_rows, with y >= 0 at a
  /// lower bound, y <= 0 at an upper bound, 0 when inactive (dims n and m).
  Eigen::VectorXd y_bounds, y_rows;
  std::vector<QpConstraint> active;  ///< active set at the solution (a warm start for the next solve)
  double objective = 0.0;    ///< 1/2 z^T H z + g^T z
  int iterations = 0;        ///< steps of the method (adds and drops; the warm start's imposed set not counted, its drops are)
  bool ok() const { return status == Status::kSolved; }
};

/// Buffers of solve_dense_qp, sized for (n, m) once: with a reused workspace
/// and result a solve does not allocate.
struct DenseQpWorkspace {
  explicit DenseQpWorkspace(Eigen::Index n = 0, Eigen::Index m = 0) { resize(n, m); }
  void resize(Eigen::Index n, Eigen::Index m);
  Eigen::MatrixXd J, R;      ///< J = L^-T Q (n x n), R upper triangular (top-left q x q)
  Eigen::MatrixXd At;        ///< A^T, n x m (rows of A contiguous)
  Eigen::VectorXd d, zdir, rdir, u, x, Az, rownorm, work, work2;
  Eigen::VectorXi is_active;  ///< per constraint (n + m): 0 no, 1 yes
  std::vector<QpConstraint> act;
  Eigen::Index prepared_q = 0, prepared_neq = 0;  ///< size of the prepared working set, of which equalities
};

struct DenseQpOptions {
  int max_iterations = 0;  ///< 0: 10 (n + m) + 10
  const std::vector<QpConstraint>* warm_start = nullptr;  ///< guessed active set; entries naming no finite bound are ignored
  /// The workspace already holds the factors of a working set, made by
  /// prepare_dense_qp_working_set with the same H and A (warm_start is then ignored):
  /// the solve starts from that set's manifold minimiser, which costs O(n^2) instead
  /// of O(n^2) per guessed constraint. The split of a real-time MPC: the factors in
  /// the preparation phase, the solve when the measurement arrives.
  bool prepared = false;
  /// Empty when every field holds (max_iterations >= 0), else the message naming the
  /// field and its value. solve_dense_qp does not call it: it takes max_iterations <= 0
  /// as the default.
  [[nodiscard]] ValidationError validate() const;
};

/// Solve the QP. Dimensions: g, lo, hi dim n = H.size(); A m x n (m may be 0),
/// bl, bu dim m. Throws NumericalError on bad sizes, NaN in g, A or a bound, or
/// an infinite equality (lo = hi = +-inf). Inconsistent constraints (lo > hi,
/// a zero row outside [bl, bu], or a set no point satisfies) give
/// status kInfeasible with a message naming a constraint. `ws` is resized if needed.
void solve_dense_qp(const DenseQpHessian& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                    const Eigen::VectorXd& hi, const Eigen::MatrixXd& A, const Eigen::VectorXd& bl,
                    const Eigen::VectorXd& bu, const DenseQpOptions& options, DenseQpWorkspace& ws,
                    DenseQpResult& result);
/// Factor a working set for a later solve_dense_qp with options.prepared: the
/// equalities of (lo, hi, bl, bu), then the guessed constraints (skipping linearly
/// dependent ones and sides whose bound is infinite). Only the normals and which
/// sides are finite are used, not the bound values, nor g: the preparation needs no
/// measurement. The bound vectors given to the solve must have the same finite sides
/// and equalities. Throws NumericalError on bad sizes.
void prepare_dense_qp_working_set(const DenseQpHessian& H, const Eigen::MatrixXd& A, const Eigen::VectorXd& lo,
                                  const Eigen::VectorXd& hi, const Eigen::VectorXd& bl, const Eigen::VectorXd& bu,
                                  const std::vector<QpConstraint>& guess, DenseQpWorkspace& ws);
/// Convenience form: factors H and allocates its own workspace.
DenseQpResult solve_dense_qp(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                             const Eigen::VectorXd& hi, const Eigen::MatrixXd& A, const Eigen::VectorXd& bl,
                             const Eigen::VectorXd& bu, const DenseQpOptions& options = {});

}  // namespace magmas::ocp
