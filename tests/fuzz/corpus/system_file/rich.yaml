
gravity: 9.7
arm:
  links:
    - {mass: 4.5, length: 0.35, com: 0.1, inertia: 0.07}
    - {mass: 3.25, length: 0.3}
    - {mass: 2.0, length: 0.25, com: 0.2}
    - {mass: 1.1, length: 0.2, inertia: 0.003}
  torque_limit: [120, 80.5, 40, 12.25]
load:
  length: 2.2
  EI: 33.3
  rhoA: 0.1875
  clamp_angle: 0.3
  modes: 3
  damping_ratio: [0.01, 0.02, 0.035]
aerial_robots:
  - {mass: 0.8, position: 2.2, thrust_min: 1.5, thrust_max: 20}
  - {mass: 1.2, position: 1.1}
control:
  Ke: [300, 350.5, 90]
  De: [50, 55, 10.1]
  attitude_gain: 15
  lqr_q_velocity: 2
  lqr_q_deflection: 0.5
  lqr_r_thrust: 0.002
  nominal_pose: [0.65, 0.35, -0.1]
  elbow: -1
