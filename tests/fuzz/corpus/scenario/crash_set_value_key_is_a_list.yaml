name: x
seed: 1
model: ../models/camera_table.xml
duration: 1
camera: {name: xtion, fx: 500, fy: 500}
task: {type: camera_accuracy, table_geom: table_top}
criteria: {projection.max_error_px: {max: 1}}
%%set
task.noise_settings={[a]: 1}
