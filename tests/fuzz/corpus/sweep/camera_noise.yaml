# Robustness of the camera-table scores to the structured-light sensor: the projector baseline and the
# disparity step on a grid, the near end of the depth range drawn at random, two seeds per point.
# 24 runs of 1 s simulated time (31 frames), ~5 s each on one core.
name: camera_noise
scenario: ../camera_table.yaml
grid:
  sensor.baseline: [0.05, 0.075, 0.1]
  sensor.disparity_step: [0.125, 0.25]
random:
  sensor.min_range: {uniform: [0.4, 0.6]}
draws: 2
seeds: 2
timeout: 120
