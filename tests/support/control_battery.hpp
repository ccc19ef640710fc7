#pragma once
// The battery of systems of the control-numerics tests (issue 22): the paper's system with m
// modes, EI scaled, and its one robot moved onto a node of a mode (the beam rebuilt with the
// robot's mass there, so the node is the loaded beam's own).
#include <gtest/gtest.h>

#include <boost/math/tools/roots.hpp>

#include "magmas/control/controllability.hpp"
#include "magmas/model/system_config.hpp"

namespace magmas::test {

inline SystemConfig paper_with(int modes, double ei_scale = 1.0) {
  auto c = paper_system();
  c.load.modes = modes;
  c.load.damping_ratio.assign(static_cast<std::size_t>(modes), 0.0);
  c.load.EI *= ei_scale;
  return c;
}

// A node of mode `mode` (0-based) at robot 0's own position, bracketed in [a, b] m.
inline double node_at_robot(const SystemConfig& base, int mode, double a, double b) {
  auto f = [&](double x) {
    auto c = base;
    c.aerial_robots[0].position = x;
    return control::beam_of(c).shape(mode, x);
  };
  EXPECT_LT(f(a) * f(b), 0.0) << "no sign change of phi_" << mode + 1 << " in [" << a << ", " << b << "]";
  boost::uintmax_t iters = 200;
  const auto r = boost::math::tools::toms748_solve(f, a, b, boost::math::tools::eps_tolerance<double>(52), iters);
  return 0.5 * (r.first + r.second);
}

// The paper's system with m modes and its robot on the node of mode 2 near 0.78 L (m >= 2).
inline SystemConfig robot_on_node(int modes) {
  auto c = paper_with(modes);
  c.aerial_robots[0].position = node_at_robot(c, 1, 0.6 * c.load.length, 0.9 * c.load.length);
  return c;
}

}  // namespace magmas::test
