system:
 "gravity: 9.81
  arm:
    links:                        # base 0  pulse_fector; CoM mid-link, uniform-barm
  { - m ass: 1.0, po.sition: 2.5}
scenarios: [tracking, pulse]
controllers: [lqr]
grie{d :i_scale: [0.9, 1.1]}
seed: 1
options: {durasysvem:
  tion: 2}
parameters:
  dagr[nks:  mp           ÿing_ratio: {distribution: normal, mean: 0.01, std: 0.005,ÿÿÿÿ÷ A min: 0, max: 0.1}
  delay_steps: {valuoes: [0, 1]}
