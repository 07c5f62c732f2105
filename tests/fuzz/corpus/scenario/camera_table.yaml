# The RGB-D camera over a table: depth accuracy on the table plane per noise setting, and projection
# accuracy of known 3-D points, with the Xtion intrinsics of the parallel-manipulator paper (Table 1):
# off-centre principal point and fx != fy. Format: docs/scenario_format.md.
name: camera_table
seed: 1
model: ../models/camera_table.xml
duration: 1.0            # s of simulated time: 31 frames at 30 Hz

physics:
  timestep: 0.002        # s

camera:
  name: xtion
  width: 640
  height: 480
  fx: 577.55158          # parallel-manipulator paper, Table 1
  fy: 579.65506
  cx: 317.47191
  cy: 243.0783
  rate: 30               # Hz
  depth_format: raw11    # the Xtion's 11-bit codes; perception converts them with eq. 14
  shadows: true          # lit like a room: the key light casts shadows (costs a render pass)

sensor:                  # structured-light model, FACTS.md sec. 2; every effect on
  baseline: 0.075
  ir_focal: 570.3          # px: the Xtion's infrared camera measures the disparity (docs/camera_model.md)
  quantise_disparity: true
  axial_noise: true
  lateral_noise: true
  grazing_holes: true
  shadows: true
  range_limits: true
  min_range: 0.5
  max_range: 4.0
  frame_drop_probability: 0.0

task:
  type: camera_accuracy
  table_geom: table_top
  markers: [marker_0, marker_1, marker_2, marker_3, marker_4, marker_5]
  noise_settings:        # scored on the same frames as the device setting above
    ideal: {enabled: false}
    axial_only: {quantise_disparity: false, lateral_noise: false, grazing_holes: false, shadows: false}
    quantised_only: {axial_noise: false, lateral_noise: false}

criteria:
  table_depth.ideal.max_abs_error_mm: {max: 1.0}
  table_depth.ideal.valid_fraction: {min: 0.999}
  table_depth.axial_only.mean_error_mm: {min: -0.2, max: 0.2}
  table_depth.axial_only.std_ratio: {min: 0.9, max: 1.1}
  table_depth.quantised_only.std_ratio: {min: 0.8, max: 1.2}
  table_depth.device.mean_error_mm: {min: -5.0, max: 5.0}
  table_depth.device.valid_fraction: {min: 0.95}
  projection.max_error_px: {max: 0.5}
  projection.markers_seen: {min: 6}
  frames.scored: {min: 31}
