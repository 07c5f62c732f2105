# Robustness of the material recognition to the lighting and the object's placement in the hand:
# the elasto-plastic squeeze with the spread of the lights' random change (task.randomise.light:
# every light's intensity changes by up to +/- this fraction per seed) widened step by step, and the
# spread of the placement in the hand drawn at random; 5 seeds per point (the recognition criterion
# is in the scenario). 60 runs of 12 s simulated time, ~8 runs per minute on 2 cores.
name: squeeze_lighting
scenario: ../squeeze_elasto_plastic.yaml
grid:
  task.randomise.light: [0.0, 0.2, 0.4, 0.6]
random:
  task.randomise.along: {uniform: [0.0, 0.008]}     # m: offset along the long axis up to +/- this
  task.randomise.yaw_deg: {uniform: [0.0, 3.0]}
draws: 3
seeds: 5
timeout: 900
