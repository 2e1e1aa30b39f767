# The pybind11 extension `slam_constructor_bridge` on OSLL slam-constructor's header-only core
# (its src/, pinned and fetched by build.sh into a cache; never copied into this repository).
# Built by build.sh for one Python interpreter: -DPython_EXECUTABLE=<python>
# -DSLAM_CONSTRUCTOR_SRC=<the extracted source tree>.
cmake_minimum_required(VERSION 3.16)
project(slam_constructor_bridge CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
if(NOT SLAM_CONSTRUCTOR_SRC)
  message(FATAL_ERROR "SLAM_CONSTRUCTOR_SRC (the slam-constructor source tree) is not set")
endif()

find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

pybind11_add_module(slam_constructor_bridge src/bridge.cpp)
# the original's own flags (its CMakeLists: -O3 -pthread); its headers warn a lot with -Wall
target_compile_options(slam_constructor_bridge PRIVATE -O3 -pthread -w)
target_include_directories(slam_constructor_bridge SYSTEM PRIVATE ${SLAM_CONSTRUCTOR_SRC}/src)
