# `cmake --install build --prefix P`: the installable C++ package. find_package(derivlab 0.2
# REQUIRED COMPONENTS estimator) gives derivlab::estimator (needs only Eigen3), with
# derivlab::version; pkg-config --cflags --libs derivlab gives the same library. A lab build
# (DERIVLAB_LAB ON) adds the components dds (derivlab::dds, the RAII layer over Cyclone DDS's C
# API, with its QoS presets) and msg (derivlab::msg, the lab's DDS types and their topics, and
# derivlab::msg_validate, the check of each sample); derivlabConfig.cmake looks for Cyclone DDS
# only when one of them is asked for.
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
set(DERIVLAB_PACKAGE_COMPONENTS estimator)

# Components dds and msg (lab builds only). derivlab::process (the DDS domain and loopback
# profile helpers) comes with dds, which links it.
if(TARGET derivlab_dds AND TARGET derivlab_process)
  install(TARGETS derivlab_dds derivlab_process EXPORT derivlab-dds-targets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/common/dds/include/
                    ${PROJECT_SOURCE_DIR}/common/process/include/
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT derivlab-dds-targets NAMESPACE derivlab::
          DESTINATION ${DERIVLAB_CMAKE_INSTALL_DIR})
  list(APPEND DERIVLAB_PACKAGE_COMPONENTS dds)
  if(TARGET derivlab_msg AND TARGET derivlab_msg_types AND TARGET derivlab_msg_validate)
    install(TARGETS derivlab_msg derivlab_msg_types derivlab_msg_validate
            EXPORT derivlab-msg-targets
            ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
            INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
    install(DIRECTORY ${PROJECT_SOURCE_DIR}/common/msg/include/
            DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
    # idlc's headers (one per idl/dds/*.idl) beside topics.h, which includes them by bare name.
    file(GLOB derivlab_package_idl_files ${PROJECT_SOURCE_DIR}/idl/dds/*.idl)
    foreach(idl IN LISTS derivlab_package_idl_files)
      get_filename_component(idl_name ${idl} NAME_WE)
      install(FILES ${PROJECT_BINARY_DIR}/idl/${idl_name}.h
              DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/derivlab/msg)
    endforeach()
    install(EXPORT derivlab-msg-targets NAMESPACE derivlab::
            DESTINATION ${DERIVLAB_CMAKE_INSTALL_DIR})
    list(APPEND DERIVLAB_PACKAGE_COMPONENTS msg)
  endif()
endif()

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
