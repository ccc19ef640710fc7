#pragma once
// Small helpers shared by tests and benchmarks: Gaussian random matrices from a seeded
// generator, and the message of the InputError a call throws.
#include <Eigen/Core>
#include <random>
#include <string>

#include "magmas/core/error.hpp"

namespace magmas::testing {

/// r x c matrix of independent N(0, 1) entries drawn from `rng` (column by column).
inline Eigen::MatrixXd randn(int r, int c, std::mt19937& rng) {
  std::normal_distribution<double> n01;
  Eigen::MatrixXd m(r, c);
  for (int j = 0; j < c; ++j)
    for (int i = 0; i < r; ++i) m(i, j) = n01(rng);
  return m;
}

/// What f() throws as InputError, or "no error".
template <class F>
std::string input_error_message(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace magmas::testing
