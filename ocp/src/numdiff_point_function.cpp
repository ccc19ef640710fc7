#include "magmas/ocp/numdiff_point_function.hpp"

#include <cmath>
#include <memory>
#include <utility>

namespace magmas::ocp {

NumDiffPointFunction::NumDiffPointFunction(std::unique_ptr<PointFunction> base, double step)
    : base_(std::move(base)), step_(step) {
  const int nz = base_->nz(), nf = base_->nf();
  z_.resize(nz);
  Fp_.resize(nf);
  Fm_.resize(nf);
}

void NumDiffPointFunction::jacobian(const double* z, double* F, double* J) {
  const int nz = base_->nz(), nf = base_->nf();
  base_->eval(z, F);
  z_ = Eigen::Map<const Eigen::VectorXd>(z, nz);
  Eigen::Map<Eigen::MatrixXd> Jm(J, nf, nz);
  for (int j = 0; j < nz; ++j) {
    const double h = step_ * std::max(1.0, std::abs(z[j]));
    const double zj = z_(j);
    z_(j) = zj + h;
    base_->eval(z_.data(), Fp_.data());
    z_(j) = zj - h;
    base_->eval(z_.data(), Fm_.data());
    z_(j) = zj;
    Jm.col(j) = (Fp_ - Fm_) / (2.0 * h);
  }
}

void NumDiffPointFunction::hessian(const double* z, const double* w, double* F, double* J, double* H) {
  // H of phi = w^T F by central second differences of phi itself (Nocedal &
  // Wright 2006, eq. 8.8 with central differences): 2 nz + 4 nz (nz - 1)/2
  // evaluations, the cheapest second-order-accurate FD Hessian, so that the
  // benchmark's baseline is a fair one (differencing FD Jacobians would cost
  // 2 nz (2 nz + 1) evaluations). Step eps^(1/4) ~ 1e-4 balances truncation
  // O(h^2) and roundoff O(eps / h^2).
  const int nz = base_->nz(), nf = base_->nf();
  jacobian(z, F, J);
  Eigen::Map<const Eigen::VectorXd> wv(w, nf);
  Eigen::Map<Eigen::MatrixXd> Hm(H, nz, nz);
  z_ = Eigen::Map<const Eigen::VectorXd>(z, nz);
  hs_.resize(nz);
  for (int j = 0; j < nz; ++j) hs_(j) = 1e-4 * std::max(1.0, std::abs(z[j]));
  auto phi = [&]() {
    base_->eval(z_.data(), Fp_.data());
    return wv.dot(Fp_);
  };
  const double phi0 = wv.dot(Eigen::Map<const Eigen::VectorXd>(F, nf));
  for (int i = 0; i < nz; ++i) {
    const double zi = z_(i), hi = hs_(i);
    z_(i) = zi + hi;
    const double pp = phi();
    z_(i) = zi - hi;
    const double pm = phi();
    z_(i) = zi;
    Hm(i, i) = (pp - 2.0 * phi0 + pm) / (hi * hi);
    for (int j = 0; j < i; ++j) {
      const double zj = z_(j), hj = hs_(j);
      double acc = 0.0;
      for (int si = -1; si <= 1; si += 2)
        for (int sj = -1; sj <= 1; sj += 2) {
          z_(i) = zi + si * hi;
          z_(j) = zj + sj * hj;
          acc += si * sj * phi();
        }
      z_(i) = zi;
      z_(j) = zj;
      Hm(i, j) = Hm(j, i) = acc / (4.0 * hi * hj);
    }
  }
}

}  // namespace magmas::ocp
