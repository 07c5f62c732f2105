# A third party's project that wants one part of twinrig: finds the installed package with COMPONENTS
# and links only what it asked for. Configured and built by tests/consumer/consume.sh (ctest: Install.*).
cmake_minimum_required(VERSION 3.25)
project(twinrig_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(twinrig 0.1 REQUIRED COMPONENTS ${TWINRIG_CONSUMER_COMPONENTS})
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE twinrig::${TWINRIG_CONSUMER_COMPONENTS})
if(TWINRIG_CONSUMER_COMPONENTS STREQUAL "control")
  target_compile_definitions(consumer PRIVATE TWINRIG_CONSUMER_CONTROL)
endif()
