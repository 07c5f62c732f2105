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
    # The conditions the real hand sets differ in (docs/gesture.md, "The twin's conditions"): the hand from
    # ~80 px across (0.7 m) to filling the frame (0.24 m: palm radius 95 px, a fifth of the image height;
    # real palm radii are 0.09-0.20 of the shorter side in hands_plain_wall/, 0.14-0.20 in the crops of
    # hands_many_people/, docs/gesture.md), a fifth of the renders
    # placed anywhere so that a border cuts the hand, bare forearms and sleeves dark to light, fingers
    # held together to spread apart, the folded thumb across the palm or over the curled fingers,
    # white, grey and coloured walls, bright to dim light, skin from light and unsaturated (the lightest
    # renders at a mean saturation of 0.13, the lightest real hand's) to very dark.
    distance_min: 0.24
    distance_max: 0.7
    offset: 0.04
    cut_probability: 0.2
    roll_deg: 35
    pitch_deg: 15
    yaw_deg: 20
    light: 0.5
    texture_probability: 0.5
    distractors_max: 6
    distractor_radius_min: 0.015
    distractor_radius_max: 0.045
    spread_min: 0.5            # fingers held together (8-9 deg apart, 0.5) to the real set's widest (1.2: neighbours 16-32 deg apart)
    spread_max: 1.2
    thumb_swing_min_deg: -5    # the thumb: real 48-76 deg from the index (median 66)
    thumb_swing_max_deg: 15
    thumb_over_fingers_probability: 0.5
    wall_probability: 0.5      # painted walls (grey-green as hands_plain_wall/, white, grey, blue-grey); the rest checker or flat colours
    back_probability: 0.5      # the real photos show the back of the hand; half the renders the palm
    bare_arm_probability: 0.3  # no sleeve: the forearm's skin to the border (hands_many_people/)
  wall_colours: [[0.47, 0.50, 0.45], [0.72, 0.72, 0.68], [0.52, 0.56, 0.60], [0.86, 0.87, 0.89], [0.62, 0.62, 0.62]]
  # Light to very dark; the lightest renders at the lightest real hand's saturation (docs/gesture.md).
  skin_tones: [[0.92, 0.74, 0.62], [0.88, 0.68, 0.56], [0.78, 0.57, 0.44], [0.65, 0.45, 0.32], [0.55, 0.37, 0.25],
               [0.42, 0.27, 0.18], [0.30, 0.19, 0.13], [0.22, 0.14, 0.10]]
  perception: {hue_min: 0.4, hue_max: 0.6, saturation_min: 0.1, saturation_max: 0.9}   # paper eq. 9
  mosaic: {tiles: 24, columns: 6}
criteria:
  # The rig's targets, which the real hand sets meet (98.0 % and 93.5 %, every count >= 85 %; docs/gesture.md);
  # the twin under these conditions: 99.2 / 97.9 / 100 % on seeds 1 / 2 / 3.
  gesture.accuracy: {min: 0.9}
  gesture.accuracy_k0: {min: 0.8}
  gesture.accuracy_k1: {min: 0.8}
  gesture.accuracy_k2: {min: 0.8}
  gesture.accuracy_k3: {min: 0.8}
  gesture.accuracy_k4: {min: 0.8}
  gesture.accuracy_k5: {min: 0.8}
  gesture.renders: {min: 200}
  gesture.pose_error_rad.max: {max: 0.001}   # the hand's joints held their pose while physics ran
