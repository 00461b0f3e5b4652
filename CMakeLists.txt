# Gloam: a SIMD-first CPU renderer of Quantum Break's lighting pipeline.
# One static library per module; flags come from INTERFACE targets in cmake/GloamFlags.cmake.
cmake_minimum_required(VERSION 3.25)
project(gloam VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(GLOAM_BUILD_TESTS "Build the GoogleTest suites" ON)
option(GLOAM_BUILD_PERF "Build the benchmarks in perf/" ON)
option(GLOAM_BUILD_PEER "Build the OpenGL (llvmpipe) peer harness in perf/peer" OFF)
set(GLOAM_SANITIZE "" CACHE STRING "Sanitizers, e.g. address;undefined")

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GloamFlags)

find_package(hwy REQUIRED)
find_package(TBB REQUIRED)
find_package(glm REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(OpenImageIO REQUIRED)

add_subdirectory(core)
add_subdirectory(simd)
add_subdirectory(scene)
add_subdirectory(raster)
add_subdirectory(io)
add_subdirectory(apps)

if(GLOAM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(GLOAM_BUILD_PERF)
  find_package(benchmark REQUIRED)
  add_subdirectory(perf)
endif()
