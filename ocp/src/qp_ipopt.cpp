#include "magmas/ocp/qp_ipopt.hpp"

#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include "magmas/core/error.hpp"

namespace magmas::ocp {

namespace {

/// min 1/2 z^T H z + g^T z, lo <= z <= hi, bl <= A z <= bu (A may have no rows):
/// the lower triangle of H (its structural nonzeros; all of it when dense) as the
/// constant Hessian, the nonzeros of A as the constant Jacobian.
class QpTnlp final : public Ipopt::TNLP {
 public:
  QpTnlp(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
         const Eigen::MatrixXd& A, const Eigen::VectorXd& bl, const Eigen::VectorXd& bu, const Eigen::VectorXd& z0)
      : H_(H), g_(g), lo_(lo), hi_(hi), A_(A), bl_(bl), bu_(bu), z0_(z0), z_(z0) {
    const Eigen::Index n = H.rows();
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = 0; j <= i; ++j)
        if (H(i, j) != 0.0 || i == j) h_.push_back({static_cast<Ipopt::Index>(i), static_cast<Ipopt::Index>(j)});
    for (Eigen::Index i = 0; i < A.rows(); ++i)
      for (Eigen::Index j = 0; j < n; ++j)
        if (A(i, j) != 0.0) jac_.push_back({static_cast<Ipopt::Index>(i), static_cast<Ipopt::Index>(j)});
    lambda_ = Eigen::VectorXd::Zero(A.rows());
    zl_ = zu_ = Eigen::VectorXd::Zero(n);
  }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = static_cast<Ipopt::Index>(g_.size());
    m = static_cast<Ipopt::Index>(A_.rows());
    nnz_jac = static_cast<Ipopt::Index>(jac_.size());
    nnz_h = static_cast<Ipopt::Index>(h_.size());
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index m, Ipopt::Number* gl,
                       Ipopt::Number* gu) override {
    auto ipopt_bound = [](double v) { return std::isfinite(v) ? v : (v > 0 ? 2e19 : -2e19); };  // |b| >= 1e19: none
    for (Ipopt::Index i = 0; i < n; ++i) xl[i] = ipopt_bound(lo_(i)), xu[i] = ipopt_bound(hi_(i));
    for (Ipopt::Index j = 0; j < m; ++j) gl[j] = ipopt_bound(bl_(j)), gu[j] = ipopt_bound(bu_(j));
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
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Number* gv) override {
    if (m > 0) Eigen::Map<Eigen::VectorXd>(gv, m).noalias() = A_ * Eigen::Map<const Eigen::VectorXd>(x, n);
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index, Ipopt::Index* iRow,
                  Ipopt::Index* jCol, Ipopt::Number* values) override {
    for (std::size_t e = 0; e < jac_.size(); ++e) {
      if (values == nullptr) iRow[e] = jac_[e].first, jCol[e] = jac_[e].second;
      else values[e] = A_(jac_[e].first, jac_[e].second);
    }
    return true;
  }
  bool eval_h(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Number obj_factor, Ipopt::Index, const Ipopt::Number*,
              bool, Ipopt::Index, Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override {
    for (std::size_t e = 0; e < h_.size(); ++e) {
      if (values == nullptr) iRow[e] = h_[e].first, jCol[e] = h_[e].second;
      else values[e] = obj_factor * H_(h_[e].first, h_[e].second);
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number* zl,
                         const Ipopt::Number* zu, Ipopt::Index m, const Ipopt::Number*, const Ipopt::Number* lambda,
                         Ipopt::Number, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    z_ = Eigen::Map<const Eigen::VectorXd>(x, n);
    zl_ = Eigen::Map<const Eigen::VectorXd>(zl, n);
    zu_ = Eigen::Map<const Eigen::VectorXd>(zu, n);
    if (m > 0) lambda_ = Eigen::Map<const Eigen::VectorXd>(lambda, m);
  }
  const Eigen::VectorXd& solution() const { return z_; }
  /// Ipopt's stationarity: H z + g + A^T lambda - z_L + z_U = 0.
  const Eigen::VectorXd& lambda() const { return lambda_; }
  Eigen::VectorXd bound_multipliers() const { return zl_ - zu_; }

 private:
  const Eigen::MatrixXd& H_;
  const Eigen::VectorXd &g_, &lo_, &hi_;
  const Eigen::MatrixXd& A_;
  const Eigen::VectorXd &bl_, &bu_, &z0_;
  Eigen::VectorXd z_, lambda_, zl_, zu_;
  std::vector<std::pair<Ipopt::Index, Ipopt::Index>> h_, jac_;
};

template <typename T>
void ipopt_option(Ipopt::SmartPtr<Ipopt::IpoptApplication>& app, const std::string& key, const T& value) {
  bool ok = false;
  if constexpr (std::is_same_v<T, double>) ok = app->Options()->SetNumericValue(key, value);
  else if constexpr (std::is_same_v<T, int>) ok = app->Options()->SetIntegerValue(key, value);
  else ok = app->Options()->SetStringValue(key, value);
  if (!ok) throw NumericalError("Ipopt QP reference: Ipopt rejected the option " + key);
}

/// Outcome of one Ipopt solve of the QP.
struct IpoptQpRun {
  QpStatus status = QpStatus::kMaxIterations;
  std::string message;
  Eigen::VectorXd z, y_bounds, y_rows;
  int iterations = 0;
};

IpoptQpRun run_ipopt_qp(const char* who, const Eigen::MatrixXd& H, const Eigen::VectorXd& g,
                        const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, const Eigen::MatrixXd& A,
                        const Eigen::VectorXd& bl, const Eigen::VectorXd& bu, const Eigen::VectorXd& z0,
                        double tolerance, bool exact_bounds) {
  const Eigen::Index n = H.rows(), m = A.rows();
  const std::string w(who);
  if (H.cols() != n || g.size() != n || lo.size() != n || hi.size() != n || z0.size() != n ||
      (m > 0 && A.cols() != n) || bl.size() != m || bu.size() != m)
    throw NumericalError(w + ": sizes of H, g, lo, hi, A, bl, bu and z0 do not agree");
  if (!(H.allFinite() && g.allFinite() && z0.allFinite() && A.allFinite()))
    throw NumericalError(w + ": H, g, A and z0 must be finite");
  for (Eigen::Index i = 0; i < n; ++i)
    if (std::isnan(lo(i)) || std::isnan(hi(i)) || lo(i) > hi(i))
      throw NumericalError(w + ": bound " + std::to_string(i) + " has lo > hi or NaN");
  for (Eigen::Index j = 0; j < m; ++j)
    if (std::isnan(bl(j)) || std::isnan(bu(j)) || bl(j) > bu(j))
      throw NumericalError(w + ": row " + std::to_string(j) + " has bl > bu or NaN");
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  ipopt_option(app, "sb", std::string("yes"));
  ipopt_option(app, "print_level", 0);
  ipopt_option(app, "linear_solver", std::string("mumps"));  // the only working solver of the Debian build
  ipopt_option(app, "jac_c_constant", std::string("yes"));
  ipopt_option(app, "jac_d_constant", std::string("yes"));
  ipopt_option(app, "hessian_constant", std::string("yes"));
  ipopt_option(app, "tol", tolerance);
  ipopt_option(app, "max_iter", 500);
  // Ipopt relaxes every bound by 1e-8 (relative) by default; the general reference does not
  // (its active rows and multipliers are compared to 1e-6), the box one keeps its default.
  if (exact_bounds) ipopt_option(app, "bound_relax_factor", 0.0);
  IpoptQpRun r;
  Ipopt::ApplicationReturnStatus st = app->Initialize();
  if (st != Ipopt::Solve_Succeeded) {
    r.message = w + ": Ipopt initialisation failed (status " + std::to_string(static_cast<int>(st)) + ")";
    r.z = z0;
    return r;
  }
  Ipopt::SmartPtr<QpTnlp> tnlp = new QpTnlp(H, g, lo, hi, A, bl, bu, z0);
  st = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(tnlp)));
  r.z = tnlp->solution();
  r.y_bounds = tnlp->bound_multipliers();
  r.y_rows = -tnlp->lambda();
  if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics(); Ipopt::IsValid(stats))
    r.iterations = stats->IterationCount();
  if (st == Ipopt::Solve_Succeeded) {
    r.status = QpStatus::kSolved;
    r.message = "solved";
  } else {
    r.status = st == Ipopt::Infeasible_Problem_Detected ? QpStatus::kInfeasible : QpStatus::kMaxIterations;
    r.message = w + ": Ipopt returned status " + std::to_string(static_cast<int>(st));
  }
  return r;
}

bool near_bound(double v, double bound, double scale) { return std::isfinite(bound) && std::abs(v - bound) <= scale; }

}  // namespace

BoxQpResult solve_box_qp_ipopt(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                               const Eigen::VectorXd& hi, const Eigen::VectorXd& z0, double tolerance) {
  const Eigen::MatrixXd A(0, H.rows());
  const Eigen::VectorXd none(0);
  IpoptQpRun run = run_ipopt_qp("solve_box_qp_ipopt", H, g, lo, hi, A, none, none, z0, tolerance, false);
  BoxQpResult r;
  r.status = run.status == QpStatus::kSolved ? QpStatus::kSolved : QpStatus::kMaxIterations;
  r.message = std::move(run.message);
  r.z = std::move(run.z);
  r.iterations = run.iterations;
  const double scale = 1e-9 * (1.0 + r.z.lpNorm<Eigen::Infinity>());
  for (Eigen::Index i = 0; i < r.z.size(); ++i)
    if (r.z(i) <= lo(i) + scale || r.z(i) >= hi(i) - scale) ++r.active;
  return r;
}

DenseQpResult solve_dense_qp_ipopt(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                                   const Eigen::VectorXd& hi, const Eigen::MatrixXd& A, const Eigen::VectorXd& bl,
                                   const Eigen::VectorXd& bu, const Eigen::VectorXd& z0, double tolerance) {
  IpoptQpRun run = run_ipopt_qp("solve_dense_qp_ipopt", H, g, lo, hi, A, bl, bu, z0, tolerance, true);
  DenseQpResult r;
  r.status = run.status;
  r.message = std::move(run.message);
  r.z = std::move(run.z);
  r.y_bounds = std::move(run.y_bounds);
  r.y_rows = std::move(run.y_rows);
  r.iterations = run.iterations;
  const Eigen::Index n = r.z.size();
  const double scale = 1e-9 * (1.0 + r.z.lpNorm<Eigen::Infinity>());
  for (Eigen::Index i = 0; i < n; ++i) {
    if (near_bound(r.z(i), lo(i), scale)) r.active.push_back({static_cast<int>(i), false});
    else if (near_bound(r.z(i), hi(i), scale)) r.active.push_back({static_cast<int>(i), true});
  }
  if (A.rows() > 0) {
    const Eigen::VectorXd Az = A * r.z;
    for (Eigen::Index j = 0; j < A.rows(); ++j) {
      const double sj = scale * (1.0 + A.row(j).norm());
      if (near_bound(Az(j), bl(j), sj)) r.active.push_back({static_cast<int>(n + j), false});
      else if (near_bound(Az(j), bu(j), sj)) r.active.push_back({static_cast<int>(n + j), true});
    }
  }
  r.objective = 0.5 * r.z.dot(H * r.z) + g.dot(r.z);
  return r;
}

}  // namespace magmas::ocp
