# derivlab-recorder: every derivlab/* topic into an MCAP file (needs derivlab::mcap, i.e. zstd).
if(NOT TARGET derivlab_mcap)
  message(STATUS "no derivlab::mcap (zstd missing): no derivlab-recorder")
  return()
endif()
# The schema of every channel: lab_types.idl itself, embedded when CMake configures (and again
# whenever the IDL changes).
set(derivlab_lab_idl ${PROJECT_SOURCE_DIR}/idl/dds/lab_types.idl)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${derivlab_lab_idl})
file(READ ${derivlab_lab_idl} DERIVLAB_LAB_TYPES_IDL)
configure_file(lab_types_idl.h.in ${CMAKE_CURRENT_BINARY_DIR}/lab_types_idl.h @ONLY)

add_executable(derivlab-recorder main.cpp recorder_node.cpp)
target_include_directories(derivlab-recorder PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                           ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(derivlab-recorder PRIVATE derivlab::service derivlab::mcap
                      derivlab::config_proto derivlab::version)
