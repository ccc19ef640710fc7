// The stage-wise OCP QP (magmas/qp/ocp_qp.hpp): size checks, the dense form for the
// reference solvers and the KKT residual of a solution.
#include "magmas/qp/ocp_qp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "magmas/core/error.hpp"
#include "qp_checks.hpp"

namespace magmas::ocp {

using detail::dims;
using detail::require;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Empty if `m` is rows x cols with finite entries, else the message (stage, name, size).
ValidationError check_matrix(const Eigen::MatrixXd& m, Eigen::Index rows, Eigen::Index cols, int stage,
                             const char* name) {
  // The message is built only on a failure: validate() runs on every solve, which must not allocate.
  auto where = [&] { return "OcpQp: stage " + std::to_string(stage) + ": " + name + " "; };
  if (m.rows() != rows || m.cols() != cols)
    return where() + "is " + dims(m) + ", expected " + std::to_string(rows) + "x" + std::to_string(cols);
  if (!m.allFinite()) return where() + "(" + dims(m) + ") has a non-finite entry";
  return std::nullopt;
}

/// As check_matrix for a vector; a bound (`bound`) may be infinite, not NaN.
ValidationError check_vector(const Eigen::VectorXd& v, Eigen::Index n, int stage, const char* name, bool bound) {
  auto where = [&] { return "OcpQp: stage " + std::to_string(stage) + ": " + name + " "; };
  if (v.size() != n) return where() + "has dim " + std::to_string(v.size()) + ", expected " + std::to_string(n);
  if (bound ? v.hasNaN() : !v.allFinite())
    return where() + "(dim " + std::to_string(n) + ") has a " + (bound ? "NaN" : "non-finite") + " entry";
  return std::nullopt;
}

double max_abs_finite(const Eigen::MatrixXd& m) {
  double a = 0.0;
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      if (std::isfinite(m(i, j))) a = std::max(a, std::abs(m(i, j)));
  return a;
}

/// max(a, b) that turns a NaN into +inf (std::max drops a NaN second argument).
double nan_max(double a, double b) { return (std::isnan(a) || std::isnan(b)) ? kInf : std::max(a, b); }

}  // namespace

ValidationError OcpQp::validate() const {
  if (stages.empty()) return std::string("OcpQp: no stages (need N + 1 >= 1)");
  const int N = horizon();
  for (int i = 0; i <= N; ++i) {
    const OcpQpStage& s = stages[static_cast<std::size_t>(i)];
    const Eigen::Index nx = s.Q.rows(), nu = s.R.rows(), ng = s.lg.size();
    ValidationError e;
    if ((e = check_matrix(s.Q, nx, nx, i, "Q"))) return e;
    if ((e = check_matrix(s.R, nu, nu, i, "R"))) return e;
    if ((e = check_matrix(s.S, nu, nx, i, "S"))) return e;
    if ((e = check_vector(s.q, nx, i, "q", false))) return e;
    if ((e = check_vector(s.r, nu, i, "r", false))) return e;
    if (i > 0) {
      if ((e = check_vector(s.lbx, nx, i, "lbx", true))) return e;
      if ((e = check_vector(s.ubx, nx, i, "ubx", true))) return e;
    } else if ((s.lbx.size() != 0 && s.lbx.size() != nx) || (s.ubx.size() != 0 && s.ubx.size() != nx)) {
      return "OcpQp: stage 0: lbx / ubx have dims " + std::to_string(s.lbx.size()) + " / " +
             std::to_string(s.ubx.size()) + ", expected 0 or " + std::to_string(nx) + " (they are ignored)";
    }
    if ((e = check_vector(s.lbu, nu, i, "lbu", true))) return e;
    if ((e = check_vector(s.ubu, nu, i, "ubu", true))) return e;
    if ((e = check_matrix(s.C, ng, nx, i, "C"))) return e;
    if ((e = check_matrix(s.D, ng, nu, i, "D"))) return e;
    if ((e = check_vector(s.lg, ng, i, "lg", true))) return e;
    if ((e = check_vector(s.ug, ng, i, "ug", true))) return e;
    if (i < N) {
      const Eigen::Index nx1 = stages[static_cast<std::size_t>(i) + 1].Q.rows();
      if ((e = check_matrix(s.A, nx1, nx, i, "A"))) return e;
      if ((e = check_matrix(s.B, nx1, nu, i, "B"))) return e;
      if ((e = check_vector(s.b, nx1, i, "b", false))) return e;
    } else if (s.A.size() != 0 || s.B.size() != 0 || s.b.size() != 0) {
      return "OcpQp: stage " + std::to_string(N) + " (the last): A, B, b must be empty, are " + dims(s.A) + ", " +
             dims(s.B) + ", dim " + std::to_string(s.b.size());
    }
  }
  if (x0.size() != stages[0].Q.rows())
    return "OcpQp: x0 has dim " + std::to_string(x0.size()) + ", expected nx_0 = " + std::to_string(stages[0].Q.rows());
  if (!x0.allFinite()) return std::string("OcpQp: x0 has a non-finite entry");
  return std::nullopt;
}

int OcpQp::total_inputs() const {
  int n = 0;
  for (const auto& s : stages) n += s.nu();
  return n;
}

int OcpQp::total_states() const {
  int n = 0;
  for (std::size_t i = 1; i < stages.size(); ++i) n += stages[i].nx();
  return n;
}

OcpQpDense to_dense(const OcpQp& qp) {
  require_valid(qp.validate());
  const int N = qp.horizon();
  const int n = qp.total_inputs() + qp.total_states();
  int m = 0;
  for (int i = 0; i <= N; ++i) {
    m += qp.stages[static_cast<std::size_t>(i)].ng();
    if (i < N) m += qp.stages[static_cast<std::size_t>(i) + 1].nx();
  }
  OcpQpDense d;
  d.H = Eigen::MatrixXd::Zero(n, n);
  d.A = Eigen::MatrixXd::Zero(m, n);
  d.g = Eigen::VectorXd::Zero(n);
  d.lo = Eigen::VectorXd::Constant(n, -kInf);
  d.hi = Eigen::VectorXd::Constant(n, kInf);
  d.bl.resize(m);
  d.bu.resize(m);
  // Offsets of x_i (i >= 1) and u_i in w.
  std::vector<int> ox(static_cast<std::size_t>(N) + 1, 0), ou(static_cast<std::size_t>(N) + 1, 0);
  int k = 0;
  for (int i = 0; i <= N; ++i) {
    const auto& s = qp.stages[static_cast<std::size_t>(i)];
    if (i > 0) {
      ox[static_cast<std::size_t>(i)] = k;
      k += s.nx();
    }
    ou[static_cast<std::size_t>(i)] = k;
    k += s.nu();
  }
  const Eigen::VectorXd& x0 = qp.x0;
  int row = 0;
  for (int i = 0; i <= N; ++i) {
    const auto si = static_cast<std::size_t>(i);
    const auto& s = qp.stages[si];
    const int nx = s.nx(), nu = s.nu(), ng = s.ng(), xo = ox[si], uo = ou[si];
    d.H.block(uo, uo, nu, nu) = s.R;
    d.g.segment(uo, nu) = s.r;
    d.lo.segment(uo, nu) = s.lbu;
    d.hi.segment(uo, nu) = s.ubu;
    if (i == 0) {
      d.g.segment(uo, nu) += s.S * x0;
      d.constant = 0.5 * x0.dot(s.Q * x0) + s.q.dot(x0);
    } else {
      d.H.block(xo, xo, nx, nx) = s.Q;
      d.H.block(uo, xo, nu, nx) = s.S;
      d.H.block(xo, uo, nx, nu) = s.S.transpose();
      d.g.segment(xo, nx) = s.q;
      d.lo.segment(xo, nx) = s.lbx;
      d.hi.segment(xo, nx) = s.ubx;
    }
    if (i < N) {
      const int nx1 = qp.stages[si + 1].nx();
      d.A.block(row, ox[si + 1], nx1, nx1).setIdentity();
      d.A.block(row, uo, nx1, nu) = -s.B;
      Eigen::VectorXd rhs = s.b;
      if (i == 0) rhs += s.A * x0;
      else d.A.block(row, xo, nx1, nx) = -s.A;
      d.bl.segment(row, nx1) = rhs;
      d.bu.segment(row, nx1) = rhs;
      row += nx1;
    }
    d.A.block(row, uo, ng, nu) = s.D;
    if (i == 0) {
      const Eigen::VectorXd cx = s.C * x0;
      d.bl.segment(row, ng) = s.lg - cx;
      d.bu.segment(row, ng) = s.ug - cx;
    } else {
      d.A.block(row, xo, ng, nx) = s.C;
      d.bl.segment(row, ng) = s.lg;
      d.bu.segment(row, ng) = s.ug;
    }
    row += ng;
  }
  return d;
}

void from_dense(const OcpQp& qp, const Eigen::VectorXd& w, std::vector<Eigen::VectorXd>& x,
                std::vector<Eigen::VectorXd>& u) {
  const int N = qp.horizon();
  const int n = qp.total_inputs() + qp.total_states();
  require(w.size() == n, "from_dense: w has dim " + std::to_string(w.size()) + ", expected " + std::to_string(n));
  x.resize(static_cast<std::size_t>(N) + 1);
  u.resize(static_cast<std::size_t>(N) + 1);
  int k = 0;
  for (int i = 0; i <= N; ++i) {
    const auto si = static_cast<std::size_t>(i);
    const auto& s = qp.stages[si];
    if (i == 0) {
      x[0] = qp.x0;
    } else {
      x[si] = w.segment(k, s.nx());
      k += s.nx();
    }
    u[si] = w.segment(k, s.nu());
    k += s.nu();
  }
}

double ocp_qp_data_scale(const OcpQp& qp) {
  double scale = max_abs_finite(qp.x0);
  for (std::size_t i = 0; i < qp.stages.size(); ++i) {
    const auto& s = qp.stages[i];
    for (const Eigen::MatrixXd* m : {&s.A, &s.B, &s.Q, &s.S, &s.R, &s.C, &s.D}) scale = std::max(scale, max_abs_finite(*m));
    for (const Eigen::VectorXd* v : {&s.b, &s.q, &s.r, &s.lbu, &s.ubu, &s.lg, &s.ug})
      scale = std::max(scale, max_abs_finite(*v));
    if (i > 0) scale = std::max({scale, max_abs_finite(s.lbx), max_abs_finite(s.ubx)});
  }
  return 1.0 + scale;
}

double ocp_qp_kkt_residual(const OcpQp& qp, const OcpQpSolution& sol) {
  require_valid(qp.validate());
  const int N = qp.horizon();
  const auto n1 = static_cast<std::size_t>(N) + 1;
  require(sol.x.size() == n1 && sol.u.size() == n1 && sol.y_x.size() == n1 && sol.y_u.size() == n1 &&
              sol.y_g.size() == n1 && sol.pi.size() == static_cast<std::size_t>(N),
          "ocp_qp_kkt_residual: the solution has " + std::to_string(sol.x.size()) + " stages of x, " +
              std::to_string(sol.u.size()) + " of u, " + std::to_string(sol.pi.size()) + " of pi, expected " +
              std::to_string(n1) + ", " + std::to_string(n1) + ", " + std::to_string(N) + " (and as many y)");
  const double scale = ocp_qp_data_scale(qp);
  double stat = 0.0, prim = 0.0, dual = 0.0, comp = 0.0;
  // One bounded quantity v with signed multiplier y and bounds [lo, hi].
  auto bound = [&](double v, double y, double lo, double hi) {
    prim = nan_max(prim, std::max({lo - v, v - hi, 0.0}));
    if (std::isnan(v)) prim = kInf;
    if (y > 0.0) {
      if (std::isfinite(lo)) comp = nan_max(comp, y * std::abs(v - lo));
      else dual = nan_max(dual, y);
    } else if (y < 0.0) {
      if (std::isfinite(hi)) comp = nan_max(comp, -y * std::abs(hi - v));
      else dual = nan_max(dual, -y);
    } else if (std::isnan(y)) {
      dual = kInf;
    }
  };
  auto check_size = [&](const Eigen::VectorXd& v, Eigen::Index n, int i, const char* name) {
    require(v.size() == n, "ocp_qp_kkt_residual: stage " + std::to_string(i) + ": " + name + " has dim " +
                               std::to_string(v.size()) + ", expected " + std::to_string(n));
  };
  auto inf_norm = [](const Eigen::VectorXd& v) { return v.size() == 0 ? 0.0 : nan_max(0.0, v.cwiseAbs().maxCoeff()); };
  for (int i = 0; i <= N; ++i) {
    const auto si = static_cast<std::size_t>(i);
    const auto& s = qp.stages[si];
    const Eigen::VectorXd &x = sol.x[si], &u = sol.u[si];
    check_size(x, s.nx(), i, "x");
    check_size(u, s.nu(), i, "u");
    check_size(sol.y_x[si], s.nx(), i, "y_x");
    check_size(sol.y_u[si], s.nu(), i, "y_u");
    check_size(sol.y_g[si], s.ng(), i, "y_g");
    if (i < N) check_size(sol.pi[si], qp.stages[si + 1].nx(), i, "pi");
    if (i == 0) prim = nan_max(prim, inf_norm(x - qp.x0));
    // Stationarity in u (every stage) and in x (i >= 1: x_0 is fixed).
    Eigen::VectorXd gu = s.R * u + s.S * x + s.r - sol.y_u[si] - s.D.transpose() * sol.y_g[si];
    if (i < N) gu += s.B.transpose() * sol.pi[si];
    stat = nan_max(stat, inf_norm(gu));
    if (i > 0) {
      Eigen::VectorXd gx =
          s.Q * x + s.S.transpose() * u + s.q - sol.pi[si - 1] - sol.y_x[si] - s.C.transpose() * sol.y_g[si];
      if (i < N) gx += s.A.transpose() * sol.pi[si];
      stat = nan_max(stat, inf_norm(gx));
    }
    if (i < N) prim = nan_max(prim, inf_norm(s.A * x + s.B * u + s.b - sol.x[si + 1]));
    for (int j = 0; j < s.nu(); ++j) bound(u(j), sol.y_u[si](j), s.lbu(j), s.ubu(j));
    if (i > 0) {
      for (int j = 0; j < s.nx(); ++j) bound(x(j), sol.y_x[si](j), s.lbx(j), s.ubx(j));
    } else {
      dual = nan_max(dual, inf_norm(sol.y_x[0]));  // x_0 has no bounds: y_x[0] = 0
    }
    const Eigen::VectorXd gv = s.C * x + s.D * u;
    for (int j = 0; j < s.ng(); ++j) bound(gv(j), sol.y_g[si](j), s.lg(j), s.ug(j));
  }
  return std::max({stat, prim, dual, comp}) / scale;
}

}  // namespace magmas::ocp
