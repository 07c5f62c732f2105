name: tiny
seed: 3
model: ../models/camera_table.xml
duration: 0.1
camera: {name: kinect, fx: 500, fy: 500}
task: {type: camera_accuracy, table_geom: floor, markers: [marker_0, nope]}
criteria: {projection.max_error_px: {max: 0.5}}
