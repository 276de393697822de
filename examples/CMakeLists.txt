# One command-line tool per examples/*.cpp (named after the file), in build/bin/.
# examples/common/ holds the small argument/JSON helpers the tools share. The tools may parse JSON
# input with nlohmann-json (header-only; never used by the library itself).
find_package(nlohmann_json 3 REQUIRED)
file(GLOB _tools CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src IN LISTS _tools)
  get_filename_component(name ${src} NAME_WE)
  lidarloc_add_tool(${name} ${src})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE lidarloc::sim nlohmann_json::nlohmann_json)
endforeach()

# The OpenCV image front end for flange_locate --image, when built (see the top-level CMakeLists).
if(TARGET lidarloc_opencv_frontend)
  target_link_libraries(flange_locate PRIVATE lidarloc::opencv_frontend)
endif()
