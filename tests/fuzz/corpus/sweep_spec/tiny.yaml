# A tiny sweep for tests and CI: 6 cases of 4 s, lqr and mpc.
system: ../configs/paper.yaml
scenarios: [pulse-bounded]
controllers: [lqr, mpc]
cases: 6
seed: 11
options: {duration: 4}
parameters:
  ei_scale: {distribution: uniform, min: 0.8, max: 1.2}
  noise_deflection: {values: [0, 5.0e-4]}
  pulse_time_shift: {distribution: uniform, min: -7.5, max: -6.0}
