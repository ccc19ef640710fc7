# Rest-to-rest manoeuvre of the paper's MAGMaS (experiments/configs/paper.yaml):
# lift the load tip 0.5 m in 3 s, from static equilibrium to static equilibrium,
# with zero modal velocities at the end (no residual vibration).
# Schema: experiments/io/include/magmas/io/task_file.hpp (parse_task); README.md, "Plan".
# SI units, radians.
transcription: hermite-simpson   # or trapezoidal
intervals: 50
horizon:
  final_time: 3.0                 # s
initial:
  tip: [3.0, 0.2, 0.0]            # load tip x, y (m), rigid load angle (rad); rigid IK gives the arm pose
target:
  tip: [3.0, 0.7, 0.0]            # 0.5 m up, load horizontal again (rigid load angle, as initial.tip)
  tip_deflection: 0.0             # end at the equilibrium of the feedforward (15), which the
                                  # paper's controllers hold after T (magmas plan --compare)
weights:
  effort: 1.0                     # on (tau / tau_max)^2
  thrust_deviation: 1.0           # on |f - f_static|^2 / thrust_max^2
  vibration: 10.0                 # on the modal kinetic energy
  smoothness: 1.0e-3              # on control increments
bounds:
  joint_angle:                    # rad; joint 2 stays on the elbow-up branch (theta_2 < 0) of the
    lower: [-3.1416, -3.1416, -3.1416]   # start: the plan never crosses the straight-elbow
    upper: [3.1416, -0.5, 3.1416]        # singularity (det J_xi ~ sin theta_2), where (12) cannot track
  joint_velocity: 3.0             # rad/s, every joint
  torque: 200.0                   # N m, every joint
solver:
  hessian: exact                  # or limited-memory
  max_iterations: 300
  tolerance: 1.0e-8
