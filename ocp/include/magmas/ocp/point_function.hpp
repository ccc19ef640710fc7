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
/// AdPointFunction<Functor, NZ, NF> differentiates a functor templated on its
/// scalar: first derivatives with Eigen's AutoDiffScalar of fixed size NZ,
/// AD1 = AutoDiffScalar<Matrix<double, NZ, 1>>; second derivatives, by default
/// (HessianMethod::kSecondOrderAdjoint), by the taped forward-over-reverse sweep
/// of second_order_adjoint.hpp, which gets the Hessian of the ONE scalar w^T F
/// in O(NZ) flops per operation. HessianMethod::kForwardOverForward keeps the
/// nested AD2 = AutoDiffScalar<Matrix<AD1, NZ, 1>> (the full Hessian of every
/// output, O(NZ^2) per operation, ~10x slower on the MAGMaS point): an
/// independent second method for the tests. Fixed sizes: no heap allocation
/// inside the AD arithmetic (the tape grows once, then is reused).
///
/// Functor contract (S in {double, AD1, AD2, AdjointScalar}):
///     template <class S> void operator()(const Eigen::Matrix<S, NZ, 1>& z, Eigen::Matrix<S, NF, 1>& F);
/// (non-const allowed: the functor may own per-scalar workspaces). It must not
/// branch on values in a way that changes the derivative structure.
///
/// Not thread-safe (workspaces are members): one PointFunction per NLP.
#include <Eigen/Core>
#include <memory>
#include <unsupported/Eigen/AutoDiff>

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

template <typename Functor, int NZ, int NF>
class AdPointFunction final : public PointFunction {
 public:
  using AD1 = Eigen::AutoDiffScalar<Eigen::Matrix<double, NZ, 1>>;
  using AD2 = Eigen::AutoDiffScalar<Eigen::Matrix<AD1, NZ, 1>>;

  /// nx: state dimension (nu = NZ - nx).
  AdPointFunction(Functor functor, int nx, HessianMethod method = HessianMethod::kSecondOrderAdjoint)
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
    return std::make_unique<AdPointFunction>(functor_, nx_, method_);
  }

  Functor& functor() { return functor_; }
  HessianMethod hessian_method() const { return method_; }
  /// Nodes of the last second-order-adjoint recording (0 before the first).
  int tape_size() const { return adjoint_.tape_size(); }

 private:
  Functor functor_;
  int nx_;
  HessianMethod method_;
  SecondOrderAdjoint<NZ> adjoint_;
  Eigen::Matrix<AdjointScalar, NZ, 1> za_;
  Eigen::Matrix<AdjointScalar, NF, 1> Fa_;
  Eigen::Matrix<double, NZ, 1> zd_;
  Eigen::Matrix<double, NF, 1> Fd_;
  Eigen::Matrix<AD1, NZ, 1> z1_;
  Eigen::Matrix<AD1, NF, 1> F1_;
  Eigen::Matrix<AD2, NZ, 1> z2_;
  Eigen::Matrix<AD2, NF, 1> F2_;
};

}  // namespace magmas::ocp
