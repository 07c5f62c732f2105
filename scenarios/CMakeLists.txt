# Scenario files, their parser, the runner, scorers and the `twinrig` command line.

# One folder per concern: core (schema, scenario, runner, task interface), tasks/<task> (a twin scenario's
# wiring, scorer and config schema), batch (sweeps, child processes, Slurm, bench), tuning, output
# (report files, plots, HTML), cli (the command line, one file per subcommand).
add_library(scenarios STATIC
  src/batch/bench_material.cpp
  src/batch/bench_record.cpp
  src/batch/child_process.cpp
  src/batch/dataset.cpp
  src/batch/sweep.cpp
  src/batch/sweep_run.cpp
  src/batch/sweep_slurm.cpp
  src/calibration/camera_calibration.cpp
  src/identification/identify_manipulator.cpp
  src/identification/identify_material.cpp
  src/identification/log_space_fit.cpp
  src/calibration/camera_calibration_report.cpp
  src/core/model_checks.cpp
  src/core/record_labels.cpp
  src/core/runner.cpp
  src/core/scenario.cpp
  src/core/schema.cpp
  src/core/task.cpp
  src/core/yaml_paths.cpp
  src/output/footage_labels.cpp
  src/output/instance_mesh.cpp
  src/output/plot.cpp
  src/output/report.cpp
  src/output/sweep_report.cpp
  src/tasks/camera_accuracy/camera_accuracy.cpp
  src/tasks/camera_accuracy/camera_accuracy_schema.cpp
  src/tasks/card_recognition/card_recognition.cpp
  src/tasks/card_recognition/card_recognition_schema.cpp
  src/tasks/gesture_counting/gesture_counting.cpp
  src/tasks/gesture_counting/gesture_counting_schema.cpp
  src/tasks/manipulator_tracking/manipulator_tracking.cpp
  src/tasks/manipulator_tracking/manipulator_tracking_schema.cpp
  src/tasks/pick_and_place/pick_and_place.cpp
  src/tasks/pick_and_place/pick_and_place_schema.cpp
  src/tasks/squeeze/squeeze.cpp
  src/tasks/squeeze/squeeze_plant.cpp
  src/tasks/squeeze/squeeze_schema.cpp
  src/tuning/ensemble.cpp
  src/tuning/tune.cpp
)
add_library(twinrig::scenarios ALIAS scenarios)
target_include_directories(scenarios PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${PROJECT_BINARY_DIR}/generated
                                      PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(scenarios PUBLIC sim apps PRIVATE devices yaml-cpp nlohmann_json::nlohmann_json NLopt::nlopt ${OpenCV_LIBS})
twinrig_warnings(scenarios)

add_executable(twinrig
  src/cli/bench.cpp
  src/cli/calibrate.cpp
  src/cli/identify.cpp
  src/cli/dataset.cpp
  src/cli/main.cpp
  src/cli/merge.cpp
  src/cli/render.cpp
  src/cli/run.cpp
  src/cli/scenario_hooks.cpp
  src/cli/sweep.cpp
  src/cli/tune.cpp
)
target_link_libraries(twinrig PRIVATE scenarios twinrig_cli)
target_include_directories(twinrig PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
set_target_properties(twinrig PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
twinrig_warnings(twinrig)
install(TARGETS twinrig RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
