// Direct collocation NLP (collocation.hpp): structure, evaluations, Ipopt TNLP.
#include "magmas/ocp/collocation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <string>

#include "IpIpoptApplication.hpp"
#include "IpSolveStatistics.hpp"
#include "IpTNLP.hpp"
#include "magmas/core/error.hpp"

namespace magmas::ocp {

const char* to_string(Transcription t) {
  return t == Transcription::kTrapezoidal ? "trapezoidal" : "hermite-simpson";
}

// ---------------------------------------------------------------------------
// NumDiffPointFunction
// ---------------------------------------------------------------------------

NumDiffPointFunction::NumDiffPointFunction(std::unique_ptr<PointFunction> base, double step)
    : base_(std::move(base)), step_(step) {
  const int nz = base_->nz(), nf = base_->nf();
  z_.resize(nz);
  Fp_.resize(nf);
  Fm_.resize(nf);
}

void NumDiffPointFunction::jacobian(const double* z, double* F, double* J) {
  const int nz = base_->nz(), nf = base_->nf();
  base_->eval(z, F);
  z_ = Eigen::Map<const Eigen::VectorXd>(z, nz);
  Eigen::Map<Eigen::MatrixXd> Jm(J, nf, nz);
  for (int j = 0; j < nz; ++j) {
    const double h = step_ * std::max(1.0, std::abs(z[j]));
    const double zj = z_(j);
    z_(j) = zj + h;
    base_->eval(z_.data(), Fp_.data());
    z_(j) = zj - h;
    base_->eval(z_.data(), Fm_.data());
    z_(j) = zj;
    Jm.col(j) = (Fp_ - Fm_) / (2.0 * h);
  }
}

void NumDiffPointFunction::hessian(const double* z, const double* w, double* F, double* J, double* H) {
  // H of phi = w^T F by central second differences of phi itself (Nocedal &
  // Wright 2006, eq. 8.8 with central differences): 2 nz + 4 nz (nz - 1)/2
  // evaluations, the cheapest second-order-accurate FD Hessian, so that the
  // benchmark's baseline is a fair one (differencing FD Jacobians would cost
  // 2 nz (2 nz + 1) evaluations). Step eps^(1/4) ~ 1e-4 balances truncation
  // O(h^2) and roundoff O(eps / h^2).
  const int nz = base_->nz(), nf = base_->nf();
  jacobian(z, F, J);
  Eigen::Map<const Eigen::VectorXd> wv(w, nf);
  Eigen::Map<Eigen::MatrixXd> Hm(H, nz, nz);
  z_ = Eigen::Map<const Eigen::VectorXd>(z, nz);
  hs_.resize(nz);
  for (int j = 0; j < nz; ++j) hs_(j) = 1e-4 * std::max(1.0, std::abs(z[j]));
  auto phi = [&]() {
    base_->eval(z_.data(), Fp_.data());
    return wv.dot(Fp_);
  };
  const double phi0 = wv.dot(Eigen::Map<const Eigen::VectorXd>(F, nf));
  for (int i = 0; i < nz; ++i) {
    const double zi = z_(i), hi = hs_(i);
    z_(i) = zi + hi;
    const double pp = phi();
    z_(i) = zi - hi;
    const double pm = phi();
    z_(i) = zi;
    Hm(i, i) = (pp - 2.0 * phi0 + pm) / (hi * hi);
    for (int j = 0; j < i; ++j) {
      const double zj = z_(j), hj = hs_(j);
      double acc = 0.0;
      for (int si = -1; si <= 1; si += 2)
        for (int sj = -1; sj <= 1; sj += 2) {
          z_(i) = zi + si * hi;
          z_(j) = zj + sj * hj;
          acc += si * sj * phi();
        }
      z_(i) = zi;
      z_(j) = zj;
      Hm(i, j) = Hm(j, i) = acc / (4.0 * hi * hj);
    }
  }
}

// ---------------------------------------------------------------------------
// NLP structure
// ---------------------------------------------------------------------------

namespace {
constexpr double kInf = 2e19;  // Ipopt's default nlp_upper_bound_inf

double clamp_inf(double v) { return std::isinf(v) ? (v > 0 ? kInf : -kInf) : v; }
}  // namespace

struct CollocationNlpStructure::Impl {
  CollocationProblem pb;
  std::unique_ptr<PointFunction> fn;
  int nx = 0, nu = 0, nz = 0, nf = 0, P = 0, N = 0, nvar = 0, ncon = 0, iT = -1;
  double dt0 = 0.0;
  std::vector<double> beta;  // quadrature weight of point p, per unit h

  // One linear-plus-f block of nx defect rows: sum_lin a x_q + (T/N) sum_f c f(z_q).
  struct Defect {
    int row0 = 0;
    int interval = 0;
    const char* label = "defect";  // for diagnoses: "defect", "midpoint defect", "Simpson defect"
    std::vector<std::pair<int, double>> lin, fterm;
  };
  std::vector<Defect> defects;
  int pc_row0 = 0;
  std::vector<double> g_lo, g_hi, x_lo, x_hi;

  // Per-point structural patterns (probed at construction).
  std::vector<char> jpat, hpat;  // nf x nz, nz x nz (column-major)

  // Jacobian contributions.
  std::vector<int> jrow, jcol;
  struct JConst { int slot; double v; };
  struct JF { int slot, point, out, col; double coef; };  // (T/N) coef J_point(out, col)
  struct JFT { int slot, point, out; double coef; };      // (1/N) coef F_point(out)
  struct JP { int slot, point, out, col; };               // J_point(out, col)
  std::vector<JConst> jconst;
  std::vector<JF> jf;
  std::vector<JFT> jft;
  std::vector<JP> jp;

  // Hessian contributions (lower triangle).
  std::vector<int> hrow, hcol;
  struct HP { int slot, point, i, j; };  // H_point(i, j)
  struct HT { int slot, point, j; };     // cross term with T
  struct HC { int slot; double v; };     // constant (smoothness), times sigma
  std::vector<HP> hp;
  std::vector<HT> ht;
  std::vector<HC> hc;

  // Per-point caches.
  std::vector<double> F, J, H, W, WT;
  std::vector<double> x_val, x_jac;  // last evaluated decision vectors
  bool have_val = false, have_jac = false;

  int var(int p, int j) const { return p * nz + j; }
  double T(const double* w) const { return iT >= 0 ? w[iT] : pb.final_time; }

  Impl(const CollocationProblem& problem, const PointFunction& f) : pb(problem), fn(f.clone()) {
    validate(pb, *fn);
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

  void build_quadrature() {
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

  void build_constraints() {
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

  void probe_patterns() {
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

  int jslot(std::map<long long, int>& m, int r, int c) {
    const long long key = static_cast<long long>(r) * nvar + c;
    auto it = m.find(key);
    if (it != m.end()) return it->second;
    const int s = static_cast<int>(jrow.size());
    jrow.push_back(r);
    jcol.push_back(c);
    m.emplace(key, s);
    return s;
  }

  void build_jacobian() {
    std::map<long long, int> m;
    for (const Defect& d : defects) {
      for (int r = 0; r < nx; ++r) {
        const int row = d.row0 + r;
        for (auto [q, a] : d.lin) jconst.push_back({jslot(m, row, var(q, r)), a});
        for (auto [q, c] : d.fterm) {
          for (int col = 0; col < nz; ++col)
            if (jpat[static_cast<size_t>(col) * nf + r]) jf.push_back({jslot(m, row, var(q, col)), q, r, col, c});
          if (iT >= 0) jft.push_back({jslot(m, row, iT), q, r, c});
        }
      }
    }
    for (size_t i = 0; i < pb.point_constraints.size(); ++i) {
      const PointConstraint& pc = pb.point_constraints[i];
      const int row = pc_row0 + static_cast<int>(i);
      bool any = false;
      for (int col = 0; col < nz; ++col)
        if (jpat[static_cast<size_t>(col) * nf + pc.output]) {
          jp.push_back({jslot(m, row, var(pc.point, col)), pc.point, pc.output, col});
          any = true;
        }
      if (!any) jp.push_back({jslot(m, row, var(pc.point, 0)), pc.point, pc.output, 0});  // keep the row non-empty
    }
  }

  int hslot(std::map<long long, int>& m, int r, int c) {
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

  void build_hessian() {
    std::map<long long, int> m;
    for (int p = 0; p < P; ++p) {
      for (int j = 0; j < nz; ++j)
        for (int i = j; i < nz; ++i)
          if (hpat[static_cast<size_t>(j) * nz + i] || hpat[static_cast<size_t>(i) * nz + j])
            hp.push_back({hslot(m, var(p, i), var(p, j)), p, i, j});
      if (iT >= 0) {
        for (int j = 0; j < nz; ++j) {
          bool dep = false;  // does any T-scaled output (f or l) depend on z_j?
          for (int o = 0; o <= nx; ++o) dep = dep || jpat[static_cast<size_t>(j) * nf + o];
          if (dep) ht.push_back({hslot(m, iT, var(p, j)), p, j});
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
          hc.push_back({hslot(m, a, a), c});
          hc.push_back({hslot(m, b, b), c});
          hc.push_back({hslot(m, b, a), -c});
        }
    }
    const TrackingCost& tc = pb.tracking;
    const double h = pb.final_time / N;
    for (int p = 0; p < P; ++p) {
      for (int i = 0; i < nx; ++i) {
        double c = tc.state_weight.size() == nx ? 2.0 * h * beta[p] * tc.state_weight(i) : 0.0;
        if (p == P - 1 && tc.terminal_weight.size() == nx) c += 2.0 * tc.terminal_weight(i);
        if (c != 0.0) hc.push_back({hslot(m, var(p, i), var(p, i)), c});
      }
      if (tc.control_weight.size() == nu)
        for (int i = 0; i < nu; ++i)
          if (tc.control_weight(i) != 0.0)
            hc.push_back({hslot(m, var(p, nx + i), var(p, nx + i)), 2.0 * h * beta[p] * tc.control_weight(i)});
    }
    if (hrow.empty()) hslot(m, 0, 0);  // Ipopt wants at least the structure; a zero entry
  }

  void build_bounds() {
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

  // --- evaluations -------------------------------------------------------

  bool same(const std::vector<double>& cache, const double* w) const {
    return cache.size() == static_cast<size_t>(nvar) && std::memcmp(cache.data(), w, sizeof(double) * nvar) == 0;
  }

  void eval_values(const double* w) {
    if (have_val && same(x_val, w)) return;
    for (int p = 0; p < P; ++p) fn->eval(w + var(p, 0), &F[static_cast<size_t>(p) * nf]);
    x_val.assign(w, w + nvar);
    have_val = true;
  }

  void eval_jacobians(const double* w) {
    if (have_jac && same(x_jac, w)) return;
    for (int p = 0; p < P; ++p)
      fn->jacobian(w + var(p, 0), &F[static_cast<size_t>(p) * nf], &J[static_cast<size_t>(p) * nf * nz]);
    x_jac.assign(w, w + nvar);
    x_val = x_jac;
    have_jac = have_val = true;
  }

  double Fp(int p, int o) const { return F[static_cast<size_t>(p) * nf + o]; }
  double Jp(int p, int o, int c) const { return J[static_cast<size_t>(p) * nf * nz + static_cast<size_t>(c) * nf + o]; }

  double objective(const double* w) {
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

  // Tracking term (TrackingCost): adds its value to *obj and/or its gradient to grad.
  void tracking_terms(const double* w, double* obj, double* grad) const {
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

  void objective_gradient(const double* w, double* grad) {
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

  void constraints(const double* w, double* g) {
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

  void jacobian_values(const double* w, double* v) {
    eval_jacobians(w);
    const double Tv = T(w);
    std::fill(v, v + jrow.size(), 0.0);
    for (const JConst& c : jconst) v[c.slot] += c.v;
    for (const JF& e : jf) v[e.slot] += Tv / N * e.coef * Jp(e.point, e.out, e.col);
    for (const JFT& e : jft) v[e.slot] += e.coef / N * Fp(e.point, e.out);
    for (const JP& e : jp) v[e.slot] += Jp(e.point, e.out, e.col);
  }

  void hessian_values(const double* w, double sigma, const double* lambda, double* v) {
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
    for (const HP& e : hp) v[e.slot] += H[static_cast<size_t>(e.point) * nz * nz + static_cast<size_t>(e.j) * nz + e.i];
    for (const HT& e : ht) {
      double s = 0.0;
      for (int o = 0; o <= nx; ++o) s += WT[static_cast<size_t>(e.point) * nf + o] * Jp(e.point, o, e.j);
      v[e.slot] += s;
    }
    for (const HC& e : hc) v[e.slot] += sigma * e.v;
  }

  double max_defect(const double* w) {
    std::vector<double> g(ncon);
    constraints(w, g.data());
    double m = 0.0;
    for (int i = 0; i < pc_row0; ++i) m = std::max(m, std::abs(g[i]));
    return m;
  }

  double constraint_violation(const double* w) {
    std::vector<double> g(ncon);
    constraints(w, g.data());
    double m = 0.0;
    for (int i = 0; i < ncon; ++i) m = std::max({m, g_lo[i] - g[i], g[i] - g_hi[i]});
    for (int i = 0; i < nvar; ++i) m = std::max({m, x_lo[i] - w[i], w[i] - x_hi[i]});
    return m;
  }

  std::string state_name(int i) const {
    return static_cast<int>(pb.state_names.size()) == nx ? pb.state_names[i] : "x_" + std::to_string(i + 1);
  }
  std::string control_name(int i) const {
    return static_cast<int>(pb.control_names.size()) == nu ? pb.control_names[i] : "u_" + std::to_string(i + 1);
  }

  // Every violation of w above `threshold` (scaled), largest first, at most `count`.
  std::vector<ConstraintViolation> violations(const double* w, int count, double threshold) {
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

  Eigen::VectorXd pack(const CollocationGuess& guess) const {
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
};

void validate(const CollocationProblem& pb, const PointFunction& f) {
  const int nx = f.nx(), nu = f.nu(), nf = f.nf();
  auto fail = [](const std::string& m) { throw InputError("collocation problem: " + m); };
  if (nf < nx + 1) fail("the point function has nf = " + std::to_string(nf) + " outputs, expected >= nx + 1");
  if (pb.intervals < 1) fail("intervals = " + std::to_string(pb.intervals) + ", expected >= 1");
  if (!(pb.final_time > 0.0) || !std::isfinite(pb.final_time))
    fail("final_time = " + std::to_string(pb.final_time) + " s, expected > 0");
  if (pb.free_final_time && !(pb.final_time_min > 0.0 && pb.final_time_min <= pb.final_time_max &&
                              std::isfinite(pb.final_time_max)))
    fail("free final time bounds [" + std::to_string(pb.final_time_min) + ", " +
         std::to_string(pb.final_time_max) + "] s, expected 0 < min <= max < inf");
  auto check_size = [&](const Eigen::VectorXd& v, int n, const char* name) {
    if (v.size() != 0 && v.size() != n)
      fail(std::string(name) + " has size " + std::to_string(v.size()) + ", expected " + std::to_string(n) + " (or empty)");
  };
  check_size(pb.x_lower, nx, "x_lower");
  check_size(pb.x_upper, nx, "x_upper");
  check_size(pb.u_lower, nu, "u_lower");
  check_size(pb.u_upper, nu, "u_upper");
  check_size(pb.x_initial, nx, "x_initial");
  check_size(pb.x_final, nx, "x_final");
  check_size(pb.u_initial, nu, "u_initial");
  check_size(pb.smoothness, nu, "smoothness");
  for (Eigen::Index i = 0; i < pb.smoothness.size(); ++i)
    if (!(pb.smoothness(i) >= 0.0)) fail("smoothness[" + std::to_string(i) + "] must be >= 0");
  const int P = pb.points();
  const TrackingCost& tc = pb.tracking;
  check_size(tc.state_weight, nx, "tracking.state_weight");
  check_size(tc.control_weight, nu, "tracking.control_weight");
  check_size(tc.terminal_weight, nx, "tracking.terminal_weight");
  for (const Eigen::VectorXd* v : {&tc.state_weight, &tc.control_weight, &tc.terminal_weight})
    for (Eigen::Index i = 0; i < v->size(); ++i)
      if (!((*v)(i) >= 0.0) || !std::isfinite((*v)(i))) fail("tracking weights must be finite and >= 0");
  auto check_ref = [&](const Eigen::MatrixXd& r, int rows, const char* name) {
    if (r.size() != 0 && (r.rows() != rows || r.cols() != P || !r.allFinite()))
      fail(std::string(name) + " is " + std::to_string(r.rows()) + " x " + std::to_string(r.cols()) +
           ", expected " + std::to_string(rows) + " x " + std::to_string(P) + " finite values (or empty)");
  };
  check_ref(tc.state_reference, nx, "tracking.state_reference");
  check_ref(tc.control_reference, nu, "tracking.control_reference");
  if (!tc.empty() && pb.free_final_time) fail("a tracking cost needs a fixed final time");
  for (size_t i = 0; i < pb.point_constraints.size(); ++i) {
    const PointConstraint& c = pb.point_constraints[i];
    if (c.point < 0 || c.point >= P || c.output < 0 || c.output >= nf || !(c.lower <= c.upper))
      fail("point_constraints[" + std::to_string(i) + "] = (point " + std::to_string(c.point) + ", output " +
           std::to_string(c.output) + ", [" + std::to_string(c.lower) + ", " + std::to_string(c.upper) +
           "]) expected point < " + std::to_string(P) + ", output < " + std::to_string(nf) + ", lower <= upper");
  }
}

std::string ConstraintViolation::describe() const {
  char buf[96];
  if (time_end > time_begin)
    std::snprintf(buf, sizeof buf, " on [%.3f, %.3f] s", time_begin, time_end);
  else
    std::snprintf(buf, sizeof buf, " at t = %.3f s", time_begin);
  char val[160];
  if (kind == "defect")
    std::snprintf(val, sizeof val, ": residual %.3g", value);
  else
    std::snprintf(val, sizeof val, ": %.6g outside [%.6g, %.6g] by %.3g", value, lower, upper, amount);
  return name + buf + val;
}

std::vector<ConstraintViolation> rank_violations(const CollocationProblem& problem, const PointFunction& f,
                                                 const Eigen::VectorXd& w, int count, double threshold) {
  CollocationNlpStructure structure(problem, f);
  if (w.size() != structure.variables())
    throw InputError("rank_violations: the decision vector has " + std::to_string(w.size()) +
                     " entries, expected " + std::to_string(structure.variables()));
  return structure.impl().violations(w.data(), count, threshold);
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

// ---------------------------------------------------------------------------
// Ipopt TNLP
// ---------------------------------------------------------------------------

namespace {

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
  bool intermediate_callback(Ipopt::AlgorithmMode, Index iter, Number, Number, Number, Number, Number, Number,
                             Number, Number, Index, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    iterations_ = iter;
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

std::string status_message(Ipopt::ApplicationReturnStatus st) {
  using namespace Ipopt;
  switch (st) {
    case Solve_Succeeded: return "Solve_Succeeded: optimal solution found";
    case Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level: solution acceptable (tolerance not reached)";
    case Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected: the constraints cannot be satisfied (restoration converged to a "
             "point of locally minimal infeasibility)";
    case Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small: no progress possible";
    case Diverging_Iterates: return "Diverging_Iterates: the iterates diverge (unbounded problem?)";
    case User_Requested_Stop: return "User_Requested_Stop";
    case Feasible_Point_Found: return "Feasible_Point_Found";
    case Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded: raise max_iterations or improve the guess";
    case Restoration_Failed: return "Restoration_Failed: could not reduce the constraint violation (likely infeasible)";
    case Error_In_Step_Computation: return "Error_In_Step_Computation: the linear solver failed";
    case Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom: more equality constraints than free variables";
    case Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Invalid_Option: return "Invalid_Option";
    case Invalid_Number_Detected: return "Invalid_Number_Detected: a NaN or Inf in a model evaluation";
    case Unrecoverable_Exception: return "Unrecoverable_Exception";
    case NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Insufficient_Memory: return "Insufficient_Memory";
    case Internal_Error: return "Internal_Error";
  }
  return "Unknown Ipopt status " + std::to_string(static_cast<int>(st));
}

void set_option(Ipopt::SmartPtr<Ipopt::IpoptApplication>& app, const std::string& key, const std::string& value) {
  if (!app->Options()->SetStringValue(key, value))
    throw InputError("Ipopt option " + key + " = '" + value + "' was rejected");
}
void set_option(Ipopt::SmartPtr<Ipopt::IpoptApplication>& app, const std::string& key, double value) {
  if (!app->Options()->SetNumericValue(key, value))
    throw InputError("Ipopt option " + key + " = " + std::to_string(value) + " was rejected");
}
void set_option(Ipopt::SmartPtr<Ipopt::IpoptApplication>& app, const std::string& key, int value) {
  if (!app->Options()->SetIntegerValue(key, value))
    throw InputError("Ipopt option " + key + " = " + std::to_string(value) + " was rejected");
}

}  // namespace

CollocationGuess CollocationResult::as_guess() const {
  CollocationGuess g;
  g.states = states;
  g.controls = controls;
  g.final_time = final_time;
  g.lambda = lambda;
  g.z_lower = z_lower;
  g.z_upper = z_upper;
  return g;
}

CollocationResult solve_collocation(const CollocationProblem& problem, const PointFunction& f,
                                    const CollocationGuess& guess, const SolverOptions& options) {
  if (options.nlp_scaling_method != "gradient-based" && options.nlp_scaling_method != "none")
    throw InputError("solver option nlp_scaling_method = '" + options.nlp_scaling_method +
                     "', expected gradient-based or none");
  if (options.mu_strategy != "monotone" && options.mu_strategy != "adaptive")
    throw InputError("solver option mu_strategy = '" + options.mu_strategy + "', expected monotone or adaptive");
  if (options.max_iterations < 0)
    throw InputError("solver option max_iterations = " + std::to_string(options.max_iterations) + ", expected >= 0");

  CollocationNlpStructure structure(problem, f);
  CollocationNlpStructure::Impl& s = structure.impl();
  Eigen::VectorXd w0 = s.pack(guess);

  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  set_option(app, "sb", std::string("yes"));
  set_option(app, "print_level", options.print_level);
  set_option(app, "linear_solver", std::string("mumps"));  // the only working solver of the Debian build
  // MUMPS workspace: Ipopt's default over-allocates 1000 % of MUMPS's estimate,
  // and the page faults of that allocation at every factorisation cost 40 % of
  // the CPU time at N = 200 (measured: 2.9 -> 1.8 s, user + sys, shipped task);
  // neutral at N <= 100. Ipopt enlarges it by itself if MUMPS runs short.
  set_option(app, "mumps_mem_percent", 100);
  set_option(app, "hessian_approximation", std::string(options.exact_hessian ? "exact" : "limited-memory"));
  set_option(app, "tol", options.tolerance);
  set_option(app, "constr_viol_tol", options.constraint_tolerance);
  set_option(app, "max_iter", options.max_iterations);
  set_option(app, "max_cpu_time", options.max_wall_time_s);
  set_option(app, "nlp_scaling_method", options.nlp_scaling_method);
  set_option(app, "mu_strategy", options.mu_strategy);
  const bool warm = options.warm_start && guess.lambda.size() == s.ncon && guess.z_lower.size() == s.nvar;
  if (warm) {
    set_option(app, "warm_start_init_point", std::string("yes"));
    set_option(app, "warm_start_bound_push", 1e-9);
    set_option(app, "warm_start_mult_bound_push", 1e-9);
    set_option(app, "mu_init", 1e-6);
  }

  CollocationResult r;
  r.transcription = problem.transcription;
  Ipopt::ApplicationReturnStatus st = app->Initialize();
  if (st != Ipopt::Solve_Succeeded) {
    r.ipopt_status = static_cast<int>(st);
    r.status = "Ipopt initialisation failed: " + status_message(st);
    return r;
  }
  Ipopt::SmartPtr<CollocationTnlp> tnlp = new CollocationTnlp(s, w0, guess, warm);
  const auto t0 = std::chrono::steady_clock::now();
  st = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(tnlp)));
  r.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.ipopt_status = static_cast<int>(st);
  r.status = status_message(st);
  if (!tnlp->eval_error_.empty()) r.status += " (last model evaluation error: " + tnlp->eval_error_ + ")";
  r.success = st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level;
  r.iterations = tnlp->iterations_;
  if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics(); Ipopt::IsValid(stats))
    r.iterations = stats->IterationCount();
  const Eigen::VectorXd x = tnlp->finalized_ ? tnlp->x_ : w0;
  if (tnlp->finalized_) {
    r.lambda = tnlp->lambda_;
    r.z_lower = tnlp->zl_;
    r.z_upper = tnlp->zu_;
  }
  try {
    r.objective = s.objective(x.data());
    r.max_defect = s.max_defect(x.data());
    r.constraint_violation = s.constraint_violation(x.data());
    // A failed solve names what it could not satisfy (above Ipopt's own tolerance).
    if (!r.success) r.largest_violations = s.violations(x.data(), 5, options.constraint_tolerance);
  } catch (const std::exception& e) {
    r.success = false;
    r.status += " (final point not evaluable: " + std::string(e.what()) + ")";
    r.objective = r.max_defect = r.constraint_violation = std::numeric_limits<double>::quiet_NaN();
  }
  r.final_time = s.T(x.data());
  const int P = s.P;
  r.time.resize(P);
  r.states.resize(s.nx, P);
  r.controls.resize(s.nu, P);
  r.outputs.resize(s.nf, P);
  for (int p = 0; p < P; ++p) {
    r.time(p) = r.final_time * p / (P - 1);
    r.states.col(p) = x.segment(s.var(p, 0), s.nx);
    r.controls.col(p) = x.segment(s.var(p, s.nx), s.nu);
    try {
      s.fn->eval(x.data() + s.var(p, 0), r.outputs.col(p).data());
    } catch (const std::exception&) {
      r.outputs.col(p).setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  }
  return r;
}

// ---------------------------------------------------------------------------
// Interpolation and replay
// ---------------------------------------------------------------------------

void interpolate_control(const CollocationResult& r, double t, Eigen::Ref<Eigen::VectorXd> u) {
  const int P = static_cast<int>(r.time.size());
  const bool trap = r.transcription == Transcription::kTrapezoidal;
  const int N = trap ? P - 1 : (P - 1) / 2;
  const double T = r.final_time, h = T / N;
  const double tc = std::clamp(t, 0.0, T);
  const int k = std::min(N - 1, static_cast<int>(std::floor(tc / h)));
  const double tau = (tc - k * h) / h;
  if (trap) {
    u = (1.0 - tau) * r.controls.col(k) + tau * r.controls.col(k + 1);
  } else {
    // Lagrange basis through tau = 0, 1/2, 1 (the quadratic the Hermite-Simpson defects imply).
    const double l0 = 2.0 * (tau - 0.5) * (tau - 1.0), lc = -4.0 * tau * (tau - 1.0), l1 = 2.0 * tau * (tau - 0.5);
    u = l0 * r.controls.col(2 * k) + lc * r.controls.col(2 * k + 1) + l1 * r.controls.col(2 * k + 2);
  }
}

void interpolate_state(const CollocationResult& r, double t, Eigen::Ref<Eigen::VectorXd> x) {
  const int P = static_cast<int>(r.time.size());
  const int nx = static_cast<int>(r.states.rows());
  const bool trap = r.transcription == Transcription::kTrapezoidal;
  const int N = trap ? P - 1 : (P - 1) / 2;
  const double T = r.final_time, h = T / N;
  const double tc = std::clamp(t, 0.0, T);
  const int k = std::min(N - 1, static_cast<int>(std::floor(tc / h)));
  const double s = tc - k * h, tau = s / h;
  const int a = trap ? k : 2 * k, b = trap ? k + 1 : 2 * k + 2;
  const auto fa = r.outputs.col(a).head(nx), fb = r.outputs.col(b).head(nx);
  if (trap) {
    x = r.states.col(a) + s * fa + (0.5 * s * tau) * (fb - fa);
  } else {
    const double t2 = tau * tau, t3 = t2 * tau;
    x = (2 * t3 - 3 * t2 + 1) * r.states.col(a) + ((t3 - 2 * t2 + tau) * h) * fa +
        (-2 * t3 + 3 * t2) * r.states.col(b) + ((t3 - t2) * h) * fb;
  }
}

ReplayResult replay_open_loop(const CollocationResult& plan, PointFunction& f, int substeps, int compare_output) {
  const int nx = f.nx(), nu = f.nu(), nf = f.nf(), nz = nx + nu;
  if (plan.states.rows() != nx || plan.controls.rows() != nu || plan.time.size() < 2)
    throw InputError("replay_open_loop: the plan does not match the point function sizes");
  if (substeps < 1) throw InputError("replay_open_loop: substeps = " + std::to_string(substeps) + ", expected >= 1");
  if (compare_output < -1 || compare_output >= nf)
    throw InputError("replay_open_loop: compare_output = " + std::to_string(compare_output) + " outside [-1, nf)");
  if (substeps % 2) ++substeps;  // Hermite-Simpson midpoints fall on the replay grid
  const int P = static_cast<int>(plan.time.size());
  const bool trap = plan.transcription == Transcription::kTrapezoidal;
  const int N = trap ? P - 1 : (P - 1) / 2;
  const int steps = N * substeps;
  const int per_point = trap ? substeps : substeps / 2;
  const double T = plan.final_time, dt = T / steps;
  ReplayResult out;
  out.time.resize(steps + 1);
  out.states.resize(nx, steps + 1);
  Eigen::VectorXd z(nz), Fv(nf), x = plan.states.col(0), k1(nx), k2(nx), k3(nx), k4(nx), u(nu);
  auto deriv = [&](const Eigen::VectorXd& xs, double t, Eigen::VectorXd& d) {
    interpolate_control(plan, t, u);
    z.head(nx) = xs;
    z.tail(nu) = u;
    f.eval(z.data(), Fv.data());
    d = Fv.head(nx);
  };
  out.time(0) = 0.0;
  out.states.col(0) = x;
  for (int i = 0; i < steps; ++i) {
    if (compare_output >= 0 && i % per_point == 0) {
      const int p = i / per_point;
      z.head(nx) = x;
      z.tail(nu) = plan.controls.col(p);
      f.eval(z.data(), Fv.data());
      out.max_output_difference = std::max(out.max_output_difference, std::abs(Fv(compare_output) - plan.outputs(compare_output, p)));
    }
    const double t = i * dt;
    deriv(x, t, k1);
    deriv(x + 0.5 * dt * k1, t + 0.5 * dt, k2);
    deriv(x + 0.5 * dt * k2, t + 0.5 * dt, k3);
    deriv(x + dt * k3, t + dt, k4);
    x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    out.time(i + 1) = (i + 1) * dt;
    out.states.col(i + 1) = x;
  }
  if (compare_output >= 0) {
    z.head(nx) = x;
    z.tail(nu) = plan.controls.col(P - 1);
    f.eval(z.data(), Fv.data());
    out.max_output_difference = std::max(out.max_output_difference, std::abs(Fv(compare_output) - plan.outputs(compare_output, P - 1)));
  }
  out.final_state_error = (x - plan.states.col(P - 1)).cwiseAbs().maxCoeff();
  return out;
}

}  // namespace magmas::ocp
