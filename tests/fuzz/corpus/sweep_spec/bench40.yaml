# The speed-up benchmark of README.md ("Robustness sweeps"): 40 cases, lqr, dlqr and mpc,
# timed with 1 and 2 MPI ranks by scripts/bench_sweep.sh.
system: ../configs/paper.yaml
scenarios: [pulse-bounded]
controllers: [lqr, dlqr, mpc]
cases: 40
seed: 40
options: {duration: 20}
parameters:
  ei_scale: {distribution: uniform, min: 0.8, max: 1.2}
  rhoa_scale: {distribution: uniform, min: 0.8, max: 1.2}
  noise_deflection: {distribution: uniform, min: 0.0, max: 1.0e-3}
