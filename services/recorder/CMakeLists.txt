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
# Foxglove's omgidl parser takes only a literal or a constant as an array length, not an
# expression: each "[NAME + N]" becomes the value of `const long NAME` plus N.
string(REGEX MATCHALL "\\[[A-Z_]+ \\+ [0-9]+\\]" derivlab_idl_sums "${DERIVLAB_LAB_TYPES_IDL}")
list(REMOVE_DUPLICATES derivlab_idl_sums)
foreach(sum IN LISTS derivlab_idl_sums)
  string(REGEX REPLACE "\\[([A-Z_]+) \\+ ([0-9]+)\\]" "\\1;\\2" parts "${sum}")
  list(GET parts 0 name)
  list(GET parts 1 add)
  if(NOT DERIVLAB_LAB_TYPES_IDL MATCHES "const long ${name} = ([0-9]+);")
    message(FATAL_ERROR "${derivlab_lab_idl}: array length ${sum}: no `const long ${name} = N;`")
  endif()
  math(EXPR value "${CMAKE_MATCH_1} + ${add}")
  string(REPLACE "${sum}" "[${value}]" DERIVLAB_LAB_TYPES_IDL "${DERIVLAB_LAB_TYPES_IDL}")
endforeach()
configure_file(lab_types_idl.h.in ${CMAKE_CURRENT_BINARY_DIR}/lab_types_idl.h @ONLY)

add_executable(derivlab-recorder main.cpp recorder_node.cpp)
target_include_directories(derivlab-recorder PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                           ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(derivlab-recorder PRIVATE derivlab::service derivlab::mcap
                      derivlab::config_proto derivlab::version)
