include(CMakePackageConfigHelpers)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/lidarloc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS lidarloc_headers lidarloc lidarloc_sim EXPORT lidarlocTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT lidarlocTargets NAMESPACE lidarloc::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/lidarloc)

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/lidarlocConfig.cmake.in
  ${PROJECT_BINARY_DIR}/lidarlocConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/lidarloc)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/lidarlocConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/lidarlocConfig.cmake ${PROJECT_BINARY_DIR}/lidarlocConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/lidarloc)
