#pragma once
// Shared by the model tests: a factory of MAGMaS configurations covering
// m = 0, k = 0, k >= 2, n = 1, and random states with fixed seeds.
#include <Eigen/Core>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "magmas/model/system_config.hpp"

namespace magmas::test {

struct NamedConfig {
  std::string name;
  SystemConfig config;
};
/// GoogleTest prints the name instead of the bytes.
inline void PrintTo(const NamedConfig& c, std::ostream* os) { *os << c.name; }

inline SystemConfig with_modes(SystemConfig c, int modes, double zeta = 0.0) {
  c.load.modes = modes;
  c.load.damping_ratio.assign(static_cast<std::size_t>(modes), zeta);
  return c;
}

inline AerialRobotConfig robot(double mass, double position) {
  AerialRobotConfig r;
  r.mass = mass;
  r.position = position;
  r.thrust_min = 0.0;
  r.thrust_max = 30.0;
  return r;
}

/// The battery's systems. Every one is valid.
inline std::vector<NamedConfig> battery_configs() {
  std::vector<NamedConfig> out;
  const SystemConfig paper = paper_system();
  out.push_back({"paper_n3_m2_k1", paper});
  out.push_back({"rigid_n3_m0_k1", with_modes(paper, 0)});
  {
    SystemConfig c = paper;
    c.aerial_robots.clear();
    out.push_back({"no_robot_n3_m2_k0", c});
  }
  {
    SystemConfig c = with_modes(paper, 3, 0.02);
    c.aerial_robots = {robot(0.6, 0.8), robot(0.7, 1.7), robot(1.0, 2.5)};
    c.load.clamp_angle = 0.3;
    out.push_back({"three_robots_n3_m3_k3", c});
  }
  {
    SystemConfig c = with_modes(paper, 1, 0.05);
    c.links.resize(1);
    c.aerial_robots = {robot(0.8, 1.9)};
    out.push_back({"one_link_n1_m1_k1", c});
  }
  {
    SystemConfig c = with_modes(paper, 4, 0.01);
    c.links.resize(2);
    c.links[0].com = 0.15;  // off-centre CoM and a non-bar inertia
    c.links[0].inertia = 0.09;
    c.links[1].mass = 2.5;
    c.load.clamp_angle = -0.4;
    c.aerial_robots = {robot(0.5, 1.2), robot(1.2, 2.5)};
    out.push_back({"two_links_n2_m4_k2", c});
  }
  return out;
}

/// Uniform in [-scale, scale]^dim.
inline Eigen::VectorXd random_vector(std::mt19937& rng, int dim, double scale) {
  std::uniform_real_distribution<double> d(-scale, scale);
  Eigen::VectorXd v(dim);
  for (int i = 0; i < dim; ++i) v(i) = d(rng);
  return v;
}

/// A random state: joint angles in [-1.5, 1.5] rad, modal coordinates in
/// [-0.2, 0.2] (of order the paper's static deflection), rates of order 1.
struct State {
  Eigen::VectorXd q, qd;
};
inline State random_state(std::mt19937& rng, int n, int m) {
  State s;
  s.q.resize(n + m);
  s.qd.resize(n + m);
  s.q.head(n) = random_vector(rng, n, 1.5);
  s.q.tail(m) = random_vector(rng, m, 0.2);
  s.qd.head(n) = random_vector(rng, n, 1.0);
  s.qd.tail(m) = random_vector(rng, m, 1.0);
  return s;
}

}  // namespace magmas::test
