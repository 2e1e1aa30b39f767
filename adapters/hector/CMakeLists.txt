# The pybind11 extension `hector_bridge` on Hector SLAM's header-only core hector_slam_lib
# (hector_mapping/include/hector_slam_lib of tu-darmstadt-ros-pkg/hector_slam, pinned and fetched
# by build.sh into a cache; never copied into this repository), with Debian's Eigen and one small
# stand-in header for the ROS 1 include it has (src/standin). Built by build.sh for one
# interpreter: -DPython_EXECUTABLE=<python> -DHECTOR_SRC=<the extracted source tree>.
cmake_minimum_required(VERSION 3.16)
project(hector_bridge CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
if(NOT HECTOR_SRC)
  message(FATAL_ERROR "HECTOR_SRC (the hector_slam source tree) is not set")
endif()

find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

pybind11_add_module(hector_bridge src/bridge.cpp)
target_include_directories(hector_bridge PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/standin)
target_include_directories(hector_bridge SYSTEM PRIVATE ${HECTOR_SRC}/hector_mapping/include/hector_slam_lib)
target_link_libraries(hector_bridge PRIVATE Eigen3::Eigen)
target_compile_options(hector_bridge PRIVATE -w)
