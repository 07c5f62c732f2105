# Scenario files, their parser, the runner, scorers and the `twinrig` command line.

add_library(scenarios STATIC
  src/bench_material.cpp
  src/camera_accuracy.cpp
  src/card_recognition.cpp
  src/child_process.cpp
  src/gesture_counting.cpp
  src/manipulator_tracking.cpp
  src/model_checks.cpp
  src/pick_and_place.cpp
  src/plot.cpp
  src/report.cpp
  src/runner.cpp
  src/scenario.cpp
  src/squeeze.cpp
  src/sweep.cpp
  src/sweep_report.cpp
  src/sweep_run.cpp
  src/sweep_slurm.cpp
  src/task.cpp
  src/tune.cpp
  src/yaml_paths.cpp
)
add_library(twinrig::scenarios ALIAS scenarios)
target_include_directories(scenarios PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(scenarios PUBLIC sim apps PRIVATE devices yaml-cpp nlohmann_json::nlohmann_json NLopt::nlopt ${OpenCV_LIBS})
twinrig_warnings(scenarios)

add_executable(twinrig src/main.cpp)
target_link_libraries(twinrig PRIVATE scenarios twinrig_cli)
set_target_properties(twinrig PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
twinrig_warnings(twinrig)
install(TARGETS twinrig RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
