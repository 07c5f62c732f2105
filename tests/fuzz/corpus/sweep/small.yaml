name: g
scenario: ../camera_table.yaml
grid:
  sensor.baseline: [0.05, 0.075]
random:
  camera.fx: {uniform: [500, 600]}
draws: 2
seeds: 2
