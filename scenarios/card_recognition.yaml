# Card recognition on the parallel-manipulator rig (seed 001, sec. 3 and 6): poker court cards (K, Q, J of
# four suits) lie at random poses on the table; the Xtion sees them; SURF features matched against the card
# database and a RANSAC homography recognise each card, its centre being the mean of the four projected
# corners. One random layout of 3-4 cards per camera frame (20 layouts), scored from the true card poses.
# Format: docs/scenario_format.md; the cards, the card area and the camera: docs/cards.md.
name: card_recognition
seed: 1
model: ../models/card_table.xml
duration: 4.0            # s: 20 layouts at 5 frames per second

physics:
  timestep: 0.001        # s

camera:
  name: xtion
  width: 640
  height: 480
  fx: 577.55158          # parallel-manipulator paper, Table 1
  fy: 579.65506
  cx: 317.47191
  cy: 243.0783
  rate: 5                # Hz: one frame per layout
  depth_format: raw11
  shadows: false          # MuJoCo 2.2.2 shadow maps speckle the 0.6 mm cards (shadow acne), docs/cards.md
  photometric: {preset: xtion}   # the Xtion's colour sensor (docs/camera_model.md)

sensor:
  baseline: 0.075
  ir_focal: 570.3          # px: the Xtion's infrared camera measures the disparity (docs/camera_model.md)
  min_range: 0.5
  max_range: 4.0

task:
  type: card_recognition
  faces: ../models/textures/cards
  labels: [KH, QH, JH, KD, QD, JD, KS, QS, JS, KC, QC, JC]
  layouts: 20
  cards_min: 3
  cards_max: 4
  area: [0.02, 0.14, -0.02, 0.15]   # card centres (m, manipulator frame): reachable and in view
  yaw_range_deg: 180
  min_gap: 0.005
  colour_noise: 0.0                 # the photometric model makes the sensor's noise

criteria:
  recognition.rate_K: {min: 0.9}
  recognition.rate_Q: {min: 0.9}
  recognition.rate_J: {min: 0.9}
  recognition.wrong_labels: {max: 0}
  recognition.false_detections: {max: 0}
  centre_error_px.mean: {max: 1.0}
  centre_error_px.max: {max: 3.0}
  layouts.scored: {min: 20}
