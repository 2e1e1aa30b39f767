# The pybind11 extension `mrpt_bridge` linking MRPT 2.5 from Debian (libmrpt-*-dev).
# Built by build.sh (called from slam_bench's scripts/setup-env.sh) for one Python interpreter,
# the one that runs the ROS 2 node: pass -DPython_EXECUTABLE=<that python>.
cmake_minimum_required(VERSION 3.16)
project(mrpt_bridge CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
find_package(MRPT 2.5 REQUIRED COMPONENTS slam maps obs config poses graphslam)

pybind11_add_module(mrpt_bridge src/bridge.cpp)
target_link_libraries(mrpt_bridge PRIVATE
  mrpt::slam mrpt::maps mrpt::obs mrpt::config mrpt::poses mrpt::graphslam)
