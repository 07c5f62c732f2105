# twinrig::devices — real device backends behind the perception interfaces: Kinect v1 (libfreenect), Xtion
# (OpenNI2), the gesture webcam (OpenCV VideoCapture, in a module loaded on first use), and the fakenect dump writer. Never the simulator.
# Each driver backend is compiled only when its library is found; without it the backend's constructor
# throws "twinrig was built without <library>". The webcam and the fakenect writer need only OpenCV.
find_path(TWINRIG_FREENECT_INCLUDE_DIR libfreenect.h)
find_library(TWINRIG_FREENECT_LIBRARY freenect)
find_path(TWINRIG_OPENNI2_INCLUDE_DIR OpenNI.h PATH_SUFFIXES openni2)
find_library(TWINRIG_OPENNI2_LIBRARY OpenNI2)

add_library(devices
  src/fakenect.cpp
  src/kinect_source.cpp
  src/webcam.cpp
  src/xtion_source.cpp
)
add_library(twinrig::devices ALIAS devices)
set_target_properties(devices PROPERTIES OUTPUT_NAME twinrig_devices EXPORT_NAME devices POSITION_INDEPENDENT_CODE ON)
target_include_directories(devices PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(devices PUBLIC perception PRIVATE opencv_core opencv_imgproc)
target_include_directories(devices SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
twinrig_warnings(devices)

# The webcam's OpenCV VideoCapture lives in a module opened on the first webcam (src/video_input.hpp).
add_library(twinrig_video_input MODULE src/video_input_opencv.cpp)
set_target_properties(twinrig_video_input PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${TWINRIG_MODULE_OUTPUT_DIR}
                      CXX_VISIBILITY_PRESET hidden)
target_link_libraries(twinrig_video_input PRIVATE perception opencv_core opencv_imgproc opencv_videoio)
target_include_directories(twinrig_video_input PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(twinrig_video_input SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
twinrig_warnings(twinrig_video_input)
install(TARGETS twinrig_video_input LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/twinrig)
add_dependencies(devices twinrig_video_input)

# libfreenect is loaded at run time (dlopen): the system library for a device, its fakenect replacement
# for a dump; both share a soname, so each is opened by its full path.
if(TWINRIG_FREENECT_INCLUDE_DIR AND TWINRIG_FREENECT_LIBRARY)
  file(REAL_PATH ${TWINRIG_FREENECT_LIBRARY} freenect_real)
  target_include_directories(devices SYSTEM PRIVATE ${TWINRIG_FREENECT_INCLUDE_DIR})
  target_compile_definitions(devices PRIVATE TWINRIG_HAVE_LIBFREENECT=1 TWINRIG_LIBFREENECT_PATH="${freenect_real}")
  target_link_libraries(devices PRIVATE ${CMAKE_DL_LIBS})
  set(TWINRIG_HAVE_LIBFREENECT ON PARENT_SCOPE)
  message(STATUS "devices: Kinect v1 backend with libfreenect (${freenect_real})")
else()
  target_compile_definitions(devices PRIVATE TWINRIG_HAVE_LIBFREENECT=0)
  message(STATUS "devices: no libfreenect; the Kinect backend reports that it is not built")
endif()
if(TWINRIG_OPENNI2_INCLUDE_DIR AND TWINRIG_OPENNI2_LIBRARY)
  target_include_directories(devices SYSTEM PRIVATE ${TWINRIG_OPENNI2_INCLUDE_DIR})
  target_compile_definitions(devices PRIVATE TWINRIG_HAVE_OPENNI2=1)
  target_link_libraries(devices PRIVATE ${TWINRIG_OPENNI2_LIBRARY})
  message(STATUS "devices: Xtion backend with OpenNI2 (${TWINRIG_OPENNI2_LIBRARY})")
else()
  target_compile_definitions(devices PRIVATE TWINRIG_HAVE_OPENNI2=0)
  message(STATUS "devices: no OpenNI2; the Xtion backend reports that it is not built")
endif()
