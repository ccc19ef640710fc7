# identified
load:
  length: 2.5
  EI: 51.29
  rhoA: 0.2051
  damping_ratio: [0.01, 0.03]
identification:
  EI_sigma: 0.1
  rhoA_sigma: 0.001
  correlation: 0.5
  status: ok
  sources:
    - {file: a.csv, tip_mass: 0.5}
    - {file: b.csv, tip_mass: 1}
