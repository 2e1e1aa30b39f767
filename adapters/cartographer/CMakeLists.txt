# The pybind11 extension `cartographer_bridge` on Google Cartographer (the C++ library of
# cartographer-project/cartographer, pinned and fetched by build.sh into a cache; never copied
# into this repository). build.sh first builds the library's own target `cartographer` with the
# library's CMakeLists (libcartographer.a and its generated protobuf headers, in
# CARTOGRAPHER_BUILD), then this: the bridge linked to it and to the Debian packages the library
# needs. -DPython_EXECUTABLE=<python> -DCARTOGRAPHER_SRC=<source tree>
# -DCARTOGRAPHER_BUILD=<the library's build tree>.
cmake_minimum_required(VERSION 3.16)
project(cartographer_bridge CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
if(NOT CARTOGRAPHER_SRC OR NOT CARTOGRAPHER_BUILD)
  message(FATAL_ERROR "CARTOGRAPHER_SRC (the source tree) and CARTOGRAPHER_BUILD (the library's build tree) must be set")
endif()

find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
# what the library links against (its CMakeLists.txt)
find_package(absl REQUIRED)
find_package(Boost REQUIRED COMPONENTS iostreams)
find_package(Ceres REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Lua 5.3 REQUIRED)
find_package(Protobuf REQUIRED)
find_package(glog REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_search_module(CAIRO REQUIRED cairo>=1.12.16)

pybind11_add_module(cartographer_bridge src/bridge.cpp)
target_include_directories(cartographer_bridge SYSTEM PRIVATE
  ${CARTOGRAPHER_BUILD} ${CARTOGRAPHER_SRC} ${LUA_INCLUDE_DIR} ${CAIRO_INCLUDE_DIRS}
  ${Protobuf_INCLUDE_DIRS})
target_link_libraries(cartographer_bridge PRIVATE
  ${CARTOGRAPHER_BUILD}/libcartographer.a
  Ceres::ceres Eigen3::Eigen ${LUA_LIBRARIES} ${CAIRO_LIBRARIES} Boost::iostreams
  protobuf::libprotobuf glog::glog gflags
  absl::algorithm absl::base absl::debugging absl::flat_hash_map absl::memory absl::meta
  absl::numeric absl::str_format absl::strings absl::synchronization absl::time absl::utility
  pthread)
target_compile_options(cartographer_bridge PRIVATE -Wall)
