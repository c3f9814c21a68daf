# hullcap: real-time markerless full-body motion capture.
# Module DAG (one way only): tools -> pipelines -> actors -> runtime.
cmake_minimum_required(VERSION 3.25)
project(hullcap VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HULLCAP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HULLCAP_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(HULLCAP_WITH_EGL "Build the headless EGL (GPU) carver" ON)
option(HULLCAP_WITH_OPEN3D "Build the Open3D comparison in benchmarks (needs libopen3d-dev)" OFF)
option(HULLCAP_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
set(HULLCAP_SANITIZE "none" CACHE STRING "Sanitizer: none, address (address+undefined), thread")
set_property(CACHE HULLCAP_SANITIZE PROPERTY STRINGS none address thread)

# Warnings for our own targets only.
add_library(hullcap_warnings INTERFACE)
target_compile_options(hullcap_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow=local
                       -Wnon-virtual-dtor -Wcast-align -Wunused -Woverloaded-virtual)

if(HULLCAP_SANITIZE STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
elseif(HULLCAP_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
elseif(NOT HULLCAP_SANITIZE STREQUAL "none")
  message(FATAL_ERROR "HULLCAP_SANITIZE must be none, address or thread (got '${HULLCAP_SANITIZE}')")
endif()

# -O3 for optimised builds, but not for sanitizer builds: those take their
# optimisation from CMAKE_CXX_FLAGS_<CONFIG> (tools/test.sh builds them at -O1).
if((CMAKE_BUILD_TYPE STREQUAL "Release" OR CMAKE_BUILD_TYPE STREQUAL "RelWithDebInfo")
   AND HULLCAP_SANITIZE STREQUAL "none")
  add_compile_options(-O3)
endif()

find_package(Threads REQUIRED)
find_package(TBB REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(PkgConfig REQUIRED)

# Built-in data (default motion clip, skin table) installed beside the binary
# and compiled-in paths for the build tree.
set(HULLCAP_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data")

add_subdirectory(runtime)
add_subdirectory(actors)
add_subdirectory(pipelines)
add_subdirectory(tools)

if(HULLCAP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
