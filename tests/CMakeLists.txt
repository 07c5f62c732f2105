find_package(GTest REQUIRED)
# Real-data rate tests that take minutes under the sanitizers skip themselves there.
if(TWINRIG_SANITIZE)
  add_compile_definitions(TWINRIG_SANITIZED=1)
endif()
include(GoogleTest)
include_directories(${CMAKE_CURRENT_SOURCE_DIR})  # sanitizer_budget.hpp

# Unit tests of perception/ and control/: these build and pass without MuJoCo (no-sim preset).
add_executable(test_perception_control
  perception/test_atomic_file.cpp
  perception/test_card_enrolment.cpp
  perception/test_card_recognition.cpp
  perception/test_contour_dtw.cpp
  perception/test_contour_tracker.cpp
  perception/test_fast_level_set.cpp
  perception/test_gesture.cpp
  perception/test_hand_eye.cpp
  perception/test_homography.cpp
  perception/test_log_polar.cpp
  perception/test_mask_png.cpp
  perception/test_module_loader.cpp
  perception/test_object_selection.cpp
  perception/test_file_writer.cpp
  perception/test_image_codec.cpp
  perception/test_opencv_image.cpp
  perception/test_surf.cpp
  perception/test_random.cpp
  perception/test_raw_depth.cpp
  perception/test_tum_dataset.cpp
  perception/test_intrinsics.cpp
  control/test_manipulator_controller.cpp
  control/test_parallel_kinematics.cpp
  control/test_pneumatic_servo.cpp
  control/test_quintic_trajectory.cpp
  control/test_squeeze_controller.cpp
  control/test_rig_log.cpp
)
target_link_libraries(test_perception_control PRIVATE perception control GTest::gtest_main ${OpenCV_LIBS})
target_compile_definitions(test_perception_control PRIVATE TWINRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
twinrig_warnings(test_perception_control)
if(TARGET generate_card_faces)
  target_compile_definitions(test_perception_control PRIVATE TWINRIG_CARD_GENERATOR="$<TARGET_FILE:generate_card_faces>")
  add_dependencies(test_perception_control generate_card_faces)
endif()
gtest_discover_tests(test_perception_control DISCOVERY_TIMEOUT 60)

# The rig programs' library (apps/): no simulator either.
add_executable(test_apps apps/test_card_pick_and_place.cpp apps/test_material_characterisation.cpp apps/test_validation.cpp)
target_link_libraries(test_apps PRIVATE apps GTest::gtest_main ${OpenCV_LIBS})
target_include_directories(test_apps SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(test_apps PRIVATE TWINRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
twinrig_warnings(test_apps)
gtest_discover_tests(test_apps DISCOVERY_TIMEOUT 60)

# The device backends (devices/) without hardware: fakenect round trip, webcam on a video file, absent devices.
# `twinrig characterise` with device sources in both builds; with the simulator, a twin run's fakenect dump
# played back through libfreenect's fakenect into the Kinect backend and the material program.
add_executable(test_devices devices/test_devices.cpp devices/test_devices_cli.cpp)
target_link_libraries(test_devices PRIVATE devices GTest::gtest_main opencv_core opencv_videoio)
target_include_directories(test_devices SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(test_devices PRIVATE TWINRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}" TWINRIG_BINARY="$<TARGET_FILE:twinrig>")
add_dependencies(test_devices twinrig)
if(TWINRIG_WITH_SIM)
  target_sources(test_devices PRIVATE devices/test_devices_twin.cpp)
  target_link_libraries(test_devices PRIVATE scenarios)
endif()
twinrig_warnings(test_devices)
# Under the sanitizers: OpenNI2's drivers leak in OpenNI::initialize() (third-party), suppressed here.
set(devices_test_env "")
if(TWINRIG_SANITIZE)
  set(devices_test_env ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/devices/lsan.supp")
endif()
gtest_discover_tests(test_devices DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 ${devices_test_env})

if(TWINRIG_WITH_SIM)
  add_executable(test_sim
    sim/test_renderer.cpp
    sim/test_structured_light.cpp
    sim/test_simulated_camera.cpp
    sim/test_parallel_manipulator_model.cpp
    sim/test_pneumatic_cylinder.cpp
    sim/test_simulated_manipulator.cpp
    sim/test_suction_cup.cpp
    sim/test_barrett_hand_model.cpp
    sim/test_simulated_hand.cpp
    sim/test_elasto_plastic.cpp
    sim/test_operator_hand.cpp
    sim/test_scene_edits.cpp
    sim/test_card_layout.cpp
    sim/test_photometric_camera.cpp
  )
  target_link_libraries(test_sim PRIVATE sim apps GTest::gtest_main ${OpenCV_LIBS} urdfdom::urdfdom_model)
  target_compile_definitions(test_sim PRIVATE TWINRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  twinrig_warnings(test_sim)
  gtest_discover_tests(test_sim DISCOVERY_TIMEOUT 60)

  add_executable(test_scenarios scenarios/test_scenario_files.cpp scenarios/test_runner.cpp
                 scenarios/test_manipulator_tracking.cpp scenarios/test_squeeze.cpp scenarios/test_gesture_counting.cpp
                 scenarios/test_card_recognition.cpp scenarios/test_pick_and_place.cpp scenarios/test_model_checks.cpp
                 scenarios/test_footage_labels.cpp scenarios/test_camera_calibration.cpp scenarios/test_identify.cpp)
  target_link_libraries(test_scenarios PRIVATE scenarios GTest::gtest_main)
  target_include_directories(test_scenarios PRIVATE ${PROJECT_SOURCE_DIR}/scenarios/src)
  target_compile_definitions(test_scenarios PRIVATE TWINRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             TWINRIG_BINARY="$<TARGET_FILE:twinrig>")
  add_dependencies(test_scenarios twinrig)
  twinrig_warnings(test_scenarios)
  gtest_discover_tests(test_scenarios DISCOVERY_TIMEOUT 60)

  if(TWINRIG_BUILD_BENCHMARKS)
    find_package(benchmark REQUIRED)
    add_executable(bench_rgbd_frame bench/bench_rgbd_frame.cpp)
    target_link_libraries(bench_rgbd_frame PRIVATE sim benchmark::benchmark)
    target_compile_definitions(bench_rgbd_frame PRIVATE TWINRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    twinrig_warnings(bench_rgbd_frame)

    add_executable(bench_photometric bench/bench_photometric.cpp)
    target_link_libraries(bench_photometric PRIVATE sim benchmark::benchmark)
    twinrig_warnings(bench_photometric)

    add_executable(bench_perception bench/bench_perception.cpp)
    target_link_libraries(bench_perception PRIVATE perception benchmark::benchmark ${OpenCV_LIBS})
    target_compile_definitions(bench_perception PRIVATE TWINRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    twinrig_warnings(bench_perception)

    add_executable(bench_scenarios bench/bench_scenarios.cpp)
    target_link_libraries(bench_scenarios PRIVATE scenarios benchmark::benchmark)
    target_include_directories(bench_scenarios PRIVATE ${PROJECT_SOURCE_DIR}/scenarios/src ${CMAKE_CURRENT_SOURCE_DIR}/scenarios)
    target_compile_definitions(bench_scenarios PRIVATE TWINRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    twinrig_warnings(bench_scenarios)

    # The performance check (docs/benchmarks.md): ratios to a reference workload, against the recorded
    # baseline; alone on the machine (RUN_SERIAL), not under the sanitizers (they slow each part differently).
    add_executable(perf_check bench/perf_check.cpp)
    target_link_libraries(perf_check PRIVATE scenarios)
    target_compile_definitions(perf_check PRIVATE TWINRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    twinrig_warnings(perf_check)
    if(NOT TWINRIG_SANITIZE)
      add_test(NAME perf_check COMMAND perf_check ${PROJECT_SOURCE_DIR}/tests/bench/perf_baseline.txt)
      set_tests_properties(perf_check PROPERTIES LABELS perf RUN_SERIAL TRUE TIMEOUT 300)
    endif()
  endif()

  # twinrig tune: runs the twinrig binary (child trials) and the tuner's library entry point.
  add_executable(test_tune scenarios/test_tune.cpp)
  target_link_libraries(test_tune PRIVATE scenarios nlohmann_json::nlohmann_json GTest::gtest_main)
  target_include_directories(test_tune PRIVATE ${PROJECT_SOURCE_DIR}/scenarios/src)
  target_compile_definitions(test_tune PRIVATE TWINRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             TWINRIG_BINARY="$<TARGET_FILE:twinrig>")
  add_dependencies(test_tune twinrig)
  twinrig_warnings(test_tune)
  gtest_discover_tests(test_tune DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

  # twinrig sweep / merge: expansion, validation, shards, resume, faults, reports.
  add_executable(test_sweep scenarios/test_sweep.cpp)
  target_link_libraries(test_sweep PRIVATE scenarios nlohmann_json::nlohmann_json GTest::gtest_main)
  target_include_directories(test_sweep PRIVATE ${PROJECT_SOURCE_DIR}/scenarios/src)
  target_compile_definitions(test_sweep PRIVATE TWINRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             TWINRIG_BINARY="$<TARGET_FILE:twinrig>")
  add_dependencies(test_sweep twinrig)
  twinrig_warnings(test_sweep)
  gtest_discover_tests(test_sweep DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

  # The fuzz harnesses: their corpus replayed as tests; with TWINRIG_FUZZ the libFuzzer executables.
  add_subdirectory(fuzz)

  # A real single-node Slurm cluster on localhost: a sweep as a job array, merged, equals a local run.
  add_test(NAME slurm_sweep COMMAND ${PROJECT_SOURCE_DIR}/tests/scenarios/slurm_test.sh $<TARGET_FILE:twinrig> ${PROJECT_SOURCE_DIR})
  set_tests_properties(slurm_sweep PROPERTIES LABELS slurm TIMEOUT 900 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
endif()

# The installed package for a third party: one component found alone, with only its own dependencies.
# Not under the sanitizer (the installed libraries would need a sanitized consumer).
if(NOT TWINRIG_SANITIZE)
  add_test(NAME Install.PerceptionAloneForAThirdParty
           COMMAND ${PROJECT_SOURCE_DIR}/tests/consumer/consume.sh ${PROJECT_BINARY_DIR} perception "375.227 243.078")
  add_test(NAME Install.ControlAloneForAThirdParty
           COMMAND ${PROJECT_SOURCE_DIR}/tests/consumer/consume.sh ${PROJECT_BINARY_DIR} control "0.500")
  set_tests_properties(Install.PerceptionAloneForAThirdParty Install.ControlAloneForAThirdParty PROPERTIES TIMEOUT 300 LABELS install)
endif()
