cmake_minimum_required(VERSION 3.16)

# The version is written once, in include/lidarloc/version.hpp (so vendored headers carry it too).
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/include/lidarloc/version.hpp _lidarloc_ver
     REGEX "^#define LIDARLOC_VERSION_STRING ")
string(REGEX REPLACE ".*\"([0-9.]+)\".*" "\\1" _lidarloc_ver "${_lidarloc_ver}")
project(lidarloc VERSION ${_lidarloc_ver} LANGUAGES CXX)

if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(LIDARLOC_TOP_LEVEL ON)
else()
  set(LIDARLOC_TOP_LEVEL OFF)
endif()

option(LIDARLOC_BUILD_TESTS "Build the Catch2 test suite" ${LIDARLOC_TOP_LEVEL})
option(LIDARLOC_BUILD_BENCHMARKS "Build the Google Benchmark executables" ${LIDARLOC_TOP_LEVEL})
option(LIDARLOC_BUILD_EXAMPLES "Build the command-line tools in examples/" ${LIDARLOC_TOP_LEVEL})
option(LIDARLOC_WERROR "Treat warnings as errors on lidarloc's own targets" OFF)
option(LIDARLOC_NATIVE "Opt-in: compile lidarloc's own targets with -march=native (never exported)" OFF)
option(LIDARLOC_INSTALL "Generate the install rules" ${LIDARLOC_TOP_LEVEL})
option(LIDARLOC_HEADER_CHECK "Compile every public header on its own (part of the tests)" ON)
option(LIDARLOC_TEST_PCH "Precompiled Catch2/Eigen header for the test executables" ON)
# Unity (jumbo) builds of the test executables: their translation units share
# the same heavy templates (Eigen, Catch2, the algorithms), so batching them cuts the build — the
# suite is built three times in CI — by avoiding re-instantiating them per file. The library
# headers stay self-contained (the header check compiles each one alone). A batch of 16 is a
# whole module's suite (12 files at most): g++ -O2 CPU for all suites 671 s in batches of 6,
# 388 s in batches of 16 (2026-12-13); the largest translation unit (flange) takes ≈ 60 s.
option(LIDARLOC_UNITY_BUILD "Unity-build the test executables (batches of LIDARLOC_UNITY_BATCH files)" OFF)
set(LIDARLOC_UNITY_BATCH 16 CACHE STRING "Translation units per unity batch")
set(LIDARLOC_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder of the real public datasets the tests read (tests skip with a message when absent)")

if(LIDARLOC_TOP_LEVEL)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    # Only for our own top-level builds: a consumer's choice is never overridden.
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
  # docs/design.md: -O2 is the portable default (CMake's Release default is -O3). Only CMake's own
  # default is replaced; flags a user sets on the command line stay.
  if(CMAKE_CXX_FLAGS_RELEASE STREQUAL "-O3 -DNDEBUG")
    set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG" CACHE STRING "Flags used by the compiler during Release builds" FORCE)
  endif()
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
endif()

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(LidarlocHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# nanoflann is header-only and Debian ships no CMake config for it: look for the header. The
# headers detect it themselves with __has_include, so a vendored copy needs no build-system help.
find_path(LIDARLOC_NANOFLANN_INCLUDE_DIR nanoflann.hpp)

# ---------------------------------------------------------------------------
# lidarloc::headers — the header-only core (Eigen, optionally nanoflann).
# lidarloc::lidarloc — headers + the small compiled part in src/ (file parsers).
add_library(lidarloc_headers INTERFACE)
add_library(lidarloc::headers ALIAS lidarloc_headers)
target_include_directories(lidarloc_headers INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(lidarloc_headers INTERFACE cxx_std_17)
target_link_libraries(lidarloc_headers INTERFACE Eigen3::Eigen)
if(LIDARLOC_NANOFLANN_INCLUDE_DIR AND NOT LIDARLOC_NANOFLANN_INCLUDE_DIR MATCHES "^/usr/include/?$")
  target_include_directories(lidarloc_headers SYSTEM INTERFACE $<BUILD_INTERFACE:${LIDARLOC_NANOFLANN_INCLUDE_DIR}>)
endif()
set_target_properties(lidarloc_headers PROPERTIES EXPORT_NAME headers)

file(GLOB_RECURSE LIDARLOC_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.cpp)
add_library(lidarloc ${LIDARLOC_SOURCES})
add_library(lidarloc::lidarloc ALIAS lidarloc)
target_link_libraries(lidarloc PUBLIC lidarloc_headers)
lidarloc_strict_warnings(lidarloc)
set_target_properties(lidarloc PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME lidarloc)

# Bags (ROS 1 bag, ROS 2 sqlite3, MCAP; src/io/bag/) are part of lidarloc. liblz4, libbz2, libzstd
# and sqlite3 are linked when found; without one, what it serves reports "unsupported" (ROS 1 and
# MCAP files without compression need none). LIDARLOC_BAG_DEFINITIONS / LIDARLOC_BAG_LIBRARIES are
# reused by the fuzz targets, which compile the bag sources themselves.
option(LIDARLOC_WITH_BAGS "Link liblz4, libbz2, libzstd and sqlite3 for bag reading when found" ON)
set(LIDARLOC_BAG_DEFINITIONS)
set(LIDARLOC_BAG_LIBRARIES)
if(LIDARLOC_WITH_BAGS AND NOT CMAKE_CROSSCOMPILING)
  set(_bag_found)
  foreach(_dep IN ITEMS "LZ4;lz4;lz4frame.h" "BZ2;bz2;bzlib.h" "ZSTD;zstd;zstd.h" "SQLITE3;sqlite3;sqlite3.h")
    list(GET _dep 0 _var)
    list(GET _dep 1 _lib)
    list(GET _dep 2 _hdr)
    find_library(LIDARLOC_${_var}_LIBRARY NAMES ${_lib})
    find_path(LIDARLOC_${_var}_INCLUDE_DIR ${_hdr})
    if(LIDARLOC_${_var}_LIBRARY AND LIDARLOC_${_var}_INCLUDE_DIR)
      list(APPEND LIDARLOC_BAG_DEFINITIONS LIDARLOC_HAVE_${_var}=1)
      list(APPEND LIDARLOC_BAG_LIBRARIES ${LIDARLOC_${_var}_LIBRARY})
      list(APPEND _bag_found ${_lib})
    endif()
  endforeach()
  message(STATUS "lidarloc: bag reading with: ${_bag_found}")
endif()
target_compile_definitions(lidarloc PRIVATE ${LIDARLOC_BAG_DEFINITIONS})
target_link_libraries(lidarloc PRIVATE ${LIDARLOC_BAG_LIBRARIES})

# lidarloc::opencv_frontend — the optional OpenCV image front end of the flange locator
# (include/lidarloc/flange/opencv/, header-only), only when OpenCV is found. The core never needs
# it. It is not installed as a target: its header is installed with the others, and a consumer
# with OpenCV links OpenCV itself (no find_dependency(OpenCV) forced on every consumer).
option(LIDARLOC_WITH_OPENCV "Build the OpenCV image front end (flange/opencv/) when OpenCV is found" ON)
# Not when cross-compiling: the toolchains search packages on the host too (header-only deps), and
# the host's OpenCV config would hand an aarch64 build x86-64 libraries.
if(LIDARLOC_WITH_OPENCV AND NOT CMAKE_CROSSCOMPILING)
  find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs)
endif()
if(LIDARLOC_WITH_OPENCV AND OpenCV_FOUND)
  add_library(lidarloc_opencv_frontend INTERFACE)
  add_library(lidarloc::opencv_frontend ALIAS lidarloc_opencv_frontend)
  target_link_libraries(lidarloc_opencv_frontend INTERFACE lidarloc_headers ${OpenCV_LIBS})
  target_include_directories(lidarloc_opencv_frontend SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
  target_compile_definitions(lidarloc_opencv_frontend INTERFACE LIDARLOC_HAVE_OPENCV=1)
  message(STATUS "lidarloc: OpenCV ${OpenCV_VERSION} found: building the flange image front end")
endif()

if(LIDARLOC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LIDARLOC_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(LIDARLOC_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

if(LIDARLOC_INSTALL)
  include(LidarlocInstall)
endif()
