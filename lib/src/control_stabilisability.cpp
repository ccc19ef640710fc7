// PBH stabilisability test of magmas/control/riccati.hpp. A unit of its own for build time
// (JacobiSVD<MatrixXcd>): see control_riccati_detail.hpp.
#include <Eigen/SVD>
#include <cmath>
#include <complex>
#include <string>

#include "control_riccati_detail.hpp"
#include "magmas/control/riccati.hpp"

namespace magmas::control {

using detail::dims;
using detail::eigenvalues;
using detail::num;
using detail::require;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;

bool is_stabilisable(const MatrixXd& A, const MatrixXd& B, bool discrete_time, double pbh_tolerance,
                     std::string* why) {
  const auto n = A.rows();
  require(A.cols() == n && B.rows() == n, "is_stabilisable", "A must be nxn and B nxm, found " + dims(A) + ", " +
                                                                 dims(B));
  MatrixXd AB(n, n + B.cols());
  AB << A, B;
  const double scale = AB.norm();
  const VectorXcd lam = eigenvalues(A);
  MatrixXcd M(n, n + B.cols());
  for (Eigen::Index i = 0; i < n; ++i) {
    const bool unstable = discrete_time ? std::abs(lam(i)) >= 1.0 - 1e-12 : lam(i).real() >= -1e-12 * std::max(1.0, scale);
    if (!unstable) continue;
    M = AB.cast<std::complex<double>>();
    M.leftCols(n).diagonal().array() -= lam(i);
    const Eigen::JacobiSVD<MatrixXcd> svd(M);
    const double smin = svd.singularValues()(n - 1);
    if (!(smin > pbh_tolerance * scale)) {
      if (why)
        *why = "eigenvalue " + num(lam(i)) + " of A is not stable and not controllable (PBH: sigma_min[A - lambda I, B] = " +
               num(smin) + " <= " + num(pbh_tolerance) + " * ||[A B]||)";
      return false;
    }
  }
  return true;
}

}  // namespace magmas::control
