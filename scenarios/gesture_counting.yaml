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
  webcam:
    name: webcam
    fx: 554                    # 60 deg horizontal field of view
    fy: 554
    photometric: {preset: webcam}   # exposure loop, Bayer, noise, tone curve, MJPEG (docs/camera_model.md)
    shadows: true              # the booth's key light (three spots) casts soft shadows
  renders: 240
  settle_steps: 5
  colour_noise: 0.0            # the photometric model makes the webcam's noise
  randomise:
    # Ranges measured on the real photos of hands_plain_wall/ (docs/gesture.md, "The hand against the real
    # photos"): palm radius 42-98 px there (median 61), i.e. this hand at 0.25-0.55 m (0.55 m: 43 px).
    distance_min: 0.27
    distance_max: 0.55
    offset: 0.04
    roll_deg: 35
    pitch_deg: 15
    yaw_deg: 20
    light: 0.3
    texture_probability: 0.5
    distractors_max: 6
    distractor_radius_min: 0.015
    distractor_radius_max: 0.045
    spread_min: 0.7            # the fingers' spread: real neighbouring fingers 16-25 deg apart (median 22)
    spread_max: 1.2
    thumb_swing_min_deg: -5    # the thumb: real 48-76 deg from the index (median 66)
    thumb_swing_max_deg: 15
    wall_probability: 0.4      # painted walls (as the real set's plain wall); the rest checker or flat colours
    back_probability: 0.5      # the real photos show the back of the hand; half the renders the palm
  perception: {hue_min: 0.4, hue_max: 0.6, saturation_min: 0.1, saturation_max: 0.9}   # paper eq. 9
  mosaic: {tiles: 24, columns: 6}
criteria:
  # The rig's targets, which the real webcam photos meet (94 %, docs/validation.md); with the realistic
  # webcam and the hand of the real photos' proportions the twin predicts them (97.9 / 97.5 / 98.3 % on
  # seeds 1-3, k = 5 95 / 90 / 97.5 % against the real 86.7 %; docs/gesture.md).
  gesture.accuracy: {min: 0.9}
  gesture.accuracy_k0: {min: 0.8}
  gesture.accuracy_k1: {min: 0.8}
  gesture.accuracy_k2: {min: 0.8}
  gesture.accuracy_k3: {min: 0.8}
  gesture.accuracy_k4: {min: 0.8}
  gesture.accuracy_k5: {min: 0.8}
  gesture.renders: {min: 200}
  gesture.pose_error_rad.max: {max: 0.001}   # the hand's joints held their pose while physics ran
