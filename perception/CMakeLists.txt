# twinrig::perception — frame types, the RgbdSource device interface, footage I/O and (in later
# issues) the papers' perception algorithms. Depends on Eigen, OpenCV and PCL, never on the simulator.
add_library(perception
  src/atomic_file.cpp
  src/card_recognition.cpp
  src/contour_dtw.cpp
  src/contour_tracker.cpp
  src/fast_level_set.cpp
  src/gesture.cpp
  src/hand_eye.cpp
  src/homography.cpp
  src/image_codec.cpp
  src/image_io.cpp
  src/log_polar.cpp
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
target_link_libraries(perception PUBLIC Eigen3::Eigen PRIVATE ${OpenCV_LIBS} twinrig_pcl PNG::PNG JPEG::JPEG)
target_include_directories(perception SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
twinrig_warnings(perception)
