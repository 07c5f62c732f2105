name: x
seed: 1
model: ../models/camera_table.xml
duration: 1
camera: {name: xtion, fx: 500, fy: 500}
task: {type: camera_accuracy, table_geom: table_top, noise_settings: {? [x] : 1}}
criteria: {? [a]: 1}
