# The plants a manipulator's gains must hold on: what a real rig of this design could have, wider than one
# rig's identified spread (docs/tuning.md "Robust tuning"):
#   twinrig tune scenarios/manipulator_tracking.yaml --ensemble scenarios/ensembles/manipulator_rigs.yaml \
#       --param task.gains.kp=100:600 --param task.gains.kv=2:30 --param task.gains.kvff=2:12 --param task.gains.kf=0:0.01
plants: 12                 # every trial is scored on these
validation_plants: 20      # drawn the same way, never seen by the tuning: the comparison afterwards
seed: 1
objective: worst           # the worst plant's objective (or mean_plus_k_sd with k)
ranges:
  task.pneumatics.supply_pressure: {uniform: [5.0e5, 8.0e5]}          # Pa absolute: 4-7 bar gauge
  task.pneumatics.coulomb_friction: {uniform: [12, 40]}               # N: seals new to worn
  task.pneumatics.static_friction: {uniform: [1.15, 1.6], times: task.pneumatics.coulomb_friction}
  task.pneumatics.spool_time_constant: {uniform: [0.001, 0.004]}      # s: the valve's data sheet range
  task.pneumatics.dead_volume: {uniform: [2.0e-6, 12.0e-6]}           # m^3: fittings and tubes
  task.pressure_noise: {uniform: [200, 1500]}                         # Pa per sensor
  task.command_delay: {uniform: [0, 0.003]}                           # s: DAQ and computation latency
