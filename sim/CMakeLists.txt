# twinrig::sim — MuJoCo world, OSMesa / EGL RGB-D renderer, sensor models and the simulated devices that
# implement the perception/ and control/ device interfaces.
add_library(sim
  src/card_layout.cpp
  src/elasto_plastic.cpp
  src/gesture_booth.cpp
  src/gl_context.cpp
  src/mujoco_world.cpp
  src/operator_hand.cpp
  src/parallel_rows.cpp
  src/photometric_camera.cpp
  src/pneumatic_cylinder.cpp
  src/rgbd_renderer.cpp
  src/simulated_camera.cpp
  src/sliced_object.cpp
  src/simulated_card_operator.cpp
  src/simulated_hand.cpp
  src/simulated_manipulator.cpp
  src/simulated_suction_cup.cpp
  src/structured_light.cpp
)
add_library(twinrig::sim ALIAS sim)
set_target_properties(sim PROPERTIES OUTPUT_NAME twinrig_sim EXPORT_NAME sim POSITION_INDEPENDENT_CODE ON)
target_include_directories(sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# OSMesa and EGL are opened at run time (src/gl_context.cpp): only their headers at build time.
target_link_libraries(sim PUBLIC perception control mujoco::mujoco PRIVATE Threads::Threads ${CMAKE_DL_LIBS} ${OpenCV_LIBS})
target_include_directories(sim SYSTEM PRIVATE $<TARGET_PROPERTY:PkgConfig::OSMesa,INTERFACE_INCLUDE_DIRECTORIES>)
target_include_directories(sim SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
twinrig_warnings(sim)
# The sensor models' per-pixel loops: no errno from sqrt and no trapping comparisons, so that
# branch-free code stays branch-free (the results are the same IEEE operations).
set_source_files_properties(src/structured_light.cpp src/photometric_camera.cpp
  PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
