#pragma once
// The point-function kernels as they were before issue 14 (compile-time sizes
// NZ, NF: AutoDiffScalar<Matrix<double, NZ, 1>> for the Jacobian, the taped
// second-order adjoint with Matrix<double, NZ, 1> tangents), kept ONLY as the
// benchmark's reference for the size-generic path (point_function.hpp):
// bench_collocation.cpp measures both in the same run. Not a library API.
#include <Eigen/Core>
#include <memory>
#include <unsupported/Eigen/AutoDiff>
#include <vector>

#include "magmas/ocp/point_function.hpp"
#include "magmas/ocp/second_order_adjoint.hpp"

namespace magmas::ocp::bench {

/// Sweeps of a recorded tape with NZ inputs (nodes 0..NZ-1): Jacobian rows
/// (forward tangents) and the Hessian of w^T F (second-order adjoint).
/// Workspaces are kept between calls (no allocation once grown).
template <int NZ>
class FixedSecondOrderAdjoint {
 public:
  using Vec = Eigen::Matrix<double, NZ, 1>;

  /// Records `fn(z_ad)` on this object's tape; z (dim NZ) becomes nodes 0..NZ-1.
  template <typename Fn>
  void record(const double* z, Eigen::Matrix<AdjointScalar, NZ, 1>& z_ad, Fn&& fn) {
    tape_.nodes.clear();
    AdjointTape*& active = AdjointTape::active();
    AdjointTape* previous = active;
    active = &tape_;
    try {
      for (int i = 0; i < NZ; ++i) z_ad(i) = AdjointScalar::input(z[i]);
      fn();
    } catch (...) {
      active = previous;
      throw;
    }
    active = previous;
  }

  /// Forward sweep: tangents of every node.
  void forward() {
    const int nn = static_cast<int>(tape_.nodes.size());
    if (static_cast<int>(t_.size()) < nn) t_.resize(nn);
    for (int i = 0; i < NZ; ++i) t_[i] = Vec::Unit(i);
    for (int i = NZ; i < nn; ++i) {
      const AdjointNode& e = tape_.nodes[i];
      if (e.b >= 0)
        t_[i] = e.da * t_[e.a] + e.db * t_[e.b];
      else
        t_[i] = e.da * t_[e.a];
    }
  }
  /// Gradient of one recorded output (after forward()); zero for a constant.
  Vec gradient(const AdjointScalar& y) const { return y.index() >= 0 ? t_[y.index()] : Vec::Zero(); }

  /// Reverse sweep (after forward()) from abar(outputs[o]) = w[o]: H = d^2 (w^T F)/dz^2
  /// into H (NZ x NZ, column-major).
  template <int NF>
  void hessian(const Eigen::Matrix<AdjointScalar, NF, 1>& outputs, const double* w, double* H) {
    const int nn = static_cast<int>(tape_.nodes.size());
    abar_.assign(nn, 0.0);
    if (static_cast<int>(adot_.size()) < nn) adot_.resize(nn);
    for (int i = 0; i < nn; ++i) adot_[i].setZero();
    for (int o = 0; o < NF; ++o)
      if (outputs(o).index() >= 0) abar_[outputs(o).index()] += w[o];
    for (int i = nn - 1; i >= NZ; --i) {
      const double ab = abar_[i];
      const Vec& ad = adot_[i];
      const AdjointNode& e = tape_.nodes[i];
      if (ab == 0.0 && ad.isZero(0.0)) continue;  // does not reach the weighted outputs
      if (e.b >= 0) {
        abar_[e.a] += e.da * ab;
        abar_[e.b] += e.db * ab;
        adot_[e.a] += e.da * ad + ab * (e.daa * t_[e.a] + e.dab * t_[e.b]);
        adot_[e.b] += e.db * ad + ab * (e.dab * t_[e.a] + e.dbb * t_[e.b]);
      } else {
        abar_[e.a] += e.da * ab;
        adot_[e.a] += e.da * ad + (ab * e.daa) * t_[e.a];
      }
    }
    Eigen::Map<Eigen::Matrix<double, NZ, NZ>> Hm(H);
    for (int i = 0; i < NZ; ++i) Hm.col(i) = adot_[i];
  }

  int tape_size() const { return static_cast<int>(tape_.nodes.size()); }

 private:
  AdjointTape tape_;
  std::vector<Vec, Eigen::aligned_allocator<Vec>> t_, adot_;
  std::vector<double> abar_;
};

template <typename Functor, int NZ, int NF>
class FixedSizeAdPointFunction final : public PointFunction {
 public:
  using AD1 = Eigen::AutoDiffScalar<Eigen::Matrix<double, NZ, 1>>;
  using AD2 = Eigen::AutoDiffScalar<Eigen::Matrix<AD1, NZ, 1>>;

  /// nx: state dimension (nu = NZ - nx).
  FixedSizeAdPointFunction(Functor functor, int nx, HessianMethod method = HessianMethod::kSecondOrderAdjoint)
      : functor_(std::move(functor)), nx_(nx), method_(method) {}

  int nx() const override { return nx_; }
  int nu() const override { return NZ - nx_; }
  int nf() const override { return NF; }

  void eval(const double* z, double* F) override {
    zd_ = Eigen::Map<const Eigen::Matrix<double, NZ, 1>>(z);
    functor_(zd_, Fd_);
    Eigen::Map<Eigen::Matrix<double, NF, 1>> out(F);
    out = Fd_;
  }

  void jacobian(const double* z, double* F, double* J) override {
    for (int i = 0; i < NZ; ++i) z1_(i) = AD1(z[i], NZ, i);
    functor_(z1_, F1_);
    Eigen::Map<Eigen::Matrix<double, NF, NZ>> Jm(J);
    for (int o = 0; o < NF; ++o) {
      F[o] = F1_(o).value();
      Jm.row(o) = F1_(o).derivatives().transpose();
    }
  }

  void hessian(const double* z, const double* w, double* F, double* J, double* H) override {
    if (method_ == HessianMethod::kSecondOrderAdjoint) {
      adjoint_.record(z, za_, [&] { functor_(za_, Fa_); });
      adjoint_.forward();
      Eigen::Map<Eigen::Matrix<double, NF, NZ>> Jm(J);
      for (int o = 0; o < NF; ++o) {
        F[o] = Fa_(o).value();
        Jm.row(o) = adjoint_.gradient(Fa_(o)).transpose();
      }
      adjoint_.hessian(Fa_, w, H);
      return;
    }
    for (int i = 0; i < NZ; ++i) {
      z2_(i).value() = AD1(z[i], NZ, i);
      z2_(i).derivatives().setConstant(AD1(0.0, Eigen::Matrix<double, NZ, 1>::Zero()));
      z2_(i).derivatives()(i) = AD1(1.0, Eigen::Matrix<double, NZ, 1>::Zero());
    }
    functor_(z2_, F2_);
    Eigen::Map<Eigen::Matrix<double, NF, NZ>> Jm(J);
    Eigen::Map<Eigen::Matrix<double, NZ, NZ>> Hm(H);
    Hm.setZero();
    for (int o = 0; o < NF; ++o) {
      F[o] = F2_(o).value().value();
      Jm.row(o) = F2_(o).value().derivatives().transpose();
      if (w[o] == 0.0) continue;
      for (int i = 0; i < NZ; ++i) Hm.col(i) += w[o] * F2_(o).derivatives()(i).derivatives();
    }
  }

  std::unique_ptr<PointFunction> clone() const override {
    return std::make_unique<FixedSizeAdPointFunction>(functor_, nx_, method_);
  }

  Functor& functor() { return functor_; }
  HessianMethod hessian_method() const { return method_; }
  /// Nodes of the last second-order-adjoint recording (0 before the first).
  int tape_size() const { return adjoint_.tape_size(); }

 private:
  Functor functor_;
  int nx_;
  HessianMethod method_;
  FixedSecondOrderAdjoint<NZ> adjoint_;
  Eigen::Matrix<AdjointScalar, NZ, 1> za_;
  Eigen::Matrix<AdjointScalar, NF, 1> Fa_;
  Eigen::Matrix<double, NZ, 1> zd_;
  Eigen::Matrix<double, NF, 1> Fd_;
  Eigen::Matrix<AD1, NZ, 1> z1_;
  Eigen::Matrix<AD1, NF, 1> F1_;
  Eigen::Matrix<AD2, NZ, 1> z2_;
  Eigen::Matrix<AD2, NF, 1> F2_;
};

}  // namespace magmas::ocp::bench
