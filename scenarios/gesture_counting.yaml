# Finger counting of the parallel-manipulator paper (sec. 4): the operator's hand shows k = 0..5 fingers
# to a 640x480 webcam, 240 times; every render has its own distance, pose, roll, skin tone (light to
# very dark), backdrop colour and texture, lighting and skin-coloured distractors, drawn from the seed.
# The perception code counts the fingers of each render; scored against the true k. See docs/gesture.md.
name: gesture_counting
seed: 1
model: ../models/gesture_stage.xml
duration: 2.4                  # s: 240 renders x 5 settle steps x 2 ms (the pose must hold while physics runs)
physics: {timestep: 0.002}
task:
  type: gesture_counting
  webcam: {name: webcam, fx: 554, fy: 554}   # 60 deg horizontal field of view
  renders: 240
  settle_steps: 5
  colour_noise: 2.0            # webcam pixel noise, 8-bit levels (standard deviation)
  randomise:
    distance_min: 0.40
    distance_max: 0.80
    offset: 0.04
    roll_deg: 35
    pitch_deg: 15
    yaw_deg: 20
    light: 0.3
    texture_probability: 0.5
    distractors_max: 6
    distractor_radius_min: 0.015
    distractor_radius_max: 0.045
  perception: {hue_min: 0.4, hue_max: 0.6, saturation_min: 0.1, saturation_max: 0.9}   # paper eq. 9
  mosaic: {tiles: 24, columns: 6}
criteria:
  gesture.accuracy: {min: 1.0}
  gesture.renders: {min: 200}
  gesture.pose_error_rad.max: {max: 0.001}   # the hand's joints held their pose while physics ran
