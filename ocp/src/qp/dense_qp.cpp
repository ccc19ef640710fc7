// The Goldfarb-Idnani dual active-set QP solver (magmas/qp/dense_qp.hpp).
//
// Notation of Goldfarb & Idnani (1983): every active constraint is written
// n^T z >= b (a lower side: n = a, b = lo/bl; an upper side: n = -a,
// b = -hi/-bu). With N the active normals (n x q) and L^-1 N = Q [R; 0],
// J = L^-T Q = [J1 J2] satisfies N^T J1 = R^T, N^T J2 = 0, so that
//   primal step direction   z = J2 J2^T n_p          (Hz moves only on the manifold)
//   dual step direction     r = R^-1 J1^T n_p
//   minimiser on the active manifold   x = -J2 J2^T g + J1 R^-T b_A
//   its multipliers                    u = R^-1 J1^T (H x + g).
#include "magmas/qp/dense_qp.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Jacobi>
#include <cmath>
#include <limits>

#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "qp_checks.hpp"

namespace magmas::ocp {

using detail::require;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// A normal is linearly dependent on the active ones when the part of J^T n
/// outside them is below this fraction of |J^T n|.
constexpr double kDependent = 1e-11;
/// Violation tolerance, relative to 1 + |bound| / |row| (scaled units of z).
constexpr double kFeasible = 1e-10;

/// The problem's data with the sided-constraint helpers of the method.
struct Problem {
  const Eigen::MatrixXd& H;
  const Eigen::VectorXd &g, &lo, &hi;
  const Eigen::MatrixXd& A;
  const Eigen::VectorXd &bl, &bu;
  Eigen::Index n, m;
  const Eigen::MatrixXd& At;  // A^T (n x m): the rows of A contiguous

  bool is_bound(const QpConstraint& c) const { return c.index < n; }
  bool is_equality(int index) const {
    return index < n ? lo(index) == hi(index) : bl(index - n) == bu(index - n);
  }
  /// The bound value of the side (lo/hi or bl/bu).
  double side_value(const QpConstraint& c) const {
    if (c.index < n) return c.upper ? hi(c.index) : lo(c.index);
    return c.upper ? bu(c.index - n) : bl(c.index - n);
  }
  double sign(const QpConstraint& c) const { return c.upper ? -1.0 : 1.0; }
  /// b of n^T z >= b.
  double b(const QpConstraint& c) const { return sign(c) * side_value(c); }
  /// a^T v (a = e_i or the row of A).
  double a_dot(const QpConstraint& c, const Eigen::VectorXd& v) const {
    return c.index < n ? v(c.index) : At.col(c.index - n).dot(v);
  }
  /// s = n^T x - b (< 0: violated).
  double slack(const QpConstraint& c, const Eigen::VectorXd& x) const { return sign(c) * a_dot(c, x) - b(c); }
  /// d = J^T n.
  void jt_normal(const QpConstraint& c, const Eigen::MatrixXd& J, Eigen::VectorXd& d) const {
    if (c.index < n) d = sign(c) * J.row(c.index).transpose();
    else d.noalias() = sign(c) * (J.transpose() * At.col(c.index - n));
  }
};

/// The state of the dual method and its factor updates.
struct Solver {
  const Problem& p;
  DenseQpWorkspace& ws;
  Eigen::Index n;
  Eigen::Index q = 0;    // active constraints
  Eigen::Index neq = 0;  // the first neq of them are equalities
  int iterations = 0;

  /// Append the constraint whose d = J^T n is in ws.d: rotate d(q+1..n-1) into d(q)
  /// (the same rotations on J's columns), d(0..q) becomes R's new column.
  void add(const QpConstraint& c) {
    Eigen::VectorXd& d = ws.d;
    for (Eigen::Index j = n - 1; j > q; --j) {
      if (d(j) == 0.0) continue;  // exact zeros: the lower-triangular J0 makes leading bounds free
      Eigen::JacobiRotation<double> G;
      double rr = 0.0;
      G.makeGivens(d(j - 1), d(j), &rr);
      d(j - 1) = rr;
      d(j) = 0.0;
      ws.J.applyOnTheRight(j - 1, j, G);
    }
    ws.R.col(q).head(q + 1) = d.head(q + 1);
    ws.act[static_cast<std::size_t>(q)] = c;
    ws.is_active(c.index) = 1;
    ++q;
  }

  /// Remove active constraint l (l >= neq): shift R's columns left, restore the
  /// triangle by rotations of rows (j, j+1), the same on J's columns (j, j+1).
  void drop(Eigen::Index l) {
    ws.is_active(ws.act[static_cast<std::size_t>(l)].index) = 0;
    for (Eigen::Index k = l; k + 1 < q; ++k) {
      ws.act[static_cast<std::size_t>(k)] = ws.act[static_cast<std::size_t>(k + 1)];
      ws.u(k) = ws.u(k + 1);
      ws.R.col(k).head(k + 2) = ws.R.col(k + 1).head(k + 2);
    }
    --q;
    for (Eigen::Index j = l; j < q; ++j) {
      Eigen::JacobiRotation<double> G;
      double rr = 0.0;
      G.makeGivens(ws.R(j, j), ws.R(j + 1, j), &rr);
      ws.R(j, j) = rr;
      ws.R(j + 1, j) = 0.0;
      if (j + 1 < q) ws.R.block(j, j + 1, 2, q - j - 1).applyOnTheLeft(0, 1, G.adjoint());
      ws.J.applyOnTheRight(j, j + 1, G);
    }
  }

  /// Whether ws.d (= J^T n) has no component outside the active normals.
  bool dependent() const {
    const double d2 = ws.d.tail(n - q).squaredNorm();
    return d2 <= kDependent * kDependent * ws.d.squaredNorm() || d2 == 0.0;
  }

  /// x and u from the active set (warm start): x = -J2 J2^T g + J1 R^-T b_A, u = R^-1 J1^T (H x + g).
  void minimise_on_manifold() {
    Eigen::VectorXd& x = ws.x;
    auto w = ws.work.head(q);
    for (Eigen::Index k = 0; k < q; ++k) w(k) = p.b(ws.act[static_cast<std::size_t>(k)]);
    ws.R.topLeftCorner(q, q).triangularView<Eigen::Upper>().transpose().solveInPlace(w);
    auto t = ws.work2.head(n - q);
    t.noalias() = ws.J.rightCols(n - q).transpose() * p.g;
    x.noalias() = -(ws.J.rightCols(n - q) * t);
    x.noalias() += ws.J.leftCols(q) * w;
    ws.zdir = p.g;
    ws.zdir.noalias() += p.H * x;  // gradient
    auto u = ws.u.head(q);
    u.noalias() = ws.J.leftCols(q).transpose() * ws.zdir;
    ws.R.topLeftCorner(q, q).triangularView<Eigen::Upper>().solveInPlace(u);
  }

  /// Drop the most negative inequality multiplier until none is (a valid S-pair),
  /// the minimiser recomputed after each drop; ws.x and ws.u hold the current pair.
  void drop_negative_multipliers() {
    for (;;) {
      Eigen::Index worst = -1;
      double most = 0.0;
      for (Eigen::Index k = neq; k < q; ++k)
        if (ws.u(k) < most) most = ws.u(k), worst = k;
      if (worst < 0) return;
      drop(worst);
      ++iterations;
      minimise_on_manifold();
    }
  }

  enum class Step { kAdded, kInfeasible, kMaxIterations };

  /// Goldfarb-Idnani step 2 for the violated constraint c (or an equality):
  /// partial (dual) steps dropping constraints until c can be added by a full step.
  Step add_violated(const QpConstraint& c, bool equality, int max_iterations) {
    double u_new = 0.0;
    for (;;) {
      if (iterations >= max_iterations) return Step::kMaxIterations;
      p.jt_normal(c, ws.J, ws.d);
      const bool dep = dependent();
      if (!dep) ws.zdir.noalias() = ws.J.rightCols(n - q) * ws.d.tail(n - q);
      auto r = ws.rdir.head(q);
      r = ws.d.head(q);
      if (q > 0) ws.R.topLeftCorner(q, q).triangularView<Eigen::Upper>().solveInPlace(r);
      // Partial step: the first inequality multiplier to reach zero.
      double t1 = kInf;
      Eigen::Index l = -1;
      for (Eigen::Index k = neq; k < q; ++k)
        if (r(k) > 0.0) {
          const double t = ws.u(k) / r(k);
          if (t < t1) t1 = t, l = k;
        }
      // Full step: the one that makes c active.
      const double s = p.slack(c, ws.x);
      const double t2 = dep ? kInf : -s / ws.d.tail(n - q).squaredNorm();
      if (equality) {
        if (dep) return std::abs(s) <= kFeasible * (1.0 + std::abs(p.b(c))) ? Step::kAdded : Step::kInfeasible;
        t1 = kInf;  // equalities are added before any inequality
      }
      const double t = std::min(t1, t2);
      if (t == kInf) return Step::kInfeasible;
      ++iterations;
      ws.u.head(q) -= t * r;
      u_new += t;
      if (dep) {  // dual step only
        drop(l);
        continue;
      }
      ws.x += t * ws.zdir;
      if (t2 <= t1) {
        add(c);
        ws.u(q - 1) = u_new;
        return Step::kAdded;
      }
      drop(l);
    }
  }
};

std::string constraint_name(const Problem& p, const QpConstraint& c) {
  if (c.index < p.n) return "bound " + std::to_string(c.index);
  return "row " + std::to_string(c.index - p.n);
}

}  // namespace

namespace {

/// J0 = U^-T with H = U U^T, U upper triangular (see dense_qp.hpp), of a dense H: the
/// Cholesky of the reversed matrix, reversed (reverse() is Pi M Pi with Pi the reversal,
/// Pi = Pi^T = Pi^-1), so J0 = Pi Lr^-T Pi; Lr^-1 column by column on its lower trailing
/// block only (n^3/3 flops, a third of a solve against the full identity).
void factor_inverse(const Eigen::MatrixXd& H, Eigen::Ref<Eigen::MatrixXd> J0, const char* who) {
  const Eigen::Index n = H.rows();
  require(H.cols() == n, std::string(who) + ": H is " + std::to_string(H.rows()) + "x" + std::to_string(H.cols()) +
                             ", expected square");
  require(H.allFinite(), std::string(who) + ": H is not finite");
  if (n == 0) return;  // an empty block (a stage without inputs)
  const double scale = n > 0 ? H.cwiseAbs().maxCoeff() : 0.0;
  require((H - H.transpose()).cwiseAbs().maxCoeff() <= 1e-10 * scale || n == 0,
          std::string(who) + ": H is not symmetric");
  Eigen::MatrixXd Hr = H.reverse();
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(Hr);
  require(llt.info() == Eigen::Success, std::string(who) + ": H is not positive definite");
  require(n == 0 || Hr.diagonal().minCoeff() > 1e-14 * std::sqrt(scale),
          std::string(who) + ": H is numerically singular (not strictly convex)");
  Eigen::MatrixXd Linv = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    auto x = Linv.col(j).tail(n - j);
    x(0) = 1.0;
    Hr.bottomRightCorner(n - j, n - j).triangularView<Eigen::Lower>().solveInPlace(x);
  }
  J0 = Linv.transpose().reverse();
}

}  // namespace

DenseQpHessian::DenseQpHessian(const Eigen::MatrixXd& H) : H_(H) {
  J0_.resize(H.rows(), H.rows());
  factor_inverse(H, J0_, "DenseQpHessian");
}

DenseQpHessian::DenseQpHessian(const std::vector<Eigen::MatrixXd>& blocks) {
  Eigen::Index n = 0;
  for (const Eigen::MatrixXd& b : blocks) n += b.rows();
  H_.setZero(n, n);
  J0_.setZero(n, n);
  Eigen::Index o = 0;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    const Eigen::MatrixXd& b = blocks[i];
    const std::string who = "DenseQpHessian: block " + std::to_string(i);
    require(b.rows() == b.cols(), who + " is " + std::to_string(b.rows()) + "x" + std::to_string(b.cols()) +
                                      ", expected square");
    H_.block(o, o, b.rows(), b.rows()) = b;
    factor_inverse(b, J0_.block(o, o, b.rows(), b.rows()), who.c_str());
    o += b.rows();
  }
}

void DenseQpWorkspace::resize(Eigen::Index n, Eigen::Index m) {
  if (J.rows() == n && Az.size() == m) return;
  J.resize(n, n);
  R.resize(n, n);
  d.resize(n);
  zdir.resize(n);
  rdir.resize(n);
  u.resize(n);
  x.resize(n);
  work.resize(n);
  work2.resize(n);
  Az.resize(m);
  rownorm.resize(m);
  At.resize(n, m);
  is_active.resize(n + m);
  act.resize(static_cast<std::size_t>(n));
}

ValidationError DenseQpOptions::validate() const {
  if (max_iterations < 0)
    return "solve_dense_qp: max_iterations = " + std::to_string(max_iterations) + ", expected >= 0 (0: the default)";
  return std::nullopt;
}

void solve_dense_qp(const DenseQpHessian& Hf, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                    const Eigen::VectorXd& hi, const Eigen::MatrixXd& A, const Eigen::VectorXd& bl,
                    const Eigen::VectorXd& bu, const DenseQpOptions& options, DenseQpWorkspace& ws,
                    DenseQpResult& r) {
  const Eigen::Index n = Hf.size(), m = A.rows();
  require(g.size() == n && lo.size() == n && hi.size() == n && (A.cols() == n || m == 0) && bl.size() == m &&
              bu.size() == m,
          "solve_dense_qp: sizes H " + std::to_string(n) + "x" + std::to_string(n) + ", g " +
              std::to_string(g.size()) + ", lo " + std::to_string(lo.size()) + ", hi " + std::to_string(hi.size()) +
              ", A " + std::to_string(A.rows()) + "x" + std::to_string(A.cols()) + ", bl " +
              std::to_string(bl.size()) + ", bu " + std::to_string(bu.size()) + " do not agree");
  require(g.allFinite() && A.allFinite(), "solve_dense_qp: g and A must be finite");
  for (Eigen::Index i = 0; i < n; ++i)
    require(!std::isnan(lo(i)) && !std::isnan(hi(i)) && !(lo(i) == hi(i) && std::isinf(lo(i))),
            "solve_dense_qp: bound " + std::to_string(i) + " is [" + format_number(lo(i)) + ", " +
                format_number(hi(i)) + "], expected numbers, not an infinite equality");
  for (Eigen::Index j = 0; j < m; ++j)
    require(!std::isnan(bl(j)) && !std::isnan(bu(j)) && !(bl(j) == bu(j) && std::isinf(bl(j))),
            "solve_dense_qp: row " + std::to_string(j) + " bounds are [" + format_number(bl(j)) + ", " +
                format_number(bu(j)) + "], expected numbers, not an infinite equality");
  ws.resize(n, m);
  if (r.z.size() != n) r.z.resize(n);
  if (r.y_bounds.size() != n) r.y_bounds.resize(n);
  if (r.y_rows.size() != m) r.y_rows.resize(m);
  r.active.clear();
  r.active.reserve(static_cast<std::size_t>(n));
  r.iterations = 0;
  r.objective = 0.0;
  r.y_bounds.setZero();
  r.y_rows.setZero();
  const int max_iterations = options.max_iterations > 0 ? options.max_iterations : static_cast<int>(10 * (n + m) + 10);

  auto infeasible = [&](const std::string& why) {
    r.status = QpStatus::kInfeasible;
    r.message = "solve_dense_qp: infeasible: " + why;
    r.z = ws.x;
  };
  ws.x.setZero();
  for (Eigen::Index i = 0; i < n; ++i)
    if (lo(i) > hi(i))
      return infeasible("bound " + std::to_string(i) + " has lo = " + format_number(lo(i)) + " > hi = " +
                        format_number(hi(i)));
  ws.At = A.transpose();
  ws.rownorm.noalias() = ws.At.colwise().norm().transpose();
  for (Eigen::Index j = 0; j < m; ++j) {
    if (bl(j) > bu(j))
      return infeasible("row " + std::to_string(j) + " has bl = " + format_number(bl(j)) + " > bu = " +
                        format_number(bu(j)));
    if (ws.rownorm(j) == 0.0 && (bl(j) > 0.0 || bu(j) < 0.0))
      return infeasible("row " + std::to_string(j) + " of A is zero and 0 is outside [" + format_number(bl(j)) +
                        ", " + format_number(bu(j)) + "]");
  }

  const Problem p{Hf.matrix(), g, lo, hi, A, bl, bu, n, m, ws.At};
  Solver s{p, ws, n};
  if (!options.prepared) {
    ws.is_active.setZero();
    ws.J = Hf.inverse_factor();
    // The unconstrained minimiser x = -H^-1 g = -J0 J0^T g.
    ws.d.noalias() = ws.J.transpose() * g;
    ws.x.noalias() = -(ws.J * ws.d);
  }

  auto finish = [&](QpStatus status, const std::string& message) {
    r.status = status;
    r.message = message;
    r.iterations = s.iterations;
    r.z = ws.x;
    for (Eigen::Index k = 0; k < s.q; ++k) {
      const QpConstraint& c = ws.act[static_cast<std::size_t>(k)];
      const double y = c.upper ? -ws.u(k) : ws.u(k);
      if (c.index < n) r.y_bounds(c.index) = y;
      else r.y_rows(c.index - n) = y;
      r.active.push_back(c);
    }
    ws.d.noalias() = Hf.matrix() * ws.x;
    r.objective = 0.5 * ws.x.dot(ws.d) + g.dot(ws.x);
  };
  auto step_failed = [&](Solver::Step st, const QpConstraint& c) {
    if (st == Solver::Step::kMaxIterations)
      finish(QpStatus::kMaxIterations,
             "solve_dense_qp: no optimum after " + std::to_string(max_iterations) + " active-set changes");
    else
      finish(QpStatus::kInfeasible, "solve_dense_qp: infeasible: " + constraint_name(p, c) +
                                        " cannot be satisfied together with the active constraints");
  };

  if (options.prepared) {
    // The prepared working set: its manifold minimiser, then drop negative multipliers.
    s.q = ws.prepared_q;
    s.neq = ws.prepared_neq;
    s.minimise_on_manifold();
    s.drop_negative_multipliers();
  } else {
    // 1. Equalities, by full steps (they are never dropped).
    for (Eigen::Index i = 0; i < n + m; ++i) {
      const int index = static_cast<int>(i);
      if (!p.is_equality(index) || (i >= n && ws.rownorm(i - n) == 0.0)) continue;
      const QpConstraint c{index, false};
      const Solver::Step st = s.add_violated(c, true, max_iterations);
      if (st != Solver::Step::kAdded) return step_failed(st, c);
      s.neq = s.q;
    }

    // 2. Warm start: impose the guess, then drop negative multipliers.
    if (options.warm_start != nullptr) {
      for (const QpConstraint& c : *options.warm_start) {
        if (c.index < 0 || c.index >= n + m || ws.is_active(c.index) || p.is_equality(c.index)) continue;
        if (!std::isfinite(p.side_value(c)) || (c.index >= n && ws.rownorm(c.index - n) == 0.0)) continue;
        if (s.q == n) break;
        p.jt_normal(c, ws.J, ws.d);
        if (s.dependent()) continue;
        s.add(c);  // not counted as an iteration: no step of the method
      }
      if (s.q > s.neq) {
        s.minimise_on_manifold();
        s.drop_negative_multipliers();
      }
    }
  }

  // 3. The dual method: add the most violated constraint until none is.
  for (;;) {
    if (m > 0) ws.Az.noalias() = A * ws.x;
    double most = 0.0;
    QpConstraint pick{-1, false};
    for (Eigen::Index i = 0; i < n; ++i) {
      if (ws.is_active(i)) continue;
      const double v_lo = lo(i) - ws.x(i), v_hi = ws.x(i) - hi(i);
      if (v_lo > most && v_lo > kFeasible * (1.0 + std::abs(lo(i)))) most = v_lo, pick = {static_cast<int>(i), false};
      if (v_hi > most && v_hi > kFeasible * (1.0 + std::abs(hi(i)))) most = v_hi, pick = {static_cast<int>(i), true};
    }
    for (Eigen::Index j = 0; j < m; ++j) {
      if (ws.is_active(n + j) || ws.rownorm(j) == 0.0) continue;
      const double w = ws.rownorm(j);
      const double v_lo = (bl(j) - ws.Az(j)) / w, v_hi = (ws.Az(j) - bu(j)) / w;
      if (v_lo > most && v_lo > kFeasible * (1.0 + std::abs(bl(j)) / w))
        most = v_lo, pick = {static_cast<int>(n + j), false};
      if (v_hi > most && v_hi > kFeasible * (1.0 + std::abs(bu(j)) / w))
        most = v_hi, pick = {static_cast<int>(n + j), true};
    }
    if (pick.index < 0) return finish(QpStatus::kSolved, "solved");
    const Solver::Step st = s.add_violated(pick, false, max_iterations);
    if (st != Solver::Step::kAdded) return step_failed(st, pick);
  }
}

void prepare_dense_qp_working_set(const DenseQpHessian& Hf, const Eigen::MatrixXd& A, const Eigen::VectorXd& lo,
                                  const Eigen::VectorXd& hi, const Eigen::VectorXd& bl, const Eigen::VectorXd& bu,
                                  const std::vector<QpConstraint>& guess, DenseQpWorkspace& ws) {
  const Eigen::Index n = Hf.size(), m = A.rows();
  require(lo.size() == n && hi.size() == n && (A.cols() == n || m == 0) && bl.size() == m && bu.size() == m,
          "prepare_dense_qp_working_set: sizes H " + std::to_string(n) + "x" + std::to_string(n) + ", lo " +
              std::to_string(lo.size()) + ", hi " + std::to_string(hi.size()) + ", A " + std::to_string(A.rows()) +
              "x" + std::to_string(A.cols()) + ", bl " + std::to_string(bl.size()) + ", bu " +
              std::to_string(bu.size()) + " do not agree");
  ws.resize(n, m);
  ws.At = A.transpose();
  ws.rownorm.noalias() = ws.At.colwise().norm().transpose();
  const Eigen::VectorXd& g = ws.work2;  // not used by the factor updates
  const Problem p{Hf.matrix(), g, lo, hi, A, bl, bu, n, m, ws.At};
  Solver s{p, ws, n};
  ws.is_active.setZero();
  ws.J = Hf.inverse_factor();
  auto try_add = [&](const QpConstraint& c) {
    if (s.q == n) return;
    p.jt_normal(c, ws.J, ws.d);
    if (!s.dependent()) s.add(c);
  };
  for (Eigen::Index i = 0; i < n + m; ++i) {
    const int index = static_cast<int>(i);
    if (!p.is_equality(index) || !std::isfinite(p.side_value({index, false})) || (i >= n && ws.rownorm(i - n) == 0.0))
      continue;
    try_add({index, false});
  }
  s.neq = s.q;
  for (const QpConstraint& c : guess) {
    if (c.index < 0 || c.index >= n + m || ws.is_active(c.index) || p.is_equality(c.index)) continue;
    if (!std::isfinite(p.side_value(c)) || (c.index >= n && ws.rownorm(c.index - n) == 0.0)) continue;
    try_add(c);
  }
  ws.prepared_q = s.q;
  ws.prepared_neq = s.neq;
}

DenseQpResult solve_dense_qp(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                             const Eigen::VectorXd& hi, const Eigen::MatrixXd& A, const Eigen::VectorXd& bl,
                             const Eigen::VectorXd& bu, const DenseQpOptions& options) {
  const DenseQpHessian Hf(H);
  DenseQpWorkspace ws(H.rows(), A.rows());
  DenseQpResult r;
  solve_dense_qp(Hf, g, lo, hi, A, bl, bu, options, ws, r);
  return r;
}

}  // namespace magmas::ocp
