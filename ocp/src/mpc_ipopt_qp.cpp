// The box QP of the linear MPC solved by Ipopt: the reference solver that
// solve_box_qp is tested against (tests/ocp/test_mpc_ipopt.cpp) and timed
// against (tests/ocp/bench_mpc.cpp).
#include <cmath>
#include <limits>
#include <string>

#include "IpIpoptApplication.hpp"
#include "IpSolveStatistics.hpp"
#include "IpTNLP.hpp"
#include "magmas/core/error.hpp"
#include "magmas/ocp/linear_mpc.hpp"

namespace magmas::ocp {

namespace {

/// min 1/2 z^T H z + g^T z, lo <= z <= hi; no constraints; dense lower-triangular Hessian.
class BoxQpTnlp final : public Ipopt::TNLP {
 public:
  BoxQpTnlp(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
            const Eigen::VectorXd& z0)
      : H_(H), g_(g), lo_(lo), hi_(hi), z0_(z0), z_(z0) {}

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = static_cast<Ipopt::Index>(g_.size());
    m = 0;
    nnz_jac = 0;
    nnz_h = n * (n + 1) / 2;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index, Ipopt::Number*,
                       Ipopt::Number*) override {
    for (Ipopt::Index i = 0; i < n; ++i) {
      xl[i] = std::isfinite(lo_(i)) ? lo_(i) : -2e19;  // Ipopt: |bound| >= 1e19 is infinite
      xu[i] = std::isfinite(hi_(i)) ? hi_(i) : 2e19;
    }
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z, Ipopt::Number*,
                          Ipopt::Number*, Ipopt::Index, bool init_lambda, Ipopt::Number*) override {
    if (init_z || init_lambda || !init_x) return false;
    for (Ipopt::Index i = 0; i < n; ++i) x[i] = z0_(i);
    return true;
  }
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    const Eigen::Map<const Eigen::VectorXd> z(x, n);
    f = 0.5 * z.dot(H_ * z) + g_.dot(z);
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* grad) override {
    const Eigen::Map<const Eigen::VectorXd> z(x, n);
    Eigen::Map<Eigen::VectorXd>(grad, n).noalias() = H_ * z + g_;
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Number*) override { return true; }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index, Ipopt::Index*,
                  Ipopt::Index*, Ipopt::Number*) override {
    return true;
  }
  bool eval_h(Ipopt::Index n, const Ipopt::Number*, bool, Ipopt::Number obj_factor, Ipopt::Index, const Ipopt::Number*,
              bool, Ipopt::Index, Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override {
    Ipopt::Index e = 0;
    for (Ipopt::Index i = 0; i < n; ++i)
      for (Ipopt::Index j = 0; j <= i; ++j, ++e) {
        if (values == nullptr) {
          iRow[e] = i;
          jCol[e] = j;
        } else {
          values[e] = obj_factor * H_(i, j);
        }
      }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*,
                         Ipopt::Number, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    z_ = Eigen::Map<const Eigen::VectorXd>(x, n);
  }
  const Eigen::VectorXd& solution() const { return z_; }

 private:
  const Eigen::MatrixXd& H_;
  const Eigen::VectorXd &g_, &lo_, &hi_, &z0_;
  Eigen::VectorXd z_;
};

template <typename T>
void ipopt_option(Ipopt::SmartPtr<Ipopt::IpoptApplication>& app, const std::string& key, const T& value) {
  bool ok = false;
  if constexpr (std::is_same_v<T, double>) ok = app->Options()->SetNumericValue(key, value);
  else if constexpr (std::is_same_v<T, int>) ok = app->Options()->SetIntegerValue(key, value);
  else ok = app->Options()->SetStringValue(key, value);
  if (!ok) throw NumericalError("solve_box_qp_ipopt: Ipopt rejected the option " + key);
}

}  // namespace

BoxQpResult solve_box_qp_ipopt(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                               const Eigen::VectorXd& hi, const Eigen::VectorXd& z0, double tolerance) {
  const Eigen::Index n = H.rows();
  if (H.cols() != n || g.size() != n || lo.size() != n || hi.size() != n || z0.size() != n)
    throw NumericalError("solve_box_qp_ipopt: sizes of H, g, lo, hi and z0 do not agree");
  if (!(H.allFinite() && g.allFinite() && z0.allFinite()))
    throw NumericalError("solve_box_qp_ipopt: H, g and z0 must be finite");
  for (Eigen::Index i = 0; i < n; ++i)
    if (std::isnan(lo(i)) || std::isnan(hi(i)) || lo(i) > hi(i))
      throw NumericalError("solve_box_qp_ipopt: bound " + std::to_string(i) + " has lo > hi or NaN");
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  ipopt_option(app, "sb", std::string("yes"));
  ipopt_option(app, "print_level", 0);
  ipopt_option(app, "linear_solver", std::string("mumps"));  // the only working solver of the Debian build
  ipopt_option(app, "jac_c_constant", std::string("yes"));
  ipopt_option(app, "jac_d_constant", std::string("yes"));
  ipopt_option(app, "hessian_constant", std::string("yes"));
  ipopt_option(app, "tol", tolerance);
  ipopt_option(app, "max_iter", 500);
  BoxQpResult r;
  Ipopt::ApplicationReturnStatus st = app->Initialize();
  if (st != Ipopt::Solve_Succeeded) {
    r.status = BoxQpResult::Status::kMaxIterations;
    r.message = "solve_box_qp_ipopt: Ipopt initialisation failed (status " + std::to_string(static_cast<int>(st)) + ")";
    r.z = z0;
    return r;
  }
  Ipopt::SmartPtr<BoxQpTnlp> tnlp = new BoxQpTnlp(H, g, lo, hi, z0);
  st = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(tnlp)));
  r.z = tnlp->solution();
  if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics(); Ipopt::IsValid(stats))
    r.iterations = stats->IterationCount();
  const double scale = 1e-9 * (1.0 + r.z.lpNorm<Eigen::Infinity>());
  for (Eigen::Index i = 0; i < n; ++i)
    if (r.z(i) <= lo(i) + scale || r.z(i) >= hi(i) - scale) ++r.active;
  if (st == Ipopt::Solve_Succeeded) {
    r.status = BoxQpResult::Status::kSolved;
    r.message = "solved";
  } else {
    r.status = BoxQpResult::Status::kMaxIterations;
    r.message = "solve_box_qp_ipopt: Ipopt returned status " + std::to_string(static_cast<int>(st));
  }
  return r;
}

}  // namespace magmas::ocp
