// The Riccati-based interior-point method for the OCP QP (magmas/qp/ocp_qp_riccati.hpp).
//
// KKT system with the inequalities c_k(z) = sigma_k (v_k(z) - bound_k) = s_k >= 0,
// lambda_k >= 0 (G the stacked sigma_k dv_k/dz, block diagonal by stage):
//   r_z   = H z + g + E^T pi - G^T lambda          (E: the dynamics rows [A B -I])
//   r_dyn = A x + B u + b - x_next
//   r_c   = c(z) - s
//   r_m   = s o lambda (- the centring target)
// Newton, with W = diag(lambda / s) and t = (lambda o r_c + r_m) / s:
//   (H + G^T W G) dz + E^T dpi = -(r_z + G^T t),   dx_{i+1} = A dx_i + B du_i + r_dyn_i,
//   dlambda = -W G dz - t,   ds = G dz + r_c,
// an LQ problem in (dx, du) with dx_0 = 0, solved by the Riccati recursion; its costate
// dpi_i = P_{i+1} dx_{i+1} + p_{i+1}.
#include "magmas/qp/ocp_qp_riccati.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "magmas/core/error.hpp"
#include "qp_checks.hpp"

namespace magmas::ocp {

namespace {

using Constraint = OcpQpIpmWorkspace::Constraint;
using Kind = Constraint::Kind;

/// Fraction of the step to the boundary of s, lambda >= 0.
constexpr double kFractionToBoundary = 0.995;
/// Half-width of the band that replaces an equality side pair (relative to 1 + |b|): two
/// inequalities with an empty interior drive both slacks to 0 and both multipliers up
/// together, and the stationarity residual then stalls at eps times their size; with the
/// band (Ipopt relaxes every bound by its bound_relax_factor for the same reason) one side
/// is active and the other's multiplier vanishes, as for any other bound. The equality is
/// then met to this band, far below the tolerance's scale.
constexpr double kEqualityBand = 1e-11;
/// Near convergence an active side's weight lambda / s grows like lambda^2 / mu, and
/// P_i = Qbar - Sbar^T Rbar^-1 Sbar cancels terms of that size: rounding errors of eps W
/// can make P_i slightly indefinite and the next stage's Cholesky fail. Such a stage is
/// retried with Rbar + delta I, delta = kRegularization (1 + max |Rbar_jj|) 10^k, k < 8: an
/// inexact Newton step (the residuals are recomputed exactly at the next iterate), while a
/// genuinely indefinite Rbar still fails.
constexpr double kRegularization = 1e-13;
/// Divergence: multipliers or variables beyond this times the data scale.
constexpr double kDivergence = 1e12;

/// Calls f(constraint) for every finite bound side of stage i, in the workspace's order:
/// state bounds (i >= 1), input bounds, rows; per quantity the lower side first.
template <class F>
void for_each_constraint(const OcpQpStage& st, int i, F&& f) {
  if (i > 0)
    for (int j = 0; j < st.nx(); ++j) {
      if (std::isfinite(st.lbx(j))) f(Constraint{Kind::kState, j, 1.0});
      if (std::isfinite(st.ubx(j))) f(Constraint{Kind::kState, j, -1.0});
    }
  for (int j = 0; j < st.nu(); ++j) {
    if (std::isfinite(st.lbu(j))) f(Constraint{Kind::kInput, j, 1.0});
    if (std::isfinite(st.ubu(j))) f(Constraint{Kind::kInput, j, -1.0});
  }
  for (int j = 0; j < st.ng(); ++j) {
    if (std::isfinite(st.lg(j))) f(Constraint{Kind::kRow, j, 1.0});
    if (std::isfinite(st.ug(j))) f(Constraint{Kind::kRow, j, -1.0});
  }
}

/// The bound of a side; an equality (lower = upper = b) becomes the band b -+ kEqualityBand (1 + |b|).
double bound_of(const OcpQpStage& st, const Constraint& c) {
  double lo = 0.0, hi = 0.0;
  switch (c.kind) {
    case Kind::kState: lo = st.lbx(c.index), hi = st.ubx(c.index); break;
    case Kind::kInput: lo = st.lbu(c.index), hi = st.ubu(c.index); break;
    case Kind::kRow: lo = st.lg(c.index), hi = st.ug(c.index); break;
  }
  if (lo == hi) return c.upper() ? hi + kEqualityBand * (1.0 + std::abs(hi)) : lo - kEqualityBand * (1.0 + std::abs(lo));
  return c.upper() ? hi : lo;
}

/// v_k of a constraint at (x, u) with the row values gv = C x + D u.
double value_of(const Constraint& c, const Eigen::VectorXd& x, const Eigen::VectorXd& u, const Eigen::VectorXd& gv) {
  switch (c.kind) {
    case Kind::kState: return x(c.index);
    case Kind::kInput: return u(c.index);
    case Kind::kRow: break;
  }
  return gv(c.index);
}

/// Adds sigma_k w_k to the gradient of v_k: into gx, gu, or grow (the rows, mapped by C^T, D^T later).
void scatter(const Constraint& c, double w, Eigen::VectorXd& gx, Eigen::VectorXd& gu, Eigen::VectorXd& grow) {
  switch (c.kind) {
    case Kind::kState: gx(c.index) += c.sigma * w; return;
    case Kind::kInput: gu(c.index) += c.sigma * w; return;
    case Kind::kRow: grow(c.index) += c.sigma * w; return;
  }
}

struct Residuals {
  double stat = 0.0, dyn = 0.0, cons = 0.0, comp = 0.0, mu = 0.0;
  bool converged(double tol, double tol_comp) const {
    return stat <= tol && dyn <= tol && cons <= tol && comp <= tol_comp;
  }
  bool finite() const { return std::isfinite(stat + dyn + cons + comp + mu); }
};

double inf_norm(const Eigen::VectorXd& v) { return v.size() == 0 ? 0.0 : v.cwiseAbs().maxCoeff(); }

/// r_z (rx, ru), r_dyn and r_c at the workspace's iterate.
Residuals residuals(const OcpQp& qp, OcpQpIpmWorkspace& ws) {
  const int N = qp.horizon();
  Residuals r;
  double sl = 0.0;
  for (int i = 0; i <= N; ++i) {
    const auto si = static_cast<std::size_t>(i);
    const OcpQpStage& st = qp.stages[si];
    auto& w = ws.stages[si];
    w.gv.noalias() = st.C * w.x;
    w.gv.noalias() += st.D * w.u;
    w.rx.noalias() = st.Q * w.x;
    w.rx.noalias() += st.S.transpose() * w.u;
    w.rx += st.q;
    w.ru.noalias() = st.R * w.u;
    w.ru.noalias() += st.S * w.x;
    w.ru += st.r;
    if (i < N) {
      w.rx.noalias() += st.A.transpose() * w.pi;
      w.ru.noalias() += st.B.transpose() * w.pi;
      w.rdyn.noalias() = st.A * w.x;
      w.rdyn.noalias() += st.B * w.u;
      w.rdyn += st.b - ws.stages[si + 1].x;
      r.dyn = std::max(r.dyn, inf_norm(w.rdyn));
    }
    if (i > 0) w.rx -= ws.stages[si - 1].pi;
    w.trow.setZero();
    for (std::size_t c = 0; c < w.cons.size(); ++c) {
      const Constraint& con = w.cons[c];
      const auto k = static_cast<Eigen::Index>(w.offset) + static_cast<Eigen::Index>(c);
      ws.rc(k) = con.sigma * (value_of(con, w.x, w.u, w.gv) - bound_of(st, con)) - ws.s(k);
      scatter(con, -ws.lam(k), w.rx, w.ru, w.trow);
      sl += ws.s(k) * ws.lam(k);
      r.comp = std::max(r.comp, ws.s(k) * ws.lam(k));
    }
    w.rx.noalias() += st.C.transpose() * w.trow;
    w.ru.noalias() += st.D.transpose() * w.trow;
    r.stat = std::max(r.stat, inf_norm(w.ru));
    if (i > 0) r.stat = std::max(r.stat, inf_norm(w.rx));
  }
  r.cons = inf_norm(ws.rc);
  r.mu = ws.s.size() > 0 ? sl / static_cast<double>(ws.s.size()) : 0.0;
  return r;
}

/// The matrix part of the Riccati recursion at the current W = lambda / s: the hat
/// Hessians, Rbar_i's Cholesky factor, K_i and P_i. Returns false (with `failure` set)
/// when a Cholesky factor fails.
bool factor(const OcpQp& qp, OcpQpIpmWorkspace& ws, std::string& failure) {
  const int N = qp.horizon();
  ws.weight = ws.lam.cwiseQuotient(ws.s);
  for (int i = N; i >= 0; --i) {
    const auto si = static_cast<std::size_t>(i);
    const OcpQpStage& st = qp.stages[si];
    auto& w = ws.stages[si];
    w.Qh = st.Q;
    w.Sh = st.S;
    w.Rh = st.R;
    w.wrow.setZero();
    for (std::size_t c = 0; c < w.cons.size(); ++c) {
      const Constraint& con = w.cons[c];
      const double wk = ws.weight(static_cast<Eigen::Index>(w.offset) + static_cast<Eigen::Index>(c));
      switch (con.kind) {
        case Kind::kState: w.Qh(con.index, con.index) += wk; break;
        case Kind::kInput: w.Rh(con.index, con.index) += wk; break;
        case Kind::kRow: w.wrow(con.index) += wk; break;
      }
    }
    if (w.ng > 0) {
      w.WC.noalias() = w.wrow.asDiagonal() * st.C;
      w.WD.noalias() = w.wrow.asDiagonal() * st.D;
      w.Qh.noalias() += st.C.transpose() * w.WC;
      w.Sh.noalias() += st.D.transpose() * w.WC;
      w.Rh.noalias() += st.D.transpose() * w.WD;
    }
    if (i < N) {
      const Eigen::MatrixXd& P1 = ws.stages[si + 1].P;
      w.AtP.noalias() = st.A.transpose() * P1;
      w.BtP.noalias() = st.B.transpose() * P1;
      w.Qh.noalias() += w.AtP * st.A;
      w.Sh.noalias() += w.BtP * st.A;
      w.Rh.noalias() += w.BtP * st.B;
    }
    if (w.nu > 0) {
      w.llt.compute(w.Rh);
      const double delta = kRegularization * (1.0 + w.Rh.diagonal().cwiseAbs().maxCoeff());
      for (int k = 0; k < 8 && w.llt.info() != Eigen::Success && w.Rh.allFinite(); ++k) {
        w.Rh.diagonal().array() += delta * std::pow(10.0, k);
        w.llt.compute(w.Rh);
      }
      if (w.llt.info() != Eigen::Success || !w.Rh.allFinite()) {
        failure = "solve_ocp_qp_riccati: stage " + std::to_string(i) + ": the reduced Hessian R + B^T P B (" +
                  detail::dims(w.Rh) + ") is not positive definite (Cholesky failed)";
        return false;
      }
      if (w.nx > 0) {  // a solve with an empty right-hand side binds a null reference in Eigen
        w.K = w.Sh;
        w.llt.solveInPlace(w.K);
        w.K = -w.K;
      }
    }
    if (i > 0) {
      w.P = w.Qh;
      if (w.nu > 0) w.P.noalias() += w.Sh.transpose() * w.K;
      for (Eigen::Index a = 0; a < w.nx; ++a)
        for (Eigen::Index b = a + 1; b < w.nx; ++b) w.P(a, b) = w.P(b, a) = 0.5 * (w.P(a, b) + w.P(b, a));
    }
  }
  return true;
}

/// The Newton step for the complementarity right-hand side ws.rm (factor() done):
/// the vector recursion, the forward substitution, then ds, dlambda.
void solve_step(const OcpQp& qp, OcpQpIpmWorkspace& ws) {
  const int N = qp.horizon();
  ws.t = (ws.lam.cwiseProduct(ws.rc) + ws.rm).cwiseQuotient(ws.s);
  for (int i = N; i >= 0; --i) {
    const auto si = static_cast<std::size_t>(i);
    const OcpQpStage& st = qp.stages[si];
    auto& w = ws.stages[si];
    w.qh = w.rx;
    w.rh = w.ru;
    w.trow.setZero();
    for (std::size_t c = 0; c < w.cons.size(); ++c)
      scatter(w.cons[c], ws.t(static_cast<Eigen::Index>(w.offset) + static_cast<Eigen::Index>(c)), w.qh, w.rh, w.trow);
    if (w.ng > 0) {
      w.qh.noalias() += st.C.transpose() * w.trow;
      w.rh.noalias() += st.D.transpose() * w.trow;
    }
    if (i < N) {
      const auto& n1 = ws.stages[si + 1];
      w.Pbp = n1.p;
      w.Pbp.noalias() += n1.P * w.rdyn;
      w.qh.noalias() += st.A.transpose() * w.Pbp;
      w.rh.noalias() += st.B.transpose() * w.Pbp;
    }
    if (w.nu > 0) {
      w.k = w.rh;
      w.llt.solveInPlace(w.k);
      w.k = -w.k;
    }
    if (i > 0) {
      w.p = w.qh;
      if (w.nu > 0) w.p.noalias() += w.K.transpose() * w.rh;
    }
  }
  for (int i = 0; i <= N; ++i) {
    const auto si = static_cast<std::size_t>(i);
    const OcpQpStage& st = qp.stages[si];
    auto& w = ws.stages[si];
    if (i == 0) w.dx.setZero();
    w.du = w.k;
    if (w.nu > 0 && i > 0) w.du.noalias() += w.K * w.dx;
    if (i < N) {
      auto& n1 = ws.stages[si + 1];
      n1.dx = w.rdyn;
      n1.dx.noalias() += st.A * w.dx;
      n1.dx.noalias() += st.B * w.du;
      w.dpi = n1.p;
      w.dpi.noalias() += n1.P * n1.dx;
    }
    w.gd.noalias() = st.C * w.dx;
    w.gd.noalias() += st.D * w.du;
    for (std::size_t c = 0; c < w.cons.size(); ++c) {
      const auto k = static_cast<Eigen::Index>(w.offset) + static_cast<Eigen::Index>(c);
      const double gdz = w.cons[c].sigma * value_of(w.cons[c], w.dx, w.du, w.gd);
      ws.ds(k) = gdz + ws.rc(k);
      ws.dlam(k) = -ws.weight(k) * gdz - ws.t(k);
    }
  }
}

/// Largest alpha in (0, 1] keeping s + alpha ds >= 0 and lambda + alpha dlambda >= 0.
double max_step(const OcpQpIpmWorkspace& ws) {
  double a = 1.0;
  for (Eigen::Index k = 0; k < ws.s.size(); ++k) {
    if (ws.ds(k) < 0.0) a = std::min(a, -ws.s(k) / ws.ds(k));
    if (ws.dlam(k) < 0.0) a = std::min(a, -ws.lam(k) / ws.dlam(k));
  }
  return a;
}

/// Copies the iterate into `sol` (sizing its vectors on the first use) with the signed
/// multipliers y = sum of sigma_k lambda_k per quantity, and the objective.
void fill_solution(const OcpQp& qp, const OcpQpIpmWorkspace& ws, OcpQpSolution& sol) {
  const int N = qp.horizon();
  const auto n1 = static_cast<std::size_t>(N) + 1;
  sol.x.resize(n1);
  sol.u.resize(n1);
  sol.pi.resize(n1 - 1);
  sol.y_x.resize(n1);
  sol.y_u.resize(n1);
  sol.y_g.resize(n1);
  sol.objective = 0.0;
  for (std::size_t i = 0; i < n1; ++i) {
    const OcpQpStage& st = qp.stages[i];
    const auto& w = ws.stages[i];
    sol.x[i] = w.x;
    sol.u[i] = w.u;
    if (i + 1 < n1) sol.pi[i] = w.pi;
    sol.y_x[i].setZero(w.nx);
    sol.y_u[i].setZero(w.nu);
    sol.y_g[i].setZero(w.ng);
    for (std::size_t c = 0; c < w.cons.size(); ++c)
      scatter(w.cons[c], ws.lam(static_cast<Eigen::Index>(w.offset) + static_cast<Eigen::Index>(c)), sol.y_x[i],
              sol.y_u[i], sol.y_g[i]);
    sol.objective += 0.5 * w.x.dot(st.Q * w.x) + w.u.dot(st.S * w.x) + 0.5 * w.u.dot(st.R * w.u) + st.q.dot(w.x) +
                     st.r.dot(w.u);
  }
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

std::string describe(const Residuals& r) {
  return "stationarity " + fmt(r.stat) + ", dynamics " + fmt(r.dyn) + ", constraints " + fmt(r.cons) + ", complementarity " + fmt(r.comp);
}

}  // namespace

ValidationError OcpQpIpmOptions::validate() const {
  if (max_iterations < 1)
    return "OcpQpIpmOptions: max_iterations = " + std::to_string(max_iterations) + ", expected >= 1";
  if (!(tolerance > 0.0) || !std::isfinite(tolerance))
    return "OcpQpIpmOptions: tolerance = " + std::to_string(tolerance) + ", expected finite and > 0";
  if (!(complementarity_tolerance >= 0.0) || !std::isfinite(complementarity_tolerance))
    return "OcpQpIpmOptions: complementarity_tolerance = " + std::to_string(complementarity_tolerance) +
           ", expected finite and >= 0";
  return std::nullopt;
}

void OcpQpIpmWorkspace::resize(const OcpQp& qp) {
  require_valid(qp.validate());
  const int N = qp.horizon();
  stages.resize(static_cast<std::size_t>(N) + 1);
  int m = 0;
  for (int i = 0; i <= N; ++i) {
    const auto si = static_cast<std::size_t>(i);
    const OcpQpStage& st = qp.stages[si];
    Stage& w = stages[si];
    w.nx = st.nx();
    w.nu = st.nu();
    w.ng = st.ng();
    w.nx_next = i < N ? qp.stages[si + 1].nx() : 0;
    w.cons.clear();
    for_each_constraint(st, i, [&](const Constraint& c) { w.cons.push_back(c); });
    w.offset = m;
    m += static_cast<int>(w.cons.size());
    w.Qh.resize(w.nx, w.nx);
    w.P.resize(w.nx, w.nx);
    w.Sh.resize(w.nu, w.nx);
    w.K.resize(w.nu, w.nx);
    w.Rh.resize(w.nu, w.nu);
    w.AtP.resize(w.nx, w.nx_next);
    w.BtP.resize(w.nu, w.nx_next);
    w.WC.resize(w.ng, w.nx);
    w.WD.resize(w.ng, w.nu);
    // Sized by a factorisation of the identity: LLT(size) leaves its status unset, and copying
    // that uninitialised enum is undefined behaviour (UBSan).
    w.llt.compute(Eigen::MatrixXd::Identity(w.nu, w.nu));
    for (Eigen::VectorXd* v : {&w.qh, &w.p, &w.rx, &w.dx, &w.x}) v->resize(w.nx);
    for (Eigen::VectorXd* v : {&w.rh, &w.k, &w.ru, &w.du, &w.u}) v->resize(w.nu);
    for (Eigen::VectorXd* v : {&w.gv, &w.gd, &w.wrow, &w.trow}) v->resize(w.ng);
    for (Eigen::VectorXd* v : {&w.rdyn, &w.dpi, &w.pi, &w.Pbp}) v->resize(w.nx_next);
  }
  for (Eigen::VectorXd* v : {&s, &lam, &ds, &dlam, &rc, &rm, &t, &weight, &ds_aff, &dlam_aff}) v->resize(m);
}

bool OcpQpIpmWorkspace::fits(const OcpQp& qp) const {
  const int N = qp.horizon();
  if (stages.size() != qp.stages.size()) return false;
  for (int i = 0; i <= N; ++i) {
    const auto si = static_cast<std::size_t>(i);
    const OcpQpStage& st = qp.stages[si];
    const Stage& w = stages[si];
    if (w.nx != st.nx() || w.nu != st.nu() || w.ng != st.ng() || w.nx_next != (i < N ? qp.stages[si + 1].nx() : 0))
      return false;
    std::size_t c = 0;
    bool same = true;
    for_each_constraint(st, i, [&](const Constraint& con) {
      same = same && c < w.cons.size() && w.cons[c].kind == con.kind && w.cons[c].index == con.index &&
             w.cons[c].sigma == con.sigma;
      ++c;
    });
    if (!same || c != w.cons.size()) return false;
  }
  return true;
}

void solve_ocp_qp_riccati(const OcpQp& qp, const OcpQpIpmOptions& options, OcpQpIpmWorkspace& ws,
                          OcpQpSolution& sol) {
  require_valid(options.validate());
  require_valid(qp.validate());
  if (!ws.fits(qp)) ws.resize(qp);
  const int N = qp.horizon();
  const double scale = ocp_qp_data_scale(qp);
  const double tol = options.tolerance * scale;
  const double tol_comp =
      (options.complementarity_tolerance > 0.0 ? options.complementarity_tolerance : options.tolerance) * scale;
  sol.iterations = 0;
  sol.message.clear();

  // Start: x = u = pi = 0 (x_0 = x0), s = max(c(z), 1), lambda = 1.
  for (int i = 0; i <= N; ++i) {
    auto& w = ws.stages[static_cast<std::size_t>(i)];
    if (i == 0) w.x = qp.x0;
    else w.x.setZero();
    w.u.setZero();
    w.pi.setZero();
  }
  for (int i = 0; i <= N; ++i) {
    const auto si = static_cast<std::size_t>(i);
    const OcpQpStage& st = qp.stages[si];
    auto& w = ws.stages[si];
    w.gv.noalias() = st.C * w.x;
    w.gv.noalias() += st.D * w.u;
    for (std::size_t c = 0; c < w.cons.size(); ++c) {
      const auto k = static_cast<Eigen::Index>(w.offset) + static_cast<Eigen::Index>(c);
      ws.s(k) = std::max(w.cons[c].sigma * (value_of(w.cons[c], w.x, w.u, w.gv) - bound_of(st, w.cons[c])), 1.0);
    }
  }
  ws.lam.setOnes();

  // A bound pair lower > upper: no point is feasible.
  for (int i = 0; i <= N; ++i) {
    const OcpQpStage& st = qp.stages[static_cast<std::size_t>(i)];
    auto crossed = [&](const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, const char* name) {
      for (Eigen::Index j = 0; j < lo.size(); ++j)
        if (lo(j) > hi(j)) {
          sol.status = QpStatus::kInfeasible;
          sol.message = "solve_ocp_qp_riccati: stage " + std::to_string(i) + ": " + name + " bounds cross at index " +
                        std::to_string(j) + " (" + std::to_string(lo(j)) + " > " + std::to_string(hi(j)) + ")";
          return true;
        }
      return false;
    };
    if ((i > 0 && crossed(st.lbx, st.ubx, "state")) || crossed(st.lbu, st.ubu, "input") ||
        crossed(st.lg, st.ug, "row")) {
      fill_solution(qp, ws, sol);
      return;
    }
  }

  const auto m = static_cast<double>(ws.s.size());
  for (int it = 0;; ++it) {
    const Residuals r = residuals(qp, ws);
    if (!r.finite()) {
      sol.status = QpStatus::kNotConvex;
      sol.message = "solve_ocp_qp_riccati: a non-finite iterate after " + std::to_string(it) + " iterations (" +
                    describe(r) + ")";
      break;
    }
    if (r.converged(tol, tol_comp)) {
      sol.status = QpStatus::kSolved;
      break;
    }
    const double big = kDivergence * scale;
    double zmax = ws.lam.size() > 0 ? ws.lam.maxCoeff() : 0.0;
    for (const auto& w : ws.stages) zmax = std::max({zmax, inf_norm(w.x), inf_norm(w.u)});
    if (zmax > big) {
      sol.status = QpStatus::kInfeasible;
      sol.message = "solve_ocp_qp_riccati: the iterates diverge (|lambda|, |x|, |u| up to " + fmt(zmax) +
                    ") after " + std::to_string(it) + " iterations: the QP is probably infeasible (" + describe(r) +
                    ")";
      break;
    }
    if (it >= options.max_iterations) {
      sol.status = QpStatus::kMaxIterations;
      sol.message = "solve_ocp_qp_riccati: not converged in " + std::to_string(it) + " iterations: " + describe(r) +
                    " (tolerance " + fmt(tol) + ")";
      break;
    }
    std::string failure;
    if (!factor(qp, ws, failure)) {
      // With complementarity already converged, the failure is the rounding of the huge
      // weights of active sides (see kRegularization): the tolerance is out of reach.
      const bool stalled = it > 0 && r.comp <= tol_comp && r.dyn <= tol && r.cons <= tol;
      sol.status = stalled ? QpStatus::kMaxIterations : QpStatus::kNotConvex;
      sol.message = stalled ? "solve_ocp_qp_riccati: stalled after " + std::to_string(it) + " iterations at " +
                                  describe(r) + " (tolerance " + std::to_string(tol) + "): " + failure
                            : failure;
      break;
    }
    double alpha = 1.0;
    if (ws.s.size() > 0) {
      // Predictor (affine scaling).
      ws.rm = ws.s.cwiseProduct(ws.lam);
      solve_step(qp, ws);
      const double a_aff = max_step(ws);
      const double mu_aff = (ws.s + a_aff * ws.ds).dot(ws.lam + a_aff * ws.dlam) / m;
      const double sigma = std::pow(std::clamp(mu_aff / r.mu, 0.0, 1.0), 3);
      // Corrector: centring towards sigma mu and the second-order term.
      ws.ds_aff = ws.ds;
      ws.dlam_aff = ws.dlam;
      ws.rm = ws.s.cwiseProduct(ws.lam) + ws.ds_aff.cwiseProduct(ws.dlam_aff);
      // The target never below a tenth of the complementarity tolerance: a smaller mu is not
      // needed, and its weights lambda / s ~ lambda^2 / mu would only add rounding errors
      // to the stationarity (see kRegularization).
      ws.rm.array() -= std::max(sigma * r.mu, 0.1 * tol_comp);
      solve_step(qp, ws);
      alpha = std::min(1.0, kFractionToBoundary * max_step(ws));
    } else {
      ws.rm.resize(0);
      solve_step(qp, ws);
    }
    for (int i = 0; i <= N; ++i) {
      auto& w = ws.stages[static_cast<std::size_t>(i)];
      if (i > 0) w.x += alpha * w.dx;
      w.u += alpha * w.du;
      if (i < N) w.pi += alpha * w.dpi;
    }
    ws.s += alpha * ws.ds;
    ws.lam += alpha * ws.dlam;
    sol.iterations = it + 1;
  }
  fill_solution(qp, ws, sol);
}

OcpQpSolution solve_ocp_qp_riccati(const OcpQp& qp, const OcpQpIpmOptions& options) {
  OcpQpIpmWorkspace ws(qp);
  OcpQpSolution sol;
  solve_ocp_qp_riccati(qp, options, ws, sol);
  return sol;
}

}  // namespace magmas::ocp
