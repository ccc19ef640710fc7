transcription: trapezoidal
intervals: 10
horizon: {final_time: 2}
initial: {joint_angles: [0.1, -1.0, 0.5]}
target: {tip: [3, 0.7], tip_deflection: 0.0}
bounds: {thrust_max: 20, thrust_min: 0.5}
min_height: 0.1
