# The manipulator's tracking test under servo gains and pressure-sensor noise: a grid over the
# proportional gain, random draws of the sensor noise, three seeds per point. ~1 s per run.
name: manipulator_gains
scenario: ../manipulator_tracking.yaml
seed: 1
grid:
  task.gains.kp: [200, 250, 300]
random:
  task.pressure_noise: {uniform: [0, 2000]}     # Pa per sensor
draws: 2
seeds: 3
timeout: 120
