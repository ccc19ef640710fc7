// The SLICOT layer of magmas/control/slicot.hpp: Fortran prototypes, workspace, INFO -> Status.
#include "magmas/control/slicot.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <complex>
#include <cstddef>
#include <string>
#include <vector>

#include "riccati_detail.hpp"

// SLICOT 5.0 (Fortran 77, gfortran): every argument by reference; one hidden length per
// CHARACTER argument, appended in order, of type size_t (gfortran >= 8); LOGICAL is a 4-byte int.
// Checked against `nm -D libslicot.so.0` (lower case, one trailing underscore) and the routines'
// argument lists in the SLICOT documentation.
extern "C" {
void sb02od_(const char* dico, const char* jobb, const char* fact, const char* uplo, const char* jobl,
             const char* sort, const int* n, const int* m, const int* p, double* a, const int* lda, double* b,
             const int* ldb, double* q, const int* ldq, double* r, const int* ldr, double* l, const int* ldl,
             double* rcond, double* x, const int* ldx, double* alfar, double* alfai, double* beta, double* s,
             const int* lds, double* t, const int* ldt, double* u, const int* ldu, const double* tol, int* iwork,
             double* dwork, const int* ldwork, int* bwork, int* info, std::size_t dico_len, std::size_t jobb_len,
             std::size_t fact_len, std::size_t uplo_len, std::size_t jobl_len, std::size_t sort_len);

void sb03md_(const char* dico, const char* job, const char* fact, const char* trana, const int* n, double* a,
             const int* lda, double* u, const int* ldu, double* c, const int* ldc, double* scale, double* sep,
             double* ferr, double* wr, double* wi, int* iwork, double* dwork, const int* ldwork, int* info,
             std::size_t dico_len, std::size_t job_len, std::size_t fact_len, std::size_t trana_len);

void ab01nd_(const char* jobz, const int* n, const int* m, double* a, const int* lda, double* b, const int* ldb,
             int* ncont, int* indcon, int* nblk, double* z, const int* ldz, double* tau, const double* tol,
             int* iwork, double* dwork, const int* ldwork, int* info, std::size_t jobz_len);
}

namespace magmas::control::slicot {

namespace {

using detail::dims;
using detail::require;
using Eigen::MatrixXd;

int to_int(Eigen::Index i) { return static_cast<int>(i); }

// Headroom over the documented minimum: LAPACK's blocked QZ/QR inside use more if given it.
constexpr int kBlock = 64;

Outcome illegal(const char* routine, int info) {
  return {routine, info, Status::kIllegalArgument,
          std::string(routine) + ": argument " + std::to_string(-info) + " had an illegal value"};
}

Outcome sb02od_outcome(int info) {
  if (info < 0) return illegal("SB02OD", info);
  switch (info) {
    case 0: return {"SB02OD", 0, Status::kSuccess, "ok"};
    case 1: return {"SB02OD", 1, Status::kSingularPencil,
                    "SB02OD: the computed extended matrix pencil is singular, possibly due to rounding errors"};
    case 2: return {"SB02OD", 2, Status::kQzFailed, "SB02OD: the QZ (or QR) algorithm failed"};
    case 3: return {"SB02OD", 3, Status::kReorderingFailed, "SB02OD: reordering of the generalised eigenvalues failed"};
    case 4: return {"SB02OD", 4, Status::kStabilityLost,
                    "SB02OD: after reordering, round-off changed some complex eigenvalues so that the leading ones "
                    "no longer satisfy the stability condition (eigenvalues on or near the stability boundary)"};
    case 5: return {"SB02OD", 5, Status::kWrongDimension,
                    "SB02OD: the computed dimension of the stable deflating subspace is not N (eigenvalues on the "
                    "stability boundary: no stabilising solution)"};
    default: return {"SB02OD", info, Status::kSingularSolution,
                     "SB02OD: a singular matrix (U11) was met when computing the solution X"};
  }
}

}  // namespace

const char* to_string(Status s) {
  switch (s) {
    case Status::kSuccess: return "success";
    case Status::kIllegalArgument: return "illegal_argument";
    case Status::kSingularPencil: return "singular_pencil";
    case Status::kQzFailed: return "qz_failed";
    case Status::kReorderingFailed: return "reordering_failed";
    case Status::kStabilityLost: return "stability_lost";
    case Status::kWrongDimension: return "wrong_dimension";
    case Status::kSingularSolution: return "singular_solution";
    case Status::kSchurFailed: return "schur_failed";
    case Status::kNearlySingular: return "nearly_singular";
  }
  return "unknown";
}

RiccatiSolution sb02od(bool discrete, const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                       double tol) {
  const int n = to_int(A.rows()), m = to_int(B.cols());
  require(n >= 1 && A.cols() == n && B.rows() == n && m >= 1 && Q.rows() == n && Q.cols() == n && R.rows() == m &&
              R.cols() == m,
          "slicot::sb02od", "expected A nxn, B nxm, Q nxn, R mxm (n, m >= 1), found " + dims(A) + ", " + dims(B) +
                                ", " + dims(Q) + ", " + dims(R));
  require(A.allFinite() && B.allFinite() && Q.allFinite() && R.allFinite(), "slicot::sb02od",
          "A, B, Q and R must be finite");
  MatrixXd a = A, b = B, q = Q, r = R, l = MatrixXd::Zero(1, 1), x(n, n);
  const int nnm = 2 * n + m, nn = 2 * n, one = 1, p = 0;
  MatrixXd s(nnm, nnm), t(nnm, nn), u(nn, nn);
  std::vector<double> alfar(static_cast<std::size_t>(nn)), alfai(alfar.size()), beta(alfar.size());
  std::vector<int> iwork(static_cast<std::size_t>(std::max({1, m, nn})));
  std::vector<int> bwork(static_cast<std::size_t>(nn));
  const int ldwork = std::max({7 * (2 * n + 1) + 16, 16 * n, 2 * n + m, 3 * m, kBlock * nnm});
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  double rcond = 0.0;
  int info = 0;
  const char dico = discrete ? 'D' : 'C', jobb = 'B', fact = 'N', uplo = 'U', jobl = 'Z', sort = 'S';
  sb02od_(&dico, &jobb, &fact, &uplo, &jobl, &sort, &n, &m, &p, a.data(), &n, b.data(), &n, q.data(), &n, r.data(),
          &m, l.data(), &one, &rcond, x.data(), &n, alfar.data(), alfai.data(), beta.data(), s.data(), &nnm, t.data(),
          &nnm, u.data(), &nn, &tol, iwork.data(), dwork.data(), &ldwork, bwork.data(), &info, 1, 1, 1, 1, 1, 1);
  RiccatiSolution out;
  out.outcome = sb02od_outcome(info);
  out.rcond = rcond;
  if (info == 0) {
    out.X = 0.5 * (x + x.transpose());
    out.r_rcond = dwork[1];
    out.closed_loop_eigenvalues.resize(n);
    for (int i = 0; i < n; ++i)
      out.closed_loop_eigenvalues(i) = std::complex<double>(alfar[static_cast<std::size_t>(i)],
                                                            alfai[static_cast<std::size_t>(i)]) /
                                       beta[static_cast<std::size_t>(i)];
  }
  return out;
}

LyapunovSolution sb03md(bool discrete, const MatrixXd& A, const MatrixXd& C, bool estimate) {
  const int n = to_int(A.rows());
  require(n >= 1 && A.cols() == n && C.rows() == n && C.cols() == n, "slicot::sb03md",
          "expected A and C square of one size (n >= 1), found " + dims(A) + " and " + dims(C));
  require(A.allFinite() && C.allFinite(), "slicot::sb03md", "A and C must be finite");
  MatrixXd a = A, u(n, n), c = 0.5 * (C + C.transpose());
  std::vector<double> wr(static_cast<std::size_t>(n)), wi(wr.size());
  std::vector<int> iwork(static_cast<std::size_t>(estimate ? n * n : 1));
  const int nn = n * n;
  const int minimum = estimate ? (discrete ? 2 * nn + 2 * n : std::max(2 * nn, 3 * n)) : std::max(nn, 3 * n);
  const int ldwork = std::max({1, minimum, kBlock * n});
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  LyapunovSolution out;
  int info = 0;
  const char dico = discrete ? 'D' : 'C', job = estimate ? 'B' : 'X', fact = 'N', trana = 'N';
  sb03md_(&dico, &job, &fact, &trana, &n, a.data(), &n, u.data(), &n, c.data(), &n, &out.scale, &out.sep, &out.ferr,
          wr.data(), wi.data(), iwork.data(), dwork.data(), &ldwork, &info, 1, 1, 1, 1);
  out.outcome.routine = "SB03MD";
  out.outcome.info = info;
  if (info < 0) {
    out.outcome = illegal("SB03MD", info);
  } else if (info == 0) {
    out.outcome.message = "ok";
  } else if (info <= n) {
    out.outcome.status = Status::kSchurFailed;
    out.outcome.message = "SB03MD: the QR algorithm failed to compute all eigenvalues of A (DGEES, INFO = " +
                          std::to_string(info) + ")";
  } else {
    out.outcome.status = Status::kNearlySingular;
    out.outcome.message = discrete ? "SB03MD: A has almost reciprocal eigenvalues; perturbed values were used"
                                   : "SB03MD: A and -A^T have common or very close eigenvalues; perturbed values "
                                     "were used (no unique solution)";
  }
  if (info == 0 || info == n + 1) {
    out.X = 0.5 * (c + c.transpose());
    out.eigenvalues.resize(n);
    for (int i = 0; i < n; ++i)
      out.eigenvalues(i) = {wr[static_cast<std::size_t>(i)], wi[static_cast<std::size_t>(i)]};
  }
  return out;
}

StaircaseForm ab01nd(const MatrixXd& A, const MatrixXd& B, double tol) {
  const int n = to_int(A.rows()), m = to_int(B.cols());
  require(n >= 1 && A.cols() == n && B.rows() == n && m >= 1, "slicot::ab01nd",
          "expected A nxn and B nxm (n, m >= 1), found " + dims(A) + " and " + dims(B));
  require(A.allFinite() && B.allFinite(), "slicot::ab01nd", "A and B must be finite");
  StaircaseForm out;
  out.A = A;
  out.B = B;
  out.Z.resize(n, n);
  std::vector<int> nblk(static_cast<std::size_t>(n)), iwork(static_cast<std::size_t>(m));
  std::vector<double> tau(static_cast<std::size_t>(n));
  const int ldwork = std::max({1, n, 3 * m, kBlock * n});
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  int info = 0;
  const char jobz = 'I';
  ab01nd_(&jobz, &n, &m, out.A.data(), &n, out.B.data(), &n, &out.ncont, &out.indcon, nblk.data(), out.Z.data(), &n,
          tau.data(), &tol, iwork.data(), dwork.data(), &ldwork, &info, 1);
  if (info < 0) {
    out.outcome = illegal("AB01ND", info);
    return out;
  }
  out.outcome = {"AB01ND", 0, Status::kSuccess, "ok"};
  out.blocks.assign(nblk.begin(), nblk.begin() + out.indcon);
  return out;
}

}  // namespace magmas::control::slicot
