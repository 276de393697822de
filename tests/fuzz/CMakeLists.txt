# libFuzzer targets, built only when the compiler supports -fsanitize=fuzzer (clang++ does, g++
# does not). fuzz_pcd fuzzes the PCD parser and LZF codec; a short ctest runs it for a bounded
# number of inputs over a seed corpus generated in the build tree.
include(CheckCXXSourceCompiles)
set(_fuzz_probe "#include <cstddef>\n#include <cstdint>\nextern \"C\" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }\n")
set(CMAKE_REQUIRED_FLAGS "-fsanitize=fuzzer,address,undefined")
check_cxx_source_compiles("${_fuzz_probe}" LIDARLOC_HAVE_LIBFUZZER_ASAN)
set(_fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
if(NOT LIDARLOC_HAVE_LIBFUZZER_ASAN)
  set(CMAKE_REQUIRED_FLAGS "-fsanitize=fuzzer")
  check_cxx_source_compiles("${_fuzz_probe}" LIDARLOC_HAVE_LIBFUZZER)
  set(_fuzz_flags -fsanitize=fuzzer)
endif()
unset(CMAKE_REQUIRED_FLAGS)
if(NOT LIDARLOC_HAVE_LIBFUZZER_ASAN AND NOT LIDARLOC_HAVE_LIBFUZZER)
  message(STATUS "lidarloc: ${CMAKE_CXX_COMPILER_ID} has no libFuzzer (-fsanitize=fuzzer); fuzz targets not built")
  return()
endif()

# The parser sources are compiled into the fuzzer itself so that they carry its coverage
# instrumentation (the lidarloc library is not instrumented).
set(_pcd_sources
  ${PROJECT_SOURCE_DIR}/src/io/file_io.cpp
  ${PROJECT_SOURCE_DIR}/src/io/lzf.cpp
  ${PROJECT_SOURCE_DIR}/src/io/pcd_header.cpp
  ${PROJECT_SOURCE_DIR}/src/io/pcd_read.cpp
  ${PROJECT_SOURCE_DIR}/src/io/pcd_write.cpp)
add_executable(fuzz_pcd fuzz_pcd.cpp ${_pcd_sources})
target_link_libraries(fuzz_pcd PRIVATE lidarloc::headers)
target_compile_options(fuzz_pcd PRIVATE ${_fuzz_flags} -g)
target_link_options(fuzz_pcd PRIVATE ${_fuzz_flags})
lidarloc_strict_warnings(fuzz_pcd)

add_executable(fuzz_pcd_seeds make_seeds.cpp)
target_link_libraries(fuzz_pcd_seeds PRIVATE lidarloc::lidarloc)
lidarloc_strict_warnings(fuzz_pcd_seeds)

set(_seeds ${CMAKE_CURRENT_BINARY_DIR}/pcd_seeds)
add_test(NAME fuzz_pcd_seeds COMMAND fuzz_pcd_seeds ${_seeds})
set_tests_properties(fuzz_pcd_seeds PROPERTIES FIXTURES_SETUP fuzz_pcd_corpus)
add_test(NAME fuzz_pcd
         COMMAND fuzz_pcd -runs=20000 -seed=1 -max_len=4096 -timeout=10 -rss_limit_mb=2048
                 -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/ ${_seeds})
set_tests_properties(fuzz_pcd PROPERTIES FIXTURES_REQUIRED fuzz_pcd_corpus TIMEOUT 300)

# Bag containers and message decoders: one target per container plus one for the decoders, the
# bag sources compiled in (instrumented) with the decompressors and sqlite3 the library found.
# Seeds: the committed fixtures, copied into the build tree (libFuzzer writes into its corpus).
file(GLOB _bag_sources ${PROJECT_SOURCE_DIR}/src/io/bag/*.cpp)
set(_bag_fixtures ${PROJECT_SOURCE_DIR}/tests/bag/data)
add_library(lidarloc_bag_fuzz_objects OBJECT ${_bag_sources} ${PROJECT_SOURCE_DIR}/src/io/file_io.cpp)
target_link_libraries(lidarloc_bag_fuzz_objects PRIVATE lidarloc::headers)
target_compile_definitions(lidarloc_bag_fuzz_objects PRIVATE ${LIDARLOC_BAG_DEFINITIONS})
target_compile_options(lidarloc_bag_fuzz_objects PRIVATE ${_fuzz_flags} -g)
lidarloc_strict_warnings(lidarloc_bag_fuzz_objects)
foreach(_kind IN ITEMS ros1 mcap sqlite messages)
  add_executable(fuzz_bag_${_kind} fuzz_bag_${_kind}.cpp $<TARGET_OBJECTS:lidarloc_bag_fuzz_objects>)
  target_link_libraries(fuzz_bag_${_kind} PRIVATE lidarloc::headers ${LIDARLOC_BAG_LIBRARIES})
  target_compile_options(fuzz_bag_${_kind} PRIVATE ${_fuzz_flags} -g)
  target_link_options(fuzz_bag_${_kind} PRIVATE ${_fuzz_flags})
  lidarloc_strict_warnings(fuzz_bag_${_kind})
  set(_corpus ${CMAKE_CURRENT_BINARY_DIR}/bag_${_kind}_seeds)
  file(MAKE_DIRECTORY ${_corpus})
  if(_kind STREQUAL "ros1")
    file(GLOB _seeds ${_bag_fixtures}/*.bag)
  elseif(_kind STREQUAL "mcap")
    file(GLOB _seeds ${_bag_fixtures}/*.mcap)
  elseif(_kind STREQUAL "sqlite")
    file(GLOB _seeds ${_bag_fixtures}/*.db3)
  else()
    set(_seeds)
  endif()
  if(_seeds)
    file(COPY ${_seeds} DESTINATION ${_corpus})
  endif()
  add_test(NAME fuzz_bag_${_kind}
           COMMAND fuzz_bag_${_kind} -runs=3000 -seed=1 -max_len=65536 -timeout=10 -rss_limit_mb=2048
                   -max_total_time=30 -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/ ${_corpus})
  set_tests_properties(fuzz_bag_${_kind} PROPERTIES TIMEOUT 300)
endforeach()
