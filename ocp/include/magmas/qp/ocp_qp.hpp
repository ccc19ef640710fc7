#pragma once
/// \file ocp_qp.hpp
/// The stage-wise optimal-control QP (the "OCP QP" of HPIPM: G. Frison and M. Diehl,
/// "HPIPM: a high-performance quadratic programming framework for model predictive
/// control", IFAC World Congress 2020), the QP that one real-time iteration of the
/// nonlinear MPC solves (rti_mpc.hpp):
///
///     min  sum_{i=0}^{N} 1/2 x_i^T Q_i x_i + u_i^T S_i x_i + 1/2 u_i^T R_i u_i + q_i^T x_i + r_i^T u_i
///     s.t. x_{i+1} = A_i x_i + B_i u_i + b_i             i = 0..N-1
///          x_0 = x0                                        (a parameter: the measured state)
///          lbu_i <= u_i <= ubu_i                           i = 0..N
///          lbx_i <= x_i <= ubx_i                           i = 1..N (lbx_0, ubx_0 ignored)
///          lg_i <= C_i x_i + D_i u_i <= ug_i               i = 0..N
///
/// Sizes vary by stage (nx_i, nu_i, ng_i; nu_N may be 0 and nx_0 may be 0): the
/// real-time iteration's trapezoidal collocation, whose state x_{i+1} depends on
/// u_{i+1}, is written stage-wise with the state (x_i, u_i) (rti_mpc.hpp).
/// A_i is nx_{i+1} x nx_i, B_i nx_{i+1} x nu_i, Q_i nx_i x nx_i, S_i nu_i x nx_i,
/// R_i nu_i x nu_i, C_i ng_i x nx_i, D_i ng_i x nu_i. Any bound may be +-inf;
/// lower = upper is an equality. The cost must be convex (the Hessian of the whole
/// QP positive semidefinite) and strictly convex in u once x is eliminated (for the
/// condensing: R_i + the propagated state cost positive definite).
///
/// Two solvers share this data (they are tested against each other and against
/// Ipopt on random stage-wise QPs and on the MPC's QP):
///  - ocp_qp_riccati.hpp: a primal-dual interior-point method whose Newton step is
///    one Riccati recursion (O(N (nx + nu)^3), HPIPM's approach);
///  - ocp_qp_condensing.hpp: the states eliminated (x = Phi x0 + Gamma u + c), the
///    dense QP in u solved by the Goldfarb-Idnani dual active-set method
///    (dense_qp.hpp), split into a preparation (condense, factor: no x0) and a
///    feedback (x0 in, u out: a gradient update and a warm-started active set).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "magmas/core/error.hpp"
#include "magmas/qp/dense_qp.hpp"

namespace magmas::ocp {

/// Stage i of the OCP QP (see the file comment for the sizes).
struct OcpQpStage {
  Eigen::MatrixXd A, B;   ///< dynamics to stage i + 1 (empty at the last stage)
  Eigen::VectorXd b;      ///< dim nx_{i+1} (empty at the last stage)
  Eigen::MatrixXd Q, S, R;
  Eigen::VectorXd q, r;
  Eigen::VectorXd lbx, ubx;  ///< dim nx_i (ignored at stage 0, where x_0 = x0)
  Eigen::VectorXd lbu, ubu;  ///< dim nu_i
  Eigen::MatrixXd C, D;      ///< ng_i x nx_i and ng_i x nu_i (ng_i may be 0)
  Eigen::VectorXd lg, ug;    ///< dim ng_i
  int nx() const { return static_cast<int>(Q.rows()); }
  int nu() const { return static_cast<int>(R.rows()); }
  int ng() const { return static_cast<int>(lg.size()); }
};

/// The OCP QP: stages 0..N (N = stages.size() - 1 >= 0) and the initial state x0 (dim nx_0).
struct OcpQp {
  std::vector<OcpQpStage> stages;
  Eigen::VectorXd x0;
  int horizon() const { return static_cast<int>(stages.size()) - 1; }
  /// Empty when every size agrees (naming the stage, the matrix, its size and the expected
  /// one otherwise) and no entry is NaN; infinite bounds are allowed, infinite matrix entries are not.
  [[nodiscard]] ValidationError validate() const;
  /// Number of u variables, sum nu_i; of x variables after x_0, sum_{i>=1} nx_i.
  int total_inputs() const;
  int total_states() const;
};

/// Solution of an OCP QP. Multipliers are signed like DenseQpResult's: the KKT
/// conditions read (pi_{-1} = 0)
///     Q_i x_i + S_i^T u_i + q_i + A_i^T pi_i - pi_{i-1} = y_x_i + C_i^T y_g_i     (i >= 1)
///     R_i u_i + S_i x_i + r_i + B_i^T pi_i = y_u_i + D_i^T y_g_i
/// with y >= 0 at an active lower bound, y <= 0 at an active upper bound, 0 when
/// inactive; pi_i (dim nx_{i+1}) is the multiplier of x_{i+1} = A_i x_i + B_i u_i + b_i
/// in the Lagrangian cost + pi_i^T (A_i x_i + B_i u_i + b_i - x_{i+1}).
struct OcpQpSolution {
  QpStatus status = QpStatus::kMaxIterations;
  std::string message;
  std::vector<Eigen::VectorXd> x, u;          ///< per stage (x[0] = x0)
  std::vector<Eigen::VectorXd> pi;            ///< per stage 0..N-1, dim nx_{i+1}
  std::vector<Eigen::VectorXd> y_x, y_u, y_g; ///< per stage, dims nx_i (y_x[0] = 0), nu_i, ng_i
  double objective = 0.0;  ///< the QP's cost at (x, u)
  int iterations = 0;      ///< interior-point iterations or active-set changes
  bool ok() const { return status == QpStatus::kSolved; }
};

/// The OCP QP as one dense QP (dense_qp.hpp's form) in w = [u_0; x_1; u_1; ...; x_N; u_N]
/// (x_0 = x0 substituted): the dynamics as equality rows (stage by stage, the row block of
/// stage i first, x_{i+1} - A_i x_i - B_i u_i = b_i, whose multipliers y_rows are pi_i),
/// then that stage's C/D rows (C_0 x0 moved to the sides); the
/// bounds of x_i and u_i as variable bounds. For tests and the Ipopt reference
/// (solve_dense_qp_ipopt); H may be only positive semidefinite.
struct OcpQpDense {
  Eigen::MatrixXd H, A;
  Eigen::VectorXd g, lo, hi, bl, bu;
  double constant = 0.0;  ///< the cost terms in x0 alone: objective = 1/2 w^T H w + g^T w + constant
};
OcpQpDense to_dense(const OcpQp& qp);
/// Splits w of to_dense back into per-stage x (x[0] = qp.x0) and u.
void from_dense(const OcpQp& qp, const Eigen::VectorXd& w, std::vector<Eigen::VectorXd>& x,
                std::vector<Eigen::VectorXd>& u);

/// The KKT residual of `s` for `qp` (infinity norms, each relative to 1 + the largest
/// data entry): stationarity, primal feasibility (dynamics and bounds), dual
/// feasibility (signs) and complementarity; max of the four. A check for tests.
double ocp_qp_kkt_residual(const OcpQp& qp, const OcpQpSolution& s);
/// 1 + the largest finite |entry| of the data (matrices, vectors, finite bounds, x0; the
/// ignored lbx_0, ubx_0 excluded): the scale of the residuals above and of the IPM's tolerance.
double ocp_qp_data_scale(const OcpQp& qp);

}  // namespace magmas::ocp
