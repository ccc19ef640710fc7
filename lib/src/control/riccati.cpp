// Riccati equations and LQR: see magmas/control/riccati.hpp for the methods, references and the
// measurement that chose them. The CARE is SLICOT's SB02OD (slicot.hpp), the DARE the doubling
// algorithm below (SB02OD on request); the Lyapunov solver (SB03MD) is in lyapunov.cpp, the PBH
// test in stabilisability.cpp.
#include "magmas/control/riccati.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <limits>

#include "riccati_detail.hpp"
#include "magmas/control/slicot.hpp"
#include "magmas/core/error.hpp"

namespace magmas::control {

namespace {

using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;
using detail::dims;
using detail::require;

// Dimension, finiteness, symmetry and definiteness preconditions of an LQR problem.
void check_problem(const char* where, const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R) {
  const auto n = A.rows();
  require(n > 0 && A.cols() == n, where, "A must be square and non-empty, found " + dims(A));
  require(B.rows() == n && B.cols() > 0, where, "B must be " + std::to_string(n) + "xm with m >= 1, found " + dims(B));
  require(Q.rows() == n && Q.cols() == n, where, "Q must be " + std::to_string(n) + "x" + std::to_string(n) +
                                                     ", found " + dims(Q));
  require(R.rows() == B.cols() && R.cols() == B.cols(), where,
          "R must be " + std::to_string(B.cols()) + "x" + std::to_string(B.cols()) + ", found " + dims(R));
  require(A.allFinite() && B.allFinite() && Q.allFinite() && R.allFinite(), where,
          "A, B, Q and R must be finite (NaN or Inf found)");
  const double qn = std::max(1.0, Q.norm()), rn = std::max(1.0, R.norm());
  require((Q - Q.transpose()).norm() <= 1e-10 * qn, where, "Q must be symmetric");
  require((R - R.transpose()).norm() <= 1e-10 * rn, where, "R must be symmetric");
  const double qmin = Eigen::SelfAdjointEigenSolver<MatrixXd>(Q, Eigen::EigenvaluesOnly).eigenvalues()(0);
  require(qmin >= -1e-10 * qn, where, "Q must be positive semidefinite, its smallest eigenvalue is " + format_number(qmin, 6));
  const double rmin = Eigen::SelfAdjointEigenSolver<MatrixXd>(R, Eigen::EigenvaluesOnly).eigenvalues()(0);
  require(rmin > 0.0, where, "R must be positive definite, its smallest eigenvalue is " + format_number(rmin, 6));
}

MatrixXd sym(const MatrixXd& M) { return 0.5 * (M + M.transpose()); }

using detail::eigenvalues;

// Fills K-derived fields, the closed-loop eigenvalues and the final status check.
void finish(LqrResult& r, const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R, bool discrete) {
  r.closed_loop_eigenvalues = eigenvalues(A - B * r.K);
  double scale = 0.0;
  const double residual = discrete ? dare_residual(A, B, Q, R, r.P, &scale) : care_residual(A, B, Q, R, r.P, &scale);
  r.residual = residual / std::max(scale, std::numeric_limits<double>::min());
  double worst = discrete ? 0.0 : -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < r.closed_loop_eigenvalues.size(); ++i) {
    const auto z = r.closed_loop_eigenvalues(i);
    worst = std::max(worst, discrete ? std::abs(z) : z.real());
  }
  const bool stable = discrete ? worst < 1.0 : worst < 0.0;
  if (!stable) {
    r.status = RiccatiStatus::kNoStabilisingSolution;
    r.message = std::string("closed loop A - B K is not stable: ") +
                (discrete ? "spectral radius " : "spectral abscissa ") + format_number(worst, 6);
  } else if (!(r.residual <= 1e-6)) {
    r.status = RiccatiStatus::kNotConverged;
    r.message = "relative Riccati residual " + format_number(r.residual, 6) + " > 1e-6";
  } else {
    r.status = RiccatiStatus::kSuccess;
    r.message = "ok";
  }
}

// Newton-Kleinman steps from r.K. With `guard` (refinement of another method's P) an iterate is
// kept only if it reduces the CARE residual, so refinement can never make a solution worse.
void refine_newton_kleinman(LqrResult& r, const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q,
                            const MatrixXd& R, int steps, double tol, bool guard, int* done) {
  const Eigen::LLT<MatrixXd> Rllt(R);
  double res = r.P.size() ? care_residual(A, B, Q, R, r.P) : std::numeric_limits<double>::infinity();
  int k = 0;
  for (; k < steps; ++k) {
    const MatrixXd Ak = A - B * r.K;
    MatrixXd Pn;
    try {
      Pn = sym(solve_continuous_lyapunov(Ak, Q + r.K.transpose() * R * r.K));
    } catch (const NumericalError&) {
      break;  // A - B K lost stability or is on the boundary: keep the last iterate
    }
    const double resn = care_residual(A, B, Q, R, Pn);
    const double step = r.P.size() ? (Pn - r.P).norm() : std::numeric_limits<double>::infinity();
    if (guard && r.P.size() && !(resn <= res)) break;
    r.P = Pn;
    r.K = Rllt.solve(B.transpose() * r.P);
    res = resn;
    if (step <= tol * std::max(1.0, r.P.norm())) {
      ++k;
      break;
    }
  }
  if (done) *done = k;
}

}  // namespace

namespace detail {
VectorXcd eigenvalues(const MatrixXd& M) { return Eigen::EigenSolver<MatrixXd>(M, false).eigenvalues(); }
}  // namespace detail

const char* to_string(RiccatiStatus s) {
  switch (s) {
    case RiccatiStatus::kSuccess: return "success";
    case RiccatiStatus::kNotStabilisable: return "not_stabilisable";
    case RiccatiStatus::kNoStabilisingSolution: return "no_stabilising_solution";
    case RiccatiStatus::kNotConverged: return "not_converged";
  }
  return "unknown";
}

double care_residual(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R, const MatrixXd& P,
                     double* scale) {
  const MatrixXd BtP = B.transpose() * P;
  const MatrixXd AtP = A.transpose() * P, PSP = BtP.transpose() * R.llt().solve(BtP);
  if (scale) *scale = Q.norm() + 2.0 * AtP.norm() + PSP.norm();
  return (AtP + AtP.transpose() - PSP + Q).norm();
}

double dare_residual(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R, const MatrixXd& P,
                     double* scale) {
  const MatrixXd BtPA = B.transpose() * P * A;
  const MatrixXd S = R + B.transpose() * P * B;
  const MatrixXd AtPA = A.transpose() * P * A, F = BtPA.transpose() * S.ldlt().solve(BtPA);
  if (scale) *scale = Q.norm() + AtPA.norm() + P.norm() + F.norm();
  return (AtPA - P - F + Q).norm();
}

namespace {

// P by SLICOT's SB02OD (generalised Schur method on the extended pencil; riccati.hpp has the
// measurement). False, with the routine's INFO meaning as the message, when it finds no solution.
bool solve_by_sb02od(LqrResult& r, bool discrete, const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q,
                     const MatrixXd& R) {
  const slicot::RiccatiSolution s = slicot::sb02od(discrete, A, B, Q, R);
  r.iterations = 1;
  if (!s.outcome.ok()) {
    r.status = RiccatiStatus::kNoStabilisingSolution;
    r.message = s.outcome.message;
    return false;
  }
  r.P = s.X;
  return true;
}

LqrResult lqr_in_given_coordinates(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                                   const RiccatiOptions& options) {
  LqrResult r;
  std::string why;
  if (!is_stabilisable(A, B, false, options.pbh_tolerance, &why)) {
    r.status = RiccatiStatus::kNotStabilisable;
    r.message = "(A, B) is not stabilisable: " + why;
    return r;
  }
  if (!solve_by_sb02od(r, false, A, B, Q, R)) return r;
  const Eigen::LLT<MatrixXd> Rllt(R);
  r.K = Rllt.solve(B.transpose() * r.P);
  refine_newton_kleinman(r, A, B, Q, R, options.refinement_steps, options.tolerance, true, nullptr);
  finish(r, A, B, Q, R, false);
  return r;
}

}  // namespace

LqrResult newton_kleinman(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                          const MatrixXd& K0, const RiccatiOptions& options) {
  check_problem("newton_kleinman", A, B, Q, R);
  require(K0.rows() == B.cols() && K0.cols() == A.rows() && K0.allFinite(), "newton_kleinman",
          "K0 must be finite and " + std::to_string(B.cols()) + "x" + std::to_string(A.rows()) + ", found " + dims(K0));
  LqrResult r;
  const VectorXcd cl = eigenvalues(A - B * K0);
  const double abscissa = cl.real().maxCoeff();
  if (!(abscissa < 0.0)) {
    r.status = RiccatiStatus::kNoStabilisingSolution;
    r.message = "K0 does not stabilise A - B K0 (spectral abscissa " + format_number(abscissa, 6) + " >= 0)";
    return r;
  }
  r.K = K0;
  // Monotone (P_k decreasing) from a stabilising start (Kleinman 1968): no residual guard.
  refine_newton_kleinman(r, A, B, Q, R, options.max_iterations, options.tolerance, false, &r.iterations);
  if (r.P.size() == 0) {
    r.status = RiccatiStatus::kNotConverged;
    r.message = "Lyapunov step failed";
    return r;
  }
  finish(r, A, B, Q, R, false);
  return r;
}

namespace {

LqrResult dlqr_in_given_coordinates(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                                    const RiccatiOptions& options) {
  LqrResult r;
  std::string why;
  if (!is_stabilisable(A, B, true, options.pbh_tolerance, &why)) {
    r.status = RiccatiStatus::kNotStabilisable;
    r.message = "(A, B) is not stabilisable: " + why;
    return r;
  }
  if (options.dare_method == DareMethod::kSchur) {
    if (!solve_by_sb02od(r, true, A, B, Q, R)) return r;
    r.K = (R + B.transpose() * r.P * B).ldlt().solve(B.transpose() * r.P * A);
    finish(r, A, B, Q, R, true);
    return r;
  }
  const auto n = A.rows();
  const MatrixXd I = MatrixXd::Identity(n, n);
  // SDA: A_{k+1} = A_k W^-1 A_k, G_{k+1} = G_k + A_k W^-1 G_k A_k^T, H_{k+1} = H_k + A_k^T H_k W^-1 A_k,
  // W = I + G_k H_k; H_k -> P quadratically when (A, B) stabilisable and no unit-circle modes.
  MatrixXd Ak = A, Gk = sym(B * R.llt().solve(B.transpose())), Hk = Q;
  bool converged = false;
  for (r.iterations = 0; r.iterations < options.max_iterations; ++r.iterations) {
    const Eigen::PartialPivLU<MatrixXd> W(I + Gk * Hk);
    const MatrixXd WA = W.solve(Ak);
    const MatrixXd WG = W.solve(Gk);
    const MatrixXd Hn = sym(Hk + Ak.transpose() * Hk * WA);
    Gk = sym(Gk + Ak * WG * Ak.transpose());
    Ak = Ak * WA;
    const double step = (Hn - Hk).norm();
    Hk = Hn;
    if (!Hk.allFinite()) break;
    if (step <= options.tolerance * std::max(1.0, Hk.norm())) {
      converged = true;
      ++r.iterations;
      break;
    }
  }
  r.P = Hk;
  if (!converged) {
    r.status = RiccatiStatus::kNoStabilisingSolution;
    r.message = "the doubling iteration did not converge in " + std::to_string(options.max_iterations) +
                " steps: the symplectic pencil has eigenvalues on or near the unit circle";
    return r;
  }
  const MatrixXd S = R + B.transpose() * r.P * B;
  r.K = S.ldlt().solve(B.transpose() * r.P * A);
  finish(r, A, B, Q, R, true);
  return r;
}

// Symplectic balancing (after Benner 2000): x = D z with D = diag(d), d_i powers of two (an
// exact transformation), chosen by Parlett-Reinsch sweeps on the Hamiltonian
// [A, -G; -Q, -A^T], G = B R^-1 B^T, scaling each pair (i, n + i) by (d_i, 1 / d_i) so that
// the result is again a Hamiltonian, [D^-1 A D, -D^-1 G D^-1; -D Q D, -(D^-1 A D)^T].
// Why: a modal system's Hamiltonian has entries from 1 to omega_max^2 (and its Q, from an
// energy weight, as large), which the sign function's singularity test and the Newton
// steps cannot resolve from ~20 beam modes on.
VectorXd symplectic_balance(const MatrixXd& A, const MatrixXd& G, const MatrixXd& Q) {
  const auto n = A.rows();
  VectorXd d = VectorXd::Ones(n);
  MatrixXd Ab = A, Gb = G, Qb = Q;
  for (int sweep = 0; sweep < 200; ++sweep) {
    bool changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      // Grows with d_i: column i of A, row i of Q (= column n+i of the lower-left block's
      // transpose); shrinks: row i of A, row i of G. Diagonals excluded where unchanged.
      double c = Ab.col(i).lpNorm<1>() - std::abs(Ab(i, i)) + Qb.row(i).lpNorm<1>();
      double r = Ab.row(i).lpNorm<1>() - std::abs(Ab(i, i)) + Gb.row(i).lpNorm<1>();
      if (!(c > 0.0 && r > 0.0)) continue;
      const double s = c + r;
      double f = 1.0;
      while (c < r / 2.0) f *= 2.0, c *= 4.0;
      while (c >= r * 2.0) f /= 2.0, c /= 4.0;
      if ((c + r) / f < 0.95 * s) {
        changed = true;
        d(i) *= f;
        Ab.row(i) /= f;
        Ab.col(i) *= f;
        Gb.row(i) /= f;
        Gb.col(i) /= f;
        Qb.row(i) *= f;
        Qb.col(i) *= f;
      }
    }
    if (!changed) break;
  }
  return d;
}

// Both Riccati solvers run in the coordinates of symplectic_balance() and transform back,
// P = D^-1 P_b D^-1, K = K_b D^-1 (closed-loop eigenvalues are unchanged); the residual and
// the status are decided again in the caller's coordinates.
template <typename Solve>
LqrResult solve_balanced(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R, bool discrete,
                         Solve&& solve) {
  const VectorXd d = symplectic_balance(A, B * R.llt().solve(B.transpose()), Q);
  if ((d.array() == 1.0).all()) return solve(A, B, Q, R);
  const VectorXd dinv = d.cwiseInverse();
  const MatrixXd Ab = dinv.asDiagonal() * A * d.asDiagonal();
  const MatrixXd Bb = dinv.asDiagonal() * B;
  const MatrixXd Qb = d.asDiagonal() * Q * d.asDiagonal();
  LqrResult r = solve(Ab, Bb, Qb, R);
  if (r.P.size() == A.size()) r.P = sym(dinv.asDiagonal() * r.P * dinv.asDiagonal());
  if (r.K.rows() == B.cols() && r.K.cols() == A.rows()) r.K = r.K * dinv.asDiagonal();
  if (r.status == RiccatiStatus::kSuccess) finish(r, A, B, Q, R, discrete);
  return r;
}

}  // namespace

LqrResult lqr(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
              const RiccatiOptions& options) {
  check_problem("lqr", A, B, Q, R);
  return solve_balanced(A, B, Q, R, false, [&](const MatrixXd& a, const MatrixXd& b, const MatrixXd& q,
                                               const MatrixXd& r) { return lqr_in_given_coordinates(a, b, q, r, options); });
}

LqrResult dlqr(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
               const RiccatiOptions& options) {
  check_problem("dlqr", A, B, Q, R);
  return solve_balanced(A, B, Q, R, true, [&](const MatrixXd& a, const MatrixXd& b, const MatrixXd& q,
                                              const MatrixXd& r) { return dlqr_in_given_coordinates(a, b, q, r, options); });
}

}  // namespace magmas::control
