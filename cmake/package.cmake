# `cmake --install build --prefix P`: the installable C++ package. find_package(derivlab 0.2
# REQUIRED COMPONENTS estimator) gives derivlab::estimator (needs only Eigen3), with
# derivlab::version; pkg-config --cflags --libs derivlab gives the same library.
if(NOT TARGET derivlab_estimator OR NOT TARGET derivlab_text OR NOT TARGET derivlab_version)
  return()  # a DERIVLAB_COMPONENTS build without the estimator: nothing to install
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(DERIVLAB_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/derivlab)

# Component estimator: the estimator library, its headers and the header-only helpers it uses.
install(TARGETS derivlab_estimator derivlab_text derivlab_version
        EXPORT derivlab-estimator-targets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/common/estimator/include/
                  ${PROJECT_SOURCE_DIR}/common/text/include/
                  ${PROJECT_BINARY_DIR}/common/version/include/
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT derivlab-estimator-targets NAMESPACE derivlab::
        DESTINATION ${DERIVLAB_CMAKE_INSTALL_DIR})

configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/package/derivlabConfig.cmake.in
  ${PROJECT_BINARY_DIR}/package/derivlabConfig.cmake
  INSTALL_DESTINATION ${DERIVLAB_CMAKE_INSTALL_DIR})
# 0.x: a minor version may break the API, so 0.2 accepts 0.2.* only.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/package/derivlabConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/package/derivlabConfig.cmake
              ${PROJECT_BINARY_DIR}/package/derivlabConfigVersion.cmake
        DESTINATION ${DERIVLAB_CMAKE_INSTALL_DIR})

# derivlab.pc, relocatable: the prefix is found from the file's own place.
file(RELATIVE_PATH DERIVLAB_PC_PREFIX_FROM_PCDIR /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)
configure_file(${CMAKE_CURRENT_LIST_DIR}/package/derivlab.pc.in ${PROJECT_BINARY_DIR}/package/derivlab.pc
               @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/package/derivlab.pc
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
