# The material paper's squeeze experiment (Hui et al., sec. IV) on a plastic object: blue
# plasticine in a bag, which stays deformed. The Barrett hand squeezes it three times.
name: squeeze_plastic
seed: 1
model: ../models/squeeze_rig.xml
duration: 12.0
physics: {timestep: 0.001}
camera: {name: kinect, fx: 525, fy: 525, cx: 319.5, cy: 239.5, rate: 30, shadows: true,
         photometric: {preset: kinect_v1}}   # the Kinect's colour sensor (docs/camera_model.md)
sensor: {min_range: 0.4, ir_focal: 591}   # Kinect near mode; disparity in the IR camera (docs/camera_model.md)
task:
  type: squeeze
  material: {kind: plastic, stiffness: 60000, damping: 40, yield_force: 3.0, hardening: 4500, recovery_time: 0.3, colour: [0.15, 0.3, 0.9]}
  controller: {cycles: 3, squeeze_torque: 0.45, hold: 0.5, rest: 0.5}
  # The material paper's perception in the loop. pixel_stride 8: a cloud sparse enough that the k = 100
  # cluster spans ~90 px and the window ~190 px, the size of the paper's 187 x 200 window.
  characterise: {fixation_jitter: 5, pixel_stride: 8}
  # Each seed places the object a little differently in the hand and changes the lighting.
  randomise: {along: 0.004, across: 0.001, yaw_deg: 1.5, light: 0.2}
criteria:
  squeeze.cycles_completed: {min: 3}
  squeeze.peak_compression_pct.min: {min: 1}
  squeeze.kept_fraction.min: {min: 0.8}      # keeps >= 80 % of its peak compression
  contact.max_penetration_mm: {max: 2.0}       # no finger sinks into the object
  material.recognised: {min: 1}                 # the perception in the loop votes the true class
