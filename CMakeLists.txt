cmake_minimum_required(VERSION 3.25)
project(twinrig VERSION 0.1.0 DESCRIPTION "Digital twin of two robot rigs with the real algorithms in the loop" LANGUAGES CXX)

# Build options. TWINRIG_WITH_SIM=OFF builds perception/ and control/ only, on a machine
# without MuJoCo or OSMesa (the `no-sim` preset); it proves those folders never need the simulator.
option(TWINRIG_WITH_SIM "Build sim/ and scenarios/ (needs MuJoCo 2.2.2 and OSMesa)" ON)
option(TWINRIG_BUILD_TESTS "Build unit tests (and, with TWINRIG_BUILD_BENCHMARKS, benchmarks)" ON)
option(TWINRIG_BUILD_TOOLS "Build the generators in models/tools (card faces)" ON)
option(TWINRIG_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TWINRIG_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang; the `fuzz` preset)" OFF)
# Under the sanitizers a benchmark would time the instrumentation, and nothing runs them there.
if(TWINRIG_SANITIZE)
  set(twinrig_benchmarks_default OFF)
else()
  set(twinrig_benchmarks_default ON)
endif()
option(TWINRIG_BUILD_BENCHMARKS "Build the benchmarks and the perf check (with the tests; off under TWINRIG_SANITIZE)" ${twinrig_benchmarks_default})

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(TWINRIG_CCACHE ccache)
if(TWINRIG_CCACHE)
  # Paths under the source tree hashed relative to the build folder, so that two presets with the same
  # flags (default and no-sim) share the cache for their unity files, which each build folder holds.
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${PROJECT_SOURCE_DIR} ${TWINRIG_CCACHE})
endif()

# Warnings are errors in our own code only; every target calls twinrig_warnings().
function(twinrig_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror)
  # GCC 12 reports false -Wrestrict positives inside libstdc++'s std::string at -O3 (GCC bug 105651).
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
endfunction()

if(TWINRIG_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # GCC 12 reports false -Wmaybe-uninitialized inside libstdc++'s std::regex / std::function under the
  # sanitizers' instrumentation; the default build keeps the warning.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
  add_link_options(-fsanitize=address,undefined)
endif()
if(TWINRIG_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TWINRIG_FUZZ needs clang (libFuzzer): use the fuzz preset")
  endif()
  # Coverage for libFuzzer in all our code; the harnesses link the fuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # libFuzzer's convention: code may cap input-driven sizes in fuzz builds (the sweep's run limit).
  add_compile_definitions(FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
execute_process(COMMAND git describe --always --dirty WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE TWINRIG_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT TWINRIG_GIT_DESCRIBE)
  set(TWINRIG_GIT_DESCRIBE "unknown")
endif()
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio features2d calib3d)
find_package(Threads REQUIRED)
# Image files through libpng and libjpeg-turbo (perception/src/image_codec.cpp), not OpenCV's imgcodecs.
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
find_package(urdfdom REQUIRED)
# PCL for RANSAC plane removal and the k-d tree (perception's module twinrig_pcl_ops only).
include(cmake/twinrig_pcl.cmake)

# The command line (CLI11) and the version header it prints.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)  # header-only: report.json of the rig programs and the scenarios
configure_file(${PROJECT_SOURCE_DIR}/cmake/version.hpp.in ${PROJECT_BINARY_DIR}/generated/twinrig/version.hpp @ONLY)

add_subdirectory(perception)
add_subdirectory(control)
add_subdirectory(devices)
add_subdirectory(apps)
set(twinrig_export_targets perception control devices apps)

# Generators of the committed model assets (models/tools): generate_card_faces draws the card textures.
if(TWINRIG_BUILD_TOOLS)
  add_executable(generate_card_faces models/tools/generate_card_faces.cpp)
  target_link_libraries(generate_card_faces PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
  target_include_directories(generate_card_faces SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  twinrig_warnings(generate_card_faces)
endif()

if(TWINRIG_WITH_SIM)
  find_package(mujoco 2.2.2 REQUIRED)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(OSMesa REQUIRED IMPORTED_TARGET osmesa)
  find_package(yaml-cpp REQUIRED)
  find_package(NLopt REQUIRED)
  add_subdirectory(sim)
  add_subdirectory(scenarios)
  list(APPEND twinrig_export_targets sim)
endif()

if(TWINRIG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
elseif(TWINRIG_FUZZ AND TWINRIG_WITH_SIM)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()

# Exported package, one export set per component so that a consumer asks for what it uses:
# find_package(twinrig REQUIRED COMPONENTS perception) needs only perception's dependencies.
include(CMakePackageConfigHelpers)
foreach(component ${twinrig_export_targets})
  install(TARGETS ${component} EXPORT twinrig-${component}-targets
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(DIRECTORY ${component}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT twinrig-${component}-targets NAMESPACE twinrig:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/twinrig)
endforeach()
set(TWINRIG_COMPONENTS ${twinrig_export_targets})
configure_package_config_file(cmake/twinrigConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/twinrigConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/twinrig)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/twinrigConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/twinrigConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/twinrigConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/twinrig)
