#pragma once
/// \file numdiff_point_function.hpp
/// A PointFunction (point_function.hpp) differentiated by central finite differences.
#include <Eigen/Core>
#include <memory>

#include "magmas/ocp/point_function.hpp"

namespace magmas::ocp {

/// Finite-difference twin (the benchmark's baseline and the tests' reference):
/// central differences of eval() for J (step h_j = 1e-6 max(1, |z_j|), 2 nz
/// evaluations) and central second differences of w^T F for H (step
/// 1e-4 max(1, |z_j|), 2 nz^2 evaluations). Wraps any PointFunction. It uses the
/// per-point block structure like the exact path, so it is the strongest FD
/// baseline (Ipopt's own jacobian_approximation finite-difference-values
/// perturbs the whole decision vector instead and has no FD Hessian).
class NumDiffPointFunction final : public PointFunction {
 public:
  explicit NumDiffPointFunction(std::unique_ptr<PointFunction> base, double step = 1e-6);
  int nx() const override { return base_->nx(); }
  int nu() const override { return base_->nu(); }
  int nf() const override { return base_->nf(); }
  void eval(const double* z, double* F) override { base_->eval(z, F); }
  void jacobian(const double* z, double* F, double* J) override;
  void hessian(const double* z, const double* w, double* F, double* J, double* H) override;
  std::unique_ptr<PointFunction> clone() const override {
    return std::make_unique<NumDiffPointFunction>(base_->clone(), step_);
  }

 private:
  std::unique_ptr<PointFunction> base_;
  double step_;
  Eigen::VectorXd z_, Fp_, Fm_, hs_;
};

}  // namespace magmas::ocp
