# The paper's MAGMaS (experiments/configs/paper.yaml: Yang, Staub, Franchi, Lee; Sec. V;
# docs/paper-corrections.md C8, C16) with TWO 1 kg aerial robots at the attachment optimum.
# SI units, angles in rad. Keys and defaults: README.md, "Configuration".
gravity: 9.81
arm:
  links:                        # base to end-effector; CoM mid-link, uniform-bar inertia by default
    - {mass: 4.0, length: 0.4}
    - {mass: 4.0, length: 0.4}
    - {mass: 4.0, length: 0.4}
load:
  length: 2.5                   # m
  EI: 51.3                      # N m^2
  rhoA: 0.205                   # kg/m
  clamp_angle: 0.0              # theta_l, rad
  modes: 2
  damping_ratio: 0.0            # scalar or one per mode
# Positions: the optimum of the attachment measure (worst-mode gain 0.8602 1/kg, both modes
# controllable) found by the tool on 2026-12-16:
#   magmas attach --robots 2 --config experiments/configs/paper.yaml --json
#   -> "positions": [1.4501112993152752, 2.479613409063813] (DIRECT_L + COBYLA, min spacing 0.3 m)
# Thrust limits: the paper's robot's (thrust_min 0, thrust_max 3 m g = 29.43 N, the defaults
# of the system file for a 1 kg robot), written out.
aerial_robots:                  # zero or more; position along the load from the clamp, m
  - {mass: 1.0, position: 1.4501, thrust_min: 0.0, thrust_max: 29.43}
  - {mass: 1.0, position: 2.4796, thrust_min: 0.0, thrust_max: 29.43}
