#include "magmas/qp/box_qp.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "magmas/core/error.hpp"
#include "magmas/core/format.hpp"
#include "qp_checks.hpp"

namespace magmas::ocp {

using detail::require;
using detail::dims;

void BoxQpWorkspace::resize(Eigen::Index n) {
  if (state.size() == n) return;
  state.resize(n);
  free_idx.resize(n);
  HFF.resize(n, n);
  rhs.resize(n);
  zF.resize(n);
}

void solve_box_qp(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                  const Eigen::VectorXd& hi, const Eigen::VectorXd& z0, int max_iterations, BoxQpWorkspace& ws,
                  BoxQpResult& r) {
  const Eigen::Index n = H.rows();
  require(H.cols() == n && g.size() == n && lo.size() == n && hi.size() == n && z0.size() == n,
          "solve_box_qp: sizes H " + dims(H) + ", g " + std::to_string(g.size()) + ", lo " +
              std::to_string(lo.size()) + ", hi " + std::to_string(hi.size()) + ", z0 " + std::to_string(z0.size()) +
              " do not agree");
  require(H.allFinite() && g.allFinite() && z0.allFinite(), "solve_box_qp: H, g and z0 must be finite");
  for (Eigen::Index i = 0; i < n; ++i)
    require(!std::isnan(lo(i)) && !std::isnan(hi(i)) && lo(i) <= hi(i),
            "solve_box_qp: bound " + std::to_string(i) + " has lo = " + format_number(lo(i)) +
                " > hi = " + format_number(hi(i)));
  ws.resize(n);
  if (r.z.size() != n) r.z.resize(n);
  r.active = 0;
  r.message.clear();

  // state: 0 free, -1 at lo, +1 at hi. Start from the projection of z0.
  auto& state = ws.state;
  r.z = z0.cwiseMax(lo).cwiseMin(hi);
  for (Eigen::Index i = 0; i < n; ++i) {
    state(i) = 0;
    if (lo(i) == hi(i) || r.z(i) <= lo(i)) state(i) = -1, r.z(i) = lo(i);
    else if (r.z(i) >= hi(i)) state(i) = 1, r.z(i) = hi(i);
  }
  const double scale = H.cwiseAbs().maxCoeff() * (1.0 + r.z.lpNorm<Eigen::Infinity>()) + g.lpNorm<Eigen::Infinity>() + 1.0;
  const double tol = 1e-11 * scale;

  for (r.iterations = 0; r.iterations <= max_iterations; ++r.iterations) {
    Eigen::Index nf = 0;
    for (Eigen::Index i = 0; i < n; ++i)
      if (state(i) == 0) ws.free_idx(nf++) = static_cast<int>(i);
    bool moved = false;
    if (nf > 0) {
      // Minimise over the free variables with the active ones fixed.
      for (Eigen::Index a = 0; a < nf; ++a) {
        const Eigen::Index i = ws.free_idx(a);
        double s = -g(i);
        for (Eigen::Index j = 0; j < n; ++j)
          if (state(j) != 0) s -= H(i, j) * r.z(j);
        ws.rhs(a) = s;
        for (Eigen::Index b = 0; b < nf; ++b) ws.HFF(a, b) = H(i, ws.free_idx(b));
      }
      // In-place LLT on the top-left block of the preallocated HFF (Eigen's
      // Ref-based in-place decomposition: no allocation, blocked and
      // vectorised, faster than an unblocked loop at nf ~ 50).
      Eigen::Ref<Eigen::MatrixXd> block(ws.HFF.topLeftCorner(nf, nf));
      Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(block);
      ws.zF.head(nf) = ws.rhs.head(nf);
      if (llt.info() == Eigen::Success) llt.solveInPlace(ws.zF.head(nf));
      if (llt.info() != Eigen::Success || !ws.zF.head(nf).allFinite()) {
        r.status = BoxQpResult::Status::kNotConvex;
        r.message = "solve_box_qp: H is not positive definite on the free variables";
        return;
      }
      // Step from the current (feasible) point towards zF; stop at the first bound.
      double alpha = 1.0;
      Eigen::Index blocking = -1;
      int blocking_side = 0;
      for (Eigen::Index a = 0; a < nf; ++a) {
        const Eigen::Index i = ws.free_idx(a);
        const double d = ws.zF(a) - r.z(i);
        if (d < 0.0 && ws.zF(a) < lo(i)) {
          const double t = (lo(i) - r.z(i)) / d;
          if (t < alpha) alpha = t, blocking = i, blocking_side = -1;
        } else if (d > 0.0 && ws.zF(a) > hi(i)) {
          const double t = (hi(i) - r.z(i)) / d;
          if (t < alpha) alpha = t, blocking = i, blocking_side = 1;
        }
      }
      alpha = std::max(alpha, 0.0);
      for (Eigen::Index a = 0; a < nf; ++a) {
        const Eigen::Index i = ws.free_idx(a);
        r.z(i) = std::clamp(r.z(i) + alpha * (ws.zF(a) - r.z(i)), lo(i), hi(i));
      }
      if (blocking >= 0) {
        state(blocking) = blocking_side;
        r.z(blocking) = blocking_side < 0 ? lo(blocking) : hi(blocking);
        moved = true;
      }
    }
    if (moved) continue;
    // Optimal on the current face: release the bound with the most negative multiplier.
    Eigen::Index release = -1;
    double worst = -tol;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (state(i) == 0 || lo(i) == hi(i)) continue;
      const double grad = H.row(i).dot(r.z) + g(i);
      const double mult = state(i) < 0 ? grad : -grad;  // >= 0 at the optimum
      if (mult < worst) worst = mult, release = i;
    }
    if (release < 0) {
      r.status = BoxQpResult::Status::kSolved;
      r.active = static_cast<int>((state.array() != 0).count());
      r.message = "solved";
      return;
    }
    state(release) = 0;
  }
  r.status = BoxQpResult::Status::kMaxIterations;
  r.message = "solve_box_qp: no optimum after " + std::to_string(max_iterations) + " active-set changes";
}

BoxQpResult solve_box_qp(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                         const Eigen::VectorXd& hi, const Eigen::VectorXd& z0, int max_iterations) {
  BoxQpWorkspace ws(H.rows());
  BoxQpResult r;
  r.z.resize(H.rows());
  solve_box_qp(H, g, lo, hi, z0, max_iterations, ws, r);
  return r;
}

}  // namespace magmas::ocp
