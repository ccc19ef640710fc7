#pragma once
/// \file slicot.hpp
/// A thin, typed layer over the SLICOT routines (Fortran 77, Debian `libslicot-dev`, version
/// 5.0) that the control numerics stand on: the Riccati equations of the LQR (19) and of the
/// MPC terminal cost, the Lyapunov equation of the Newton-Kleinman step, and the
/// controllability staircase of (16).
///
/// Contract of every function: dense column-major Eigen inputs (copied: SLICOT overwrites its
/// arguments), real, finite; dimensions as documented (a mismatch throws
/// magmas::NumericalError before SLICOT is called). Numerical outcomes are not exceptions: the
/// result carries the routine's INFO, a Status naming the routine's own meaning of that INFO,
/// and a message. The Fortran prototypes are private to lib/src/control/slicot.cpp (every
/// argument by pointer, the hidden CHARACTER lengths as size_t at the end, gfortran >= 8).
/// Workspace: the Debian 12 build of SLICOT 5.0 (2010) predates LDWORK = -1 queries for
/// these routines, so DWORK is sized by each routine's documented minimum formula, with
/// headroom for blocked LAPACK calls (see slicot.cpp). These functions allocate (design time).
#include <Eigen/Core>
#include <string>
#include <vector>

namespace magmas::control::slicot {

enum class Status {
  kSuccess,            ///< INFO = 0
  kIllegalArgument,    ///< INFO < 0: argument -INFO had an illegal value (a bug of this layer)
  kSingularPencil,     ///< SB02OD INFO = 1: the extended matrix pencil is singular
  kQzFailed,           ///< SB02OD INFO = 2: the QZ (or QR) algorithm failed
  kReorderingFailed,   ///< SB02OD INFO = 3: reordering of the generalised eigenvalues failed
  kStabilityLost,      ///< SB02OD INFO = 4: after reordering, round-off moved eigenvalues across the boundary
  kWrongDimension,     ///< SB02OD INFO = 5: the computed stable subspace does not have dimension N
  kSingularSolution,   ///< SB02OD INFO = 6: U11 singular, X = U21 U11^-1 not computable
  kSchurFailed,        ///< SB03MD 0 < INFO <= N: the QR algorithm (DGEES) failed
  kNearlySingular,     ///< SB03MD INFO = N + 1: A and -A^T (continuous) have common or close eigenvalues;
                       ///< perturbed values were used, the solution is not unique / not accurate
};

const char* to_string(Status s);

/// Common part of every result: the routine, its INFO, the status it means, and a message.
struct Outcome {
  std::string routine;  ///< "SB02OD", "SB03MD", "AB01ND"
  int info = 0;
  Status status = Status::kSuccess;
  std::string message;  ///< "ok" or the routine's meaning of INFO
  bool ok() const { return status == Status::kSuccess; }
};

/// SB02OD, generalised Schur method (Van Dooren 1981) on the extended (2n + m) pencil, JOBB = 'B',
/// FACT = 'N', JOBL = 'Z' (no cross term), SORT = 'S' (the stabilising solution):
///   continuous:  Q + A^T X + X A - X B R^-1 B^T X = 0,                      (CARE, LQR (19))
///   discrete:    X = A^T X A - A^T X B (R + B^T X B)^-1 B^T X A + Q.        (DARE)
/// A: n x n, B: n x m, Q: n x n symmetric, R: m x m symmetric (R need not be well conditioned:
/// the pencil is compressed by a QR of [R; B], rcond of that factor in `r_rcond`).
struct RiccatiSolution {
  Outcome outcome;
  Eigen::MatrixXd X;                         ///< n x n, symmetrised; empty unless outcome.ok()
  Eigen::VectorXcd closed_loop_eigenvalues;  ///< the n stable generalised eigenvalues (alpha / beta)
  double rcond = 0.0;    ///< reciprocal condition number of U11 (accuracy of X = U21 U11^-1)
  double r_rcond = 0.0;  ///< reciprocal condition number of the compressed R factor (DWORK(2))
};
RiccatiSolution sb02od(bool discrete, const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                       const Eigen::MatrixXd& R, double tol = 0.0);

/// SB03MD (Bartels-Stewart on the real Schur form, Hammarling's notation), JOB = 'X' or 'B',
/// FACT = 'N', TRANA = 'N':
///   continuous:  A^T X + X A = scale C,      discrete:  A^T X A - X = scale C.
/// A: n x n, C: n x n symmetric. scale <= 1 is chosen by SLICOT to avoid overflow (X is returned
/// as computed: the solution of the equation with right-hand side scale * C).
/// With `estimate`, JOB = 'B': also the separation sep(A, -A^T) and a forward error bound.
struct LyapunovSolution {
  Outcome outcome;
  Eigen::MatrixXd X;   ///< n x n, symmetric; also set for kNearlySingular (perturbed solve)
  double scale = 1.0;
  double sep = 0.0;    ///< only with estimate
  double ferr = 0.0;   ///< only with estimate: bound on ||X - X_true||_F / ||X_true||_F
  Eigen::VectorXcd eigenvalues;  ///< of A (WR + i WI), dim n; set when X is
};
LyapunovSolution sb03md(bool discrete, const Eigen::MatrixXd& A, const Eigen::MatrixXd& C, bool estimate = false);

/// AB01ND: orthogonal controllability staircase form (Konstantinov, Petkov & Christov 1981;
/// Paige 1981) of (A, B), A: n x n, B: n x m. Z^T A Z = [Ac, *; 0, Au], Z^T B = [Bc; 0] with Ac
/// upper block Hessenberg whose sub-diagonal blocks have full row rank: `ncont` = dim of the
/// controllable subspace = rank [B, A B, ..., A^(n-1) B], decided by rank-revealing QRs with
/// relative tolerance `tol` (<= 0: SLICOT's default n^2 eps). The first block's rank is relative
/// to ||B||_F, the following ones to ||A||_F: scale A and B first (energy coordinates,
/// balancing) as for any rank decision.
struct StaircaseForm {
  Outcome outcome;
  int ncont = 0;            ///< order of the controllable part
  int indcon = 0;           ///< controllability index
  std::vector<int> blocks;  ///< orders of Ac's diagonal blocks (indcon entries)
  Eigen::MatrixXd A;        ///< Z^T A Z, n x n
  Eigen::MatrixXd B;        ///< Z^T B, n x m
  Eigen::MatrixXd Z;        ///< orthogonal, n x n
};
StaircaseForm ab01nd(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double tol = 0.0);

}  // namespace magmas::control::slicot
