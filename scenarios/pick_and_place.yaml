# The parallel-manipulator paper's experiment (sec. 6) in one run: the hand-eye calibration with the
# red marker on the end effector over ten poses (sec. 5.3, eq. 16-18), then the cards on the table
# recognised by SURF + RANSAC against the card database (sec. 3), the operator's finger count choosing
# each card (sec. 4), its position from the Xtion's raw depth (eq. 14, 15) mapped by the calibration,
# and a quintic pick and place (eq. 19) with the suction cup. Format: docs/scenario_format.md.
name: pick_and_place
seed: 1
model: ../models/pick_and_place.xml
duration: 32.0

physics:
  timestep: 0.001          # s: the DAQ rate

camera:
  name: xtion
  width: 640
  height: 480
  fx: 577.55158            # parallel-manipulator paper, Table 1
  fy: 579.65506
  cx: 317.47191
  cy: 243.0783
  rate: 10                 # Hz: enough for the task's snapshots, keeps rendering cheap
  depth_format: raw11      # the Xtion's 11-bit codes; perception converts them with eq. 14
  shadows: false          # shadow maps speckle the thin cards (docs/cards.md)
  photometric: {preset: xtion}   # the Xtion's colour sensor (docs/camera_model.md)

sensor:                    # structured-light model, FACTS.md sec. 2
  baseline: 0.075
  ir_focal: 570.3          # px: the Xtion's infrared camera measures the disparity (docs/camera_model.md)
  min_range: 0.4          # near mode: the Xtion hangs 0.47 m above the table, over the card area
  max_range: 4.0

task:
  type: pick_and_place
  urdf: ../models/parallel_manipulator.urdf
  control_rate: 1000       # Hz
  pressure_noise: 500      # Pa
  gains: {kp: 250, ki: 0, kv: 8, kvff: 7, kaff: 0.2, kf: 0.003}
  park: [-0.15, 0.20, -0.05]
  calibration:
    method: least_squares  # the paper's: all 12 entries of eq. 17 free
    move_time: 0.8
    settle: 0.4
    marker_offset: [0.065, 0.0375, 0.0]   # the red sphere's centre from the end-effector point, m
    marker_radius: 0.010
    poses:                 # ten end-effector points over the card area; the marker must stay >= 0.4 m from the Xtion, m
      - [0.01, -0.01, -0.33]
      - [0.16, -0.01, -0.305]
      - [0.06,  0.06, -0.305]
      - [0.01,  0.15, -0.305]
      - [0.09,  0.07, -0.28]
      - [0.03,  0.03, -0.28]
      - [0.12,  0.00, -0.28]
      - [0.06,  0.13, -0.28]
      - [0.03,  0.12, -0.33]
      - [0.09,  0.07, -0.33]
  card_database: ../models/textures/cards   # the card faces, <label>.png
  cards_on_table: [KH, KD, JS]              # laid out at random from the seed in the card area
  webcam:                                   # the operator's hand is shown to this camera
    name: webcam
    photometric: {preset: webcam}           # exposure loop, Bayer, noise, tone curve, MJPEG (docs/camera_model.md)
  picks:                   # the paper's cards: the king of diamonds and the jack of spades
    - {card: KD, place: [-0.12, 0.15]}    # the paper's (100, 200) mm lies in our card area: cards would stack
    - {card: JS, place: [-0.15, -0.10]}   # the paper's second place target

criteria:
  hand_eye.poses_used: {min: 10}
  hand_eye.rms_residual_mm: {max: 2.0}
  cards.recognised: {min: 3}
  cards.wrong_label: {max: 0}
  gesture.correct: {min: 2}
  selection.correct: {min: 2}
  picks.held: {min: 2}
  placement.error_mm.max: {max: 3.0}
