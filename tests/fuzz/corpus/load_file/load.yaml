load:
  length: 2.6
  EI: 61.56
  rhoA: 0.1845
  modes: 3
  damping_ratio: [0.011, 0.022, 0.033]
  clamp_angle: 0.7
