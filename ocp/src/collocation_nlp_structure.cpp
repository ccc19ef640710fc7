// The collocation NLP (collocation_nlp_structure.hpp): its construction (sizes,
// sparsity patterns, bounds) and its evaluations.
#include "magmas/ocp/collocation_nlp_structure.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <string>

#include "collocation_nlp_impl.hpp"
#include "magmas/core/error.hpp"

namespace magmas::ocp {

namespace {
constexpr double kInf = 2e19;  // Ipopt's default nlp_upper_bound_inf

double clamp_inf(double v) { return std::isinf(v) ? (v > 0 ? kInf : -kInf) : v; }
}  // namespace

CollocationNlpStructure::Impl::Impl(const CollocationProblem& problem, const PointFunction& f) : pb(problem), fn(f.clone()) {
  require_valid(validate(pb, *fn));
  nx = fn->nx();
  nu = fn->nu();
  nz = fn->nz();
  nf = fn->nf();
  N = pb.intervals;
  P = pb.points();
  nvar = P * nz + (pb.free_final_time ? 1 : 0);
  iT = pb.free_final_time ? P * nz : -1;
  dt0 = pb.final_time / (P - 1);
  F.assign(static_cast<size_t>(P) * nf, 0.0);
  J.assign(static_cast<size_t>(P) * nf * nz, 0.0);
  H.assign(static_cast<size_t>(P) * nz * nz, 0.0);
  W.assign(static_cast<size_t>(P) * nf, 0.0);
  WT.assign(static_cast<size_t>(P) * nf, 0.0);
  build_quadrature();
  build_constraints();
  probe_patterns();
  build_jacobian();
  build_hessian();
  build_bounds();
}

void CollocationNlpStructure::Impl::build_quadrature() {
  beta.assign(P, 0.0);
  if (pb.transcription == Transcription::kTrapezoidal) {
    for (int k = 0; k < N; ++k) {
      beta[k] += 0.5;
      beta[k + 1] += 0.5;
    }
  } else {
    for (int k = 0; k < N; ++k) {
      beta[2 * k] += 1.0 / 6.0;
      beta[2 * k + 1] += 4.0 / 6.0;
      beta[2 * k + 2] += 1.0 / 6.0;
    }
  }
}

void CollocationNlpStructure::Impl::build_constraints() {
  int row = 0;
  for (int k = 0; k < N; ++k) {
    if (pb.transcription == Transcription::kTrapezoidal) {
      Defect d;
      d.row0 = row;
      d.interval = k;
      d.lin = {{k + 1, 1.0}, {k, -1.0}};
      d.fterm = {{k, -0.5}, {k + 1, -0.5}};
      defects.push_back(d);
      row += nx;
    } else {
      const int a = 2 * k, c = 2 * k + 1, b = 2 * k + 2;
      Defect mid;
      mid.row0 = row;
      mid.interval = k;
      mid.label = "midpoint defect";
      mid.lin = {{c, 1.0}, {a, -0.5}, {b, -0.5}};
      mid.fterm = {{a, -1.0 / 8.0}, {b, 1.0 / 8.0}};
      defects.push_back(mid);
      row += nx;
      Defect simpson;
      simpson.row0 = row;
      simpson.interval = k;
      simpson.label = "Simpson defect";
      simpson.lin = {{b, 1.0}, {a, -1.0}};
      simpson.fterm = {{a, -1.0 / 6.0}, {c, -4.0 / 6.0}, {b, -1.0 / 6.0}};
      defects.push_back(simpson);
      row += nx;
    }
  }
  pc_row0 = row;
  ncon = row + static_cast<int>(pb.point_constraints.size());
  g_lo.assign(ncon, 0.0);
  g_hi.assign(ncon, 0.0);
  for (size_t i = 0; i < pb.point_constraints.size(); ++i) {
    g_lo[pc_row0 + i] = clamp_inf(pb.point_constraints[i].lower);
    g_hi[pc_row0 + i] = clamp_inf(pb.point_constraints[i].upper);
  }
}

void CollocationNlpStructure::Impl::probe_patterns() {
  // Structural zeros of dF/dz and of d^2 F/dz^2 are exact zeros of the AD
  // (and of central differences) everywhere; a nonzero at any of three
  // pseudo-random points (fixed seed) with random nonzero weights is structural.
  jpat.assign(static_cast<size_t>(nf) * nz, 0);
  hpat.assign(static_cast<size_t>(nz) * nz, 0);
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> uni(-1.0, 1.0), pos(0.5, 1.5);
  Eigen::VectorXd z(nz), w(nf), Fv(nf);
  Eigen::MatrixXd Jv(nf, nz), Hv(nz, nz);
  for (int trial = 0; trial < 3; ++trial) {
    for (int j = 0; j < nz; ++j) z(j) = uni(rng);
    for (int o = 0; o < nf; ++o) w(o) = pos(rng);
    fn->hessian(z.data(), w.data(), Fv.data(), Jv.data(), Hv.data());
    for (int i = 0; i < nf * nz; ++i)
      if (Jv.data()[i] != 0.0) jpat[i] = 1;
    for (int i = 0; i < nz * nz; ++i)
      if (Hv.data()[i] != 0.0) hpat[i] = 1;
  }
}

int CollocationNlpStructure::Impl::jslot(std::map<long long, int>& m, int r, int c) {
  const long long key = static_cast<long long>(r) * nvar + c;
  auto it = m.find(key);
  if (it != m.end()) return it->second;
  const int s = static_cast<int>(jrow.size());
  jrow.push_back(r);
  jcol.push_back(c);
  m.emplace(key, s);
  return s;
}

void CollocationNlpStructure::Impl::build_jacobian() {
  std::map<long long, int> m;
  for (const Defect& d : defects) {
    for (int r = 0; r < nx; ++r) {
      const int row = d.row0 + r;
      for (auto [q, a] : d.lin) jconst.push_back({jslot(m, row, var(q, r)), a});
      for (auto [q, c] : d.fterm) {
        for (int col = 0; col < nz; ++col)
          if (jpat[static_cast<size_t>(col) * nf + r]) dynamics_jacobian_entries.push_back({jslot(m, row, var(q, col)), q, r, col, c});
        if (iT >= 0) final_time_jacobian_entries.push_back({jslot(m, row, iT), q, r, c});
      }
    }
  }
  for (size_t i = 0; i < pb.point_constraints.size(); ++i) {
    const PointConstraint& pc = pb.point_constraints[i];
    const int row = pc_row0 + static_cast<int>(i);
    bool any = false;
    for (int col = 0; col < nz; ++col)
      if (jpat[static_cast<size_t>(col) * nf + pc.output]) {
        path_jacobian_entries.push_back({jslot(m, row, var(pc.point, col)), pc.point, pc.output, col});
        any = true;
      }
    if (!any) path_jacobian_entries.push_back({jslot(m, row, var(pc.point, 0)), pc.point, pc.output, 0});  // keep the row non-empty
  }
}

int CollocationNlpStructure::Impl::hslot(std::map<long long, int>& m, int r, int c) {
  if (r < c) std::swap(r, c);
  const long long key = static_cast<long long>(r) * nvar + c;
  auto it = m.find(key);
  if (it != m.end()) return it->second;
  const int s = static_cast<int>(hrow.size());
  hrow.push_back(r);
  hcol.push_back(c);
  m.emplace(key, s);
  return s;
}

void CollocationNlpStructure::Impl::build_hessian() {
  std::map<long long, int> m;
  for (int p = 0; p < P; ++p) {
    for (int j = 0; j < nz; ++j)
      for (int i = j; i < nz; ++i)
        if (hpat[static_cast<size_t>(j) * nz + i] || hpat[static_cast<size_t>(i) * nz + j])
          point_hessian_entries.push_back({hslot(m, var(p, i), var(p, j)), p, i, j});
    if (iT >= 0) {
      for (int j = 0; j < nz; ++j) {
        bool dep = false;  // does any T-scaled output (f or l) depend on z_j?
        for (int o = 0; o <= nx; ++o) dep = dep || jpat[static_cast<size_t>(j) * nf + o];
        if (dep) final_time_hessian_entries.push_back({hslot(m, iT, var(p, j)), p, j});
      }
    }
  }
  if (pb.smoothness.size() == nu) {
    for (int p = 0; p + 1 < P; ++p)
      for (int i = 0; i < nu; ++i) {
        const double s = pb.smoothness(i);
        if (s == 0.0) continue;
        const double c = 2.0 * s / dt0;
        const int a = var(p, nx + i), b = var(p + 1, nx + i);
        constant_hessian_entries.push_back({hslot(m, a, a), c});
        constant_hessian_entries.push_back({hslot(m, b, b), c});
        constant_hessian_entries.push_back({hslot(m, b, a), -c});
      }
  }
  const TrackingCost& tc = pb.tracking;
  const double h = pb.final_time / N;
  for (int p = 0; p < P; ++p) {
    for (int i = 0; i < nx; ++i) {
      double c = tc.state_weight.size() == nx ? 2.0 * h * beta[p] * tc.state_weight(i) : 0.0;
      if (p == P - 1 && tc.terminal_weight.size() == nx) c += 2.0 * tc.terminal_weight(i);
      if (c != 0.0) constant_hessian_entries.push_back({hslot(m, var(p, i), var(p, i)), c});
    }
    if (tc.control_weight.size() == nu)
      for (int i = 0; i < nu; ++i)
        if (tc.control_weight(i) != 0.0)
          constant_hessian_entries.push_back({hslot(m, var(p, nx + i), var(p, nx + i)), 2.0 * h * beta[p] * tc.control_weight(i)});
  }
  if (hrow.empty()) hslot(m, 0, 0);  // Ipopt wants at least the structure; a zero entry
}

void CollocationNlpStructure::Impl::build_bounds() {
  x_lo.assign(nvar, -kInf);
  x_hi.assign(nvar, kInf);
  for (int p = 0; p < P; ++p) {
    for (int i = 0; i < nx; ++i) {
      if (pb.x_lower.size() == nx) x_lo[var(p, i)] = clamp_inf(pb.x_lower(i));
      if (pb.x_upper.size() == nx) x_hi[var(p, i)] = clamp_inf(pb.x_upper(i));
    }
    for (int i = 0; i < nu; ++i) {
      if (pb.u_lower.size() == nu) x_lo[var(p, nx + i)] = clamp_inf(pb.u_lower(i));
      if (pb.u_upper.size() == nu) x_hi[var(p, nx + i)] = clamp_inf(pb.u_upper(i));
    }
  }
  for (int i = 0; i < nx; ++i) {
    if (pb.x_initial.size() == nx && !std::isnan(pb.x_initial(i)))
      x_lo[var(0, i)] = x_hi[var(0, i)] = pb.x_initial(i);
    if (pb.x_final.size() == nx && !std::isnan(pb.x_final(i)))
      x_lo[var(P - 1, i)] = x_hi[var(P - 1, i)] = pb.x_final(i);
  }
  for (int i = 0; i < nu; ++i)
    if (pb.u_initial.size() == nu && !std::isnan(pb.u_initial(i)))
      x_lo[var(0, nx + i)] = x_hi[var(0, nx + i)] = pb.u_initial(i);
  if (iT >= 0) {
    x_lo[iT] = pb.final_time_min;
    x_hi[iT] = pb.final_time_max;
  }
}

bool CollocationNlpStructure::Impl::same(const std::vector<double>& cache, const double* w) const {
  return cache.size() == static_cast<size_t>(nvar) && std::memcmp(cache.data(), w, sizeof(double) * nvar) == 0;
}

void CollocationNlpStructure::Impl::eval_values(const double* w) {
  if (have_val && same(x_val, w)) return;
  for (int p = 0; p < P; ++p) fn->eval(w + var(p, 0), &F[static_cast<size_t>(p) * nf]);
  x_val.assign(w, w + nvar);
  have_val = true;
}

void CollocationNlpStructure::Impl::eval_jacobians(const double* w) {
  if (have_jac && same(x_jac, w)) return;
  for (int p = 0; p < P; ++p)
    fn->jacobian(w + var(p, 0), &F[static_cast<size_t>(p) * nf], &J[static_cast<size_t>(p) * nf * nz]);
  x_jac.assign(w, w + nvar);
  x_val = x_jac;
  have_jac = have_val = true;
}

double CollocationNlpStructure::Impl::objective(const double* w) {
  eval_values(w);
  const double Tv = T(w);
  double obj = iT >= 0 ? pb.time_weight * Tv : 0.0;
  double run = 0.0;
  for (int p = 0; p < P; ++p) run += beta[p] * Fp(p, nx);
  obj += Tv / N * run;
  if (pb.smoothness.size() == nu)
    for (int p = 0; p + 1 < P; ++p)
      for (int i = 0; i < nu; ++i) {
        const double du = w[var(p + 1, nx + i)] - w[var(p, nx + i)];
        obj += pb.smoothness(i) * du * du / dt0;
      }
  if (!pb.tracking.empty()) tracking_terms(w, &obj, nullptr);
  return obj;
}

void CollocationNlpStructure::Impl::tracking_terms(const double* w, double* obj, double* grad) const {
  const TrackingCost& tc = pb.tracking;
  const double h = pb.final_time / N;
  auto ref = [](const Eigen::MatrixXd& r, int i, int p) { return r.size() ? r(i, p) : 0.0; };
  auto add = [&](int v, double weight, double r) {
    const double e = w[v] - r;
    if (obj) *obj += weight * e * e;
    if (grad) grad[v] += 2.0 * weight * e;
  };
  for (int p = 0; p < P; ++p) {
    if (tc.state_weight.size() == nx)
      for (int i = 0; i < nx; ++i) add(var(p, i), h * beta[p] * tc.state_weight(i), ref(tc.state_reference, i, p));
    if (tc.control_weight.size() == nu)
      for (int i = 0; i < nu; ++i)
        add(var(p, nx + i), h * beta[p] * tc.control_weight(i), ref(tc.control_reference, i, p));
  }
  if (tc.terminal_weight.size() == nx)
    for (int i = 0; i < nx; ++i) add(var(P - 1, i), tc.terminal_weight(i), ref(tc.state_reference, i, P - 1));
}

void CollocationNlpStructure::Impl::objective_gradient(const double* w, double* grad) {
  eval_jacobians(w);
  const double Tv = T(w);
  std::fill(grad, grad + nvar, 0.0);
  for (int p = 0; p < P; ++p)
    for (int c = 0; c < nz; ++c) grad[var(p, c)] += Tv / N * beta[p] * Jp(p, nx, c);
  if (iT >= 0) {
    double run = 0.0;
    for (int p = 0; p < P; ++p) run += beta[p] * Fp(p, nx);
    grad[iT] = pb.time_weight + run / N;
  }
  if (pb.smoothness.size() == nu)
    for (int p = 0; p + 1 < P; ++p)
      for (int i = 0; i < nu; ++i) {
        const double g = 2.0 * pb.smoothness(i) * (w[var(p + 1, nx + i)] - w[var(p, nx + i)]) / dt0;
        grad[var(p + 1, nx + i)] += g;
        grad[var(p, nx + i)] -= g;
      }
  if (!pb.tracking.empty()) tracking_terms(w, nullptr, grad);
}

void CollocationNlpStructure::Impl::constraints(const double* w, double* g) {
  eval_values(w);
  const double h = T(w) / N;
  for (const Defect& d : defects)
    for (int r = 0; r < nx; ++r) {
      double s = 0.0;
      for (auto [q, a] : d.lin) s += a * w[var(q, r)];
      for (auto [q, c] : d.fterm) s += h * c * Fp(q, r);
      g[d.row0 + r] = s;
    }
  for (size_t i = 0; i < pb.point_constraints.size(); ++i) {
    const PointConstraint& pc = pb.point_constraints[i];
    g[pc_row0 + i] = Fp(pc.point, pc.output);
  }
}

void CollocationNlpStructure::Impl::jacobian_values(const double* w, double* v) {
  eval_jacobians(w);
  const double Tv = T(w);
  std::fill(v, v + jrow.size(), 0.0);
  for (const JConst& c : jconst) v[c.slot] += c.v;
  for (const DynamicsJacobianEntry& e : dynamics_jacobian_entries) v[e.slot] += Tv / N * e.coef * Jp(e.point, e.out, e.col);
  for (const FinalTimeJacobianEntry& e : final_time_jacobian_entries) v[e.slot] += e.coef / N * Fp(e.point, e.out);
  for (const PathJacobianEntry& e : path_jacobian_entries) v[e.slot] += Jp(e.point, e.out, e.col);
}

void CollocationNlpStructure::Impl::hessian_values(const double* w, double sigma, const double* lambda, double* v) {
  const double Tv = T(w);
  std::fill(W.begin(), W.end(), 0.0);
  std::fill(WT.begin(), WT.end(), 0.0);
  for (const Defect& d : defects)
    for (int r = 0; r < nx; ++r) {
      const double l = lambda[d.row0 + r];
      for (auto [q, c] : d.fterm) {
        W[static_cast<size_t>(q) * nf + r] += l * Tv / N * c;
        WT[static_cast<size_t>(q) * nf + r] += l * c / N;
      }
    }
  for (int p = 0; p < P; ++p) {
    W[static_cast<size_t>(p) * nf + nx] += sigma * Tv / N * beta[p];
    WT[static_cast<size_t>(p) * nf + nx] += sigma * beta[p] / N;
  }
  for (size_t i = 0; i < pb.point_constraints.size(); ++i) {
    const PointConstraint& pc = pb.point_constraints[i];
    W[static_cast<size_t>(pc.point) * nf + pc.output] += lambda[pc_row0 + i];
  }
  for (int p = 0; p < P; ++p)
    fn->hessian(w + var(p, 0), &W[static_cast<size_t>(p) * nf], &F[static_cast<size_t>(p) * nf],
                &J[static_cast<size_t>(p) * nf * nz], &H[static_cast<size_t>(p) * nz * nz]);
  x_jac.assign(w, w + nvar);
  x_val = x_jac;
  have_jac = have_val = true;
  std::fill(v, v + hrow.size(), 0.0);
  for (const PointHessianEntry& e : point_hessian_entries) v[e.slot] += H[static_cast<size_t>(e.point) * nz * nz + static_cast<size_t>(e.j) * nz + e.i];
  for (const FinalTimeHessianEntry& e : final_time_hessian_entries) {
    double s = 0.0;
    for (int o = 0; o <= nx; ++o) s += WT[static_cast<size_t>(e.point) * nf + o] * Jp(e.point, o, e.j);
    v[e.slot] += s;
  }
  for (const ConstantHessianEntry& e : constant_hessian_entries) v[e.slot] += sigma * e.v;
}

double CollocationNlpStructure::Impl::max_defect(const double* w) {
  std::vector<double> g(ncon);
  constraints(w, g.data());
  double m = 0.0;
  for (int i = 0; i < pc_row0; ++i) m = std::max(m, std::abs(g[i]));
  return m;
}

double CollocationNlpStructure::Impl::constraint_violation(const double* w) {
  std::vector<double> g(ncon);
  constraints(w, g.data());
  double m = 0.0;
  for (int i = 0; i < ncon; ++i) m = std::max({m, g_lo[i] - g[i], g[i] - g_hi[i]});
  for (int i = 0; i < nvar; ++i) m = std::max({m, x_lo[i] - w[i], w[i] - x_hi[i]});
  return m;
}

std::string CollocationNlpStructure::Impl::state_name(int i) const {
  return static_cast<int>(pb.state_names.size()) == nx ? pb.state_names[i] : "x_" + std::to_string(i + 1);
}

std::string CollocationNlpStructure::Impl::control_name(int i) const {
  return static_cast<int>(pb.control_names.size()) == nu ? pb.control_names[i] : "u_" + std::to_string(i + 1);
}

std::vector<ConstraintViolation> CollocationNlpStructure::Impl::violations(const double* w, int count, double threshold) {
  std::vector<double> g(ncon);
  constraints(w, g.data());
  const double Tv = T(w), h = Tv / N;
  auto time_of = [&](int p) { return Tv * p / (P - 1); };
  std::vector<ConstraintViolation> all;
  // slack: what the solver itself tolerates (Ipopt relaxes variable bounds by
  // bound_relax_factor = 1e-8 relative), so that it is not reported as a violation.
  auto add = [&](ConstraintViolation v, double scale, double slack = 0.0) {
    v.amount = std::max(v.lower - v.value, v.value - v.upper);
    v.scaled = v.amount / scale;
    if (v.scaled > threshold && v.amount > slack) all.push_back(std::move(v));
  };
  for (const Defect& d : defects)
    for (int r = 0; r < nx; ++r) {
      ConstraintViolation v;
      v.kind = "defect";
      v.name = std::string(d.label) + " of " + state_name(r);
      v.time_begin = d.interval * h;
      v.time_end = (d.interval + 1) * h;
      v.value = g[d.row0 + r];
      v.lower = v.upper = 0.0;
      add(std::move(v), 1.0);
    }
  for (size_t i = 0; i < pb.point_constraints.size(); ++i) {
    const PointConstraint& pc = pb.point_constraints[i];
    ConstraintViolation v;
    v.kind = "path";
    v.name = pc.name.empty() ? "output " + std::to_string(pc.output) : pc.name;
    v.time_begin = v.time_end = time_of(pc.point);
    v.value = g[pc_row0 + i];
    v.lower = pc.lower;
    v.upper = pc.upper;
    add(std::move(v), pc.scale > 0.0 ? pc.scale : 1.0);
  }
  for (int p = 0; p < P; ++p)
    for (int c = 0; c < nz; ++c) {
      const int iv = var(p, c);
      ConstraintViolation v;
      v.kind = "bound";
      const std::string what = c < nx ? state_name(c) : control_name(c - nx);
      const bool fixed = x_lo[iv] == x_hi[iv];
      if (fixed)
        v.name = (p == 0 ? "initial condition " : p == P - 1 ? "terminal condition " : "fixed value of ") + what;
      else
        v.name = (w[iv] < x_lo[iv] ? "lower bound of " : "upper bound of ") + what;
      v.time_begin = v.time_end = time_of(p);
      v.value = w[iv];
      v.lower = x_lo[iv];
      v.upper = x_hi[iv];
      const double b = w[iv] < x_lo[iv] ? x_lo[iv] : x_hi[iv];
      add(std::move(v), 1.0, 2e-8 * std::max(1.0, std::abs(b)));
    }
  if (iT >= 0) {
    ConstraintViolation v;
    v.kind = "bound";
    v.name = "final time bound";
    v.time_begin = v.time_end = Tv;
    v.value = Tv;
    v.lower = x_lo[iT];
    v.upper = x_hi[iT];
    add(std::move(v), 1.0);
  }
  std::stable_sort(all.begin(), all.end(),
                   [](const ConstraintViolation& a, const ConstraintViolation& b) { return a.scaled > b.scaled; });
  if (static_cast<int>(all.size()) > count) all.resize(std::max(0, count));
  return all;
}

Eigen::VectorXd CollocationNlpStructure::Impl::pack(const CollocationGuess& guess) const {
  if (guess.states.rows() != nx || guess.states.cols() != P || guess.controls.rows() != nu ||
      guess.controls.cols() != P)
    throw InputError("collocation guess: states must be " + std::to_string(nx) + " x " + std::to_string(P) +
                     " and controls " + std::to_string(nu) + " x " + std::to_string(P) + ", found " +
                     std::to_string(guess.states.rows()) + " x " + std::to_string(guess.states.cols()) +
                     " and " + std::to_string(guess.controls.rows()) + " x " +
                     std::to_string(guess.controls.cols()));
  Eigen::VectorXd w(nvar);
  for (int p = 0; p < P; ++p) {
    w.segment(var(p, 0), nx) = guess.states.col(p);
    w.segment(var(p, nx), nu) = guess.controls.col(p);
  }
  if (iT >= 0) w(iT) = guess.final_time > 0 ? guess.final_time : pb.final_time;
  return w;
}

// ---------------------------------------------------------------------------
// CollocationNlpStructure (public face of Impl, for tests)
// ---------------------------------------------------------------------------

CollocationNlpStructure::CollocationNlpStructure(const CollocationProblem& problem, const PointFunction& f)
    : impl_(std::make_unique<Impl>(problem, f)) {}
CollocationNlpStructure::~CollocationNlpStructure() = default;
int CollocationNlpStructure::variables() const { return impl_->nvar; }
int CollocationNlpStructure::constraints() const { return impl_->ncon; }
int CollocationNlpStructure::jacobian_nonzeros() const { return static_cast<int>(impl_->jrow.size()); }
int CollocationNlpStructure::hessian_nonzeros() const { return static_cast<int>(impl_->hrow.size()); }
const std::vector<int>& CollocationNlpStructure::jacobian_rows() const { return impl_->jrow; }
const std::vector<int>& CollocationNlpStructure::jacobian_cols() const { return impl_->jcol; }
const std::vector<int>& CollocationNlpStructure::hessian_rows() const { return impl_->hrow; }
const std::vector<int>& CollocationNlpStructure::hessian_cols() const { return impl_->hcol; }
double CollocationNlpStructure::objective(const Eigen::VectorXd& w) { return impl_->objective(w.data()); }
Eigen::VectorXd CollocationNlpStructure::objective_gradient(const Eigen::VectorXd& w) {
  Eigen::VectorXd g(impl_->nvar);
  impl_->objective_gradient(w.data(), g.data());
  return g;
}
Eigen::VectorXd CollocationNlpStructure::constraint_values(const Eigen::VectorXd& w) {
  Eigen::VectorXd g(impl_->ncon);
  impl_->constraints(w.data(), g.data());
  return g;
}
Eigen::VectorXd CollocationNlpStructure::jacobian_values(const Eigen::VectorXd& w) {
  Eigen::VectorXd v(jacobian_nonzeros());
  impl_->jacobian_values(w.data(), v.data());
  return v;
}
Eigen::VectorXd CollocationNlpStructure::hessian_values(const Eigen::VectorXd& w, double sigma,
                                                        const Eigen::VectorXd& lambda) {
  Eigen::VectorXd v(hessian_nonzeros());
  impl_->hessian_values(w.data(), sigma, lambda.data(), v.data());
  return v;
}
Eigen::VectorXd CollocationNlpStructure::pack(const CollocationGuess& guess) const { return impl_->pack(guess); }

}  // namespace magmas::ocp
