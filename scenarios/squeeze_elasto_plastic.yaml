# The material paper's squeeze experiment (Hui et al., sec. IV) on an elasto-plastic object: a
# green sponge that recovers part of the way. The Barrett hand squeezes it three times.
name: squeeze_elasto_plastic
seed: 1
model: ../models/squeeze_rig.xml
duration: 12.0
physics: {timestep: 0.001}
camera: {name: kinect, fx: 525, fy: 525, cx: 319.5, cy: 239.5, rate: 30, shadows: true,
         photometric: {preset: kinect_v1}}   # the Kinect's colour sensor (docs/camera_model.md)
sensor: {min_range: 0.4, ir_focal: 591}   # Kinect near mode; disparity in the IR camera (docs/camera_model.md)
task:
  type: squeeze
  material: {kind: elasto-plastic, stiffness: 3500, damping: 20, yield_force: 5.0, hardening: 2500, recovery_time: 0.3, colour: [0.15, 0.75, 0.25]}
  controller: {cycles: 3, squeeze_torque: 0.45, hold: 0.5, rest: 0.5}
  # The material paper's perception in the loop. pixel_stride 8: a cloud sparse enough that the k = 100
  # cluster spans ~90 px and the window ~190 px, the size of the paper's 187 x 200 window.
  characterise: {fixation_jitter: 5, pixel_stride: 8}
  # Each seed places the object a little differently in the hand and changes the lighting.
  randomise: {along: 0.004, across: 0.001, yaw_deg: 1.5, light: 0.2}
criteria:
  squeeze.cycles_completed: {min: 3}
  squeeze.peak_compression_pct.min: {min: 1}
  squeeze.kept_fraction.min: {min: 0.25}     # keeps 25-75 % of its peak compression
  squeeze.kept_fraction.max: {max: 0.75}
  contact.max_penetration_mm: {max: 2.0}       # no finger sinks into the object
  material.recognised: {min: 1}                 # the perception in the loop votes the true class
