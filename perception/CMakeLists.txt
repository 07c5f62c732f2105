# twinrig::perception — frame types, the RgbdSource device interface, footage I/O and (in later
# issues) the papers' perception algorithms. Depends on Eigen, OpenCV, libpng, libjpeg and
# (through a module opened on first use) PCL, never on the simulator.
add_library(perception
  src/atomic_file.cpp
  src/card_enrolment.cpp
  src/card_recognition.cpp
  src/contour_dtw.cpp
  src/contour_tracker.cpp
  src/fast_level_set.cpp
  src/file_writer.cpp
  src/gesture.cpp
  src/hand_eye.cpp
  src/homography.cpp
  src/image_codec.cpp
  src/image_io.cpp
  src/log_polar.cpp
  src/mask_png.cpp
  src/module_loader.cpp
  src/mjpeg_avi.cpp
  src/object_selection.cpp
  src/opencv_image.cpp
  src/raw_depth.cpp
  src/surf.cpp
  src/tum_dataset.cpp
)
add_library(twinrig::perception ALIAS perception)
set_target_properties(perception PROPERTIES OUTPUT_NAME twinrig_perception EXPORT_NAME perception
                      POSITION_INDEPENDENT_CODE ON)
target_include_directories(perception PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(perception PUBLIC Eigen3::Eigen Threads::Threads PRIVATE ${OpenCV_LIBS} PNG::PNG ZLIB::ZLIB JPEG::JPEG ${CMAKE_DL_LIBS})
target_include_directories(perception SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
twinrig_warnings(perception)

# Run-time modules (module_loader.hpp): built into <build>/lib/twinrig, installed into <libdir>/twinrig.
set(TWINRIG_MODULE_OUTPUT_DIR ${PROJECT_BINARY_DIR}/lib/twinrig CACHE INTERNAL "")
target_compile_definitions(perception PRIVATE TWINRIG_BUILD_MODULE_DIR="${TWINRIG_MODULE_OUTPUT_DIR}"
                           TWINRIG_INSTALL_MODULE_DIR="${CMAKE_INSTALL_FULL_LIBDIR}/twinrig"
                           TWINRIG_INSTALL_LIBDIR="${CMAKE_INSTALL_LIBDIR}")
# Object selection's PCL (RANSAC plane, k-d tree): src/pcl_ops.hpp.
add_library(twinrig_pcl_ops MODULE src/pcl_ops_module.cpp)
set_target_properties(twinrig_pcl_ops PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${TWINRIG_MODULE_OUTPUT_DIR} CXX_VISIBILITY_PRESET hidden)
target_link_libraries(twinrig_pcl_ops PRIVATE twinrig_pcl Eigen3::Eigen)
twinrig_warnings(twinrig_pcl_ops)
install(TARGETS twinrig_pcl_ops LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/twinrig)
add_dependencies(perception twinrig_pcl_ops)
