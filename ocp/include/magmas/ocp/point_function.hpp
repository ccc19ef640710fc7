#pragma once
/// \file point_function.hpp
/// The per-collocation-point function of a direct transcription and its exact
/// derivatives by forward-mode automatic differentiation.
///
/// Every nonlinear quantity of the transcription (collocation.hpp) depends on
/// ONE collocation point z = (x, u), dim nz = nx + nu:
///     F(z) = [ f(x, u)        (nx)  state derivative xdot = f(x, u)
///              l(x, u)        (1)   running-cost integrand
///              y(x, u)        (nf - nx - 1)  path outputs (tip pose, |thrust|^2, ...) ]
/// so the NLP Jacobian is assembled from the nf x nz blocks dF/dz and the
/// Hessian of the Lagrangian from the nz x nz blocks d^2 (w^T F)/dz^2, one per
/// point, with w a combination of the multipliers (Betts 2010, Sec. 4.6,
/// "sparse finite differences / per-point structure").
///
/// AdPointFunction<Functor> differentiates a functor templated on its scalar,
/// for sizes chosen at run time (nx, nu, nf from the model, no recompiling):
///  - Jacobian and, by default (HessianMethod::kSecondOrderAdjoint), Hessian by
///    ONE recording of the functor on AdjointScalar (second_order_adjoint.hpp)
///    and its sweeps: forward tangents give dF/dz, the taped forward-over-reverse
///    sweep gives the Hessian of the ONE scalar w^T F in O(nz) flops per
///    operation. The tangents are fixed-capacity vectors (AdjointSweeps::make:
///    capacity P >= nz, a multiple of 4 or 8), so the run-time size costs at most
///    P/nz more sweep flops than a compile-time size (nz = 15: 16/15). Measured
///    (tests/ocp/bench_collocation.cpp, BM_PointFunctionGeneric vs
///    BM_PointFunctionFixedSize, paper's size): see the README's benchmark table.
///  - HessianMethod::kForwardOverForward: nested forward AD (ForwardAD2, derivative
///    vectors of capacity 32: nz <= 32), the full Hessian of every output,
///    O(32^2) per operation (~30x slower): an independent second method for the tests.
/// No heap allocation on the default path once the tape has grown to the
/// function's size (first call).
///
/// Functor contract (S in {double, AdjointScalar, AD2}; z arrives sized nz, F sized nf):
///     template <class S> void operator()(const Eigen::Matrix<S, Eigen::Dynamic, 1>& z,
///                                        Eigen::Matrix<S, Eigen::Dynamic, 1>& F);
/// (non-const allowed: the functor may own per-scalar workspaces). It must not
/// branch on values in a way that changes the derivative structure.
///
/// Not thread-safe (workspaces are members): one PointFunction per NLP.
#include <Eigen/Core>
#include <memory>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/AutoDiff>
#include <vector>

#include "magmas/ocp/second_order_adjoint.hpp"

namespace magmas::ocp {

/// How AdPointFunction computes second derivatives (both exact).
enum class HessianMethod {
  kSecondOrderAdjoint,  ///< taped forward-over-reverse (default, fast)
  kForwardOverForward,  ///< nested forward AD (reference)
};

/// Abstract per-point function. Matrices are column-major raw buffers so that
/// the transcription can keep them in one preallocated block per point.
class PointFunction {
 public:
  virtual ~PointFunction() = default;
  virtual int nx() const = 0;  ///< state dimension
  virtual int nu() const = 0;  ///< control dimension
  virtual int nf() const = 0;  ///< outputs, >= nx + 1
  int nz() const { return nx() + nu(); }

  /// F(z): z dim nz, F dim nf.
  virtual void eval(const double* z, double* F) = 0;
  /// F(z) and J = dF/dz (nf x nz, column-major).
  virtual void jacobian(const double* z, double* F, double* J) = 0;
  /// F(z), J = dF/dz and H = sum_o w_o d^2 F_o / dz^2 (nz x nz, column-major, symmetric).
  virtual void hessian(const double* z, const double* w, double* F, double* J, double* H) = 0;
  /// A fresh copy (own workspaces), for a second NLP or a replay.
  virtual std::unique_ptr<PointFunction> clone() const = 0;
};

/// The scalars of HessianMethod::kForwardOverForward: derivative vectors of a
/// fixed capacity (entries nz..31 stay zero), so that constants carry full-size
/// zero derivatives (Eigen's heap-sized AutoDiffScalar gives constants EMPTY
/// derivatives, which nested AD mixes inconsistently). For nz <= 32 only.
inline constexpr int kForwardOverForwardCapacity = 32;
using ForwardAD1 = Eigen::AutoDiffScalar<Eigen::Matrix<double, kForwardOverForwardCapacity, 1>>;
using ForwardAD2 = Eigen::AutoDiffScalar<Eigen::Matrix<ForwardAD1, kForwardOverForwardCapacity, 1>>;

template <typename Functor>
class AdPointFunction final : public PointFunction {
 public:
  template <class S>
  using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
  using AD1 = ForwardAD1;
  using AD2 = ForwardAD2;

  /// nx states, nu controls (nz = nx + nu >= 1), nf >= nx + 1 outputs.
  AdPointFunction(Functor functor, int nx, int nu, int nf, HessianMethod method = HessianMethod::kSecondOrderAdjoint)
      : functor_(std::move(functor)), nx_(nx), nu_(nu), nf_(nf), method_(method),
        sweeps_(AdjointSweeps::make(nx + nu)), outputs_(nf), za_(nx + nu), Fa_(nf), zd_(nx + nu), Fd_(nf) {
    if (nx < 0 || nu < 0 || nf < nx + 1)
      throw std::logic_error("AdPointFunction: sizes nx = " + std::to_string(nx) + ", nu = " + std::to_string(nu) +
                             ", nf = " + std::to_string(nf) + " (expected nx, nu >= 0, nx + nu >= 1, nf >= nx + 1)");
  }

  int nx() const override { return nx_; }
  int nu() const override { return nu_; }
  int nf() const override { return nf_; }

  void eval(const double* z, double* F) override {
    zd_ = Eigen::Map<const Eigen::VectorXd>(z, nz());
    functor_(zd_, Fd_);
    Eigen::Map<Eigen::VectorXd>(F, nf_) = Fd_;
  }

  void jacobian(const double* z, double* F, double* J) override {
    record(z, F);
    sweeps_->forward(recording_);
    sweeps_->jacobian(outputs_.data(), nf_, J);
  }

  void hessian(const double* z, const double* w, double* F, double* J, double* H) override {
    if (method_ == HessianMethod::kSecondOrderAdjoint) {
      jacobian(z, F, J);
      sweeps_->hessian(recording_, outputs_.data(), w, nf_, H);
      return;
    }
    const int nz = this->nz();
    constexpr int C = kForwardOverForwardCapacity;
    if (nz > C)
      throw std::logic_error("AdPointFunction: HessianMethod::kForwardOverForward supports nz <= " +
                             std::to_string(C) + ", this function has nz = " + std::to_string(nz));
    using D1 = Eigen::Matrix<double, C, 1>;
    Vec<AD2> z2(nz), F2(nf_);
    for (int i = 0; i < nz; ++i) {
      z2(i).value() = AD1(z[i], D1::Unit(i));
      z2(i).derivatives().setConstant(AD1(0.0, D1::Zero()));
      z2(i).derivatives()(i) = AD1(1.0, D1::Zero());
    }
    functor_(z2, F2);
    Eigen::Map<Eigen::MatrixXd> Jm(J, nf_, nz), Hm(H, nz, nz);
    Hm.setZero();
    for (int o = 0; o < nf_; ++o) {
      F[o] = F2(o).value().value();
      Jm.row(o) = F2(o).value().derivatives().head(nz).transpose();
      if (w[o] == 0.0) continue;
      for (int i = 0; i < nz; ++i) Hm.col(i) += w[o] * F2(o).derivatives()(i).derivatives().head(nz);
    }
  }

  std::unique_ptr<PointFunction> clone() const override {
    return std::make_unique<AdPointFunction>(functor_, nx_, nu_, nf_, method_);
  }

  Functor& functor() { return functor_; }
  HessianMethod hessian_method() const { return method_; }
  /// Nodes of the last recording (0 before the first).
  int tape_size() const { return recording_.size(); }
  /// Tangent capacity of the sweeps (>= nz; AdjointSweeps::make).
  int tangent_capacity() const { return sweeps_->capacity(); }

 private:
  void record(const double* z, double* F) {
    recording_.record(z, nz(), za_, [&] { functor_(za_, Fa_); });
    for (int o = 0; o < nf_; ++o) {
      F[o] = Fa_(o).value();
      outputs_[o] = Fa_(o).index();
    }
  }

  Functor functor_;
  int nx_, nu_, nf_;
  HessianMethod method_;
  AdjointRecording recording_;
  std::unique_ptr<AdjointSweeps> sweeps_;
  std::vector<int> outputs_;
  Vec<AdjointScalar> za_, Fa_;
  Eigen::VectorXd zd_, Fd_;
};

}  // namespace magmas::ocp
