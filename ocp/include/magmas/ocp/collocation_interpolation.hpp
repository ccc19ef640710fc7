#pragma once
/// \file collocation_interpolation.hpp
/// The trajectory between the collocation points of a solution, as its transcription implies.
#include <Eigen/Core>

#include "magmas/ocp/collocation.hpp"

namespace magmas::ocp {

/// Control at time t (s, clamped to [0, T]) as the transcription implies:
/// piecewise linear (trapezoidal) or piecewise quadratic (Hermite-Simpson).
/// `u` (dim nu) is overwritten; no allocation.
void interpolate_control(const CollocationResult& r, double t, Eigen::Ref<Eigen::VectorXd> u);
/// State at time t (s, clamped to [0, T]) as the transcription implies, from the
/// states and the derivatives f = r.outputs.topRows(nx): on each interval the
/// quadratic x_k + f_k s + (f_{k+1} - f_k) s^2 / (2h) (trapezoidal), or the cubic
/// Hermite through (x_k, f_k), (x_{k+1}, f_{k+1}) (Hermite-Simpson). `x` (dim nx)
/// is overwritten; no allocation.
void interpolate_state(const CollocationResult& r, double t, Eigen::Ref<Eigen::VectorXd> x);

}  // namespace magmas::ocp
