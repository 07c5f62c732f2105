# twinrig::control — device interfaces, robot descriptions and controllers. Depends on Eigen (and
# urdfdom for robot descriptions), never on the simulator.
add_library(control
  src/manipulator_controller.cpp
  src/parallel_kinematics.cpp
  src/pneumatic_servo.cpp
  src/quintic_trajectory.cpp
  src/rig_log.cpp
  src/squeeze_controller.cpp
)
add_library(twinrig::control ALIAS control)
set_target_properties(control PROPERTIES OUTPUT_NAME twinrig_control EXPORT_NAME control
                      POSITION_INDEPENDENT_CODE ON)
target_include_directories(control PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(control PUBLIC Eigen3::Eigen PRIVATE urdfdom::urdfdom_model)
twinrig_warnings(control)
