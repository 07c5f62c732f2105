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
  renders: 240
  settle_steps: 5
  colour_noise: 0.0            # the photometric model makes the webcam's noise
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
  # The rig's targets, which the real webcam photos meet (94 %, docs/validation.md); with the realistic
  # webcam the twin predicts them (93-94 % on seeds 1-3), with an ideal camera it counts 100 %.
  gesture.accuracy: {min: 0.9}
  gesture.accuracy_k0: {min: 0.8}
  gesture.accuracy_k1: {min: 0.8}
  gesture.accuracy_k2: {min: 0.8}
  gesture.accuracy_k3: {min: 0.8}
  gesture.accuracy_k4: {min: 0.8}
  gesture.accuracy_k5: {min: 0.8}
  gesture.renders: {min: 200}
  gesture.pose_error_rad.max: {max: 0.001}   # the hand's joints held their pose while physics ran
