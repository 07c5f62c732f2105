# twinrig::apps — the rig programs and what serves them (validation on labelled real recordings). They see
# only device interfaces and perception / control; they build without the simulator (no-sim preset).
add_library(apps
  src/card_pick_and_place.cpp
  src/material_characterisation.cpp
  src/validation.cpp
)
add_library(twinrig::apps ALIAS apps)
set_target_properties(apps PROPERTIES OUTPUT_NAME twinrig_apps EXPORT_NAME apps POSITION_INDEPENDENT_CODE ON)
target_include_directories(apps PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(apps PUBLIC perception control PRIVATE ${OpenCV_LIBS} Threads::Threads $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
target_include_directories(apps SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
twinrig_warnings(apps)

# The rig's subcommands of `twinrig` (replay, characterise, validate), shared by both builds; without the
# simulator they are the whole command line.
add_library(twinrig_cli STATIC cli/rig_commands.cpp)
target_include_directories(twinrig_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cli ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(twinrig_cli PUBLIC apps devices CLI11::CLI11)
twinrig_warnings(twinrig_cli)
if(NOT TWINRIG_WITH_SIM)
  add_executable(twinrig cli/main_rig.cpp)
  target_link_libraries(twinrig PRIVATE twinrig_cli)
  set_target_properties(twinrig PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  twinrig_warnings(twinrig)
  install(TARGETS twinrig RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
