system:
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
  aerial_robots:                  # zero or more; position along the load from the clamp, m
    - {mass: 1.0, position: 2.5}
scenarios: [tracking, pulse]
controllers: [lqr]
grid: {ei_scale: [0.9, 1.1]}
seed: 1
options: {duration: 2}
parameters:
  damping_ratio: {distribution: normal, mean: 0.01, std: 0.005, min: 0, max: 0.1}
  delay_steps: {values: [0, 1]}
