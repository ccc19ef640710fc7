#pragma once
/// \file system_config.hpp
/// The description of a MAGMaS (paper Sec. II, V): an n-link planar arm, a
/// uniform Euler-Bernoulli load clamped to its end-effector, and k aerial
/// robots attached to the load as point masses. Plain data, SI units, angles in
/// radians. `validate()` checks every physical value; the YAML reader
/// (magmas/io/system_file.hpp) fills this struct and calls it, and a Model
/// is only ever built from a validated SystemConfig. The gains of the
/// controllers are not part of the system (control::ControlGains, given to
/// each controller; a system file may hold both, io::SystemFile).
#include <string>
#include <vector>

#include "magmas/core/error.hpp"

namespace magmas {

/// One rigid link of the planar arm (docs/paper-corrections.md C4): CoM at `com` from its proximal
/// joint (default length/2), inertia about the CoM (default m l^2 / 12).
struct LinkConfig {
  double mass = 0.0;     ///< kg, > 0
  double length = 0.0;   ///< m, > 0
  double com = 0.0;      ///< m from the proximal joint, in [0, length]
  double inertia = 0.0;  ///< kg m^2 about the CoM, >= 0
};

/// The flexible load (Sec. III-A): uniform beam clamped at the end-effector.
struct LoadConfig {
  double length = 0.0;        ///< l_f, m, > 0
  double EI = 0.0;            ///< bending stiffness, N m^2, > 0
  double rhoA = 0.0;          ///< linear density, kg/m, > 0
  double clamp_angle = 0.0;   ///< theta_l: load angle relative to the end-effector, rad
  int modes = 0;              ///< m, number of assumed modes, 0..30
  std::vector<double> damping_ratio;  ///< modal damping ratios zeta_i, one per mode, >= 0
};

/// One aerial robot (Sec. II): a point mass on the load at `position` from the
/// clamp, producing a thrust lambda along its body axis (passive joint: no
/// moment on the load).
struct AerialRobotConfig {
  double mass = 0.0;        ///< kg, > 0
  double position = 0.0;    ///< m from the clamp, in (0, load.length]
  double thrust_min = 0.0;  ///< lambda_min, N
  double thrust_max = 0.0;  ///< lambda_max, N (> thrust_min)
};

/// The physically meaningful ranges SystemConfig::validate() checks besides the signs (README
/// "Configuration"): each link's and each robot's mass within [kMinMassRatio, kMaxMassRatio] times
/// the load's mass rhoA L (the mass matrix's condition number grows as the ratio: beyond,
/// the accelerations keep fewer than 7 significant digits of double precision); the load's bare modal frequencies, from
/// the first (beta_1 L = 1.8751) to mode load.modes, within [kMinModalFrequency,
/// kMaxModalFrequency] rad/s (a slower mode is a rigid body within any run; a faster one needs
/// more than 2000 RK4 substeps per 1 ms step); gravity <= kMaxGravity.
inline constexpr double kMinMassRatio = 1e-9;
inline constexpr double kMaxMassRatio = 1e9;
inline constexpr double kMinModalFrequency = 1e-3;  ///< rad/s
inline constexpr double kMaxModalFrequency = 1e6;   ///< rad/s
inline constexpr double kMaxGravity = 1e3;          ///< m/s^2 (100 g)

struct SystemConfig {
  double gravity = 9.81;  ///< m/s^2, >= 0, acting along -y of the world frame
  std::vector<LinkConfig> links;           ///< base to end-effector, n >= 1
  std::vector<double> torque_limit;        ///< |tau_i| <= torque_limit[i], N m, one per link (> 0)
  LoadConfig load;
  std::vector<AerialRobotConfig> aerial_robots;  ///< k >= 0, sorted by position
  std::string source;  ///< where it came from (file name), for messages

  int n() const { return static_cast<int>(links.size()); }
  int m() const { return load.modes; }
  int k() const { return static_cast<int>(aerial_robots.size()); }

  /// Empty when every field holds, else the message naming the source, the key
  /// path, the value and what is expected at the first violation. A
  /// SystemConfig that passed may be used to build models.
  [[nodiscard]] ValidationError validate() const;
};

/// The paper's system (Sec. V, docs/paper-corrections.md C8): 3 links of 4 kg and 0.4 m, a 2.5 m
/// load with EI = 51.3 N m^2 and rhoA = 0.205 kg/m, 2 modes, one 1 kg aerial
/// robot at the tip. The same system as experiments/configs/paper.yaml.
SystemConfig paper_system();

}  // namespace magmas
