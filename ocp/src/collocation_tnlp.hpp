#pragma once
// The collocation NLP (collocation_nlp_impl.hpp) as an Ipopt TNLP: sizes,
// bounds, starting point (projected into the bounds; multipliers on a warm
// start), evaluations guarded against model exceptions, and the final point.
// Internal to solve_collocation (collocation.cpp). Not installed.
#include <functional>
#include <Eigen/Core>
#include <algorithm>
#include <exception>
#include <string>
#include <utility>

#include <IpTNLP.hpp>
#include "collocation_nlp_impl.hpp"
#include "magmas/ocp/collocation.hpp"

namespace magmas::ocp::detail {

using Ipopt::Index;
using Ipopt::Number;

class CollocationTnlp : public Ipopt::TNLP {
 public:
  CollocationTnlp(CollocationNlpStructure::Impl& s, Eigen::VectorXd w0, const CollocationGuess& guess, bool warm)
      : s_(s), w0_(std::move(w0)), guess_(guess), warm_(warm) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = s_.nvar;
    m = s_.ncon;
    nnz_jac = static_cast<Index>(s_.jrow.size());
    nnz_h = static_cast<Index>(s_.hrow.size());
    style = TNLP::C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    std::copy(s_.x_lo.begin(), s_.x_lo.end(), xl);
    std::copy(s_.x_hi.begin(), s_.x_hi.end(), xu);
    std::copy(s_.g_lo.begin(), s_.g_lo.end(), gl);
    std::copy(s_.g_hi.begin(), s_.g_hi.end(), gu);
    return n == s_.nvar && m == s_.ncon;
  }
  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* zl, Number* zu, Index m,
                          bool init_lambda, Number* lambda) override {
    if (init_x) {
      // Project into the bounds (fixed boundary values, boxes) so Ipopt starts consistent.
      for (Index i = 0; i < n; ++i) x[i] = std::clamp(w0_(i), s_.x_lo[i], s_.x_hi[i]);
    }
    if (init_z) {
      if (!warm_ || guess_.z_lower.size() != n || guess_.z_upper.size() != n) return false;
      std::copy(guess_.z_lower.data(), guess_.z_lower.data() + n, zl);
      std::copy(guess_.z_upper.data(), guess_.z_upper.data() + n, zu);
    }
    if (init_lambda) {
      if (!warm_ || guess_.lambda.size() != m) return false;
      std::copy(guess_.lambda.data(), guess_.lambda.data() + m, lambda);
    }
    return true;
  }
  bool eval_f(Index, const Number* x, bool, Number& obj) override { return guard([&] { obj = s_.objective(x); }); }
  bool eval_grad_f(Index, const Number* x, bool, Number* g) override {
    return guard([&] { s_.objective_gradient(x, g); });
  }
  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    return guard([&] { s_.constraints(x, g); });
  }
  bool eval_jac_g(Index, const Number* x, bool, Index, Index, Index* iRow, Index* jCol, Number* values) override {
    if (values == nullptr) {
      std::copy(s_.jrow.begin(), s_.jrow.end(), iRow);
      std::copy(s_.jcol.begin(), s_.jcol.end(), jCol);
      return true;
    }
    return guard([&] { s_.jacobian_values(x, values); });
  }
  bool eval_h(Index, const Number* x, bool, Number sigma, Index, const Number* lambda, bool, Index, Index* iRow,
              Index* jCol, Number* values) override {
    if (values == nullptr) {
      std::copy(s_.hrow.begin(), s_.hrow.end(), iRow);
      std::copy(s_.hcol.begin(), s_.hcol.end(), jCol);
      return true;
    }
    return guard([&] { s_.hessian_values(x, sigma, lambda, values); });
  }
  bool intermediate_callback(Ipopt::AlgorithmMode, Index iter, Number obj_value, Number inf_pr, Number, Number,
                             Number, Number, Number, Number, Index, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    iterations_ = iter;
    if (on_iteration_) on_iteration_(static_cast<int>(iter), obj_value, inf_pr);
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number* zl, const Number* zu, Index m,
                         const Number*, const Number* lambda, Number obj, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    x_ = Eigen::Map<const Eigen::VectorXd>(x, n);
    zl_ = Eigen::Map<const Eigen::VectorXd>(zl, n);
    zu_ = Eigen::Map<const Eigen::VectorXd>(zu, n);
    lambda_ = Eigen::Map<const Eigen::VectorXd>(lambda, m);
    obj_ = obj;
    finalized_ = true;
  }

  Eigen::VectorXd x_, zl_, zu_, lambda_;
  double obj_ = 0.0;
  int iterations_ = 0;
  bool finalized_ = false;
  std::function<void(int, double, double)> on_iteration_;  ///< SolverOptions::on_iteration
  std::string eval_error_;

 private:
  // A model evaluation that throws (e.g. a non-finite state) is reported to
  // Ipopt as an evaluation error (it then cuts the step), never propagated.
  template <typename Fn>
  bool guard(Fn&& fn) {
    try {
      fn();
      return true;
    } catch (const std::exception& e) {
      eval_error_ = e.what();
      s_.have_val = s_.have_jac = false;
      return false;
    }
  }
  CollocationNlpStructure::Impl& s_;
  Eigen::VectorXd w0_;
  const CollocationGuess& guess_;
  bool warm_;
};

}  // namespace magmas::ocp::detail
