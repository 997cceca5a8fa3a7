# `cmake --install build --prefix P`: the installable C++ package. find_package(derivlab 0.2
# REQUIRED COMPONENTS estimator) gives derivlab::estimator (static, needs only Eigen3) and
# derivlab::estimator_shared, with derivlab::version; pkg-config --cflags --libs derivlab gives
# the same library (the shared one, where the linker finds both). A lab build
# (DERIVLAB_LAB ON) adds the components dds (derivlab::dds, the RAII layer over Cyclone DDS's C
# API, with its QoS presets) and msg (derivlab::msg, the lab's DDS types and their topics, and
# derivlab::msg_validate, the check of each sample); derivlabConfig.cmake looks for Cyclone DDS
# only when one of them is asked for. Every library is installed static and shared (the
# target's name with _shared: derivlab::dds_shared, derivlab::msg_shared, ...).
if(NOT TARGET derivlab_estimator OR NOT TARGET derivlab_text OR NOT TARGET derivlab_version)
  return()  # a DERIVLAB_COMPONENTS build without the estimator: nothing to install
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(DERIVLAB_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/derivlab)

# derivlab_shared_twin(<target>): <target>_shared, the same sources and usage requirements as a
# shared library of the same name, with the SONAME lib<name>.so.<major>.<minor> (0.x: a minor
# version may break the ABI), exported as derivlab::<export name>_shared. A derivlab library it
# links is replaced by that library's own twin (so libderivlab_dds.so needs
# libderivlab_process.so instead of holding a copy of it); the private dependencies a static
# library passes on to its users ($<LINK_ONLY:...>) are dropped, as a shared library holds them.
# An INTERFACE <target> (derivlab::msg) gets an INTERFACE twin that brings the twins of what it
# brings. The twins of <target>'s derivlab dependencies must exist before it.
function(derivlab_shared_twin target)
  get_target_property(type ${target} TYPE)
  set(props INTERFACE_INCLUDE_DIRECTORIES INTERFACE_COMPILE_FEATURES INTERFACE_LINK_LIBRARIES)
  if(type STREQUAL "INTERFACE_LIBRARY")
    add_library(${target}_shared INTERFACE)
  else()
    get_target_property(dir ${target} SOURCE_DIR)
    get_target_property(sources ${target} SOURCES)
    list(TRANSFORM sources PREPEND ${dir}/ REGEX "^[^/$]")
    add_library(${target}_shared SHARED ${sources})
    list(APPEND props INCLUDE_DIRECTORIES COMPILE_DEFINITIONS COMPILE_OPTIONS COMPILE_FEATURES
                      LINK_LIBRARIES)
    get_target_property(deps ${target} MANUALLY_ADDED_DEPENDENCIES)
    if(deps)
      add_dependencies(${target}_shared ${deps})
    endif()
    # INSTALL_RPATH $ORIGIN: an installed library finds the derivlab libraries it needs
    # beside itself, wherever the prefix was moved (a program's RUNPATH does not serve them).
    set_target_properties(${target}_shared PROPERTIES OUTPUT_NAME ${target}
      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
      INSTALL_RPATH "\$ORIGIN")
  endif()
  foreach(prop IN LISTS props)
    get_target_property(value ${target} ${prop})
    if(NOT value)
      continue()
    endif()
    if(prop MATCHES "LINK_LIBRARIES")
      set(twinned)
      foreach(lib IN LISTS value)
        if(lib MATCHES "^\\$<LINK_ONLY:")
          continue()
        endif()
        string(REGEX REPLACE "^derivlab::" "derivlab_" name "${lib}")
        if(TARGET ${name}_shared)
          set(lib ${name}_shared)
        endif()
        list(APPEND twinned ${lib})
      endforeach()
      set(value "${twinned}")
    endif()
    set_property(TARGET ${target}_shared PROPERTY ${prop} "${value}")
  endforeach()
  get_target_property(export_name ${target} EXPORT_NAME)
  set_target_properties(${target}_shared PROPERTIES EXPORT_NAME ${export_name}_shared)
endfunction()

# Component estimator: the estimator library (static: derivlab::estimator; shared:
# derivlab::estimator_shared), its headers and the header-only helpers it uses.
derivlab_shared_twin(derivlab_estimator)
install(TARGETS derivlab_estimator derivlab_estimator_shared derivlab_text derivlab_version
        EXPORT derivlab-estimator-targets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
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
  derivlab_shared_twin(derivlab_process)
  derivlab_shared_twin(derivlab_dds)
  install(TARGETS derivlab_dds derivlab_process derivlab_dds_shared derivlab_process_shared
          EXPORT derivlab-dds-targets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/common/dds/include/
                    ${PROJECT_SOURCE_DIR}/common/process/include/
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT derivlab-dds-targets NAMESPACE derivlab::
          DESTINATION ${DERIVLAB_CMAKE_INSTALL_DIR})
  list(APPEND DERIVLAB_PACKAGE_COMPONENTS dds)
  if(TARGET derivlab_msg AND TARGET derivlab_msg_types AND TARGET derivlab_msg_validate)
    derivlab_shared_twin(derivlab_msg_types)
    derivlab_shared_twin(derivlab_msg)
    derivlab_shared_twin(derivlab_msg_validate)
    install(TARGETS derivlab_msg derivlab_msg_types derivlab_msg_validate derivlab_msg_shared
                    derivlab_msg_types_shared derivlab_msg_validate_shared
            EXPORT derivlab-msg-targets
            ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
            LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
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
