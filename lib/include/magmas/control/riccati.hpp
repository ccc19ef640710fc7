#pragma once
/// \file riccati.hpp
/// Algebraic Riccati equations and linear-quadratic regulators: the LQR of the
/// paper's vibration suppression (Sec. IV-C, eq. (19)) and the terminal cost of
/// the linear MPC.
///
/// Convention (docs/paper-corrections.md C14): the feedback is u = -K x. The paper's eq. (19) writes
/// lambda_ar = K_LQR x + feedforward; with this library K_LQR = -K.
///
/// Continuous time (CARE), for x' = A x + B u and cost int x^T Q x + u^T R u dt:
///     A^T P + P A - P B R^-1 B^T P + Q = 0,     K = R^-1 B^T P.
/// Discrete time (DARE), for x+ = A x + B u and cost sum x^T Q x + u^T R u:
///     A^T P A - P - A^T P B (R + B^T P B)^-1 B^T P A + Q = 0,
///     K = (R + B^T P B)^-1 B^T P A.
/// P is the stabilising solution (A - B K Hurwitz, resp. Schur stable).
///
/// Methods (all dense; for the small systems of this project, n <= ~60). Chosen by the measurement
/// on the battery of systems (m = 1..20 modes, EI x 1 and x 100, a robot on a node;
/// tests/control/test_control_numerics.cpp prints the table; README "Control numerics"):
///  - CARE: SLICOT SB02OD (slicot.hpp), the generalised Schur method on the extended pencil
///    (Van Dooren 1981), then at most `refinement_steps` Newton-Kleinman steps (Kleinman 1968),
///    each kept only if it lowers the residual. Measured relative residual <= 3.9e-12 on the
///    battery (SB02OD alone <= 2.5e-11), equal to the former hand-written matrix-sign-function
///    solver (<= 5.5e-12) at equal time, so the sign function and the Hamiltonian-eigenvector
///    solver were deleted (commit bd1841e has them and the side-by-side table).
///  - CARE, newton_kleinman(): Newton's method from a given stabilising gain.
///  - DARE: HAND-WRITTEN, kept because measured better: the structure-preserving doubling
///    algorithm (SDA; Chu, Fan, Lin & Wang 2004), quadratically convergent and free of A^-1.
///    On the battery's MPC terminal cost (ZOH at 100 Hz) its relative residual is <= 1.6e-15
///    against SB02OD's <= 2.4e-14, in 10-30 % less time; gains agree to <= 1.5e-9 (relative).
///    DareMethod::kSchur selects SB02OD (the independent second method of the tests).
/// Both Riccati solvers run in exactly (powers of two) symplectically balanced coordinates.
/// Lyapunov sub-problems: SLICOT SB03MD (Bartels-Stewart on the real Schur form); measured
/// residual <= 3.5e-8 where the former complex-Schur solver reached 0.95 (EI x 100, m = 20).
///
/// Status, not exceptions, for numerical outcomes: a non-stabilisable (A, B)
/// (PBH test), no stabilising solution, or no convergence is a status with a
/// message. Misuse (wrong dimensions, NaN, R not symmetric positive definite,
/// Q not symmetric positive semidefinite) throws magmas::NumericalError.
/// These routines allocate: they are design-time, not hot-path, functions.
#include <Eigen/Core>
#include <string>

namespace magmas::control {

enum class RiccatiStatus {
  kSuccess,                 ///< P stabilising, residual small
  kNotStabilisable,         ///< (A, B) has an uncontrollable mode that is not stable (PBH)
  kNoStabilisingSolution,   ///< the Hamiltonian/symplectic pencil has eigenvalues on the stability boundary
  kNotConverged,            ///< iteration limit reached
};

const char* to_string(RiccatiStatus s);

/// The DARE method: kDoubling (SDA, hand-written, the default: measured better) or kSchur (SLICOT SB02OD).
enum class DareMethod { kDoubling, kSchur };

struct RiccatiOptions {
  DareMethod dare_method = DareMethod::kDoubling;
  /// Newton-Kleinman refinement steps after SB02OD (0 = none). Each
  /// step is one Lyapunov solve; the refinement stops early once converged.
  int refinement_steps = 3;
  int max_iterations = 100;  ///< SDA / Newton-Kleinman iterations
  double tolerance = 1e-13;  ///< relative step size at which an iteration stops
  /// Relative tolerance of the PBH test: a mode lambda with Re >= 0 (|lambda| >= 1)
  /// is uncontrollable when sigma_min([A - lambda I, B]) <= pbh_tolerance * ||[A B]||.
  double pbh_tolerance = 1e-10;
};

/// Result of lqr()/dlqr()/newton_kleinman(). On any status other than kSuccess,
/// K and P hold the last iterate (possibly empty) and must not be used.
struct LqrResult {
  Eigen::MatrixXd K;  ///< gain, m x n, u = -K x
  Eigen::MatrixXd P;  ///< stabilising solution, n x n, symmetric
  Eigen::VectorXcd closed_loop_eigenvalues;  ///< eig(A - B K), dim n
  RiccatiStatus status = RiccatiStatus::kNotConverged;
  std::string message;
  /// Relative residual ||Riccati(P)||_F / (sum of the Frobenius norms of its terms),
  /// e.g. ||Res|| / (||Q|| + 2||A^T P|| + ||P B R^-1 B^T P||) for the CARE; success needs <= 1e-6.
  double residual = 0.0;
  int iterations = 0;     ///< of the main method (1 for SB02OD; SDA / Newton iterations)
  bool ok() const { return status == RiccatiStatus::kSuccess; }
};

/// Continuous-time LQR (CARE). A: n x n, B: n x m, Q: n x n sym. PSD, R: m x m sym. PD.
LqrResult lqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
              const Eigen::MatrixXd& R, const RiccatiOptions& options = {});

/// Continuous-time Newton-Kleinman iteration from a gain K0 (m x n) with
/// A - B K0 Hurwitz (else status kNoStabilisingSolution, message names the
/// closed-loop abscissa). Converges quadratically to the stabilising P.
LqrResult newton_kleinman(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                          const Eigen::MatrixXd& R, const Eigen::MatrixXd& K0, const RiccatiOptions& options = {});

/// Discrete-time LQR (DARE) by options.dare_method (default the doubling algorithm). Same dimensions as lqr().
LqrResult dlqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
               const Eigen::MatrixXd& R, const RiccatiOptions& options = {});

/// ||A^T P + P A - P B R^-1 B^T P + Q||_F (absolute); `scale` (if given) receives the sum of
/// the Frobenius norms of the terms, the natural denominator of a relative residual.
double care_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R, const Eigen::MatrixXd& P, double* scale = nullptr);
/// ||A^T P A - P - A^T P B (R + B^T P B)^-1 B^T P A + Q||_F (absolute); `scale` as for care_residual.
double dare_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R, const Eigen::MatrixXd& P, double* scale = nullptr);

/// X solving the continuous Lyapunov equation A^T X + X A + C = 0 (n x n), by SLICOT SB03MD.
/// Throws NumericalError if A and -A^T share an eigenvalue (no unique solution),
/// i.e. if lambda_i + conj(lambda_j) ~ 0 for some pair. C symmetric gives X symmetric.
Eigen::MatrixXd solve_continuous_lyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C);

/// PBH stabilisability of (A, B): every eigenvalue with Re >= 0 (continuous)
/// or |lambda| >= 1 (discrete) is controllable. On failure `why` (if given)
/// names the offending eigenvalue and its PBH singular value.
bool is_stabilisable(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, bool discrete_time,
                     double pbh_tolerance = 1e-10, std::string* why = nullptr);

}  // namespace magmas::control
