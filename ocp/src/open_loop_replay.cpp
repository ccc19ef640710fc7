#include "magmas/ocp/open_loop_replay.hpp"

#include <algorithm>
#include <cmath>

#include "magmas/core/error.hpp"
#include "magmas/ocp/collocation_interpolation.hpp"

namespace magmas::ocp {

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
