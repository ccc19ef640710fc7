#pragma once
/// \file test_collocation_support.hpp
/// Helpers shared by the planner tests (tests/ocp/test_collocation_*.cpp).
#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "magmas/core/error.hpp"

namespace magmas::ocp::test {

/// A small task of the paper's system (fast to solve); per-joint bounds as
/// scalars, so that it parses for any number of joints.
inline constexpr const char* kSmallTask = R"(
intervals: 10
horizon: {final_time: 3.0}
initial: {tip: [3.0, 0.2, 0.0]}
target: {tip: [3.0, 0.7, 0.0]}
bounds: {joint_velocity: 3.0, torque: 200.0}
)";

/// The message of the InputError `fn` throws; a test failure (and "") if it throws none.
inline std::string expect_input_error(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected InputError";
  return "";
}

}  // namespace magmas::ocp::test
