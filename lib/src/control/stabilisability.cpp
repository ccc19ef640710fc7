// PBH (Hautus) test, balancing and the stabilisability test of magmas/control/riccati.hpp and
// linear_system.hpp. A unit of its own for build time (JacobiSVD<MatrixXcd>): see
// riccati_detail.hpp.
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <complex>
#include <numeric>
#include <string>

#include "riccati_detail.hpp"
#include "magmas/control/linear_system.hpp"
#include "magmas/control/riccati.hpp"

namespace magmas::control {

using detail::dims;
using detail::eigenvalues;
using detail::format_complex;
using detail::require;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;

Balanced balance(const MatrixXd& A) {
  const auto n = A.rows();
  require(A.cols() == n, "balance", "A must be square, found " + dims(A));
  require(A.allFinite(), "balance", "A must be finite (NaN or Inf found)");
  Balanced b{A, VectorXd::Ones(n)};
  constexpr double radix = 2.0, radix2 = radix * radix;
  // Each sweep scales every index whose row and column norms differ by more than the
  // radix; the loop ends when a sweep changes nothing (at most a few dozen sweeps, as
  // each scaling lowers the sum of the norms by >= 5 %).
  for (int sweep = 0; sweep < 200; ++sweep) {
    bool changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      double c = b.A.col(i).lpNorm<1>() - std::abs(b.A(i, i));
      double r = b.A.row(i).lpNorm<1>() - std::abs(b.A(i, i));
      if (!(c > 0.0 && r > 0.0)) continue;
      const double s = c + r;
      double f = 1.0;
      while (c < r / radix) f *= radix, c *= radix2;
      while (c >= r * radix) f /= radix, c /= radix2;
      if ((c + r) / f < 0.95 * s) {
        changed = true;
        b.d(i) *= f;
        b.A.row(i) /= f;
        b.A.col(i) *= f;
      }
    }
    if (!changed) break;
  }
  return b;
}

std::vector<PbhEigenvalue> pbh_test(const MatrixXd& A, const MatrixXd& B, double input_threshold,
                                    double cluster_tolerance) {
  const auto n = A.rows();
  require(n >= 1 && A.cols() == n && B.rows() == n, "pbh_test",
          "A must be nxn (n >= 1) and B nxm, found " + dims(A) + ", " + dims(B));
  require(A.allFinite() && B.allFinite(), "pbh_test", "A and B must be finite (NaN or Inf found)");
  require(input_threshold >= 0.0 && cluster_tolerance >= 0.0, "pbh_test",
          "input_threshold = " + format_number(input_threshold, 6) + " and cluster_tolerance = " + format_number(cluster_tolerance, 6) +
              ", expected both >= 0");
  const VectorXcd lam = eigenvalues(A);
  const double scale = std::max(1.0, lam.cwiseAbs().maxCoeff());
  // Clusters: single linkage over the eigenvalues (n is small: O(n^2) is nothing).
  std::vector<int> cluster(static_cast<std::size_t>(n));
  std::iota(cluster.begin(), cluster.end(), 0);
  auto root = [&](int i) {
    while (cluster[static_cast<std::size_t>(i)] != i) i = cluster[static_cast<std::size_t>(i)];
    return i;
  };
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = i + 1; j < n; ++j)
      if (std::abs(lam(i) - lam(j)) <= cluster_tolerance * scale)
        cluster[static_cast<std::size_t>(root(static_cast<int>(j)))] = root(static_cast<int>(i));
  const double a_norm = A.norm();
  std::vector<PbhEigenvalue> out;
  MatrixXcd M(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (root(static_cast<int>(i)) != i) continue;
    PbhEigenvalue e;
    std::complex<double> sum = 0.0;
    int count = 0;
    for (Eigen::Index j = 0; j < n; ++j)
      if (root(static_cast<int>(j)) == i) sum += lam(j), ++count;
    e.lambda = sum / static_cast<double>(count);
    e.multiplicity = count;
    double radius = 0.0;
    for (Eigen::Index j = 0; j < n; ++j)
      if (root(static_cast<int>(j)) == i) radius = std::max(radius, std::abs(lam(j) - e.lambda));
    // The left (near-)null space W of A - lambda I: its left singular vectors whose singular
    // values are at the level of the cluster's spread and of round-off. At least one (lambda
    // is an eigenvalue), at most the cluster's multiplicity.
    M = A.cast<std::complex<double>>();
    M.diagonal().array() -= e.lambda;
    const Eigen::JacobiSVD<MatrixXcd> svd(M, Eigen::ComputeFullU);
    const VectorXd sa = svd.singularValues();
    const double a_threshold = 2.0 * radius + 1e-10 * std::max(1.0, a_norm);
    int d = 1;
    while (d < count && sa(n - 1 - d) <= a_threshold) ++d;
    // The inputs seen from those directions: W^H B (d x k); each direction it cannot reach
    // (a singular value <= input_threshold, or d > k) is an uncontrollable one.
    const MatrixXcd P = svd.matrixU().rightCols(d).adjoint() * B.cast<std::complex<double>>();
    const VectorXd sp = Eigen::JacobiSVD<MatrixXcd>(P).singularValues();
    int reached = 0;
    for (Eigen::Index j = 0; j < sp.size(); ++j) reached += sp(j) > input_threshold;
    e.uncontrollable = d - reached;
    e.sigma_min = sp.size() >= d ? sp(d - 1) : 0.0;
    out.push_back(e);
  }
  return out;
}

bool is_stabilisable(const MatrixXd& A, const MatrixXd& B, bool discrete_time, double pbh_tolerance,
                     std::string* why) {
  const auto n = A.rows();
  require(A.cols() == n && B.rows() == n, "is_stabilisable", "A must be nxn and B nxm, found " + dims(A) + ", " +
                                                                 dims(B));
  // Balanced coordinates (balance()), and the input measured against its own size: a
  // direction of an eigenvalue is unreachable when |w^H B| <= pbh_tolerance * ||B|| (w a unit
  // left eigenvector). A threshold relative to ||[A B]|| instead mixes units and, for a
  // modal system, declares the well-actuated high modes of a 10-mode beam uncontrollable.
  const Balanced bal = balance(A);
  const MatrixXd Bb = bal.d.cwiseInverse().asDiagonal() * B;
  const double b_norm = Bb.norm();
  const double scale = bal.A.norm();
  for (const PbhEigenvalue& e : pbh_test(bal.A, Bb, pbh_tolerance * b_norm, 0.0)) {
    const bool unstable = discrete_time ? std::abs(e.lambda) >= 1.0 - 1e-12
                                        : e.lambda.real() >= -1e-12 * std::max(1.0, scale);
    if (!unstable || e.uncontrollable == 0) continue;
    if (why)
      *why = "eigenvalue " + format_complex(e.lambda) + " of A is not stable and not controllable (PBH in balanced "
             "coordinates: |w^H B| = " + format_number(e.sigma_min, 6) + " <= " + format_number(pbh_tolerance, 6) + " * ||B||, w its unit "
             "left eigenvector)";
    return false;
  }
  return true;
}

}  // namespace magmas::control
