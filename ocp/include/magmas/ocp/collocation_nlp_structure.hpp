#pragma once
/// \file collocation_nlp_structure.hpp
/// The NLP of a direct collocation (collocation.hpp): sizes, the sparsity patterns
/// of the constraint Jacobian and of the Hessian of the Lagrangian, and the raw
/// evaluations.
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "magmas/ocp/collocation.hpp"
#include "magmas/ocp/point_function.hpp"

namespace magmas::ocp {

/// Structure of the NLP, exposed for tests: sizes, the sparsity patterns, and
/// the raw TNLP-style evaluations (used to check derivatives by finite differences).
class CollocationNlpStructure {
 public:
  CollocationNlpStructure(const CollocationProblem& problem, const PointFunction& f);
  ~CollocationNlpStructure();
  CollocationNlpStructure(const CollocationNlpStructure&) = delete;
  CollocationNlpStructure& operator=(const CollocationNlpStructure&) = delete;

  int variables() const;
  int constraints() const;
  int jacobian_nonzeros() const;
  int hessian_nonzeros() const;  ///< lower triangle
  const std::vector<int>& jacobian_rows() const;
  const std::vector<int>& jacobian_cols() const;
  const std::vector<int>& hessian_rows() const;
  const std::vector<int>& hessian_cols() const;

  double objective(const Eigen::VectorXd& w);
  Eigen::VectorXd objective_gradient(const Eigen::VectorXd& w);
  Eigen::VectorXd constraint_values(const Eigen::VectorXd& w);
  Eigen::VectorXd jacobian_values(const Eigen::VectorXd& w);  ///< in pattern order
  Eigen::VectorXd hessian_values(const Eigen::VectorXd& w, double sigma, const Eigen::VectorXd& lambda);
  /// Packs a guess into the decision vector.
  Eigen::VectorXd pack(const CollocationGuess& guess) const;

  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace magmas::ocp
