#pragma once
/// \file scalar.hpp
/// Scalar-generic helpers for numerical templates on the scalar type (the
/// MAGMaS model algorithms, the Cholesky solve), so that double, ceres::Jet,
/// Eigen::AutoDiffScalar (and nestings of them, for second derivatives) run
/// THE SAME code.
///
/// `value_of(s)` peels AD layers down to the double value, without this header
/// knowing any AD library: an arithmetic type is its own value, a type with a
/// `.value()` member is an Eigen::AutoDiffScalar, a type with a public `.a`
/// member is a ceres::Jet. It is only used for argument checks (NaN, finiteness),
/// never to branch the computation (which would break derivatives).
#include <cmath>
#include <type_traits>

namespace magmas {

template <typename S>
double value_of(const S& s) {
  if constexpr (std::is_arithmetic_v<S>) {
    return static_cast<double>(s);
  } else if constexpr (requires { s.value(); }) {
    return value_of(s.value());
  } else if constexpr (requires { s.a; }) {
    return value_of(s.a);
  } else {
    static_assert(std::is_arithmetic_v<S>, "value_of: unsupported scalar type");
    return 0.0;
  }
}

/// True when the value part of `s` is finite (derivative parts are not inspected).
template <typename S>
bool is_finite_value(const S& s) {
  return std::isfinite(value_of(s));
}

}  // namespace magmas
