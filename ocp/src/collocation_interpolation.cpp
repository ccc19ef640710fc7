#include "magmas/ocp/collocation_interpolation.hpp"

#include <algorithm>
#include <cmath>

namespace magmas::ocp {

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

}  // namespace magmas::ocp
