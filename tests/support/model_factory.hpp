#pragma once
// A factory of MAGMaS systems for batteries of tests (Crocoddyl's "action
// battery" idea): n links, m modes, k robots, a stiffness scale, built around the
// paper's system so every member is physically sensible. Deterministic.
#include <algorithm>
#include <string>

#include "magmas/model/system_config.hpp"

namespace magmas::testing {

/// The paper's system with n links (the paper's 4 kg, 0.4 m links when n = 3;
/// otherwise 4 kg links of length 1.2 / n m, so every arm reaches as far), m modes (damping
/// 0.01 each), k robots of 1 kg spread over the load (the last at the tip), and
/// EI scaled by ei_scale.
inline SystemConfig factory_system(int n, int m, int k, double ei_scale = 1.0) {
  SystemConfig c = paper_system();
  if (n != 3) {
    c.links.clear();
    const double len = 1.2 / n;
    for (int i = 0; i < n; ++i) c.links.push_back({4.0, len, 0.5 * len, 4.0 * len * len / 12.0});
  }
  c.load.modes = m;
  c.load.damping_ratio.assign(static_cast<std::size_t>(m), 0.01);
  c.load.EI *= ei_scale;
  const AerialRobotConfig robot = c.aerial_robots[0];
  c.aerial_robots.clear();
  for (int j = 0; j < k; ++j) {
    AerialRobotConfig r = robot;
    r.position = c.load.length * (j + 1.0) / k;
    c.aerial_robots.push_back(r);
  }
  c.source = "factory n=" + std::to_string(n) + " m=" + std::to_string(m) + " k=" + std::to_string(k);
  return c;
}

}  // namespace magmas::testing
