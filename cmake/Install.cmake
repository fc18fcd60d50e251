# `cmake --install`: the public headers, libesam_vk (shaders embedded), the esam tool, a CMake package
# (find_package(esam_vk CONFIG REQUIRED) → esam_vk::esam_vk) and a pkg-config file.
include(CMakePackageConfigHelpers)
set(ESAM_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/esam_vk)

install(FILES ${ESAM_PUBLIC_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/esam)
install(TARGETS esam_vk EXPORT esam_vk_targets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} NAMELINK_COMPONENT Development
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS esam RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT esam_vk_targets NAMESPACE esam_vk:: FILE esam_vkTargets.cmake DESTINATION ${ESAM_CMAKE_INSTALL_DIR})

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/esam_vkConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/esam_vkConfig.cmake INSTALL_DESTINATION ${ESAM_CMAKE_INSTALL_DIR})
# Before 1.0 only the same minor version is compatible (the SONAME says the same).
if(PROJECT_VERSION_MAJOR EQUAL 0)
  set(ESAM_COMPATIBILITY SameMinorVersion)
else()
  set(ESAM_COMPATIBILITY SameMajorVersion)
endif()
write_basic_package_version_file(${PROJECT_BINARY_DIR}/esam_vkConfigVersion.cmake VERSION ${PROJECT_VERSION}
                                 COMPATIBILITY ${ESAM_COMPATIBILITY})
install(FILES ${PROJECT_BINARY_DIR}/esam_vkConfig.cmake ${PROJECT_BINARY_DIR}/esam_vkConfigVersion.cmake
        DESTINATION ${ESAM_CMAKE_INSTALL_DIR})

# The prefix relative to the .pc file, so that the package works wherever `cmake --install --prefix` puts it.
file(RELATIVE_PATH ESAM_PC_TO_PREFIX /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
string(REGEX REPLACE "/$" "" ESAM_PC_TO_PREFIX "${ESAM_PC_TO_PREFIX}")
configure_file(${PROJECT_SOURCE_DIR}/cmake/esam_vk.pc.in ${PROJECT_BINARY_DIR}/esam_vk.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/esam_vk.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
