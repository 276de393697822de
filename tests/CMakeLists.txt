find_package(Catch2 2 REQUIRED)

# Catch2's main() compiled once for all test executables.
add_library(lidarloc_catch_main STATIC support/catch_main.cpp)
target_link_libraries(lidarloc_catch_main PUBLIC Catch2::Catch2 lidarloc::headers)
# Catch2 and Eigen parsed once, reused by every test executable (the suite is built three times
# in CI). The precompiled header lives on its own target: catch_main.cpp must see
# CATCH_CONFIG_MAIN before catch.hpp, so it cannot use it.
if(LIDARLOC_TEST_PCH)
  add_library(lidarloc_test_pch OBJECT support/pch.cpp)
  target_link_libraries(lidarloc_test_pch PRIVATE lidarloc::lidarloc lidarloc_catch_main)
  lidarloc_strict_warnings(lidarloc_test_pch)
  target_precompile_headers(lidarloc_test_pch PRIVATE <catch2/catch.hpp> <Eigen/Core> <Eigen/Geometry>
                            <vector> <string> <cmath> <algorithm>)
endif()
target_include_directories(lidarloc_catch_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(lidarloc_catch_main PUBLIC
  LIDARLOC_DATA_DIR="${LIDARLOC_DATA_DIR}"
  LIDARLOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  LIDARLOC_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")

# One test executable per module folder (tests/<module>/*.cpp → test_<module>), one ctest each.
file(GLOB _lidarloc_test_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS _lidarloc_test_dirs)
  # The tools' tests need the tools: without them (LIDARLOC_BUILD_EXAMPLES=OFF) there is nothing
  # to run, and a suite of skips would only be noise.
  if(dir STREQUAL "tools" AND NOT LIDARLOC_BUILD_EXAMPLES)
    continue()
  endif()
  if(NOT IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${dir} OR dir STREQUAL "support"
     OR dir STREQUAL "consumers" OR dir STREQUAL "fuzz" OR dir STREQUAL "firmware" OR dir STREQUAL "opencv")
    continue()
  endif()
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  if(NOT _srcs)
    continue()
  endif()
  add_executable(test_${dir} ${_srcs})
  target_link_libraries(test_${dir} PRIVATE lidarloc::lidarloc lidarloc_catch_main)
  lidarloc_strict_warnings(test_${dir})
  if(LIDARLOC_TEST_PCH)
    target_precompile_headers(test_${dir} REUSE_FROM lidarloc_test_pch)
  endif()
  # The tool tests stay file by file: they are cheap to compile (they run the tools through popen)
  # and each file keeps its own small helpers.
  if(LIDARLOC_UNITY_BUILD AND NOT dir STREQUAL "tools")
    set_target_properties(test_${dir} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${LIDARLOC_UNITY_BATCH})
  endif()
  add_test(NAME ${dir} COMMAND test_${dir})
  # 77: something was skipped (a dataset, tool or optional part absent; support/skip.hpp) and
  # nothing failed — ctest reports SKIPPED, never passed.
  set_tests_properties(${dir} PROPERTIES ENVIRONMENT "LIDARLOC_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
                       SKIP_RETURN_CODE 77)
endforeach()

# The optional OpenCV image front end (tests/opencv/ → test_opencv): only when OpenCV is found,
# without the shared precompiled header (its compile definitions differ).
if(TARGET lidarloc_opencv_frontend)
  file(GLOB _cv_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/opencv/*.cpp)
  add_executable(test_opencv ${_cv_srcs})
  target_link_libraries(test_opencv PRIVATE lidarloc::lidarloc lidarloc::opencv_frontend lidarloc_catch_main)
  lidarloc_strict_warnings(test_opencv)
  add_test(NAME opencv COMMAND test_opencv)
  set_tests_properties(opencv PROPERTIES ENVIRONMENT "LIDARLOC_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
                       SKIP_RETURN_CODE 77)
endif()

# Every public header compiles on its own (one generated translation unit per header).
# Umbrella headers — nothing but #pragma once, comments and #include "lidarloc/....hpp" — are
# self-contained when what they include is, and every included header has its own check, so they
# are not compiled again (≈ 90 s of g++ for the umbrellas, 30 s of it for lidarloc.hpp, which
# test_no_exceptions compiles anyway). A header with anything else in it is checked.
if(LIDARLOC_HEADER_CHECK)
file(GLOB_RECURSE _lidarloc_headers RELATIVE ${PROJECT_SOURCE_DIR}/include CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/include/lidarloc/*.hpp)
set(_hc_srcs)
set(_hc_umbrellas 0)
foreach(h IN LISTS _lidarloc_headers)
  if(h MATCHES "/detail/" OR h MATCHES "/pcl/" OR h MATCHES "/opencv/")
    continue()
  endif()
  file(READ ${PROJECT_SOURCE_DIR}/include/${h} _hc_text)
  string(REGEX REPLACE "#pragma once|//[^\n]*|#include \"lidarloc/[A-Za-z0-9_/]+\\.hpp\"" "" _hc_rest "${_hc_text}")
  string(STRIP "${_hc_rest}" _hc_rest)
  if(_hc_rest STREQUAL "")
    math(EXPR _hc_umbrellas "${_hc_umbrellas} + 1")
    continue()
  endif()
  string(REPLACE "/" "__" _name ${h})
  set(_src ${CMAKE_CURRENT_BINARY_DIR}/header_check/${_name}.cpp)
  file(CONFIGURE OUTPUT ${_src} CONTENT "#include <${h}>\n#include <${h}>  // include guard works\n")
  list(APPEND _hc_srcs ${_src})
endforeach()
message(STATUS "lidarloc: header check of ${_hc_umbrellas} umbrella headers skipped (only includes of checked headers)")
add_library(lidarloc_header_check OBJECT ${_hc_srcs})
target_link_libraries(lidarloc_header_check PRIVATE lidarloc::headers)
lidarloc_strict_warnings(lidarloc_header_check)
endif()

# The core without exceptions or RTTI, as firmware builds it.
add_executable(test_no_exceptions support/no_exceptions_main.cpp)
target_link_libraries(test_no_exceptions PRIVATE lidarloc::headers)
target_compile_options(test_no_exceptions PRIVATE -fno-exceptions -fno-rtti)
lidarloc_strict_warnings(test_no_exceptions)
add_test(NAME no_exceptions COMMAND test_no_exceptions)

# Tests of the command-line tools and of the packaging, when present.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/consumers/CMakeLists.txt)
  add_subdirectory(consumers)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()

# The layer order (docs/design.md, "Layers"): every include of include/ and src/ goes downward.
find_program(LIDARLOC_PYTHON3 NAMES python3)
if(LIDARLOC_PYTHON3)
  add_test(NAME layers COMMAND ${LIDARLOC_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/check_layers.py ${PROJECT_SOURCE_DIR})
endif()

# Golden outputs (scripts/golden.py): every tool on the real datasets and fixed simulator seeds
# gives the committed output (tests/golden), timing keys apart. The golden files are g++ Release
# output on x86-64; other compilers and the sanitizer builds may round differently, so only that
# configuration checks them.
if(LIDARLOC_BUILD_EXAMPLES AND LIDARLOC_PYTHON3 AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU"
   AND CMAKE_BUILD_TYPE STREQUAL "Release" AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  add_test(NAME golden COMMAND ${LIDARLOC_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/golden.py check
           ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${PROJECT_SOURCE_DIR}/tests/golden)
endif()
