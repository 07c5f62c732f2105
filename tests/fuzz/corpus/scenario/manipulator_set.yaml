# The parallel-manipulator paper's tracking test (sec. 6, Fig. 19-23): the end effector moves from
# (-150, -100, -150) mm back to (0, 0, 0) mm in 2 s on the quintic of eq. 19; each rod-less pneumatic
# cylinder is servoed at 1 kHz from its 1 um encoder and two chamber pressure sensors. Scored on the
# per-axis tracking error and the end-effector error by forward kinematics of the encoders.
name: manipulator_tracking
seed: 1
model: ../models/parallel_manipulator.xml
duration: 3.5              # 1 s hold at the start, the 2 s move, 0.5 s at the goal

physics:
  timestep: 0.001          # s: the DAQ rate

task:
  type: manipulator_tracking
  urdf: ../models/parallel_manipulator.urdf
  start: [-0.150, -0.100, -0.150]   # m
  goal: [0.0, 0.0, 0.0]
  hold_before: 1.0         # s, settle at the start
  move_time: 2.0           # s
  control_rate: 1000       # Hz
  pressure_noise: 500      # Pa, per sensor
  gains: {kp: 250, ki: 0, kv: 8, kvff: 7, kaff: 0.2, kf: 0.003}   # hand-tuned; twinrig tune searches further

criteria:
  end_effector.rms_error_mm: {max: 1.0}
  end_effector.max_error_mm: {max: 3.0}

%%set
task.gains.kp=300
task.start=[-0.1, 0, -0.1]
