# Robustness of the vibration laws of controller 1 over the uncertainty a real load has.
# `magmas sweep --spec experiments/sweeps/robustness.yaml --out results/robustness`
# (or `mpirun -np K magmas sweep ...`); schema: README.md, "Robustness sweeps".
#
# Every case runs the paper's closed loop on the benchmark's pulse-bounded scenario (thrust
# bounds of +-1 N around the feedforward that bind, the two tip pulses) with a plant drawn
# from the distributions below; the controllers are designed on the nominal system.
description: EI and rhoA +-20 %, modal damping 0-2 %, robot mass +-15 %, robot up to 10 cm inboard, sensor noise, delay, pulse size and time
system: ../configs/paper.yaml
scenarios: [pulse-bounded]
controllers:
  - lqr
  - dlqr
  - mpc
  - {name: rti, cases: 100}     # the real-time iteration MPC, about 1 s a case: the first 100 cases
  - {name: nmpc, cases: 8}      # the converged nonlinear MPC, about a minute a case: the first 8
cases: 500
seed: 2026
options:
  duration: 20                  # s per run: both pulses (8 s, 16 s) and their decay
parameters:
  ei_scale: {distribution: uniform, min: 0.8, max: 1.2}
  rhoa_scale: {distribution: uniform, min: 0.8, max: 1.2}
  damping_ratio: {distribution: uniform, min: 0.0, max: 0.02}   # paper.yaml's load is undamped
  damping_scale: 1.0
  robot_mass_scale: {distribution: normal, mean: 1.0, std: 0.075, min: 0.85, max: 1.15}
  robot_position_shift: {distribution: uniform, min: -0.1, max: 0.0}   # the robot is at the tip
  noise_deflection: {distribution: uniform, min: 0.0, max: 1.0e-3}
  noise_rate: {distribution: uniform, min: 0.0, max: 1.0e-2}
  delay_steps: {values: [0, 1]}
  pulse_scale: {distribution: uniform, min: 0.5, max: 1.5}
  pulse_time_shift: {distribution: uniform, min: -1.0, max: 1.0}
